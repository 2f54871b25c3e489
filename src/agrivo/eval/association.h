#pragma once
// Association of an estimated trajectory with its ground truth: pose pairs (gt_k, est_k)
// that describe the same instant.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "agrivo/geometry/trajectory.h"

namespace agrivo {

struct AssociationOptions {
  double max_diff_s = 0.01;  ///< largest accepted |t_gt - (t_est + offset)| (s); evo's default
  double offset_s = 0.0;     ///< added to the estimate's stamps before matching (s)
  bool Check() const { return max_diff_s >= 0.0; }
};

/// Pose pairs: gt[k] and est[k] belong together; gt_index / est_index point into the inputs.
struct AssociatedTrajectories {
  Trajectory gt;                       ///< ground-truth poses, one per pair, in time order
  Trajectory est;                      ///< estimated poses, one per pair (stamps as in the input)
  std::vector<std::size_t> gt_index;   ///< index of gt[k] in the ground truth given
  std::vector<std::size_t> est_index;  ///< index of est[k] in the estimate given
  std::size_t size() const { return gt.size(); }
};

/// Matches time stamps the way evo's sync.associate_trajectories does: for every stamp of
/// the shorter trajectory the nearest stamp of the longer one (estimate shifted by offset_s)
/// is taken if it is within max_diff_s. Pairs come out in time order; none: empty result.
AssociatedTrajectories associateByTime(const Trajectory& gt, const Trajectory& est,
                                       const AssociationOptions& options = {});

/// Matches frame ids (KITTI: line k of a ground-truth file is frame k; kitti-odom-eval's
/// 13-column estimates list their frame ids). Ids must be increasing in both lists.
AssociatedTrajectories associateByFrameId(const Trajectory& gt,
                                          const std::vector<std::int64_t>& gt_frame_ids,
                                          const Trajectory& est,
                                          const std::vector<std::int64_t>& est_frame_ids);

}  // namespace agrivo
