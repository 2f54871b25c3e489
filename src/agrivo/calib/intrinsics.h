#pragma once
// Camera intrinsics from views of a planar board (Zhang's method as implemented by OpenCV's
// calibrateCamera / cv::fisheye::calibrate), with per-view reprojection errors, rejection of
// bad views, a coverage report and a verdict on whether the result can be trusted.
//
// Reprojection errors follow OpenCV (and its calibration sample): the RMS over all points of
// the 2D distance between a detected point and the projection of its board point,
// sqrt(sum |e|^2 / N) with N the number of points; a view's error is the same over its points.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "agrivo/calib/board.h"
#include "agrivo/camera/camera.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::calib {

/// One image's detected board points (a BoardDetection that was found).
struct CalibrationView {
  std::string label;                           ///< image name, for reports
  std::vector<Eigen::Vector2d> image_points;   ///< detected points (px)
  std::vector<Eigen::Vector3d> object_points;  ///< their board-frame coordinates (m)
};

/// A view from a detection (label, image and object points).
CalibrationView makeView(const std::string& label, const BoardDetection& detection);

/// Options of calibrateIntrinsics().
struct IntrinsicsOptions {
  /// Lens model: kRadTan (OpenCV calibrateCamera, k1 k2 p1 p2 k3) or kEquidistant
  /// (cv::fisheye::calibrate, k1..k4). kNone calibrates a pinhole without distortion.
  DistortionModel model = DistortionModel::kRadTan;
  /// CALIB_FIX_ASPECT_RATIO with fx / fy = aspect_ratio (as OpenCV's sample with -a 1 and the
  /// stored OpenCV result did). Radtan / none only.
  bool fix_aspect_ratio = false;
  double aspect_ratio = 1.0;      ///< fx / fy when fix_aspect_ratio
  bool zero_tangent = false;      ///< radtan: CALIB_ZERO_TANGENT_DIST (p1 = p2 = 0)
  bool fix_k3 = false;            ///< radtan: CALIB_FIX_K3 (k3 = 0: 4 coefficients)
  bool fix_principal_point = false;  ///< CALIB_FIX_PRINCIPAL_POINT (at the image centre)
  /// A view whose RMS error exceeds max(max_view_rms_px, reject_median_factor x the median
  /// view RMS) is rejected and the calibration is run again without it (at most
  /// max_rejection_rounds times). Such a view is a detection error (a wrong corner, motion
  /// blur, a bent board), not noise. 0 disables rejection.
  double max_view_rms_px = 2.0;
  double reject_median_factor = 5.0;  ///< see max_view_rms_px (-)
  int max_rejection_rounds = 3;       ///< rounds of rejection and recalibration
  // ---- when the result is trustworthy ----
  int min_views = 3;             ///< fewer views than this: no calibration at all
  int recommended_views = 8;     ///< fewer views than this: not trustworthy
  double max_rms_px = 1.0;       ///< overall RMS above this: not trustworthy (px)
  /// Fraction of the coverage grid's cells (coverage_cols x coverage_rows over the image) in
  /// which some point was seen, below which the result is not trustworthy: distortion is only
  /// known where the board was.
  double min_coverage = 0.5;
  int coverage_cols = 8;         ///< coverage grid columns
  int coverage_rows = 6;         ///< coverage grid rows
  /// Standard deviation of fx (from OpenCV's covariance) above this fraction of fx: not
  /// trustworthy (-).
  double max_focal_std_rel = 0.01;
  int max_iterations = 30;       ///< Levenberg-Marquardt iterations (OpenCV's default 30)
  bool Check(std::string* why) const;
};

/// Per-view outcome.
struct ViewReport {
  std::string label;       ///< the view's label
  bool used = false;       ///< in the final calibration
  double rms_px = 0.0;     ///< RMS reprojection error with the final intrinsics (px)
  double max_px = 0.0;     ///< largest point error of the view (px)
  std::string rejected_because;  ///< empty when used
  SE3d T_S_board;          ///< board pose in the camera frame (final solve; PnP for rejected)
};

/// Where in the image board points were seen.
struct CoverageReport {
  int cols = 0, rows = 0;         ///< grid size
  std::vector<int> counts;        ///< points per cell, row-major (rows x cols)
  double fraction = 0.0;          ///< cells with at least one point / all cells
  /// Fraction of the image's radius (centre to corner) out to which points were seen (the
  /// largest distance of a point from the principal point / half the diagonal).
  double radial_extent = 0.0;
};

/// Result of calibrateIntrinsics().
struct IntrinsicsResult {
  bool ok = false;           ///< a calibration was computed (enough views)
  bool trustworthy = false;  ///< ok and none of the options' limits was violated
  std::vector<std::string> problems;  ///< why it is not ok / not trustworthy (readable)
  Camera camera;             ///< the calibrated camera (when ok)
  double rms_px = 0.0;       ///< RMS over the used views (px)
  /// Standard deviations of fx, fy, cx, cy (px) and of the distortion coefficients, from the
  /// covariance OpenCV estimates (radtan only; empty otherwise).
  std::vector<double> intrinsics_std;
  int views_used = 0;         ///< views in the final calibration
  std::vector<ViewReport> views;  ///< one per input view, in input order
  CoverageReport coverage;    ///< of the used views
};

/// Coverage of the image by a set of views (points anywhere in the image).
CoverageReport computeCoverage(const std::vector<CalibrationView>& views, int width, int height,
                               int grid_cols, int grid_rows, double cx, double cy);

/// Calibrates a camera of image size width x height from board views (see the file comment).
/// Throws InvalidArgument for invalid options, a view whose point lists differ in length, or a
/// non-positive size; too few views is reported in the result (ok = false).
IntrinsicsResult calibrateIntrinsics(const std::vector<CalibrationView>& views, int width, int height,
                                     const IntrinsicsOptions& options = {});

/// Reprojection errors of a view for a known camera and board pose: per point |e| (px).
std::vector<double> reprojectionErrors(const Camera& camera, const SE3d& T_S_board,
                                       const CalibrationView& view);

/// Board pose in the camera frame from one view (cv::solvePnP, iterative, after an IPPE
/// start for planar boards). Empty when the solve fails.
std::optional<SE3d> solveBoardPose(const Camera& camera, const CalibrationView& view);

}  // namespace agrivo::calib
