#include "agrivo/eval/association.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "agrivo/core/check.h"

namespace agrivo {
namespace {
/// Index of the stamp in `stamps` (sorted) nearest to t; the first one on a tie (np.argmin).
std::size_t nearest(const std::vector<TimeNs>& stamps, TimeNs t) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
  if (it == stamps.begin()) return 0;
  if (it == stamps.end()) return stamps.size() - 1;
  const std::size_t hi = static_cast<std::size_t>(it - stamps.begin());
  const std::size_t lo = hi - 1;
  return (t - stamps[lo]) <= (stamps[hi] - t) ? lo : hi;
}

void addPair(AssociatedTrajectories& out, const Trajectory& gt, std::size_t i_gt,
             const Trajectory& est, std::size_t i_est) {
  out.gt.poses.push_back(gt[i_gt]);
  out.est.poses.push_back(est[i_est]);
  out.gt_index.push_back(i_gt);
  out.est_index.push_back(i_est);
}
}  // namespace

AssociatedTrajectories associateByTime(const Trajectory& gt, const Trajectory& est,
                                       const AssociationOptions& options) {
  AGRIVO_CHECK(options.Check(), "max_diff_s must be >= 0");
  AssociatedTrajectories out;
  if (gt.empty() || est.empty()) return out;
  const TimeNs offset_ns = secondsToNs(options.offset_s);
  const TimeNs max_diff_ns = secondsToNs(options.max_diff_s);
  const bool est_longer = est.size() > gt.size();
  const Trajectory& shorter = est_longer ? gt : est;
  const Trajectory& longer = est_longer ? est : gt;
  // Shift the estimate's stamps: t_est + offset is compared with t_gt.
  const TimeNs shift_long = est_longer ? offset_ns : 0;
  const TimeNs shift_short = est_longer ? 0 : offset_ns;
  std::vector<TimeNs> long_stamps;
  long_stamps.reserve(longer.size());
  for (const auto& p : longer.poses) long_stamps.push_back(p.t_ns + shift_long);
  for (std::size_t i = 0; i < shorter.size(); ++i) {
    const TimeNs t = shorter[i].t_ns + shift_short;
    const std::size_t j = nearest(long_stamps, t);
    if (std::llabs(long_stamps[j] - t) > max_diff_ns) continue;
    if (est_longer)
      addPair(out, gt, i, est, j);
    else
      addPair(out, gt, j, est, i);
  }
  return out;
}

AssociatedTrajectories associateByFrameId(const Trajectory& gt,
                                          const std::vector<std::int64_t>& gt_frame_ids,
                                          const Trajectory& est,
                                          const std::vector<std::int64_t>& est_frame_ids) {
  AGRIVO_CHECK(gt_frame_ids.size() == gt.size(), "one frame id per ground-truth pose");
  AGRIVO_CHECK(est_frame_ids.size() == est.size(), "one frame id per estimated pose");
  AssociatedTrajectories out;
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < gt.size() && j < est.size()) {
    if (gt_frame_ids[i] < est_frame_ids[j]) {
      ++i;
    } else if (est_frame_ids[j] < gt_frame_ids[i]) {
      ++j;
    } else {
      addPair(out, gt, i++, est, j++);
    }
  }
  return out;
}

}  // namespace agrivo
