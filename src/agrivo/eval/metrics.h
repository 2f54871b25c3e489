#pragma once
// Trajectory error metrics on associated pose pairs (gt[k], est[k]) (association.h):
//
//   APE / ATE   e_k = |t(P_k) - t(Q_k)|, the position error of each pose (evo's APE
//               w.r.t. translation part); rotation: angle of Q_k^-1 P_k.
//   RPE         E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) for selected pairs (i, j) (evo's RPE,
//               TUM RGB-D notation); translation: |t(E_ij)|, rotation: angle of E_ij.
//   End point   the final pose of the estimate against the ground truth's, both relative to
//               their first pose (T_0_n = T_w_0^-1 T_w_n): what dead reckoning drifts by.
//
// Q: ground truth, P: estimate. Positions in metres, angles reported in degrees.

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "agrivo/eval/statistics.h"
#include "agrivo/geometry/trajectory.h"

namespace agrivo {

/// Absolute (position) errors of every pair.
struct ApeResult {
  std::vector<double> translation_errors;   ///< |t(P_k) - t(Q_k)| (m), one per pair
  std::vector<double> rotation_errors_deg;  ///< angle of Q_k^-1 P_k (deg), one per pair
  ErrorStatistics translation;              ///< statistics of translation_errors (m)
  ErrorStatistics rotation_deg;             ///< statistics of rotation_errors_deg (deg)
};

/// APE of associated trajectories (same size; alignment, if any, already applied to est).
ApeResult computeApe(const Trajectory& gt, const Trajectory& est);

/// How far apart the two poses of an RPE pair are.
enum class DeltaUnit {
  kMeters,   ///< travelled path length (m)
  kSeconds,  ///< time (s)
  kFrames,   ///< index distance
};

struct RpeOptions {
  double delta = 1.0;                   ///< pair spacing, in `unit`
  DeltaUnit unit = DeltaUnit::kFrames;  ///< unit of delta (evo's default: 1 frame)
  bool all_pairs = false;  ///< every pose starts a pair (else consecutive, non-overlapping pairs)
  double rel_tol = 0.1;    ///< all_pairs, m or s: accept |spacing - delta| <= rel_tol * delta
  bool select_on_estimate = true;  ///< pick pairs on the estimate's path (evo) or on the GT's
  bool Check() const {
    return delta > 0.0 && rel_tol >= 0.0 &&
           (unit != DeltaUnit::kFrames || delta == static_cast<double>(static_cast<long>(delta)));
  }
};

using IdPair = std::pair<std::size_t, std::size_t>;

/// Pairs (i, j), i < j, of poses `delta` apart, with evo's semantics (filters.py):
///  - frames, consecutive: ids 0, d, 2d, ...; all pairs: (i, i + d).
///  - metres, consecutive: walk the path accumulating the distance between neighbours; each
///    pose where the sum reaches delta becomes an id and the sum restarts at 0; pairs join
///    neighbouring ids (so the stretch before the first id is not used).
///    all pairs: for each i the j > i whose path distance from i is nearest delta, kept when
///    within rel_tol * delta.
///  - seconds (agrivo's, same pattern as frames): consecutive: id 0, then each first pose at
///    least delta after the previous id; all pairs: the j nearest t_i + delta, within tolerance.
std::vector<IdPair> selectRpePairs(const Trajectory& trajectory, const RpeOptions& options);

struct RpeResult {
  std::vector<IdPair> pairs;                ///< the pairs compared (indices into the inputs)
  std::vector<double> translation_errors;   ///< |t(E_ij)| (m), one per pair
  std::vector<double> rotation_errors_deg;  ///< angle of E_ij (deg), one per pair
  ErrorStatistics translation;              ///< statistics of translation_errors (m)
  ErrorStatistics rotation_deg;             ///< statistics of rotation_errors_deg (deg)
};

/// RPE of associated trajectories (same size). No pairs: empty result (count 0).
RpeResult computeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options = {});

/// Drift at the end of the run, both trajectories relative to their first pose.
struct EndpointResult {
  double position_error_m = 0.0;  ///< |t(P_0n) - t(Q_0n)|
  double gt_path_length_m = 0.0;  ///< path length of the ground truth
  double position_error_percent =
      0.0;                          ///< 100 * position_error_m / gt_path_length_m (0 if no path)
  double heading_error_deg = 0.0;   ///< yaw(P_0n) - yaw(Q_0n), wrapped to (-180, 180]
  double rotation_error_deg = 0.0;  ///< angle of Q_0n^-1 P_0n (all three axes)
  /// |xy of t(P_0n) - t(Q_0n)|: the error in the first pose's ground plane (z up), without the
  /// height, which a planar odometer does not claim.
  double planar_error_m = 0.0;
  double planar_error_percent = 0.0;  ///< 100 * planar_error_m / gt_path_length_m
};

/// End-point error of associated trajectories (same size, at least one pair). The heading is
/// the yaw about z of the frames' own axes: meaningful for body frames with z up.
EndpointResult computeEndpointError(const Trajectory& gt, const Trajectory& est);

}  // namespace agrivo
