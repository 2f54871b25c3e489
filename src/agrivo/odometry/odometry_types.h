#pragma once
// What every agrivo odometer returns for a frame, and the "distance since a mark" helper.
//
// Frames (docs/conventions.md): W is the world frame = the vehicle (body) frame at the first
// image; V (= B) the vehicle frame now. pose_W_V maps vehicle points to world points. A step
// T_prev_curr is the pose of the vehicle at this frame in the vehicle frame of the previous
// frame (x forward, y left, theta counter-clockwise, REP-103).

#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "agrivo/core/time.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {

/// Tracking state of an odometer after a frame.
enum class TrackingStatus {
  kInitializing,  ///< first frame (or first after a reset): the pose is the world origin
  kTracking,      ///< the step was measured
  kLost,          ///< no trustworthy step: the pose was carried forward (by prediction or
                  ///< not at all, see OdometryResult::message); tracking re-initialises
};

/// "initializing", "tracking", "lost".
std::string toString(TrackingStatus status);

/// The common part of every odometer's per-frame result.
struct OdometryResult {
  std::size_t frame_index = 0;  ///< 0-based number of the frame in the order it was fed
  TimeNs t_ns = 0;              ///< the frame's time stamp (ns)
  TrackingStatus status = TrackingStatus::kInitializing;
  SE2d pose_W_V;                ///< planar vehicle pose in the world frame (x, y, heading)
  SE3d pose3_W_V;               ///< the same as SE(3) (z = 0, roll = pitch = 0 unless measured)
  SE2d step;                    ///< T_prev_curr: motion since the previous frame
  /// Covariance of the step (x, y, theta) in the previous vehicle frame (m^2, rad^2); a large
  /// diagonal (1e6) when the step was not measured.
  Eigen::Matrix3d step_covariance = Eigen::Matrix3d::Identity() * 1e6;
  /// Quality in [0, 1]: 0 nothing usable, 1 every measurement consistent and sharp. Each
  /// odometer documents how it forms the figure.
  double quality = 0.0;
  int features_used = 0;      ///< features / windows that entered the final fit
  int features_rejected = 0;  ///< features / windows rejected (outliers, invalid, out of image)
  bool keyframe = false;      ///< this frame became the new reference (keyframe)
  int frames_skipped = 0;     ///< frames missing before this one, from the time stamps
  double time_ms = 0.0;       ///< wall time spent in the odometer for this frame (ms)
  std::string message;        ///< why tracking was lost / notes (empty when tracking)
};

/// Distance travelled and angle turned since a mark, integrated from the steps (how seed 000
/// drove a commanded distance and turn). Distance is the sum of |step translation| (path
/// length, m), angle the sum of step headings (signed, rad, not wrapped).
class MotionSinceMark {
 public:
  /// Starts counting from zero at the current pose.
  void mark(const SE2d& pose_W_V);
  /// Adds one step (T_prev_curr) and remembers the new pose.
  void add(const SE2d& step, const SE2d& pose_W_V);
  double distance() const { return distance_; }  ///< path length since the mark (m)
  double angle() const { return angle_; }        ///< heading change since the mark (rad)
  /// Straight-line displacement since the mark (m).
  double displacement() const;
  const SE2d& markPose() const { return mark_pose_; }  ///< pose at the mark

 private:
  SE2d mark_pose_;
  SE2d last_pose_;
  double distance_ = 0.0;
  double angle_ = 0.0;
};

}  // namespace agrivo
