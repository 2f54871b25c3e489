#pragma once
// Vehicle paths for the simulator: T_w_b(t) as a continuous function of time, so a
// frame (or the sub-frames of a motion-blurred exposure) can be rendered at any instant.
// The world frame is the body frame at t = 0: pose(0) is the identity (docs/conventions.md).
//
// A trajectory is a list of planar segments (drive straight, turn on the spot, drive an arc,
// stand still, step like a lathe carriage) integrated exactly, plus optional perturbations:
// steering wander (heading), and bumps in roll, pitch and height (the body above the ground
// plane), each a smooth, seeded sum of sinusoids.
//
// Timing. Each segment lasts llround(seconds * 1e9) ns (seconds = |distance| / speed,
// |angle| / rate, duration_s), a kSteps segment steps * llround(step_period_s * 1e9) ns; the
// segment start times are the exact integer sums. Inside a segment the motion is a function
// of the integer fraction (t - start) / duration, so each segment ends exactly on its nominal
// end pose (distance, angle) and the next one starts there, with its heading.
//
// Lathe steps. Move k (k = 1..steps) happens at start + k * period_ns: a frame at exactly
// start + k * period_ns sees k moves, one at start + k * period_ns - 1 ns sees k - 1 (the
// comparison is in integer ns, so no rounding can shift a frame onto the wrong step).
//
// Perturbations, all zero at t = 0 (so pose(0) = identity in every case):
//   heading(t) = planar_heading(t) + wander(t)
//   position:  d/dt p(t) = Rz(wander(t)) * d/dt p_planar(t), p(0) = 0, i.e. the vehicle
//              drives its planar speed along the perturbed heading, so wander steers it off
//              the planar path (the path length, distanceAt, is unchanged). The integral is
//              evaluated on a fixed 1 ms grid from each segment's start (cached at
//              construction, 16 bytes per ms of straight/arc driving), each 1 ms step being
//              Rz(wander(mid-time)) * (planar displacement over the step): exact in the
//              planar motion, second-order in the wander. A lathe move is rotated by
//              Rz(wander) at the instant of the move (positions stay piecewise constant).
//              Spins and pauses do not move the position.
//   T_w_b(t) = SE3d::fromRollPitchYaw(roll(t), pitch(t), heading(t), (p_x, p_y, height(t)))
//            = [Rz(heading) | (p_x, p_y, 0)] * [I | (0, 0, height)] * [Ry(pitch) Rx(roll) | 0]
// Each perturbation is f(t) = sum_i a_i * (sin(w_i t + p_i) - sin(p_i)), t in seconds, with
// w_i = 2 pi f_i, f_i uniform in [min_hz, max_hz], p_i uniform in [0, 2 pi), a_i > 0 random
// weights scaled so that sum_i a_i * (1 + |sin(p_i)|) = amplitude: |f(t)| <= amplitude for
// every t (a guaranteed bound; over a 10 min run the peak reaches 50-100 % of it).
// Note that the "- sin(p_i)" offset gives a non-zero mean, e.g. a slow heading bias.

#include <cstddef>
#include <cstdint>
#include <memory>  // kept: users of this header (sequence_sim.h) may rely on it
#include <string>
#include <vector>

#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::sim {

struct Segment {
  enum class Kind {
    kStraight,  ///< forward (or backward, negative distance) at speed, heading kept
    kSpin,      ///< rotation on the spot by angle at rate
    kArc,       ///< drive distance at speed along an arc of radius (left positive)
    kPause,     ///< stand still for duration_s
    kSteps,  ///< lathe: `steps` moves of step_m along x, each instantaneous, one per step_period_s
  };
  Kind kind = Kind::kStraight;
  double distance_m = 0.0;     ///< kStraight, kArc: path length (m), negative = reverse
  double speed_mps = 0.1;      ///< kStraight, kArc: |speed| (m/s), > 0
  double angle_rad = 0.0;      ///< kSpin: signed rotation (rad), positive = counter-clockwise
  double rate_radps = 0.05;    ///< kSpin: |yaw rate| (rad/s), > 0
  double radius_m = 1.0;       ///< kArc: signed radius (m), positive turns left
  double duration_s = 0.0;     ///< kPause: seconds, >= 0
  int steps = 0;               ///< kSteps: number of moves, >= 0
  double step_m = 0.01;        ///< kSteps: length of each move along the body x axis (m)
  double step_period_s = 1.0;  ///< kSteps: time between moves (s); the move happens at the
                               ///< end of each period (a frame at k * period sees k steps)
};

