#pragma once
// One call that evaluates an estimate against its ground truth the way `agrivo eval` reports
// it: association, alignment, end-point error, ATE, RPE and (for long runs) the KITTI metric.
//
// Alignment kNone (the default) expresses both associated trajectories relative to their
// first pose (T_0_k = T_w_0^-1 T_w_k): an estimate of agrivo starts at the identity in the
// vehicle frame of the first image, and so is compared with the ground truth's motion from
// the same instant. Other methods fit the alignment on all associated positions and leave
// the ground truth as it is. The end-point error always uses the relative-to-first poses
// without any fitted alignment (it measures the dead-reckoning drift).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/eval/alignment.h"
#include "agrivo/eval/association.h"
#include "agrivo/eval/kitti_metric.h"
#include "agrivo/eval/metrics.h"

namespace agrivo {

struct EvaluationOptions {
  AlignmentMethod alignment = AlignmentMethod::kNone;  ///< see the file comment
  AssociationOptions association;      ///< time-stamp association (unless by frame id)
  bool associate_by_frame_id = false;  ///< pair equal frame ids instead (KITTI files)
  RpeOptions rpe;                      ///< pair selection of the RPE
  bool kitti_metric = false;  ///< compute the KITTI metric even when the GT path is shorter
                              ///< than the shortest sub-sequence length
  KittiMetricOptions kitti;   ///< lengths and step of the KITTI metric
};

struct EvaluationResult {
  bool ok = false;                 ///< false: nothing could be evaluated; `failure` says why
  std::string failure;             ///< reason when !ok (no matching stamps, alignment failed, ...)
  std::size_t num_gt = 0;          ///< poses in the ground truth
  std::size_t num_est = 0;         ///< poses in the estimate
  std::size_t num_pairs = 0;       ///< associated pairs
  double gt_path_length_m = 0.0;   ///< path length of the associated ground truth
  double est_path_length_m = 0.0;  ///< path length of the associated estimate
  Alignment alignment;             ///< the fitted alignment (identity for kNone)
  EndpointResult endpoint;         ///< end-point error
  ApeResult ape;                   ///< absolute errors after the alignment
  RpeResult rpe;                   ///< relative errors after the alignment
  std::optional<KittiMetricResult> kitti;  ///< when the GT path is long enough or forced
};

/// Evaluates `est` against `gt`. Frame ids (one per pose) are needed only with
/// associate_by_frame_id; pass empty vectors otherwise.
EvaluationResult evaluateTrajectories(const Trajectory& gt,
                                      const std::vector<std::int64_t>& gt_frame_ids,
                                      const Trajectory& est,
                                      const std::vector<std::int64_t>& est_frame_ids,
                                      const EvaluationOptions& options = {});

}  // namespace agrivo
