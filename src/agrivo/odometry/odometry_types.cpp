#include "agrivo/odometry/odometry_types.h"

namespace agrivo {

std::string toString(TrackingStatus status) {
  switch (status) {
    case TrackingStatus::kInitializing: return "initializing";
    case TrackingStatus::kTracking: return "tracking";
    case TrackingStatus::kLost: return "lost";
  }
  return "unknown";
}

void MotionSinceMark::mark(const SE2d& pose_W_V) {
  mark_pose_ = pose_W_V;
  last_pose_ = pose_W_V;
  distance_ = 0.0;
  angle_ = 0.0;
}

void MotionSinceMark::add(const SE2d& step, const SE2d& pose_W_V) {
  distance_ += step.translation().norm();
  angle_ += step.theta();
  last_pose_ = pose_W_V;
}

double MotionSinceMark::displacement() const {
  return (last_pose_.translation() - mark_pose_.translation()).norm();
}

}  // namespace agrivo
