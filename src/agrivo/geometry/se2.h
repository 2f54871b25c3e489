#pragma once
// Planar rigid motion: the vehicle's (x, y, heading) on the ground. Same naming as SE3d:
// T_a_b maps planar coordinates in b to a; heading theta is counter-clockwise about +z.

#include <Eigen/Core>

#include "agrivo/geometry/se3.h"

namespace agrivo {

class SE2d {
 public:
  SE2d() = default;  ///< identity
  SE2d(double x, double y, double theta);

  double x() const { return t_.x(); }
  double y() const { return t_.y(); }
  double theta() const { return theta_; }  ///< heading (rad) in (-pi, pi]
  const Eigen::Vector2d& translation() const { return t_; }
  Eigen::Matrix2d rotation() const;
  Eigen::Matrix3d matrix() const;  ///< homogeneous 3x3

  SE2d inverse() const;
  SE2d operator*(const SE2d& o) const;
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const;

  /// Lifts to 3D: rotation about z, z translation as given (0: on the ground).
  SE3d toSE3(double z = 0.0) const;
  /// Projects a 3D pose onto the ground plane: (x, y) of the translation and the yaw.
  static SE2d fromSE3(const SE3d& T);

  /// exp of (vx, vy, omega): constant-velocity motion over unit time.
  static SE2d exp(const Eigen::Vector3d& xi);
  Eigen::Vector3d log() const;

 private:
  Eigen::Vector2d t_ = Eigen::Vector2d::Zero();
  double theta_ = 0.0;
};

/// Linear interpolation of translation and shortest-arc interpolation of heading.
SE2d interpolate(const SE2d& a, const SE2d& b, double alpha);

}  // namespace agrivo
