#include "agrivo/geometry/se2.h"

#include <cmath>

#include "agrivo/geometry/angles.h"

namespace agrivo {

SE2d::SE2d(double x, double y, double theta) : t_(x, y), theta_(normalizeAngle(theta)) {}

Eigen::Matrix2d SE2d::rotation() const {
  const double c = std::cos(theta_), s = std::sin(theta_);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}
Eigen::Matrix3d SE2d::matrix() const {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T.topLeftCorner<2, 2>() = rotation();
  T.topRightCorner<2, 1>() = t_;
  return T;
}
SE2d SE2d::inverse() const {
  const Eigen::Vector2d ti = -(rotation().transpose() * t_);
  return SE2d(ti.x(), ti.y(), -theta_);
}
SE2d SE2d::operator*(const SE2d& o) const {
  const Eigen::Vector2d t = rotation() * o.t_ + t_;
  return SE2d(t.x(), t.y(), theta_ + o.theta_);
}
Eigen::Vector2d SE2d::operator*(const Eigen::Vector2d& p) const { return rotation() * p + t_; }

SE3d SE2d::toSE3(double z) const { return SE3d::fromYaw(theta_, Eigen::Vector3d(t_.x(), t_.y(), z)); }
SE2d SE2d::fromSE3(const SE3d& T) { return SE2d(T.translation().x(), T.translation().y(), T.yaw()); }

SE2d SE2d::exp(const Eigen::Vector3d& xi) {
  const double w = xi.z();
  double a, b;  // V = [a -b; b a]
  if (std::fabs(w) < 1e-10) {
    a = 1.0 - w * w / 6.0;
    b = 0.5 * w;
  } else {
    a = std::sin(w) / w;
    b = (1.0 - std::cos(w)) / w;
  }
  return SE2d(a * xi.x() - b * xi.y(), b * xi.x() + a * xi.y(), w);
}
Eigen::Vector3d SE2d::log() const {
  const double w = theta_;
  double a, b;
  if (std::fabs(w) < 1e-10) {
    a = 1.0 - w * w / 6.0;
    b = 0.5 * w;
  } else {
    a = std::sin(w) / w;
    b = (1.0 - std::cos(w)) / w;
  }
  const double det = a * a + b * b;
  // V^-1 = [a b; -b a] / det
  return {(a * t_.x() + b * t_.y()) / det, (-b * t_.x() + a * t_.y()) / det, w};
}

SE2d interpolate(const SE2d& a, const SE2d& b, double alpha) {
  const Eigen::Vector2d t = (1.0 - alpha) * a.translation() + alpha * b.translation();
  const double dth = normalizeAngle(b.theta() - a.theta());
  return SE2d(t.x(), t.y(), a.theta() + alpha * dth);
}

}  // namespace agrivo
