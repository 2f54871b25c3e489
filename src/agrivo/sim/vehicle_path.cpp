#include "agrivo/sim/vehicle_path.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include "agrivo/core/check.h"
#include "agrivo/core/hash.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::sim {
namespace {

// Largest duration accepted (ns), per segment and in total: ~285 years, far from int64 max.
constexpr double kMaxNs = 9.0e18;
// Grid of the wander integration (ns).
constexpr TimeNs kWanderStepNs = 1'000'000;

const char* kindName(Segment::Kind kind) {
  switch (kind) {
    case Segment::Kind::kStraight:
      return "straight";
    case Segment::Kind::kSpin:
      return "spin";
    case Segment::Kind::kArc:
      return "arc";
    case Segment::Kind::kPause:
      return "pause";
    case Segment::Kind::kSteps:
      return "steps";
  }
  return "unknown";
}

[[noreturn]] void failSegment(std::size_t index, const Segment& s, const char* field,
                              const std::string& what, double value) {
  std::ostringstream os;
  os << "VehiclePath: segment " << index << " (" << kindName(s.kind) << "): " << field << ' '
     << what << " (got " << value << ')';
  throw InvalidArgument(os.str());
}

[[noreturn]] void failPerturbation(const char* field, const std::string& what, double value) {
  std::ostringstream os;
  os << "VehiclePath: perturbations: " << field << ' ' << what << " (got " << value << ')';
  throw InvalidArgument(os.str());
}

void requireFinite(std::size_t i, const Segment& s, const char* field, double v) {
  if (!std::isfinite(v)) failSegment(i, s, field, "must be finite", v);
}
void requirePositive(std::size_t i, const Segment& s, const char* field, double v) {
  requireFinite(i, s, field, v);
  if (!(v > 0.0)) failSegment(i, s, field, "must be > 0", v);
}

TimeNs secondsToDurationNs(std::size_t i, const Segment& s, const char* field, double seconds) {
  const double ns = seconds * 1e9;
  if (!(ns <= kMaxNs)) failSegment(i, s, field, "gives a duration too long for int64 ns", seconds);
  return static_cast<TimeNs>(std::llround(ns));
}

/// Validates one segment and returns its duration (ns).
TimeNs segmentDurationNs(std::size_t i, const Segment& s) {
  switch (s.kind) {
    case Segment::Kind::kStraight:
    case Segment::Kind::kArc:
      requireFinite(i, s, "distance_m", s.distance_m);
      requirePositive(i, s, "speed_mps", s.speed_mps);
      if (s.kind == Segment::Kind::kArc) {
        requireFinite(i, s, "radius_m", s.radius_m);
        if (!(std::fabs(s.radius_m) > 0.0)) failSegment(i, s, "radius_m", "must be non-zero", 0.0);
      }
      return secondsToDurationNs(i, s, "distance_m / speed_mps",
                                 std::fabs(s.distance_m) / s.speed_mps);
    case Segment::Kind::kSpin:
      requireFinite(i, s, "angle_rad", s.angle_rad);
      requirePositive(i, s, "rate_radps", s.rate_radps);
      return secondsToDurationNs(i, s, "angle_rad / rate_radps",
                                 std::fabs(s.angle_rad) / s.rate_radps);
    case Segment::Kind::kPause:
      requireFinite(i, s, "duration_s", s.duration_s);
      if (!(s.duration_s >= 0.0)) failSegment(i, s, "duration_s", "must be >= 0", s.duration_s);
      return secondsToDurationNs(i, s, "duration_s", s.duration_s);
    case Segment::Kind::kSteps: {
      if (s.steps < 0) failSegment(i, s, "steps", "must be >= 0", s.steps);
      requireFinite(i, s, "step_m", s.step_m);
      requirePositive(i, s, "step_period_s", s.step_period_s);
      const TimeNs period_ns = secondsToDurationNs(i, s, "step_period_s", s.step_period_s);
      if (period_ns < 1)
        failSegment(i, s, "step_period_s", "must round to >= 1 ns", s.step_period_s);
      if (s.steps > 0 && static_cast<double>(period_ns) * s.steps > kMaxNs)
        failSegment(i, s, "steps", "* step_period_s is too long for int64 ns", s.steps);
      return period_ns * s.steps;
    }
  }
  failSegment(i, s, "kind", "is not a known Segment::Kind", static_cast<double>(s.kind));
}

TimeNs stepPeriodNs(const Segment& s) {
  return static_cast<TimeNs>(std::llround(s.step_period_s * 1e9));
}

double toSeconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

}  // namespace

