#include "agrivo/geometry/trajectory.h"

#include <algorithm>

namespace agrivo {

double Trajectory::pathLength() const {
  double length = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    length += (poses[i].T_w_b.translation() - poses[i - 1].T_w_b.translation()).norm();
  return length;
}

std::optional<std::size_t> Trajectory::firstNonIncreasingStamp() const {
  for (std::size_t i = 1; i < poses.size(); ++i)
    if (poses[i].t_ns <= poses[i - 1].t_ns) return i;
  return std::nullopt;
}

std::optional<SE3d> Trajectory::poseAt(TimeNs t_ns) const {
  if (poses.empty() || t_ns < poses.front().t_ns || t_ns > poses.back().t_ns) return std::nullopt;
  const auto it = std::lower_bound(poses.begin(), poses.end(), t_ns,
                                   [](const StampedPose& p, TimeNs t) { return p.t_ns < t; });
  if (it->t_ns == t_ns) return it->T_w_b;
  const auto prev = std::prev(it);
  const double alpha = static_cast<double>(t_ns - prev->t_ns) / static_cast<double>(it->t_ns - prev->t_ns);
  return interpolate(prev->T_w_b, it->T_w_b, alpha);
}

Trajectory Trajectory::relativeToFirst() const {
  if (poses.empty()) return {};
  return transformed(poses.front().T_w_b.inverse());
}

Trajectory Trajectory::transformed(const SE3d& T_new_w) const {
  Trajectory out;
  out.poses.reserve(poses.size());
  for (const auto& p : poses) out.poses.push_back({p.t_ns, T_new_w * p.T_w_b});
  return out;
}

}  // namespace agrivo
