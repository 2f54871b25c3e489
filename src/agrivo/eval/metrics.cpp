#include "agrivo/eval/metrics.h"

#include <algorithm>
#include <cmath>

#include "agrivo/core/check.h"
#include "agrivo/geometry/angles.h"

namespace agrivo {
namespace {
void checkSameSize(const Trajectory& gt, const Trajectory& est) {
  AGRIVO_CHECK(gt.size() == est.size(), "associated trajectories must have one pose each per pair: "
                                            << gt.size() << " vs " << est.size());
}

/// Accumulated path length at every pose.
std::vector<double> pathDistances(const Trajectory& t) {
  std::vector<double> d(t.size(), 0.0);
  for (std::size_t i = 1; i < t.size(); ++i)
    d[i] = d[i - 1] + (t[i].T_w_b.translation() - t[i - 1].T_w_b.translation()).norm();
  return d;
}

/// For each i, the j > i with |v[j] - v[i] - delta| smallest (first on a tie), if within tol.
std::vector<IdPair> nearestPairs(const std::vector<double>& v, double delta, double tol) {
  std::vector<IdPair> pairs;
  for (std::size_t i = 0; i + 1 < v.size(); ++i) {
    std::size_t best = i + 1;
    double best_res = std::fabs(v[i + 1] - v[i] - delta);
    for (std::size_t j = i + 2; j < v.size(); ++j) {
      const double res = std::fabs(v[j] - v[i] - delta);
      if (res < best_res) {
        best = j;
        best_res = res;
      }
      if (v[j] - v[i] - delta > best_res) break;  // v increases: no better j further on
    }
    if (best_res <= tol) pairs.emplace_back(i, best);
  }
  return pairs;
}

std::vector<IdPair> consecutive(const std::vector<std::size_t>& ids) {
  std::vector<IdPair> pairs;
  for (std::size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}
}  // namespace

ApeResult computeApe(const Trajectory& gt, const Trajectory& est) {
  checkSameSize(gt, est);
  ApeResult r;
  r.translation_errors.reserve(gt.size());
  r.rotation_errors_deg.reserve(gt.size());
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const SE3d& Q = gt[k].T_w_b;
    const SE3d& P = est[k].T_w_b;
    r.translation_errors.push_back((P.translation() - Q.translation()).norm());
    r.rotation_errors_deg.push_back(rad2deg((Q.inverse() * P).rotationAngle()));
  }
  r.translation = computeStatistics(r.translation_errors);
  r.rotation_deg = computeStatistics(r.rotation_errors_deg);
  return r;
}

std::vector<IdPair> selectRpePairs(const Trajectory& trajectory, const RpeOptions& options) {
  AGRIVO_CHECK(options.Check(), "invalid RPE options (delta " << options.delta << ")");
  const std::size_t n = trajectory.size();
  std::vector<IdPair> pairs;
  if (n < 2) return pairs;
  switch (options.unit) {
    case DeltaUnit::kFrames: {
      const auto d = static_cast<std::size_t>(options.delta);
      if (options.all_pairs) {
        for (std::size_t i = 0; i + d < n; ++i) pairs.emplace_back(i, i + d);
        return pairs;
      }
      std::vector<std::size_t> ids;
      for (std::size_t i = 0; i < n; i += d) ids.push_back(i);
      return consecutive(ids);
    }
    case DeltaUnit::kMeters: {
      if (options.all_pairs)
        return nearestPairs(pathDistances(trajectory), options.delta,
                            options.delta * options.rel_tol);
      std::vector<std::size_t> ids;
      double path = 0.0;
      for (std::size_t i = 1; i < n; ++i) {
        path += (trajectory[i].T_w_b.translation() - trajectory[i - 1].T_w_b.translation()).norm();
        if (path >= options.delta) {
          ids.push_back(i);
          path = 0.0;
        }
      }
      return consecutive(ids);
    }
    case DeltaUnit::kSeconds: {
      std::vector<double> t(n);
      for (std::size_t i = 0; i < n; ++i)
        t[i] = static_cast<double>(trajectory[i].t_ns - trajectory[0].t_ns) * 1e-9;
      if (options.all_pairs) return nearestPairs(t, options.delta, options.delta * options.rel_tol);
      std::vector<std::size_t> ids{0};
      for (std::size_t i = 1; i < n; ++i)
        if (t[i] - t[ids.back()] >= options.delta) ids.push_back(i);
      return consecutive(ids);
    }
  }
  return pairs;
}

RpeResult computeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options) {
  checkSameSize(gt, est);
  RpeResult r;
  r.pairs = selectRpePairs(options.select_on_estimate ? est : gt, options);
  r.translation_errors.reserve(r.pairs.size());
  r.rotation_errors_deg.reserve(r.pairs.size());
  for (const auto& [i, j] : r.pairs) {
    const SE3d Q_rel = gt[i].T_w_b.inverse() * gt[j].T_w_b;
    const SE3d P_rel = est[i].T_w_b.inverse() * est[j].T_w_b;
    const SE3d E = Q_rel.inverse() * P_rel;
    r.translation_errors.push_back(E.translation().norm());
    r.rotation_errors_deg.push_back(rad2deg(E.rotationAngle()));
  }
  r.translation = computeStatistics(r.translation_errors);
  r.rotation_deg = computeStatistics(r.rotation_errors_deg);
  return r;
}

EndpointResult computeEndpointError(const Trajectory& gt, const Trajectory& est) {
  checkSameSize(gt, est);
  AGRIVO_CHECK(!gt.empty(), "end-point error needs at least one pose pair");
  const SE3d Q = gt.poses.front().T_w_b.inverse() * gt.poses.back().T_w_b;
  const SE3d P = est.poses.front().T_w_b.inverse() * est.poses.back().T_w_b;
  EndpointResult r;
  r.position_error_m = (P.translation() - Q.translation()).norm();
  r.planar_error_m = (P.translation() - Q.translation()).head<2>().norm();
  r.gt_path_length_m = gt.pathLength();
  r.position_error_percent =
      r.gt_path_length_m > 0.0 ? 100.0 * r.position_error_m / r.gt_path_length_m : 0.0;
  r.planar_error_percent = r.gt_path_length_m > 0.0 ? 100.0 * r.planar_error_m / r.gt_path_length_m : 0.0;
  r.heading_error_deg = rad2deg(normalizeAngle(P.yaw() - Q.yaw()));
  r.rotation_error_deg = rad2deg((Q.inverse() * P).rotationAngle());
  return r;
}

}  // namespace agrivo