void VehiclePath::validate(const std::vector<Segment>& segments, const Perturbations& p) {
  double total = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    total += static_cast<double>(segmentDurationNs(i, segments[i]));
    if (total > kMaxNs)
      failSegment(i, segments[i], "duration", "makes the total too long for int64 ns (s)",
                  total * 1e-9);
  }
  const std::pair<const char*, double> amplitudes[] = {{"heading_wander_rad", p.heading_wander_rad},
                                                       {"roll_rad", p.roll_rad},
                                                       {"pitch_rad", p.pitch_rad},
                                                       {"height_m", p.height_m}};
  for (const auto& [field, value] : amplitudes) {
    if (!std::isfinite(value)) failPerturbation(field, "must be finite", value);
    if (value < 0.0) failPerturbation(field, "must be >= 0", value);
  }
  if (!std::isfinite(p.min_hz) || !(p.min_hz > 0.0))
    failPerturbation("min_hz", "must be finite and > 0", p.min_hz);
  if (!std::isfinite(p.max_hz) || !(p.max_hz >= p.min_hz))
    failPerturbation("max_hz", "must be finite and >= min_hz", p.max_hz);
  if (p.components < 1) failPerturbation("components", "must be >= 1", p.components);
}

VehiclePath::VehiclePath(std::vector<Segment> segments, Perturbations perturbations)
    : segments_(std::move(segments)), perturbations_(perturbations) {
  validate(segments_, perturbations_);

  // Perturbation waves: one independent stream per perturbation, so enabling roll does not
  // change the wander of the same seed.
  auto makeWaves = [&](double amplitude, std::uint64_t stream) {
    std::vector<Wave> waves;
    if (amplitude == 0.0) return waves;
    SplitMix64 rng{perturbations_.seed ^ (0xD1B54A32D192ED03ull * (stream + 1))};
    rng.next();
    double norm = 0.0;
    for (int c = 0; c < perturbations_.components; ++c) {
      const double hz =
          perturbations_.min_hz + (perturbations_.max_hz - perturbations_.min_hz) * rng.uniform();
      const double phase = 2.0 * kPi * rng.uniform();
      const double weight = 0.5 + 0.5 * rng.uniform();
      waves.push_back({weight, 2.0 * kPi * hz, phase, std::sin(phase)});
      norm += weight * (1.0 + std::fabs(std::sin(phase)));
    }
    for (Wave& w : waves) w.amplitude *= amplitude / norm;
    return waves;
  };
  wander_ = makeWaves(perturbations_.heading_wander_rad, 0);
  roll_ = makeWaves(perturbations_.roll_rad, 1);
  pitch_ = makeWaves(perturbations_.pitch_rad, 2);
  height_ = makeWaves(perturbations_.height_m, 3);

  starts_.reserve(segments_.size());
  Start cur{0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0};
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    cur.duration_ns = segmentDurationNs(i, s);
    cur.cache_begin = cache_.size();
    cur.cache_count = 0;
    starts_.push_back(cur);

    if (!wander_.empty()) {
      // Cache the perturbed positions (see the header for the definition).
      auto rotate = [&](double t_s, double dx, double dy) {
        const double w = evalWaves(wander_, t_s);
        const double c = std::cos(w), sn = std::sin(w);
        return Point{c * dx - sn * dy, sn * dx + c * dy};
      };
      const TimeNs t0 = cur.t_ns;
      const TimeNs dur = cur.duration_ns;
      Point p{cur.px, cur.py};
      if (s.kind == Segment::Kind::kStraight || s.kind == Segment::Kind::kArc) {
        const TimeNs n = (dur + kWanderStepNs - 1) / kWanderStepNs;
        cache_.reserve(cache_.size() + static_cast<std::size_t>(n) + 1);
        cache_.push_back(p);
        Planar prev = planarLocal(i, 0);
        for (TimeNs j = 0; j < n; ++j) {
          const TimeNs a = j * kWanderStepNs;
          const TimeNs b = std::min(a + kWanderStepNs, dur);
          const Planar next = planarLocal(i, b);
          const Point d = rotate(toSeconds(t0 + a) + 0.5e-9 * static_cast<double>(b - a),
                                 next.x - prev.x, next.y - prev.y);
          p.x += d.x;
          p.y += d.y;
          cache_.push_back(p);
          prev = next;
        }
      } else if (s.kind == Segment::Kind::kSteps) {
        const TimeNs period_ns = stepPeriodNs(s);
        const double dx = s.step_m * std::cos(cur.yaw), dy = s.step_m * std::sin(cur.yaw);
        cache_.reserve(cache_.size() + static_cast<std::size_t>(s.steps) + 1);
        cache_.push_back(p);
        for (int k = 1; k <= s.steps; ++k) {
          const Point d = rotate(toSeconds(t0 + period_ns * k), dx, dy);
          p.x += d.x;
          p.y += d.y;
          cache_.push_back(p);
        }
      }
      starts_.back().cache_count = cache_.size() - starts_.back().cache_begin;
    }

    // The next segment starts where this one ends.
    const Planar end = planarLocal(i, cur.duration_ns);
    const Point pend = perturbedPosition(i, cur.duration_ns);
    cur.t_ns += cur.duration_ns;
    cur.x = end.x;
    cur.y = end.y;
    cur.yaw = end.yaw;
    cur.distance = end.distance;
    cur.angle = end.angle;
    cur.px = pend.x;
    cur.py = pend.y;
  }
  duration_ns_ = cur.t_ns;
}

