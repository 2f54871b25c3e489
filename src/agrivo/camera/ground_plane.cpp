#include "agrivo/camera/ground_plane.h"

#include <Eigen/LU>
#include <cmath>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"

namespace agrivo {

GroundPlane::GroundPlane(const Eigen::Vector3d& normal_B, double offset) {
  const double norm = normal_B.norm();
  if (!normal_B.allFinite() || !std::isfinite(offset) || !(norm > 0.0))
    throw InvalidArgument("GroundPlane: the normal must be finite and non-zero, the offset finite");
  n_B = normal_B / norm;
  d = offset / norm;
}

GroundPlane GroundPlane::atHeight(double z0) { return GroundPlane(Eigen::Vector3d::UnitZ(), z0); }

GroundPlane GroundPlane::fromRollPitch(double roll, double pitch, double z0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d n = R.col(2);
  return GroundPlane(n, n.z() * z0);
}

void GroundPlane::expressIn(const SE3d& T_B_X, Eigen::Vector3d* n_X, double* d_X) const {
  AGRIVO_CHECK(n_X != nullptr && d_X != nullptr, "GroundPlane::expressIn: null output");
  *n_X = T_B_X.rotation().transpose() * n_B;
  *d_X = d - n_B.dot(T_B_X.translation());
}

Eigen::Matrix3d levelCameraRotation() {
  Eigen::Matrix3d R0;
  R0.col(0) = -Eigen::Vector3d::UnitY();
  R0.col(1) = -Eigen::Vector3d::UnitZ();
  R0.col(2) = Eigen::Vector3d::UnitX();
  return R0;
}

SE3d cameraMountPose(double x, double y, double z, double pitch_down, double yaw, double roll) {
  const Eigen::Matrix3d R = SE3d::fromRollPitchYaw(roll, pitch_down, yaw).rotation() * levelCameraRotation();
  return SE3d(R, Eigen::Vector3d(x, y, z));
}

Eigen::Vector3d cameraMountAngles(const SE3d& T_BS) {
  const Eigen::Matrix3d R = T_BS.rotation() * levelCameraRotation().transpose();
  return SE3d(R, Eigen::Vector3d::Zero()).rollPitchYaw();
}

std::optional<Eigen::Vector3d> rayToGround(const SE3d& T_BS, const Eigen::Vector3d& ray_S,
                                           const GroundPlane& plane) {
  const Eigen::Vector3d& o = T_BS.translation();
  const Eigen::Vector3d r = T_BS.rotation() * ray_S;
  const double rn = r.norm();
  if (!r.allFinite() || !(rn > 0.0)) return std::nullopt;
  const double denom = plane.n_B.dot(r);
  if (std::abs(denom) < 1e-12 * rn) return std::nullopt;
  const double s = (plane.d - plane.n_B.dot(o)) / denom;
  if (!(s > 0.0) || !std::isfinite(s)) return std::nullopt;
  return Eigen::Vector3d(o + s * r);
}

std::optional<Eigen::Vector3d> pixelToGround(const Camera& cam, const SE3d& T_BS,
                                             const Eigen::Vector2d& uv, const GroundPlane& plane) {
  Eigen::Vector3d ray_S;
  if (!cam.unproject(uv, &ray_S)) return std::nullopt;
  return rayToGround(T_BS, ray_S, plane);
}

std::optional<Eigen::Vector2d> groundToPixel(const Camera& cam, const SE3d& T_BS,
                                             const Eigen::Vector3d& p_B) {
  Eigen::Vector2d uv;
  if (!cam.project(T_BS.inverse() * p_B, &uv)) return std::nullopt;
  return uv;
}

Eigen::Matrix3d euclideanHomography(const Eigen::Matrix3d& R_c2_c1, const Eigen::Vector3d& t_c2_c1,
                                    const Eigen::Vector3d& n_c1, double d_c1) {
  if (!std::isfinite(d_c1) || d_c1 == 0.0)
    throw InvalidArgument(
        "euclideanHomography: plane offset d must be finite and non-zero "
        "(the camera lies on the plane)");
  return R_c2_c1 + t_c2_c1 * n_c1.transpose() / d_c1;
}

Eigen::Matrix3d euclideanHomography(const SE3d& T_c2_c1, const Eigen::Vector3d& n_c1, double d_c1) {
  return euclideanHomography(T_c2_c1.rotation(), T_c2_c1.translation(), n_c1, d_c1);
}

Eigen::Matrix3d projectiveHomography(const Eigen::Matrix3d& H_c2_c1, const Eigen::Matrix3d& K1,
                                     const Eigen::Matrix3d& K2) {
  return K2 * H_c2_c1 * K1.inverse();
}

Eigen::Matrix3d normalizeHomography(const Eigen::Matrix3d& H) {
  if (!H.allFinite() || !(std::abs(H(2, 2)) > 1e-12 * H.norm()))
    throw InvalidArgument("normalizeHomography: H(2,2) is zero or H is not finite");
  return H / H(2, 2);
}

Eigen::Matrix3d groundHomography(const Eigen::Matrix3d& K, const SE3d& T_BS, const SE3d& T_b1_b2,
                                 const GroundPlane& plane_b1) {
  const SE3d T_c2_c1 = T_BS.inverse() * T_b1_b2.inverse() * T_BS;
  Eigen::Vector3d n_c1;
  double d_c1 = 0.0;
  plane_b1.expressIn(T_BS, &n_c1, &d_c1);
  return projectiveHomography(euclideanHomography(T_c2_c1, n_c1, d_c1), K, K);
}

std::optional<Eigen::Vector2d> applyHomography(const Eigen::Matrix3d& H,
                                               const Eigen::Vector2d& uv) {
  const Eigen::Vector3d h = H * uv.homogeneous();
  if (h.z() == 0.0 || !h.allFinite()) return std::nullopt;
  return Eigen::Vector2d(h.x() / h.z(), h.y() / h.z());
}

}  // namespace agrivo
