#pragma once
// Stereo calibration: both cameras' intrinsics (calibrateIntrinsics on each side), then their
// relative pose from the views both cameras saw (cv::stereoCalibrate, or
// cv::fisheye::stereoCalibrate), with the checks a user needs before trusting it:
//   - RMS reprojection error of the joint solve (px);
//   - epipolar error: distance of each right point from the epipolar line of its left point,
//     computed on undistorted points with the fundamental matrix F (px), as OpenCV's
//     stereo_calib sample does;
//   - rectified row error: after rectifyStereo() the same board corner must lie on the same
//     row in both images; |v_left - v_right| (px);
//   - the baseline's spread over subsets of the pairs (leave-one-pair-out), which shows whether
//     the baseline is determined by the data or by a few views.
//
// Frames: S0 = left camera (cam0), S1 = right camera (cam1). T_S0_S1 is the pose of the right
// camera in the left frame (t ~ (+b, 0, 0) for a usual rig). OpenCV's (R, T) are T_S1_S0.

#include <string>
#include <vector>

#include "agrivo/calib/intrinsics.h"
#include "agrivo/camera/stereo_rig.h"

namespace agrivo::calib {

/// Options of calibrateStereo().
struct StereoOptions {
  IntrinsicsOptions intrinsics;  ///< for each camera's own calibration (both models alike)
  /// Refine both cameras' intrinsics in the joint solve (CALIB_USE_INTRINSIC_GUESS) instead of
  /// keeping each camera's own calibration fixed (CALIB_FIX_INTRINSIC, the default: the
  /// per-camera results are better determined than a joint solve of every parameter).
  bool refine_intrinsics = false;
  /// Leave-one-pair-out baseline spread (costs one stereoCalibrate per pair).
  bool subset_spread = true;
  int min_pairs = 3;             ///< fewer pairs seen by both cameras: no calibration
  int recommended_pairs = 8;     ///< fewer pairs: not trustworthy
  double max_rms_px = 1.0;       ///< joint RMS above this: not trustworthy (px)
  double max_row_error_px = 0.5; ///< rectified row error (RMS over corners) above: not trustworthy (px)
  /// Relative spread (max - min over leave-one-out subsets, / baseline) above which the
  /// baseline is not trustworthy (-).
  double max_baseline_spread_rel = 0.02;
  bool Check(std::string* why) const;
};

/// A left / right view pair of the same board pose. Views are paired by position; a side
/// without a detection has empty point lists.
struct StereoPair {
  CalibrationView left;
  CalibrationView right;
};

/// Result of calibrateStereo().
struct StereoResult {
  bool ok = false;
  bool trustworthy = false;
  std::vector<std::string> problems;  ///< why not ok / not trustworthy
  IntrinsicsResult left;              ///< cam0's own calibration (all its views)
  IntrinsicsResult right;             ///< cam1's own calibration
  Camera cam0, cam1;                  ///< final cameras (refined when refine_intrinsics)
  SE3d T_S0_S1;                       ///< right camera in the left camera frame
  double baseline_m = 0.0;            ///< |t_S0_S1|
  double rms_px = 0.0;                ///< RMS of the joint solve (px)
  int pairs_used = 0;                 ///< pairs in the joint solve
  std::vector<std::string> pair_labels;  ///< their labels (left image names)
  double epipolar_rms_px = 0.0;       ///< RMS distance of points from their epipolar lines (px)
  double epipolar_max_px = 0.0;       ///< largest such distance (px)
  double row_error_rms_px = 0.0;      ///< rectified |v0 - v1|, RMS over all corners (px)
  double row_error_max_px = 0.0;      ///< rectified |v0 - v1|, max (px)
  std::vector<double> pair_row_error_rms_px;  ///< rectified |v0 - v1|, RMS per used pair (px)
  std::vector<double> pair_row_error_max_px;  ///< rectified |v0 - v1|, max per used pair (px)
  /// Baselines of the leave-one-pair-out solves (m), one per left-out pair (empty when
  /// subset_spread is off or fewer than 4 pairs).
  std::vector<double> subset_baselines_m;
  double baseline_spread_m = 0.0;     ///< max - min of subset_baselines_m (m)
  double baseline_std_m = 0.0;        ///< jackknife standard error of the baseline (m)

  /// The rig with cam0 at T_B_S0 (identity: the body frame is cam0's frame).
  StereoRig rig(const SE3d& T_B_S0 = SE3d()) const;
};

/// Calibrates a stereo pair (see the file comment). Throws InvalidArgument for invalid
/// options or sizes; too few pairs is reported in the result.
StereoResult calibrateStereo(const std::vector<StereoPair>& pairs, int width, int height,
                             const StereoOptions& options = {});

/// Rectified row error of corner pairs for a rig: |v0 - v1| after rectification, per corner.
std::vector<double> rectifiedRowErrors(const StereoRig& rig, const std::vector<StereoPair>& pairs);

}  // namespace agrivo::calib