double VehiclePath::evalWaves(const std::vector<Wave>& waves, double t_s) {
  double sum = 0.0;
  for (const Wave& w : waves)
    sum += w.amplitude * (std::sin(w.omega * t_s + w.phase) - w.sin_phase);
  return sum;
}

TimeNs VehiclePath::clamp(TimeNs t_ns) const { return std::clamp<TimeNs>(t_ns, 0, duration_ns_); }

std::size_t VehiclePath::segmentIndex(TimeNs t_ns) const {
  // The last segment starting at or before t (a zero-length segment at t is taken: its end
  // pose is the next segment's start pose, so the choice does not matter).
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), t_ns,
                                   [](TimeNs t, const Start& s) { return t < s.t_ns; });
  return static_cast<std::size_t>(it - starts_.begin()) - 1;
}

VehiclePath::Planar VehiclePath::planarLocal(std::size_t i, TimeNs local_ns) const {
  const Segment& s = segments_[i];
  const Start& st = starts_[i];
  Planar p{st.x, st.y, st.yaw, st.distance, st.angle};
  // Fraction of the segment done, exactly 1 at its end.
  const double frac = st.duration_ns == 0
                          ? 1.0
                          : static_cast<double>(local_ns) / static_cast<double>(st.duration_ns);
  switch (s.kind) {
    case Segment::Kind::kStraight: {
      const double d = s.distance_m * frac;
      p.x += d * std::cos(st.yaw);
      p.y += d * std::sin(st.yaw);
      p.distance += std::fabs(d);
      break;
    }
    case Segment::Kind::kArc: {
      // Exact circular arc: the chord 2 R sin(phi / 2) along the mid heading.
      const double d = s.distance_m * frac;
      const double phi = d / s.radius_m;
      const double chord = 2.0 * s.radius_m * std::sin(0.5 * phi);
      const double mid = st.yaw + 0.5 * phi;
      p.x += chord * std::cos(mid);
      p.y += chord * std::sin(mid);
      p.yaw += phi;
      p.distance += std::fabs(d);
      p.angle += phi;
      break;
    }
    case Segment::Kind::kSpin: {
      const double a = s.angle_rad * frac;
      p.yaw += a;
      p.angle += a;
      break;
    }
    case Segment::Kind::kPause:
      break;
    case Segment::Kind::kSteps: {
      // Integer comparison: a frame at exactly k periods sees k moves.
      const TimeNs k = std::min<TimeNs>(local_ns / stepPeriodNs(s), s.steps);
      const double d = static_cast<double>(k) * s.step_m;
      p.x += d * std::cos(st.yaw);
      p.y += d * std::sin(st.yaw);
      p.distance += static_cast<double>(k) * std::fabs(s.step_m);
      break;
    }
  }
  return p;
}

