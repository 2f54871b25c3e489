#include "agrivo/eval/kitti_metric.h"

#include <Eigen/LU>
#include <cmath>

#include "agrivo/core/check.h"
#include "agrivo/geometry/angles.h"

namespace agrivo {
namespace {
using Matrix34d = Eigen::Matrix<double, 3, 4>;

// The sub-sequence code works on SE3d poses and on raw 4x4 matrices alike.
Eigen::Vector3d position(const SE3d& T) { return T.translation(); }
Eigen::Vector3d position(const Eigen::Matrix4d& T) { return T.topRightCorner<3, 1>(); }
SE3d relative(const SE3d& a, const SE3d& b) { return a.inverse() * b; }
Eigen::Matrix4d relative(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  return a.inverse() * b;
}
/// Rotation angle from the trace, clamped, as the devkit does.
double traceAngle(const Eigen::Matrix3d& R) {
  const double d = 0.5 * (R.trace() - 1.0);
  return std::acos(std::max(std::min(d, 1.0), -1.0));
}
double traceAngle(const SE3d& E) { return traceAngle(E.rotation()); }
double traceAngle(const Eigen::Matrix4d& E) {
  return traceAngle(Eigen::Matrix3d(E.topLeftCorner<3, 3>()));
}

/// est index of every GT frame (nullopt: no estimate for it).
std::vector<std::optional<std::size_t>> frameLookup(std::size_t num_gt,
                                                    const std::vector<std::int64_t>& ids) {
  std::vector<std::optional<std::size_t>> lookup(num_gt);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    AGRIVO_CHECK(ids[i] >= 0, "frame ids must be non-negative");
    AGRIVO_CHECK(i == 0 || ids[i] > ids[i - 1], "frame ids must increase");
    if (static_cast<std::size_t>(ids[i]) < num_gt) lookup[static_cast<std::size_t>(ids[i])] = i;
  }
  return lookup;
}

template <typename Pose>
KittiMetricResult kittiMetric(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                              const std::vector<std::int64_t>& est_frame_ids,
                              const KittiMetricOptions& options) {
  AGRIVO_CHECK(options.Check(), "invalid KITTI metric options");
  AGRIVO_CHECK(est.size() == est_frame_ids.size(), "one frame id per estimated pose");
  const std::size_t n = gt.size();
  const auto lookup = frameLookup(n, est_frame_ids);
  std::vector<double> dist(n, 0.0);
  for (std::size_t i = 1; i < n; ++i)
    dist[i] = dist[i - 1] + (position(gt[i]) - position(gt[i - 1])).norm();

  KittiMetricResult r;
  r.lengths = options.lengths;
  const std::size_t num_lengths = options.lengths.size();
  std::vector<double> sum_t(num_lengths, 0.0);
  std::vector<double> sum_r(num_lengths, 0.0);
  r.length_count.assign(num_lengths, 0);
  double total_t = 0.0;
  double total_r = 0.0;
  for (std::size_t first = 0; first < n; first += options.step_frames) {
    for (std::size_t k = 0; k < num_lengths; ++k) {
      const double len = options.lengths[k];
      std::size_t last = first;
      while (last < n && !(dist[last] > dist[first] + len)) ++last;
      if (last >= n || !lookup[first] || !lookup[last]) continue;
      const Pose Q = relative(gt[first], gt[last]);
      const Pose P = relative(est[*lookup[first]], est[*lookup[last]]);
      const Pose E = relative(P, Q);  // (P_f^-1 P_l)^-1 (Q_f^-1 Q_l)
      KittiSegmentError s;
      s.first_frame = static_cast<std::int64_t>(first);
      s.last_frame = static_cast<std::int64_t>(last);
      s.length_m = len;
      s.translation_error = position(E).norm() / len;
      s.rotation_error = traceAngle(E) / len;
      r.segments.push_back(s);
      sum_t[k] += s.translation_error;
      sum_r[k] += s.rotation_error;
      total_t += s.translation_error;
      total_r += s.rotation_error;
      ++r.length_count[k];
    }
  }
  if (!r.segments.empty()) {
    const double count = static_cast<double>(r.segments.size());
    r.translation_percent = 100.0 * total_t / count;
    r.rotation_deg_per_100m = rad2deg(total_r / count) * 100.0;
  }
  for (std::size_t k = 0; k < num_lengths; ++k) {
    const double c = static_cast<double>(std::max<std::size_t>(r.length_count[k], 1));
    r.length_translation_percent.push_back(100.0 * sum_t[k] / c);
    r.length_rotation_deg_per_100m.push_back(rad2deg(sum_r[k] / c) * 100.0);
  }
  return r;
}

Eigen::Matrix4d toMatrix4(const Matrix34d& M) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topRows<3>() = M;
  return T;
}
}  // namespace

