#pragma once
// A trajectory: time-stamped poses T_w_b (body in world), sorted by time. For estimates
// of agrivo, w is the vehicle frame at the first image (docs/conventions.md); for ground
// truth read from files, whatever frame the file uses.

#include <optional>
#include <string>
#include <vector>

#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {

struct StampedPose {
  TimeNs t_ns = 0;  ///< time stamp, ns
  SE3d T_w_b;       ///< pose of the body (or camera, per the file) in the world frame
};

struct Trajectory {
  std::vector<StampedPose> poses;

  std::size_t size() const { return poses.size(); }
  bool empty() const { return poses.empty(); }
  const StampedPose& operator[](std::size_t i) const { return poses[i]; }

  /// Sum of the distances between consecutive positions (m).
  double pathLength() const;
  /// Index of the first stamp that is not later than the one before, or nullopt.
  std::optional<std::size_t> firstNonIncreasingStamp() const;
  /// Pose at time t by interpolation between the neighbouring stamps; nullopt outside.
  std::optional<SE3d> poseAt(TimeNs t_ns) const;
  /// Every pose expressed relative to the first: T_0_i = T_w_0^-1 * T_w_i.
  Trajectory relativeToFirst() const;
  /// Applies T_new_w on the left of every pose.
  Trajectory transformed(const SE3d& T_new_w) const;
};

}  // namespace agrivo
