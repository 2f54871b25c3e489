#include "agrivo/geometry/se3.h"

#include <Eigen/SVD>
#include <cmath>

#include "agrivo/geometry/angles.h"

namespace agrivo {
namespace {
Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

// Left Jacobian of SO(3) and its inverse.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = hat(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * W;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}
}  // namespace

SE3d::SE3d(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
SE3d::SE3d(const Eigen::Matrix3d& R, const Eigen::Vector3d& t)
    : q_(Eigen::Quaterniond(nearestRotation(R)).normalized()), t_(t) {}

SE3d SE3d::fromMatrix(const Eigen::Matrix4d& T) {
  return SE3d(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}
SE3d SE3d::fromMatrix3x4(const Eigen::Matrix<double, 3, 4>& T) {
  return SE3d(Eigen::Matrix3d(T.leftCols<3>()), Eigen::Vector3d(T.col(3)));
}
SE3d SE3d::fromYaw(double yaw, const Eigen::Vector3d& t) {
  return SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), t);
}
SE3d SE3d::fromRollPitchYaw(double roll, double pitch, double yaw, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  return SE3d(q, t);
}

SE3d SE3d::exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  const double theta = phi.norm();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (theta > 1e-12) q = Eigen::Quaterniond(Eigen::AngleAxisd(theta, phi / theta));
  return SE3d(q, leftJacobian(phi) * rho);
}

SE3d::Vector6d SE3d::log() const {
  const Eigen::AngleAxisd aa(q_);
  double angle = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (angle > kPi) {
    angle = 2.0 * kPi - angle;
    axis = -axis;
  }
  const Eigen::Vector3d phi = angle * axis;
  Vector6d xi;
  xi.head<3>() = leftJacobian(phi).inverse() * t_;
  xi.tail<3>() = phi;
  return xi;
}

Eigen::Matrix4d SE3d::matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = rotation();
  T.topRightCorner<3, 1>() = t_;
  return T;
}
Eigen::Matrix<double, 3, 4> SE3d::matrix3x4() const {
  Eigen::Matrix<double, 3, 4> T;
  T.leftCols<3>() = rotation();
  T.col(3) = t_;
  return T;
}

SE3d SE3d::inverse() const {
  const Eigen::Quaterniond qi = q_.conjugate();
  return SE3d(qi, -(qi * t_));
}
SE3d SE3d::operator*(const SE3d& o) const { return SE3d(q_ * o.q_, q_ * o.t_ + t_); }

double SE3d::yaw() const {
  const Eigen::Matrix3d R = rotation();
  return std::atan2(R(1, 0), R(0, 0));
}
Eigen::Vector3d SE3d::rollPitchYaw() const {
  const Eigen::Matrix3d R = rotation();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw_ = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw_};
}
double SE3d::rotationAngle() const {
  const double w = std::min(1.0, std::fabs(q_.w()));
  return 2.0 * std::acos(w);
}

SE3d interpolate(const SE3d& a, const SE3d& b, double alpha) {
  return SE3d(a.quaternion().slerp(alpha, b.quaternion()),
              (1.0 - alpha) * a.translation() + alpha * b.translation());
}

}  // namespace agrivo
