#pragma once
// Rigid motion in 3D. Naming (docs/conventions.md): T_a_b maps coordinates in frame b to
// frame a, p_a = T_a_b * p_b, and composes as T_a_c = T_a_b * T_b_c.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace agrivo {

class SE3d {
 public:
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  SE3d() = default;  ///< identity
  SE3d(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);
  SE3d(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

  static SE3d identity() { return {}; }
  /// From a 4x4 homogeneous or 3x4 [R|t] matrix; R is re-orthonormalised (nearest rotation).
  static SE3d fromMatrix(const Eigen::Matrix4d& T);
  static SE3d fromMatrix3x4(const Eigen::Matrix<double, 3, 4>& T);
  /// Rotation about z by yaw (rad) and a translation: a planar pose lifted to 3D.
  static SE3d fromYaw(double yaw, const Eigen::Vector3d& t = Eigen::Vector3d::Zero());
  /// R = Rz(yaw) * Ry(pitch) * Rx(roll) (aerospace / REP-103 ZYX convention).
  static SE3d fromRollPitchYaw(double roll, double pitch, double yaw,
                               const Eigen::Vector3d& t = Eigen::Vector3d::Zero());
  /// exp of a twist (rho, phi): translation part first, rotation vector last.
  static SE3d exp(const Vector6d& xi);

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotation() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Vector3d& translation() { return t_; }
  Eigen::Matrix4d matrix() const;
  Eigen::Matrix<double, 3, 4> matrix3x4() const;

  SE3d inverse() const;
  SE3d operator*(const SE3d& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }
  /// log: the twist (rho, phi) with exp(log(T)) == T.
  Vector6d log() const;

  /// Heading: rotation about the z axis, yaw of the ZYX decomposition, in (-pi, pi].
  double yaw() const;
  /// (roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Vector3d rollPitchYaw() const;
  /// Rotation angle of the rotation part (rad, in [0, pi]).
  double rotationAngle() const;

 private:
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();
};

/// Interpolates between a (alpha = 0) and b (alpha = 1): slerp of the rotation and linear
/// interpolation of the translation (what trajectory tools such as evo do between stamps).
SE3d interpolate(const SE3d& a, const SE3d& b, double alpha);

}  // namespace agrivo
