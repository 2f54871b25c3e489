// The downward odometer on fast simulated scenes (flat "lathe_dots" ground, ~20 ms per image):
// accuracy against the simulator's ground truth, tilted and non-ideal rigs, missing frames,
// loss and recovery, turning, standing still, the mono mode, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "stereo_sim_run.h"

namespace agrivo {
namespace {

using test::MultiRunner;
using test::StereoRun;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The seed rig over the flat dotted reference texture, 10 Hz.
sim::Scenario flatScenario(std::vector<sim::Segment> path) {
  sim::Scenario s = sim::namedScenario("lathe-soil-flat");
  s.name = "test-flat";
  s.scene.ground.material = "lathe_dots";
  s.sensor.rate_hz = 10.0;
  s.path = std::move(path);
  return s;
}

std::vector<StereoRun> run(const sim::Scenario& sc, std::vector<StereoDownOdometer*> odos,
                           std::function<void(std::size_t, std::vector<cv::Mat>&)> tamper = {}) {
  const sim::SequenceSimulator simulator(sc);
  MultiRunner r;
  r.odometers = std::move(odos);
  r.tamper = std::move(tamper);
  simulator.run(r, 2);
  return r.runs;
}

TEST(StereoDown, RejectsBadRigsOptionsAndInput) {
  const sim::Scenario sc = flatScenario(sim::straightDrive(0.1, 0.1));
  const sim::SequenceSimulator simulator(sc);
  StereoRig rig = test::rigOf(simulator);
  StereoRig forward = rig;
  forward.T_B_S0 = cameraMountPose(0, 0.05, 0.9, 20 * kDeg);
  forward.T_B_S1 = cameraMountPose(0, -0.05, 0.9, 20 * kDeg);
  EXPECT_THROW(StereoDownOdometer o(forward), InvalidArgument);
  StereoRig same = rig;
  same.T_B_S1 = same.T_B_S0;
  EXPECT_THROW(StereoDownOdometer o(same), InvalidArgument);
  StereoDownOptions bad;
  bad.window_size = 4;
  EXPECT_THROW(StereoDownOdometer o(rig, bad), InvalidArgument);
  EXPECT_THROW(StereoDownOdometer o(rig.cam0, forward.T_B_S0), InvalidArgument);

  StereoDownOdometer odo(rig);
  EXPECT_TRUE(odo.stereo());
  const auto imgs = simulator.renderFrame(0);
  const cv::Mat small(100, 100, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(odo.process(test::view(small), test::view(imgs[1]), 0), InvalidArgument);
  EXPECT_THROW(odo.process(test::view(imgs[0]), 0), CheckError);
  odo.process(test::view(imgs[0]), test::view(imgs[1]), 1000);
  EXPECT_THROW(odo.process(test::view(imgs[0]), test::view(imgs[1]), 1000), InvalidArgument);
}

TEST(StereoDown, FlatStraightDefaultSeedAndMono) {
  const sim::Scenario sc = flatScenario(sim::straightDrive(0.3, 0.1));
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  StereoDownOptions every_frame_windows;
  every_frame_windows.direct_fast_path = false;  // the windows matched on every frame as well
  StereoDownOdometer def(rig), seed(rig, StereoDownOptions::seedPreset()),
      mono(rig.cam0, rig.T_B_S0), slow(rig, every_frame_windows);
  const auto runs = run(sc, {&def, &seed, &mono, &slow});
  ASSERT_EQ(runs.size(), 4u);
  const StereoRun& d = runs[0];
  EXPECT_EQ(d.results.front().status, TrackingStatus::kInitializing);
  EXPECT_EQ(d.lost(), 0);
  EXPECT_LT(std::abs(d.distanceError()), 0.001) << d.distanceError();
  EXPECT_LT(d.endPointError(), 0.002);
  EXPECT_LT(std::abs(d.headingError()), 0.05 * kDeg);
  for (std::size_t k = 1; k < d.results.size(); ++k) {
    const StereoDownResult& r = d.results[k];
    EXPECT_EQ(r.status, TrackingStatus::kTracking) << k;
    EXPECT_NEAR(r.height_m, 0.453, 0.002) << k;  // flat ground at z = 0, camera at 0.453 m
    EXPECT_NEAR(r.disparity_y_px, 0.0, 0.1);
    if (r.windows_used == 0) {  // the fast path: the direct alignment alone
      EXPECT_TRUE(r.direct_used) << k;
      EXPECT_GE(r.direct_inliers, 100) << k;
    } else {
      EXPECT_GT(r.peak_height, 0.8);
      EXPECT_GE(r.windows_used, 6);
    }
    EXPECT_GT(r.quality, 0.3);
    EXPECT_GT(r.step_covariance(0, 0), 0.0);
    EXPECT_LT(r.step_covariance(0, 0), 1e-6);  // < (1 mm)^2
    EXPECT_GT(r.v_max_mps, r.speed_mps);
    EXPECT_FALSE(r.near_speed_limit);
  }
  EXPECT_LT(std::abs(runs[1].distanceError()), 0.01) << runs[1].distanceError();
  EXPECT_TRUE(runs[1].last().used_external_heading);
  EXPECT_LT(std::abs(runs[2].distanceError()), 0.003) << runs[2].distanceError();
  EXPECT_EQ(runs[2].last().height_m, rig.T_B_S0.translation().z());
  // Windows on every frame, refined by the direct alignment.
  const StereoRun& w = runs[3];
  EXPECT_EQ(w.lost(), 0);
  EXPECT_LT(std::abs(w.distanceError()), 0.001) << w.distanceError();
  for (std::size_t k = 1; k < w.results.size(); ++k) {
    EXPECT_GT(w.results[k].peak_height, 0.8) << k;
    EXPECT_GE(w.results[k].windows_used, 6) << k;
    EXPECT_TRUE(w.results[k].direct_used) << k;
  }
}

TEST(StereoDown, TiltedRigIsHandledThroughTBS) {
  // Both cameras pitched 12 deg from straight down and rolled 4 deg: the default preset
  // works in the body frame through T_BS; the seed assumes perpendicular cameras.
  sim::Scenario sc = flatScenario(sim::straightDrive(0.3, 0.1));
  sc.rig.cameras[0].T_BS = cameraMountPose(0.0, 0.05, 0.453, 78 * kDeg, 0.0, 4 * kDeg);
  sc.rig.cameras[1].T_BS = cameraMountPose(0.0, -0.05, 0.453, 78 * kDeg, 0.0, 4 * kDeg);
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  StereoDownOdometer def(rig), seed(rig, StereoDownOptions::seedPreset());
  const auto runs = run(sc, {&def, &seed});
  EXPECT_EQ(runs[0].lost(), 0);
  EXPECT_LT(std::abs(runs[0].distanceError()), 0.001) << runs[0].distanceError();
  EXPECT_LT(runs[0].endPointError(), 0.002);
  EXPECT_GT(runs[1].endPointError(), 3 * runs[0].endPointError());
}

TEST(StereoDown, NonIdealRigIsRectified) {
  // The right camera yawed 0.4 deg and with another focal length: rectified, then matched.
  sim::Scenario sc = flatScenario(sim::straightDrive(0.2, 0.1));
  sc.rig.cameras[1].T_BS = cameraMountPose(0.0, -0.05, 0.453, 90 * kDeg, 0.4 * kDeg);
  sc.rig.cameras[1].camera.fx = sc.rig.cameras[1].camera.fy = 580.0;
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  ASSERT_FALSE(rig.isRectified());
  StereoDownOdometer def(rig);
  const auto runs = run(sc, {&def});
  EXPECT_EQ(runs[0].lost(), 0);
  EXPECT_LT(std::abs(runs[0].distanceError()), 0.002) << runs[0].distanceError();
  EXPECT_NEAR(runs[0].last().height_m, 0.453, 0.003);
}

TEST(StereoDown, MissingFramesAreDetectedAndBridged) {
  sim::Scenario sc = flatScenario(sim::straightDrive(0.3, 0.15));
  sc.sensor.dropped_frames = {5, 11, 12};
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  StereoDownOdometer def(rig), seed(rig, StereoDownOptions::seedPreset());
  const auto runs = run(sc, {&def, &seed});
  for (const StereoRun& r : runs) {
    EXPECT_EQ(r.lost(), 0);
    int skipped = 0;
    for (const auto& res : r.results) skipped += res.frames_skipped;
    EXPECT_EQ(skipped, 3);
    EXPECT_EQ(r.results[5].frames_skipped, 1);   // the frame after 4 is nominal frame 6
    EXPECT_EQ(r.results[10].frames_skipped, 2);  // after 10 comes 13
  }
  EXPECT_LT(std::abs(runs[0].distanceError()), 0.001) << runs[0].distanceError();
  EXPECT_LT(std::abs(runs[1].distanceError()), 0.01) << runs[1].distanceError();
}

TEST(StereoDown, LossIsReportedAndRecoveredWithoutLosingThePose) {
  const sim::Scenario sc = flatScenario(sim::straightDrive(0.4, 0.1));
  const sim::SequenceSimulator simulator(sc);
  StereoDownOdometer def(test::rigOf(simulator));
  const auto runs = run(sc, {&def}, [](std::size_t k, std::vector<cv::Mat>& imgs) {
    if (k == 15 || k == 16)  // no texture (a lens cap, a deep shadow)
      for (auto& m : imgs) m.setTo(cv::Scalar(40));
  });
  const StereoRun& r = runs[0];
  EXPECT_EQ(r.results[15].status, TrackingStatus::kLost);
  EXPECT_FALSE(r.results[15].message.empty());
  EXPECT_EQ(r.results[16].status, TrackingStatus::kLost);
  for (std::size_t k = 18; k < r.results.size(); ++k)
    EXPECT_EQ(r.results[k].status, TrackingStatus::kTracking) << k;
  // Carried forward by the last motion over the two blank frames, then tracked again.
  EXPECT_LT(std::abs(r.distanceError()), 0.01) << r.distanceError();
}

TEST(StereoDown, FallbackAfterAFastPathKeyframeMatchesItsWindows) {
  const sim::Scenario sc = flatScenario(sim::straightDrive(0.5, 0.1));
  const sim::SequenceSimulator simulator(sc);
  StereoDownOdometer first(test::rigOf(simulator));
  const auto clean = run(sc, {&first});
  // A keyframe taken on the fast path leaves its windows unmatched (0 on the frames after).
  const auto& c = clean[0].results;
  std::size_t k0 = 0;
  for (std::size_t k = 1; k + 6 < c.size() && k0 == 0; ++k)
    if (c[k].keyframe && c[k].direct_used && c[k + 1].windows_total == 0 && c[k + 2].windows_total == 0) k0 = k;
  ASSERT_GT(k0, 0u) << "no keyframe taken on the fast path";
  // The same drive with a blank frame two frames later: the fast path fails there, and the
  // fallback matches the keyframe's windows from the pair it kept.
  const std::size_t blank = k0 + 2;
  StereoDownOdometer second(test::rigOf(simulator));
  const auto runs = run(sc, {&second}, [blank](std::size_t k, std::vector<cv::Mat>& imgs) {
    if (k == blank)
      for (auto& m : imgs) m.setTo(cv::Scalar(40));
  });
  const auto& r = runs[0].results;
  EXPECT_EQ(r[blank - 1].windows_total, 0);
  EXPECT_EQ(r[blank].status, TrackingStatus::kLost);
  EXPECT_GE(r[blank].windows_total, 10);  // matched now, 20 on this texture
  for (std::size_t k = blank + 2; k < r.size(); ++k) EXPECT_EQ(r[k].status, TrackingStatus::kTracking) << k;
  EXPECT_LT(std::abs(runs[0].distanceError()), 0.01) << runs[0].distanceError();
}

TEST(StereoDown, ArcGivesTheHeadingChange) {
  sim::Segment arc;
  arc.kind = sim::Segment::Kind::kArc;
  arc.distance_m = 0.4;
  arc.speed_mps = 0.1;
  arc.radius_m = -1.0;  // right turn, 23 deg
  const sim::Scenario sc = flatScenario({arc});
  const sim::SequenceSimulator simulator(sc);
  StereoDownOdometer def(test::rigOf(simulator));
  const auto runs = run(sc, {&def});
  EXPECT_EQ(runs[0].lost(), 0);
  EXPECT_NEAR(runs[0].lastTruth().theta(), -0.4, 1e-6);
  // Measured 0.24 deg over the 23 deg turn (1.1 %); the field limit of issue 5 is 0.5 deg.
  EXPECT_LT(std::abs(runs[0].headingError()), 0.5 * kDeg) << runs[0].headingError() / kDeg;
  EXPECT_LT(runs[0].endPointError(), 0.003);
}

TEST(StereoDown, StandingStillReportsNoMotionAndMarkCounts) {
  sim::Segment pause;
  pause.kind = sim::Segment::Kind::kPause;
  pause.duration_s = 1.5;
  const sim::Scenario sc = flatScenario({pause});
  const sim::SequenceSimulator simulator(sc);
  StereoDownOdometer def(test::rigOf(simulator));
  const auto runs = run(sc, {&def});
  EXPECT_LT(runs[0].last().pose_W_V.translation().norm(), 1e-4);
  EXPECT_LT(std::abs(runs[0].last().pose_W_V.theta()), 0.01 * kDeg);
  EXPECT_LT(def.sinceMark().distance(), 1e-3);
  def.reset();
  EXPECT_EQ(def.sinceMark().distance(), 0.0);
}

// A synthetic soil-like texture: uniform noise blurred by sigma px, stretched to 0..255.
cv::Mat blurredNoise(int rows, int cols, int seed, double sigma) {
  cv::Mat noise(rows, cols, CV_8UC1), tex;
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, tex, cv::Size(0, 0), sigma);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  return tex;
}

// A 640x480 pinhole camera straight down at kDownH over the ground (mono-downward tests).
constexpr double kDownF = 600.0, kDownH = 0.5;
Camera downCamera() { return Camera::pinhole(640, 480, kDownF, kDownF, 319.5, 239.5); }
SE3d downMount() { return cameraMountPose(0.0, 0.0, kDownH, 90.0 * kDeg); }

// The coarse search (coarse_search_scale) on a mono camera straight down over a synthetic
// soil-like texture: the second frame is moved by 62 % of the image height (38 % overlap),
// far beyond initial_search_radius_px; the default loses it, the coarse search finds it.
TEST(StereoDown, CoarseSearchRecoversLargeMotionInMonoMode) {
  const cv::Mat tex = blurredNoise(1200, 640, 7, 2.0);
  const double f = kDownF, h = kDownH;
  const Camera cam = downCamera();
  const SE3d T_BS = downMount();
  const int shift = 300;  // rows
  const cv::Mat a = tex(cv::Rect(0, 400, 640, 480)).clone();
  const cv::Mat b = tex(cv::Rect(0, 400 - shift, 640, 480)).clone();
  auto measure = [&](const StereoDownOptions& o, StereoDownResult* res) {
    StereoDownOdometer odo(cam, T_BS, o);
    odo.process(test::view(a), 0);
    *res = odo.process(test::view(b), 100'000'000);
  };
  StereoDownResult plain, coarse;
  StereoDownOptions o;
  o.windows_x = 6;
  o.windows_y = 8;
  o.grid_extent = 0.95;
  measure(o, &plain);
  EXPECT_FALSE(plain.status == TrackingStatus::kTracking &&
               std::abs(plain.step.translation().norm() - shift * h / f) < 0.01 * shift * h / f);
  o.coarse_search_scale = 8;
  measure(o, &coarse);
  ASSERT_EQ(coarse.status, TrackingStatus::kTracking) << coarse.message;
  EXPECT_NEAR(coarse.step.translation().norm(), shift * h / f, 0.002 * shift * h / f);
  EXPECT_LT(std::abs(coarse.step.theta()), 0.05 * kDeg);
  EXPECT_GE(coarse.windows_used, 8);
}

// The coarse-to-fine initial search (initial_coarse_to_fine, default) against the
// full-resolution search it replaces: first steps across the +-32 px search area, on a mono
// camera straight down over a synthetic texture, give the same step (both refine the same
// full-resolution peak).
TEST(StereoDown, CoarseToFineInitialSearchAgreesWithTheFullSearch) {
  const cv::Mat tex = blurredNoise(700, 800, 11, 1.5);
  const double f = kDownF, h = kDownH;
  const Camera cam = downCamera();
  const SE3d T_BS = downMount();
  const cv::Mat a = tex(cv::Rect(80, 110, 640, 480)).clone();
  for (const cv::Point shift : {cv::Point(0, 12), cv::Point(-9, 29), cv::Point(27, -5), cv::Point(-30, -30)}) {
    const cv::Mat b = tex(cv::Rect(80 - shift.x, 110 - shift.y, 640, 480)).clone();
    auto measure = [&](bool c2f) {
      StereoDownOptions o;
      o.initial_coarse_to_fine = c2f;
      StereoDownOdometer odo(cam, T_BS, o);
      odo.process(test::view(a), 0);
      return odo.process(test::view(b), 100'000'000);
    };
    const StereoDownResult full = measure(false), c2f = measure(true);
    const double expected = std::hypot(shift.x, shift.y) * h / f;
    ASSERT_EQ(full.status, TrackingStatus::kTracking) << shift << ": " << full.message;
    ASSERT_EQ(c2f.status, TrackingStatus::kTracking) << shift << ": " << c2f.message;
    EXPECT_NEAR(c2f.step.translation().norm(), expected, 0.002 * expected) << shift;
    EXPECT_LT((c2f.step.translation() - full.step.translation()).norm(), 0.01 * h / f) << shift;  // 0.01 px
    EXPECT_EQ(c2f.windows_used, full.windows_used) << shift;
  }
}

}  // namespace
}  // namespace agrivo