VehiclePath::Point VehiclePath::perturbedPosition(std::size_t i, TimeNs local_ns) const {
  const Start& st = starts_[i];
  if (wander_.empty()) {
    const Planar p = planarLocal(i, local_ns);
    return {p.x, p.y};
  }
  const Segment& s = segments_[i];
  switch (s.kind) {
    case Segment::Kind::kStraight:
    case Segment::Kind::kArc: {
      const TimeNs j =
          std::min<TimeNs>(local_ns / kWanderStepNs, static_cast<TimeNs>(st.cache_count) - 1);
      const TimeNs a = j * kWanderStepNs;
      Point p = cache_[st.cache_begin + static_cast<std::size_t>(j)];
      if (local_ns > a) {
        const Planar pa = planarLocal(i, a);
        const Planar pb = planarLocal(i, local_ns);
        const double w =
            evalWaves(wander_, toSeconds(st.t_ns + a) + 0.5e-9 * static_cast<double>(local_ns - a));
        const double c = std::cos(w), sn = std::sin(w);
        const double dx = pb.x - pa.x, dy = pb.y - pa.y;
        p.x += c * dx - sn * dy;
        p.y += sn * dx + c * dy;
      }
      return p;
    }
    case Segment::Kind::kSteps: {
      const TimeNs k = std::min<TimeNs>(local_ns / stepPeriodNs(s), s.steps);
      return cache_[st.cache_begin + static_cast<std::size_t>(k)];
    }
    case Segment::Kind::kSpin:
    case Segment::Kind::kPause:
      break;
  }
  return {st.px, st.py};
}

VehiclePath::Planar VehiclePath::planarAt(TimeNs t_ns) const {
  if (starts_.empty()) return {0.0, 0.0, 0.0, 0.0, 0.0};
  const TimeNs t = clamp(t_ns);
  const std::size_t i = segmentIndex(t);
  return planarLocal(i, t - starts_[i].t_ns);
}

SE3d VehiclePath::pose(TimeNs t_ns) const {
  if (starts_.empty()) return SE3d();
  const TimeNs t = clamp(t_ns);
  const std::size_t i = segmentIndex(t);
  const TimeNs local = t - starts_[i].t_ns;
  const Planar planar = planarLocal(i, local);
  const Point p = perturbedPosition(i, local);
  const PerturbationValues v = perturbationAt(t);
  return SE3d::fromRollPitchYaw(v.roll_rad, v.pitch_rad, planar.yaw + v.wander_rad,
                                Eigen::Vector3d(p.x, p.y, v.height_m));
}

SE3d VehiclePath::planarPose(TimeNs t_ns) const {
  const Planar p = planarAt(t_ns);
  return SE3d::fromYaw(p.yaw, Eigen::Vector3d(p.x, p.y, 0.0));
}

double VehiclePath::distanceAt(TimeNs t_ns) const { return planarAt(t_ns).distance; }

double VehiclePath::angleAt(TimeNs t_ns) const { return planarAt(t_ns).angle; }

PerturbationValues VehiclePath::perturbationAt(TimeNs t_ns) const {
  const double t_s = toSeconds(clamp(t_ns));
  return {evalWaves(wander_, t_s), evalWaves(roll_, t_s), evalWaves(pitch_, t_s),
          evalWaves(height_, t_s)};
}

TimeNs VehiclePath::segmentStart(std::size_t i) const {
  AGRIVO_CHECK(i <= starts_.size(),
               "VehiclePath::segmentStart: index " << i << " > " << starts_.size());
  return i == starts_.size() ? duration_ns_ : starts_[i].t_ns;
}

std::vector<Segment> straightDrive(double distance_m, double speed_mps) {
  Segment s;
  s.kind = Segment::Kind::kStraight;
  s.distance_m = distance_m;
  s.speed_mps = speed_mps;
  return {s};
}

std::vector<Segment> spinInPlace(double angle_rad, double rate_radps) {
  Segment s;
  s.kind = Segment::Kind::kSpin;
  s.angle_rad = angle_rad;
  s.rate_radps = rate_radps;
  return {s};
}

std::vector<Segment> squareLoop(double side_m, double speed_mps, double turn_rate_radps) {
  std::vector<Segment> out;
  for (int side = 0; side < 4; ++side) {
    out.push_back(straightDrive(side_m, speed_mps).front());
    out.push_back(spinInPlace(kPi / 2.0, turn_rate_radps).front());
  }
  return out;
}

std::vector<Segment> latheSteps(int steps, double step_m, double period_s) {
  Segment s;
  s.kind = Segment::Kind::kSteps;
  s.steps = steps;
  s.step_m = step_m;
  s.step_period_s = period_s;
  return {s};
}

}  // namespace agrivo::sim
