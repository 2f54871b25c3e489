#include "agrivo/eval/evaluate.h"

#include <fmt/format.h>

#include "agrivo/core/check.h"

namespace agrivo {

EvaluationResult evaluateTrajectories(const Trajectory& gt,
                                      const std::vector<std::int64_t>& gt_frame_ids,
                                      const Trajectory& est,
                                      const std::vector<std::int64_t>& est_frame_ids,
                                      const EvaluationOptions& options) {
  EvaluationResult r;
  r.num_gt = gt.size();
  r.num_est = est.size();
  const AssociatedTrajectories pairs =
      options.associate_by_frame_id ? associateByFrameId(gt, gt_frame_ids, est, est_frame_ids)
                                    : associateByTime(gt, est, options.association);
  r.num_pairs = pairs.size();
  if (pairs.size() < 2) {
    r.failure =
        options.associate_by_frame_id
            ? fmt::format("{} matching frame ids (need at least 2)", pairs.size())
            : fmt::format(
                  "{} matching time stamps within {} s (offset {} s; need at "
                  "least 2)",
                  pairs.size(), options.association.max_diff_s, options.association.offset_s);
    return r;
  }
  r.gt_path_length_m = pairs.gt.pathLength();
  r.est_path_length_m = pairs.est.pathLength();
  r.endpoint = computeEndpointError(pairs.gt, pairs.est);

  Trajectory gt_eval = pairs.gt;
  Trajectory est_eval = pairs.est;
  if (options.alignment == AlignmentMethod::kNone) {
    gt_eval = pairs.gt.relativeToFirst();
    est_eval = pairs.est.relativeToFirst();
  } else {
    const auto a = estimateAlignment(pairs.est, pairs.gt, options.alignment);
    if (!a) {
      r.failure = fmt::format("{} alignment failed ({} pairs, degenerate positions?)",
                              toString(options.alignment), pairs.size());
      return r;
    }
    r.alignment = *a;
    est_eval = applyAlignment(pairs.est, *a);
  }
  r.ape = computeApe(gt_eval, est_eval);
  r.rpe = computeRpe(gt_eval, est_eval, options.rpe);

  const double shortest = options.kitti.lengths.empty() ? 0.0 : options.kitti.lengths.front();
  if (options.kitti_metric || r.gt_path_length_m > shortest) {
    if (options.associate_by_frame_id) {
      // The whole ground truth (frame k = pose k after sorting by id) with the listed frames.
      Trajectory gt_frames;
      std::vector<std::int64_t> ids;
      const std::int64_t first_gt = gt_frame_ids.front();
      bool contiguous = true;
      for (std::size_t i = 0; i < gt.size(); ++i)
        contiguous = contiguous && gt_frame_ids[i] == first_gt + static_cast<std::int64_t>(i);
      if (contiguous) {
        gt_frames = gt;
        for (const std::size_t i : pairs.gt_index) ids.push_back(static_cast<std::int64_t>(i));
      } else {
        gt_frames = pairs.gt;
        for (std::size_t i = 0; i < pairs.size(); ++i) ids.push_back(static_cast<std::int64_t>(i));
      }
      r.kitti = computeKittiMetric(gt_frames, est_eval, ids, options.kitti);
    } else {
      std::vector<std::int64_t> ids;
      for (std::size_t i = 0; i < pairs.size(); ++i) ids.push_back(static_cast<std::int64_t>(i));
      r.kitti = computeKittiMetric(gt_eval, est_eval, ids, options.kitti);
    }
  }
  r.ok = true;
  return r;
}

}  // namespace agrivo
