#pragma once
// Alignment of an estimated trajectory onto its ground truth by least squares on the
// associated positions (Umeyama 1991, as evo and kitti-odom-eval do):
//   p_gt ~ s * R * p_est + t
// The aligned estimate is T'_w_b = [R R_i | s R t_i + t]: rotation applied to the whole
// pose, scale to the positions only.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "agrivo/geometry/se3.h"
#include "agrivo/geometry/trajectory.h"

namespace agrivo {

enum class AlignmentMethod {
  kNone,  ///< no fitted alignment (the evaluation expresses both relative to their first pose)
  kSE2,   ///< heading (yaw about z) and x, y translation, fitted on the x, y positions
  kSE3,   ///< rotation and translation (evo -a, kitti-odom-eval 6dof)
  kSim3,  ///< rotation, translation and scale (evo -as, kitti-odom-eval 7dof)
};

/// "none", "se2", "se3", "sim3".
std::string toString(AlignmentMethod method);
/// Inverse of toString(); nullopt if unknown.
std::optional<AlignmentMethod> parseAlignmentMethod(std::string_view name);

/// p_gt = scale * (T_gt_est.rotation() * p_est) + T_gt_est.translation().
struct Alignment {
  SE3d T_gt_est;       ///< rotation and translation of the alignment
  double scale = 1.0;  ///< scale applied to the estimate's positions (1 unless kSim3)
};

/// Fits the alignment of est_positions onto gt_positions (same size, pairwise). nullopt when
/// there are too few points (kSE2: 2, kSE3 / kSim3: 3) or they are degenerate (all equal).
/// kNone returns the identity.
std::optional<Alignment> estimateAlignment(const std::vector<Eigen::Vector3d>& est_positions,
                                           const std::vector<Eigen::Vector3d>& gt_positions,
                                           AlignmentMethod method);

/// Same on the positions of two associated trajectories (same size).
std::optional<Alignment> estimateAlignment(const Trajectory& est, const Trajectory& gt,
                                           AlignmentMethod method);

/// Applies an alignment to every pose: [R R_i | s R t_i + t].
Trajectory applyAlignment(const Trajectory& est, const Alignment& alignment);
SE3d applyAlignment(const SE3d& T_w_b, const Alignment& alignment);

}  // namespace agrivo