/// Smooth perturbations on top of the planar path, each a sum of `components` sinusoids with
/// random frequencies in [min_hz, max_hz] and phases (seeded), scaled to the given amplitude
/// (the peak of the sum does not exceed it). Amplitudes are >= 0; 0 disables a perturbation.
struct Perturbations {
  double heading_wander_rad = 0.0;  ///< steering wander: amplitude of the heading deviation
  double roll_rad = 0.0;            ///< amplitude of the body roll (bumps)
  double pitch_rad = 0.0;           ///< amplitude of the body pitch
  double height_m = 0.0;            ///< amplitude of the body's height above the ground plane
  double min_hz = 0.2;              ///< lowest frequency of the perturbations (Hz), > 0
  double max_hz = 2.0;              ///< highest frequency (Hz), >= min_hz
  int components = 4;               ///< sinusoids per perturbation, >= 1
  std::uint64_t seed = 1;           ///< selects the frequencies, phases and weights
};

/// The values of the perturbations at one instant (0 where disabled).
struct PerturbationValues {
  double wander_rad = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double height_m = 0.0;
};

/// A continuous vehicle path (agrivo::Trajectory is the sampled, time-stamped list).
class VehiclePath {
 public:
  /// Validates (see validate()) and precomputes the segment starts and the wander cache.
  /// An empty segment list is allowed: the body stays at the identity (duration 0).
  VehiclePath(std::vector<Segment> segments, Perturbations perturbations = {});

  /// Total duration (ns) of all segments.
  TimeNs duration() const { return duration_ns_; }
  /// T_w_b at time t (ns since the start; clamped to [0, duration]). pose(0) = identity
  /// when the perturbations are zero at t = 0 (they are: each perturbation starts at 0).
  SE3d pose(TimeNs t_ns) const;
  /// The planar part only (x, y, heading) of the unperturbed path, for tests.
  SE3d planarPose(TimeNs t_ns) const;
  /// Path length of the planar path up to t (m): sum of |distance| driven (straight, arc,
  /// lathe moves); spins and pauses add nothing. Unaffected by the perturbations.
  double distanceAt(TimeNs t_ns) const;
  /// Heading turned (signed, unwrapped) up to t (rad), without wander: spins and arcs.
  double angleAt(TimeNs t_ns) const;
  /// The perturbation values at t (clamped to [0, duration]).
  PerturbationValues perturbationAt(TimeNs t_ns) const;
  /// Start time (ns) of segment i (i == segments().size() gives duration()).
  TimeNs segmentStart(std::size_t i) const;
  const std::vector<Segment>& segments() const { return segments_; }
  const Perturbations& perturbations() const { return perturbations_; }

  /// Checks segment parameters; throws InvalidArgument naming the segment otherwise.
  /// Only the fields the segment's kind uses are checked (the others are ignored):
  /// finite values, speed/rate/period > 0, |radius| > 0, duration_s >= 0, steps >= 0, the
  /// duration fits in int64 ns (and a step period rounds to >= 1 ns); perturbation amplitudes
  /// finite and >= 0, 0 < min_hz <= max_hz finite, components >= 1.
  static void validate(const std::vector<Segment>& segments, const Perturbations& p);

 private:
  struct Planar {
    double x, y, yaw, distance, angle;
  };
  struct Wave {
    double amplitude, omega, phase, sin_phase;
  };
  struct Point {
    double x, y;
  };
  // Per segment: start time and duration, start planar pose, start distance/angle
  // (cumulative), the start position of the perturbed path and its wander cache
  // (cache_[cache_begin .. cache_begin + cache_count)).
  struct Start {
    TimeNs t_ns;
    TimeNs duration_ns;
    double x, y, yaw, distance, angle;
    double px, py;
    std::size_t cache_begin, cache_count;
  };

  std::size_t segmentIndex(TimeNs t_ns) const;  ///< t already clamped
  TimeNs clamp(TimeNs t_ns) const;
  Planar planarLocal(std::size_t i, TimeNs local_ns) const;
  Planar planarAt(TimeNs t_ns) const;
  Point perturbedPosition(std::size_t i, TimeNs local_ns) const;
  static double evalWaves(const std::vector<Wave>& waves, double t_s);

  std::vector<Segment> segments_;
  Perturbations perturbations_;
  TimeNs duration_ns_ = 0;
  std::vector<Start> starts_;
  std::vector<Wave> wander_, roll_, pitch_, height_;
  std::vector<Point> cache_;
};

/// Convenience builders for the shapes the seeds' experiments drive (not validated until a
/// VehiclePath is built from them).
std::vector<Segment> straightDrive(double distance_m, double speed_mps);
std::vector<Segment> spinInPlace(double angle_rad, double rate_radps);
/// A closed square loop of side `side_m`: straight, turn 90 deg (left) on the spot, x4.
/// Returns to the start pose (heading turned by 2 pi).
std::vector<Segment> squareLoop(double side_m, double speed_mps, double turn_rate_radps);
std::vector<Segment> latheSteps(int steps, double step_m, double period_s);

}  // namespace agrivo::sim
