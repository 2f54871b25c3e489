#include "agrivo/eval/alignment.h"

#include <Eigen/Geometry>
#include <cmath>

#include "agrivo/core/check.h"

namespace agrivo {

std::string toString(AlignmentMethod method) {
  switch (method) {
    case AlignmentMethod::kNone:
      return "none";
    case AlignmentMethod::kSE2:
      return "se2";
    case AlignmentMethod::kSE3:
      return "se3";
    case AlignmentMethod::kSim3:
      return "sim3";
  }
  return "unknown";
}

std::optional<AlignmentMethod> parseAlignmentMethod(std::string_view name) {
  for (auto m : {AlignmentMethod::kNone, AlignmentMethod::kSE2, AlignmentMethod::kSE3,
                 AlignmentMethod::kSim3})
    if (toString(m) == name) return m;
  return std::nullopt;
}

std::optional<Alignment> estimateAlignment(const std::vector<Eigen::Vector3d>& est_positions,
                                           const std::vector<Eigen::Vector3d>& gt_positions,
                                           AlignmentMethod method) {
  AGRIVO_CHECK(est_positions.size() == gt_positions.size(),
               "alignment needs pairwise positions: " << est_positions.size() << " vs "
                                                      << gt_positions.size());
  if (method == AlignmentMethod::kNone) return Alignment{};
  const auto n = static_cast<Eigen::Index>(est_positions.size());
  const bool planar = method == AlignmentMethod::kSE2;
  if (n < (planar ? 2 : 3)) return std::nullopt;
  const int dim = planar ? 2 : 3;
  Eigen::MatrixXd src(dim, n);
  Eigen::MatrixXd dst(dim, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = est_positions[static_cast<std::size_t>(i)].head(dim);
    dst.col(i) = gt_positions[static_cast<std::size_t>(i)].head(dim);
  }
  const Eigen::VectorXd mean = src.rowwise().mean();
  if ((src.colwise() - mean).squaredNorm() <= 1e-18 * static_cast<double>(n)) return std::nullopt;
  const Eigen::MatrixXd T = Eigen::umeyama(src, dst, method == AlignmentMethod::kSim3);
  if (!T.allFinite()) return std::nullopt;
  Alignment a;
  if (planar) {
    const Eigen::Matrix2d R = T.topLeftCorner<2, 2>();
    a.T_gt_est =
        SE3d::fromYaw(std::atan2(R(1, 0), R(0, 0)), Eigen::Vector3d(T(0, 2), T(1, 2), 0.0));
    return a;
  }
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  a.scale = method == AlignmentMethod::kSim3 ? std::cbrt(sR.determinant()) : 1.0;
  a.T_gt_est = SE3d(Eigen::Matrix3d(sR / a.scale), Eigen::Vector3d(T.topRightCorner<3, 1>()));
  return a;
}

std::optional<Alignment> estimateAlignment(const Trajectory& est, const Trajectory& gt,
                                           AlignmentMethod method) {
  std::vector<Eigen::Vector3d> p_est;
  std::vector<Eigen::Vector3d> p_gt;
  p_est.reserve(est.size());
  p_gt.reserve(gt.size());
  for (const auto& p : est.poses) p_est.push_back(p.T_w_b.translation());
  for (const auto& p : gt.poses) p_gt.push_back(p.T_w_b.translation());
  return estimateAlignment(p_est, p_gt, method);
}

SE3d applyAlignment(const SE3d& T_w_b, const Alignment& a) {
  return SE3d(a.T_gt_est.quaternion() * T_w_b.quaternion(),
              a.scale * (a.T_gt_est.quaternion() * T_w_b.translation()) + a.T_gt_est.translation());
}

Trajectory applyAlignment(const Trajectory& est, const Alignment& alignment) {
  Trajectory out;
  out.poses.reserve(est.size());
  for (const auto& p : est.poses) out.poses.push_back({p.t_ns, applyAlignment(p.T_w_b, alignment)});
  return out;
}

}  // namespace agrivo
