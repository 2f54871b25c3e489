#pragma once
// The KITTI odometry benchmark metric (devkit evaluate_odometry.cpp) as kitti-odom-eval
// (Huangying-Zhan) computes it, and that tool's whole evaluation (eval_odom.py).
//
// Sub-sequences: for every first frame f = 0, step, 2 step, ... of the ground truth and every
// length L in lengths, the last frame l is the first frame whose GT path distance from frame 0
// exceeds dist(f) + L. Both f and l must have an estimate. The error of the sub-sequence is
//   E = (P_f^-1 P_l)^-1 (Q_f^-1 Q_l),  t_err = |t(E)| / L,  r_err = angle(E) / L,
// and the sequence figures are the means over all sub-sequences (of every length):
// translational error 100 * mean(t_err) (%), rotational error mean(r_err) * 180/pi * 100
// (deg / 100 m).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "agrivo/eval/alignment.h"
#include "agrivo/geometry/trajectory.h"

namespace agrivo {

struct KittiMetricOptions {
  std::vector<double> lengths = {100, 200, 300, 400, 500, 600, 700, 800};  ///< L (m)
  std::size_t step_frames = 10;  ///< spacing of the first frames of the sub-sequences
  bool Check() const { return step_frames > 0 && !lengths.empty(); }
};

struct KittiSegmentError {
  std::int64_t first_frame = 0;    ///< f
  std::int64_t last_frame = 0;     ///< l
  double length_m = 0.0;           ///< L
  double translation_error = 0.0;  ///< |t(E)| / L (m/m)
  double rotation_error = 0.0;     ///< angle(E) / L (rad/m)
};

struct KittiMetricResult {
  std::vector<KittiSegmentError> segments;  ///< every sub-sequence evaluated
  double translation_percent = 0.0;         ///< 100 * mean translation_error (0 if none)
  double rotation_deg_per_100m = 0.0;       ///< mean rotation_error in deg / 100 m (0 if none)
  std::vector<double> lengths;              ///< the lengths L, as in the options
  std::vector<double> length_translation_percent;    ///< per L: mean over its sub-sequences
  std::vector<double> length_rotation_deg_per_100m;  ///< per L: mean over its sub-sequences
  std::vector<std::size_t> length_count;             ///< per L: number of sub-sequences
};

/// KITTI metric. gt_frames[k] is frame k; est[i] is frame est_frame_ids[i] (increasing).
KittiMetricResult computeKittiMetric(const Trajectory& gt_frames, const Trajectory& est,
                                     const std::vector<std::int64_t>& est_frame_ids,
                                     const KittiMetricOptions& options = {});

/// kitti-odom-eval's figures for one sequence.
struct KittiOdometryResult {
  Alignment alignment;                  ///< fitted on the relative-to-first positions
  KittiMetricResult kitti;              ///< translational % and deg / 100 m
  double ate_rmse_m = 0.0;              ///< RMSE of the position errors of the listed frames
  double rpe_translation_mean_m = 0.0;  ///< mean |t(E)| over consecutive frames (f, f + 1)
  double rpe_rotation_mean_deg = 0.0;   ///< mean angle(E) over consecutive frames (deg)
  std::size_t num_frames = 0;           ///< frames with an estimate
};

/// eval_odom.py for one sequence: both trajectories expressed relative to the first frame
/// that has an estimate (gt frame ids 0..N-1), the estimate aligned (kSE3: its "6dof", kSim3:
/// "7dof", kNone: none) on the listed frames, then the KITTI metric, ATE and RPE over those.
/// Only frames listed in the estimate are evaluated. nullopt when the alignment fails.
/// (eval_odom.py leaves the GT frames before the first listed one in their original frame
/// when computing path distances; here all GT frames are re-expressed. Distances between
/// evaluated frames, and hence every figure, are the same whenever the first listed frame
/// is before the first sub-sequence start at or after it, as in its example_0.)
std::optional<KittiOdometryResult> evaluateKittiOdometry(
    const Trajectory& gt_frames, const Trajectory& est,
    const std::vector<std::int64_t>& est_frame_ids, AlignmentMethod alignment,
    const KittiMetricOptions& options = {});

/// The same on the 3x4 [R|t] matrices as read from the files, with eval_odom.py's arithmetic
/// (general 4x4 inverses, angles from the trace). KITTI files hold R with 6 to 9 digits, so
/// R is not exactly orthonormal; for the small rotations between consecutive frames this
/// changes the RPE angle by up to ~0.5 % against the re-orthonormalised poses of the
/// Trajectory overload. Use this one to reproduce the tool's published numbers exactly.
std::optional<KittiOdometryResult> evaluateKittiOdometry(
    const std::vector<Eigen::Matrix<double, 3, 4>>& gt_frames,
    const std::vector<Eigen::Matrix<double, 3, 4>>& est,
    const std::vector<std::int64_t>& est_frame_ids, AlignmentMethod alignment,
    const KittiMetricOptions& options = {});

}  // namespace agrivo
