#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/vehicle_path.h"

namespace agrivo::sim {
namespace {

constexpr TimeNs kMs = 1'000'000;

double maxDiff(const SE3d& a, const SE3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

bool isIdentity(const SE3d& T, double tol) { return maxDiff(T, SE3d()) <= tol; }

Perturbations allPerturbations(std::uint64_t seed = 7) {
  Perturbations p;
  p.heading_wander_rad = 0.05;
  p.roll_rad = 0.03;
  p.pitch_rad = 0.02;
  p.height_m = 0.01;
  p.seed = seed;
  return p;
}

std::vector<Segment> mixedPath() {
  std::vector<Segment> s = straightDrive(1.0, 0.2);
  Segment arc;
  arc.kind = Segment::Kind::kArc;
  arc.distance_m = 1.5;
  arc.speed_mps = 0.15;
  arc.radius_m = -1.2;
  s.push_back(arc);
  s.push_back(spinInPlace(-1.0, 0.3).front());
  Segment pause;
  pause.kind = Segment::Kind::kPause;
  pause.duration_s = 2.0;
  s.push_back(pause);
  s.push_back(straightDrive(-0.5, 0.1).front());
  return s;
}

TEST(VehiclePath, StartsAtIdentity) {
  EXPECT_TRUE(isIdentity(VehiclePath(mixedPath()).pose(0), 0.0));
  const VehiclePath perturbed(mixedPath(), allPerturbations());
  EXPECT_TRUE(isIdentity(perturbed.pose(0), 1e-15));
  EXPECT_TRUE(isIdentity(perturbed.pose(-5), 1e-15));  // clamped
  // ...while the perturbations are non-zero later on.
  EXPECT_FALSE(isIdentity(
      VehiclePath({Segment{Segment::Kind::kPause, 0, 0.1, 0, 0.05, 1, 5.0}}, allPerturbations())
          .pose(3 * kNsPerSecond),
      1e-4));
  EXPECT_TRUE(isIdentity(VehiclePath({}).pose(12345), 0.0));
  EXPECT_EQ(VehiclePath({}).duration(), 0);
}

TEST(VehiclePath, Straight) {
  const VehiclePath path(straightDrive(3.05, 0.11));
  EXPECT_EQ(path.duration(), std::llround(3.05 / 0.11 * 1e9));
  EXPECT_EQ(path.duration(), 27'727'272'727);
  const SE3d end = path.pose(path.duration());
  EXPECT_NEAR(end.translation().x(), 3.05, 1e-12);
  EXPECT_NEAR(end.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(end.translation().z(), 0.0, 1e-12);
  EXPECT_NEAR(end.rotationAngle(), 0.0, 1e-12);
  EXPECT_TRUE(isIdentity(path.pose(path.duration() + 10 * kNsPerSecond).inverse() * end, 0.0));
  // Constant speed.
  EXPECT_NEAR(path.pose(10 * kNsPerSecond).translation().x(), 1.1, 1e-9);
  EXPECT_NEAR(path.distanceAt(10 * kNsPerSecond), 1.1, 1e-9);
  EXPECT_DOUBLE_EQ(path.distanceAt(path.duration()), 3.05);
  EXPECT_EQ(path.angleAt(path.duration()), 0.0);
  // Reverse.
  const SE3d back = VehiclePath(straightDrive(-2.0, 0.5)).pose(4 * kNsPerSecond);
  EXPECT_NEAR(back.translation().x(), -2.0, 1e-12);
  EXPECT_NEAR(VehiclePath(straightDrive(-2.0, 0.5)).distanceAt(4 * kNsPerSecond), 2.0, 1e-12);
}

TEST(VehiclePath, Spin) {
  const VehiclePath path(spinInPlace(kPi, deg2rad(3.0)));
  EXPECT_EQ(path.duration(), 60 * kNsPerSecond);
  const SE3d end = path.pose(path.duration());
  EXPECT_NEAR(std::fabs(end.yaw()), kPi, 1e-12);
  EXPECT_NEAR(end.rotationAngle(), kPi, 1e-12);
  EXPECT_LT(end.translation().norm(), 1e-15);
  EXPECT_NEAR(path.pose(30 * kNsPerSecond).yaw(), kPi / 2, 1e-12);
  EXPECT_LT(path.pose(30 * kNsPerSecond).translation().norm(), 1e-15);
  EXPECT_NEAR(path.angleAt(path.duration()), kPi, 1e-15);
  EXPECT_EQ(path.distanceAt(path.duration()), 0.0);
  // Clockwise.
  EXPECT_NEAR(VehiclePath(spinInPlace(-1.0, 0.5)).pose(kNsPerSecond).yaw(), -0.5, 1e-12);
}

TEST(VehiclePath, Arc) {
  Segment arc;
  arc.kind = Segment::Kind::kArc;
  arc.radius_m = 2.0;
  arc.distance_m = kPi / 2 * 2.0;
  arc.speed_mps = 0.1;
  const VehiclePath path({arc});
  const SE3d end = path.pose(path.duration());
  EXPECT_NEAR(end.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(end.translation().y(), 2.0, 1e-12);
  EXPECT_NEAR(end.yaw(), kPi / 2, 1e-12);
  EXPECT_NEAR(path.angleAt(path.duration()), kPi / 2, 1e-12);
  EXPECT_NEAR(path.distanceAt(path.duration()), kPi, 1e-12);
  // Every intermediate point lies on the circle of centre (0, 2), tangent to the heading.
  for (TimeNs t = 0; t <= path.duration(); t += path.duration() / 37) {
    const SE3d T = path.pose(t);
    const Eigen::Vector3d c(0.0, 2.0, 0.0);
    EXPECT_NEAR((T.translation() - c).norm(), 2.0, 1e-12);
    EXPECT_NEAR(T.yaw(), path.distanceAt(t) / 2.0, 1e-12);
  }
  // Right turn (negative radius).
  arc.radius_m = -2.0;
  const SE3d right = VehiclePath({arc}).pose(VehiclePath({arc}).duration());
  EXPECT_NEAR(right.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(right.translation().y(), -2.0, 1e-12);
  EXPECT_NEAR(right.yaw(), -kPi / 2, 1e-12);
}

TEST(VehiclePath, SegmentsChain) {
  // Straight 1 m, turn left 90 deg, straight 1 m: ends at (1, 1) facing +y.
  std::vector<Segment> s = straightDrive(1.0, 0.25);
  s.push_back(spinInPlace(kPi / 2, 0.5).front());
  s.push_back(straightDrive(1.0, 0.25).front());
  const VehiclePath path(s);
  EXPECT_EQ(path.segmentStart(0), 0);
  EXPECT_EQ(path.segmentStart(1), 4 * kNsPerSecond);
  EXPECT_EQ(path.segmentStart(2), 4 * kNsPerSecond + std::llround(kPi * 1e9));
  EXPECT_EQ(path.segmentStart(3), path.duration());
  const SE3d end = path.pose(path.duration());
  EXPECT_NEAR(end.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(end.translation().y(), 1.0, 1e-12);
  EXPECT_NEAR(end.yaw(), kPi / 2, 1e-12);
  EXPECT_NEAR(path.distanceAt(path.duration()), 2.0, 1e-12);
}

TEST(VehiclePath, SquareLoopCloses) {
  const double side = 3.0;
  const VehiclePath path(squareLoop(side, 0.2, 0.1));
  ASSERT_EQ(path.segments().size(), 8u);
  const SE3d end = path.pose(path.duration());
  EXPECT_LT(maxDiff(end, SE3d()), 1e-9);
  EXPECT_NEAR(path.distanceAt(path.duration()), 4 * side, 1e-12);
  EXPECT_NEAR(path.angleAt(path.duration()), 2 * kPi, 1e-12);
  // Halfway round: at the opposite corner (side, side), heading pi.
  const SE3d half = path.pose(path.segmentStart(4));
  EXPECT_NEAR(half.translation().x(), side, 1e-12);
  EXPECT_NEAR(half.translation().y(), side, 1e-12);
  EXPECT_NEAR(std::fabs(half.yaw()), kPi, 1e-12);
}

TEST(VehiclePath, LatheStepsLandExactlyOnFrames) {
  const VehiclePath path(latheSteps(70, 0.010, 1.0));
  EXPECT_EQ(path.duration(), 70 * kNsPerSecond);
  for (int k = 0; k <= 70; ++k) {
    const TimeNs t = k * kNsPerSecond;
    const SE3d T = path.pose(t);
    EXPECT_NEAR(T.translation().x(), k * 0.010, 1e-12) << "k = " << k;
    EXPECT_EQ(T.translation().y(), 0.0);
    EXPECT_EQ(T.rotationAngle(), 0.0);
    EXPECT_NEAR(path.distanceAt(t), k * 0.010, 1e-12);
    if (k < 70) {
      // Piecewise constant until the next frame, which sees the next step.
      for (const TimeNs dt : {TimeNs{1}, kMs, kNsPerSecond / 2, kNsPerSecond - 1})
        EXPECT_EQ(path.pose(t + dt).translation(), T.translation()) << "k = " << k;
      EXPECT_NEAR(path.pose(t + kNsPerSecond).translation().x() - T.translation().x(), 0.010,
                  1e-12);
    }
  }
  // A period that is not a whole number of ns in binary: 1/30 s.
  const VehiclePath fast(latheSteps(90, 0.001, 1.0 / 30.0));
  const TimeNs period = std::llround(1e9 / 30.0);
  EXPECT_EQ(fast.duration(), 90 * period);
  for (int k = 0; k <= 90; ++k) {
    EXPECT_NEAR(fast.pose(k * period).translation().x(), k * 0.001, 1e-12) << k;
    if (k > 0) {
      EXPECT_NEAR(fast.pose(k * period - 1).translation().x(), (k - 1) * 0.001, 1e-12);
    }
  }
}

TEST(VehiclePath, LatheStepsFollowHeadingAndWander) {
  // After a quarter turn the steps go along +y.
  std::vector<Segment> s = spinInPlace(kPi / 2, 0.5);
  s.push_back(latheSteps(5, 0.02, 0.5).front());
  const VehiclePath path(s);
  const SE3d end = path.pose(path.duration());
  EXPECT_NEAR(end.translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(end.translation().y(), 0.1, 1e-12);
  // With wander, still piecewise constant between the moves, each move 20 mm long.
  Perturbations p;
  p.heading_wander_rad = 0.1;
  const VehiclePath wandering(latheSteps(20, 0.02, 0.5), p);
  const TimeNs period = kNsPerSecond / 2;
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d a = wandering.pose(k * period).translation();
    EXPECT_EQ(wandering.pose(k * period + period - 1).translation(), a);
    EXPECT_NEAR((wandering.pose((k + 1) * period).translation() - a).norm(), 0.02, 1e-12);
  }
  EXPECT_GT(std::fabs(wandering.pose(wandering.duration()).translation().y()), 1e-5);
}

TEST(VehiclePath, PerturbationsBoundedByAmplitudes) {
  Segment pause;
  pause.kind = Segment::Kind::kPause;
  pause.duration_s = 600.0;
  const Perturbations p = allPerturbations(3);
  const VehiclePath path({pause}, p);
  double max_w = 0, max_r = 0, max_p = 0, max_h = 0;
  for (TimeNs t = 0; t <= path.duration(); t += 7 * kMs) {
    const PerturbationValues v = path.perturbationAt(t);
    max_w = std::max(max_w, std::fabs(v.wander_rad));
    max_r = std::max(max_r, std::fabs(v.roll_rad));
    max_p = std::max(max_p, std::fabs(v.pitch_rad));
    max_h = std::max(max_h, std::fabs(v.height_m));
  }
  EXPECT_LE(max_w, p.heading_wander_rad);
  EXPECT_LE(max_r, p.roll_rad);
  EXPECT_LE(max_p, p.pitch_rad);
  EXPECT_LE(max_h, p.height_m);
  // ...and not trivially small: a long run comes near the amplitude.
  EXPECT_GT(max_w, 0.3 * p.heading_wander_rad);
  EXPECT_GT(max_r, 0.3 * p.roll_rad);
  EXPECT_GT(max_p, 0.3 * p.pitch_rad);
  EXPECT_GT(max_h, 0.3 * p.height_m);
}

TEST(VehiclePath, RollPitchHeightShowUpInPose) {
  Perturbations p;
  p.roll_rad = 0.03;
  p.pitch_rad = 0.02;
  p.height_m = 0.01;
  const VehiclePath path(straightDrive(2.0, 0.2), p);
  const VehiclePath flat(straightDrive(2.0, 0.2));
  double max_roll = 0, max_pitch = 0, max_z = 0;
  for (TimeNs t = 0; t <= path.duration(); t += 50 * kMs) {
    const SE3d T = path.pose(t);
    const PerturbationValues v = path.perturbationAt(t);
    const Eigen::Vector3d rpy = T.rollPitchYaw();
    EXPECT_NEAR(rpy.x(), v.roll_rad, 1e-12);
    EXPECT_NEAR(rpy.y(), v.pitch_rad, 1e-12);
    EXPECT_NEAR(rpy.z(), 0.0, 1e-12);  // no wander
    EXPECT_NEAR(T.translation().z(), v.height_m, 1e-15);
    // The ground track is the planar path.
    EXPECT_NEAR(T.translation().x(), flat.pose(t).translation().x(), 1e-15);
    EXPECT_NEAR(T.translation().y(), 0.0, 1e-15);
    // R = Rz(yaw) Ry(pitch) Rx(roll).
    EXPECT_LT(maxDiff(T, SE3d::fromRollPitchYaw(v.roll_rad, v.pitch_rad, 0.0, T.translation())),
              1e-15);
    max_roll = std::max(max_roll, std::fabs(rpy.x()));
    max_pitch = std::max(max_pitch, std::fabs(rpy.y()));
    max_z = std::max(max_z, std::fabs(T.translation().z()));
  }
  EXPECT_GT(max_roll, 0.005);
  EXPECT_GT(max_pitch, 0.003);
  EXPECT_GT(max_z, 0.001);
  // Each perturbation has its own stream: adding roll does not change the pitch.
  Perturbations only_pitch;
  only_pitch.pitch_rad = 0.02;
  EXPECT_EQ(
      VehiclePath(straightDrive(2.0, 0.2), only_pitch).perturbationAt(3 * kNsPerSecond).pitch_rad,
      path.perturbationAt(3 * kNsPerSecond).pitch_rad);
}

TEST(VehiclePath, WanderSteersButKeepsDistance) {
  Perturbations p;
  p.heading_wander_rad = 0.05;
  p.seed = 11;
  const VehiclePath plain(straightDrive(5.0, 0.5));
  const VehiclePath wander(straightDrive(5.0, 0.5), p);
  ASSERT_EQ(plain.duration(), wander.duration());
  const TimeNs end = wander.duration();
  EXPECT_GT((wander.pose(end).translation() - plain.pose(end).translation()).norm(), 1e-3);
  EXPECT_EQ(wander.distanceAt(end), plain.distanceAt(end));
  EXPECT_EQ(wander.angleAt(end), plain.angleAt(end));
  EXPECT_EQ(wander.planarPose(end).translation(), plain.pose(end).translation());
  // Yaw = planar heading + wander, and the position moves along that heading at the speed.
  double length = 0.0;
  Eigen::Vector3d prev = wander.pose(0).translation();
  for (TimeNs t = 0; t < end; t += 10 * kMs) {
    const TimeNs dt = 10 * kMs;
    EXPECT_NEAR(wander.pose(t).yaw(), wander.perturbationAt(t).wander_rad, 1e-12);
    const Eigen::Vector3d step = wander.pose(t + dt).translation() - wander.pose(t).translation();
    const double heading_mid = wander.pose(t + dt / 2).yaw();
    // (A chord over 10 ms deviates from the mid-time tangent by ~ heading'' * dt^2 / 24.)
    EXPECT_NEAR(std::atan2(step.y(), step.x()), heading_mid, 1e-4);
    EXPECT_NEAR(step.norm(), 0.5 * 0.01, 1e-9);
    length += (wander.pose(t + dt).translation() - prev).norm();
    prev = wander.pose(t + dt).translation();
  }
  EXPECT_NEAR(length, 5.0, 1e-6);
}

TEST(VehiclePath, WanderOnArcAndReverse) {
  Segment arc;
  arc.kind = Segment::Kind::kArc;
  arc.radius_m = 1.5;
  arc.distance_m = -2.0;  // reverse along a left-steered arc
  arc.speed_mps = 0.2;
  Perturbations p;
  p.heading_wander_rad = 0.04;
  const VehiclePath path({arc}, p);
  const TimeNs dt = 10 * kMs;
  for (TimeNs t = 0; t + dt <= path.duration(); t += 97 * kMs) {
    const Eigen::Vector3d step = path.pose(t + dt).translation() - path.pose(t).translation();
    const double heading_mid = path.pose(t + dt / 2).yaw();
    // Reversing: the motion is opposite the heading.
    EXPECT_NEAR(std::atan2(-step.y(), -step.x()), heading_mid, 1e-4);
    EXPECT_NEAR(step.norm(), 0.2 * 0.01, 1e-7);
  }
}

TEST(VehiclePath, DeterministicPerSeed) {
  const VehiclePath a(mixedPath(), allPerturbations(5));
  const VehiclePath b(mixedPath(), allPerturbations(5));
  const VehiclePath c(mixedPath(), allPerturbations(6));
  double max_ac = 0.0;
  for (TimeNs t = 0; t <= a.duration(); t += 333 * kMs) {
    EXPECT_EQ(a.pose(t).matrix(), b.pose(t).matrix());
    max_ac = std::max(max_ac, maxDiff(a.pose(t), c.pose(t)));
  }
  EXPECT_GT(max_ac, 1e-3);
}

TEST(VehiclePath, Continuous) {
  const VehiclePath path(mixedPath(), allPerturbations());
  // Speeds <= 0.2 m/s, yaw rate <= 0.3 rad/s plus the perturbations' (<= amplitude * 2 pi * 2 Hz).
  for (TimeNs t = 0; t + kMs <= path.duration(); t += kMs) {
    const SE3d d = path.pose(t).inverse() * path.pose(t + kMs);
    ASSERT_LT(d.translation().norm(), 0.2e-3 + 0.01 * 4 * kPi * 1e-3 + 1e-9) << t;
    ASSERT_LT(d.rotationAngle(), 0.3e-3 + 0.1 * 4 * kPi * 1e-3) << t;
  }
  // Across segment boundaries in particular (both sides of each start).
  for (std::size_t i = 1; i < path.segments().size(); ++i) {
    const TimeNs t = path.segmentStart(i);
    EXPECT_LT(maxDiff(path.pose(t - 1), path.pose(t)), 1e-8) << i;
    EXPECT_LT(maxDiff(path.pose(t), path.pose(t + 1)), 1e-8) << i;
  }
}

void expectInvalid(const Segment& s, const std::string& field, std::size_t index = 1) {
  std::vector<Segment> segments = straightDrive(1.0, 0.1);
  segments.insert(segments.begin() + static_cast<std::ptrdiff_t>(index), s);
  try {
    VehiclePath path(segments);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("segment " + std::to_string(index)), std::string::npos) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
  }
}

TEST(VehiclePath, InvalidSegmentsThrow) {
  const double nan = std::nan("");
  const double inf = HUGE_VAL;
  Segment s;
  s.kind = Segment::Kind::kStraight;
  s.distance_m = 1.0;
  s.speed_mps = 0.0;
  expectInvalid(s, "speed_mps");
  s.speed_mps = -0.1;
  expectInvalid(s, "speed_mps");
  s.speed_mps = nan;
  expectInvalid(s, "speed_mps");
  s.speed_mps = 0.1;
  s.distance_m = inf;
  expectInvalid(s, "distance_m");
  s.distance_m = 1e12;  // 3e5 years
  expectInvalid(s, "distance_m");

  Segment spin = spinInPlace(1.0, 0.0).front();
  expectInvalid(spin, "rate_radps");
  spin.rate_radps = 0.1;
  spin.angle_rad = nan;
  expectInvalid(spin, "angle_rad");

  Segment arc;
  arc.kind = Segment::Kind::kArc;
  arc.distance_m = 1.0;
  arc.radius_m = 0.0;
  expectInvalid(arc, "radius_m");
  arc.radius_m = nan;
  expectInvalid(arc, "radius_m");
  arc.radius_m = 1.0;
  arc.speed_mps = -1.0;
  expectInvalid(arc, "speed_mps");

  Segment pause;
  pause.kind = Segment::Kind::kPause;
  pause.duration_s = -1.0;
  expectInvalid(pause, "duration_s");
  pause.duration_s = inf;
  expectInvalid(pause, "duration_s");

  Segment steps = latheSteps(-1, 0.01, 1.0).front();
  expectInvalid(steps, "steps");
  steps = latheSteps(3, 0.01, 0.0).front();
  expectInvalid(steps, "step_period_s");
  steps = latheSteps(3, 0.01, 1e-12).front();  // rounds to 0 ns
  expectInvalid(steps, "step_period_s");
  steps = latheSteps(3, nan, 1.0).front();
  expectInvalid(steps, "step_m");
  expectInvalid(steps, "step_m", 0);

  // Fields a kind does not use are ignored; zero-length segments are fine.
  Segment spin_ok = spinInPlace(0.0, 0.1).front();
  spin_ok.speed_mps = -1.0;
  EXPECT_NO_THROW(VehiclePath({spin_ok, latheSteps(0, 0.01, 1.0).front()}));

  // Perturbations.
  Perturbations p;
  p.roll_rad = -0.1;
  EXPECT_THROW(VehiclePath(straightDrive(1, 1), p), InvalidArgument);
  p = {};
  p.min_hz = 0.0;
  EXPECT_THROW(VehiclePath(straightDrive(1, 1), p), InvalidArgument);
  p = {};
  p.max_hz = 0.1;  // below min_hz
  EXPECT_THROW(VehiclePath(straightDrive(1, 1), p), InvalidArgument);
  p = {};
  p.components = 0;
  EXPECT_THROW(VehiclePath(straightDrive(1, 1), p), InvalidArgument);
  p = {};
  p.height_m = nan;
  EXPECT_THROW(VehiclePath::validate(straightDrive(1, 1), p), InvalidArgument);
  EXPECT_NO_THROW(VehiclePath::validate(mixedPath(), allPerturbations()));
}

}  // namespace
}  // namespace agrivo::sim