KittiMetricResult computeKittiMetric(const Trajectory& gt_frames, const Trajectory& est,
                                     const std::vector<std::int64_t>& est_frame_ids,
                                     const KittiMetricOptions& options) {
  std::vector<SE3d> gt;
  std::vector<SE3d> es;
  gt.reserve(gt_frames.size());
  es.reserve(est.size());
  for (const auto& p : gt_frames.poses) gt.push_back(p.T_w_b);
  for (const auto& p : est.poses) es.push_back(p.T_w_b);
  return kittiMetric(gt, es, est_frame_ids, options);
}

std::optional<KittiOdometryResult> evaluateKittiOdometry(
    const std::vector<Matrix34d>& gt_frames, const std::vector<Matrix34d>& est,
    const std::vector<std::int64_t>& est_frame_ids, AlignmentMethod alignment,
    const KittiMetricOptions& options) {
  AGRIVO_CHECK(est.size() == est_frame_ids.size(), "one frame id per estimated pose");
  frameLookup(gt_frames.size(), est_frame_ids);  // checks the ids
  // The estimated frames that have ground truth.
  std::vector<Eigen::Matrix4d> est_used;
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < est.size(); ++i)
    if (static_cast<std::size_t>(est_frame_ids[i]) < gt_frames.size()) {
      est_used.push_back(toMatrix4(est[i]));
      ids.push_back(est_frame_ids[i]);
    }
  if (est_used.empty()) return std::nullopt;
  // Both relative to the first listed frame.
  const Eigen::Matrix4d gt0_inv =
      toMatrix4(gt_frames[static_cast<std::size_t>(ids.front())]).inverse();
  const Eigen::Matrix4d est0_inv = est_used.front().inverse();
  std::vector<Eigen::Matrix4d> gt;
  gt.reserve(gt_frames.size());
  for (const auto& M : gt_frames) gt.push_back(gt0_inv * toMatrix4(M));
  for (auto& P : est_used) P = est0_inv * P;
  std::vector<Eigen::Matrix4d> gt_listed;
  for (const auto id : ids) gt_listed.push_back(gt[static_cast<std::size_t>(id)]);

  std::vector<Eigen::Vector3d> p_est;
  std::vector<Eigen::Vector3d> p_gt;
  for (std::size_t i = 0; i < est_used.size(); ++i) {
    p_est.push_back(position(est_used[i]));
    p_gt.push_back(position(gt_listed[i]));
  }
  const auto a = estimateAlignment(p_est, p_gt, alignment);
  if (!a) return std::nullopt;
  Eigen::Matrix4d A = a->T_gt_est.matrix();
  for (auto& P : est_used) {
    P.topRightCorner<3, 1>() *= a->scale;
    P = A * P;
  }

  KittiOdometryResult r;
  r.alignment = *a;
  r.num_frames = est_used.size();
  r.kitti = kittiMetric(gt, est_used, ids, options);

  double sse = 0.0;
  for (std::size_t i = 0; i < est_used.size(); ++i)
    sse += (position(gt_listed[i]) - position(est_used[i])).squaredNorm();
  r.ate_rmse_m = std::sqrt(sse / static_cast<double>(est_used.size()));

  double sum_t = 0.0;
  double sum_r = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i + 1 < est_used.size(); ++i) {
    if (ids[i + 1] != ids[i] + 1) continue;
    const Eigen::Matrix4d Q = relative(gt_listed[i], gt_listed[i + 1]);
    const Eigen::Matrix4d P = relative(est_used[i], est_used[i + 1]);
    const Eigen::Matrix4d E = relative(Q, P);  // (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
    sum_t += position(E).norm();
    sum_r += traceAngle(E);
    ++count;
  }
  if (count > 0) {
    r.rpe_translation_mean_m = sum_t / static_cast<double>(count);
    r.rpe_rotation_mean_deg = rad2deg(sum_r / static_cast<double>(count));
  }
  return r;
}

std::optional<KittiOdometryResult> evaluateKittiOdometry(
    const Trajectory& gt_frames, const Trajectory& est,
    const std::vector<std::int64_t>& est_frame_ids, AlignmentMethod alignment,
    const KittiMetricOptions& options) {
  std::vector<Matrix34d> gt;
  std::vector<Matrix34d> es;
  for (const auto& p : gt_frames.poses) gt.push_back(p.T_w_b.matrix3x4());
  for (const auto& p : est.poses) es.push_back(p.T_w_b.matrix3x4());
  return evaluateKittiOdometry(gt, es, est_frame_ids, alignment, options);
}

}  // namespace agrivo
