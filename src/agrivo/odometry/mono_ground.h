#pragma once
// The monocular ground-plane odometer of seed 000 (Younse & Burks, sections 3-4) and agrivo's
// default that replaces what limits it.
//
// Both presets see the ground through the flat-ground camera model: a pixel is unprojected
// with the camera's intrinsics and distortion and its ray intersected with the plane z_B = 0 of
// the vehicle (body) frame, T_BS being the camera's pose in that frame (docs/conventions.md).
//
//   seed preset (MonoGroundMethod::kSeed): five Shi-Tomasi corners in a 151 x 31 px box at row
//     380, column 320 (640 x 480; scaled for other sizes); each 7 x 7 patch of the previous image
//     matched by windowed SSD over a 25 x 25 search box placed where its last motion predicts
//     it (whole pixels); features whose ground distances to the others change by >= 0.25 cm in
//     >= n/2 pairs are replaced, as are features whose search box leaves the image; the step is
//     the two-feature candidate (rotation gamma, translation Tx, Ty of section 4.4) with the
//     least summed squared ground error; W_T_V = W_T_V,old * 1_T_2.
//   default preset (MonoGroundMethod::kKeyframe): on keyframes only, the strongest
//     Shi-Tomasi corner of each cell of a 12 x 8 grid (24 x 16 where much of the view is
//     not ground) over the visible ground (within max_ground_range_m); every frame each keyframe patch is tracked sub-pixel
//     (inverse-compositional Lucas-Kanade with gain/bias compensation) through the local warp
//     that the predicted motion gives (constant velocity from the time stamps, so dropped
//     frames are bridged); each track is weighted by its expected error (its patch's structure
//     tensor and the image noise); a locally optimised RANSAC with the minimal two-point SE(2)
//     model on the ground, each new best consensus refined by a robust Gauss-Newton fit of the
//     SE(2) pose relative to the keyframe and the camera's roll/pitch (vibration) to the pixel
//     measurements and scored by its inliers minus the points below its plane (the ground is
//     the lowest surface in view): points above the ground, moving shadows and mismatches do
//     not follow the plane's motion and are rejected, and a consensus on an elevated surface
//     (a band of a bench face) loses to the floor. The keyframe
//     is kept while enough of it is tracked, which stops frame-to-frame drift. Where a keyframe
//     has too few corners (sand, smooth concrete) the ground region is registered directly
//     instead: a bird's-eye view through the flat-ground model, aligned in SE(2)
//     (mono_bev.h). Black, saturated or textureless frames and fits with too few inliers are
//     reported as lost; tracking restarts on a new keyframe with the pose kept.
//
// Steps are T_prev_curr in the previous vehicle frame (x forward, y left, theta CCW).

#include <Eigen/Core>
#include <memory>
#include <string>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/core/time.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/odometry/odometry_types.h"

namespace agrivo {

/// Which algorithm the odometer runs.
enum class MonoGroundMethod {
  kSeed,      ///< seed 000 as published (frame-to-frame SSD, five features, pair candidates)
  kKeyframe,  ///< agrivo's default: keyframe sub-pixel KLT + RANSAC + robust planar fit
};

/// "seed" / "keyframe".
std::string toString(MonoGroundMethod method);

/// Every parameter of the mono ground odometer. Pixel sizes and positions that are given for a
/// 640 x 480 image ("_ref" in their documentation) are scaled with the image size.
struct MonoGroundOptions {
  /// The algorithm (default kKeyframe; seedPreset(): kSeed).
  MonoGroundMethod method = MonoGroundMethod::kKeyframe;

  // ---- seed method (section 4 of seed 000) ----
  /// Width of the initial KLT search box (px, 640 x 480 reference). Default 151.
  int seed_box_width_px = 151;
  /// Height of the search box (px, reference). Default 31.
  int seed_box_height_px = 31;
  /// Row of the search box centre (px, reference). Default 380.
  double seed_box_row_px = 380.0;
  /// Column of the search box centre (px, reference). Default 320.
  double seed_box_col_px = 320.0;
  /// Number of features tracked (the strongest corners). Default 5.
  int seed_features = 5;
  /// Side of the square feature patch (px, odd). Default 7.
  int seed_patch_px = 7;
  /// Side of the square SSD search box (px, odd). Default 25.
  int seed_search_px = 25;
  /// A change of a feature-pair ground distance at least this large is significant (m).
  /// Default 0.0025 (0.25 cm).
  double seed_distance_change_m = 0.0025;
  /// SSD window W(i, j): 0 = uniform (all ones); > 0 = Gaussian with this sigma (px). The paper
  /// does not give W; default 0 (uniform).
  double seed_window_sigma_px = 0.0;
  /// Minimum Shi-Tomasi response of a corner relative to the strongest in the box (-).
  /// Default 0.01 (OpenCV goodFeaturesToTrack's usual quality level).
  double seed_corner_quality = 0.01;
  /// Minimum distance between seed features (px). Default 7 (one patch).
  double seed_min_distance_px = 7.0;

  // ---- keyframe method: features ----
  /// Grid of cells spreading the features over the usable ground: columns x rows. One corner
  /// (the strongest) per cell. Defaults 12 x 8.
  int grid_cols = 12;
  int grid_rows = 8;  ///< see grid_cols
  /// Where much of the view is not ground (benches, plants), few cells hold ground corners: when
  /// the fraction of a keyframe's corners that are inliers on the first frame tracked against
  /// it falls below dense_below_inlier_fraction, a new keyframe is taken at once and it and all
  /// later ones use a grid dense_grid_factor times finer in each direction, until reset().
  /// Defaults 2 and 0.85 (on open ground 90-100 % of the corners are inliers). Factor 1: off.
  int dense_grid_factor = 2;
  double dense_below_inlier_fraction = 0.85;  ///< see dense_grid_factor
  /// Only ground within this horizontal distance from the body origin is used (m): far ground
  /// is seen at grazing angles (poor resolution, and a point above the ground, e.g. a bench top,
  /// maps far away). Default 2.5.
  double max_ground_range_m = 2.5;
  /// Margin kept from the image border (px, reference). Default 8.
  int border_px = 8;
  /// Minimum Shi-Tomasi response (smaller eigenvalue of the 5 x 5 structure tensor of Sobel
  /// gradients, OpenCV cornerMinEigenVal(block 5, Sobel 3) x 255^2) for a corner to be used;
  /// sensor noise alone gives about 2, tape marks and gravel hundreds. Default 20.
  double min_corner_response = 20.0;
  /// Side of the tracked patch (px, odd). Default 11.
  int patch_px = 11;
  /// Gauss-Newton iterations of the patch tracker at most. Default 12.
  int klt_iterations = 12;
  /// The patch tracker stops when its update is below this (px). Default 0.01.
  double klt_epsilon_px = 0.01;
  /// A tracked patch whose RMS grey difference (after gain/bias) exceeds this is rejected
  /// (grey levels). Default 18.
  double klt_max_residual = 18.0;

  // ---- keyframe method: fit ----
  /// RANSAC hypotheses (two-point SE(2) on the ground) at most; fewer when the consensus so far
  /// makes a better one unlikely (p = 0.9999, at least 16). Default 64.
  int ransac_iterations = 64;
  /// With noise_weighted_fit false: RANSAC inlier threshold on the ground, in pixels of the
  /// image (the ground error is converted with each point's ground resolution) (px).
  /// Default 1.0.
  double ransac_threshold_px = 1.0;
  /// With noise_weighted_fit false: inlier threshold of the final robust fit (px; inliers
  /// within twice this, Huber weights beyond it). Default 0.4.
  double inlier_threshold_px = 0.4;
  /// Weight and test each feature by its expected tracking error instead of by isotropic pixel
  /// thresholds: the position covariance of a tracked patch is s^2 (sum grad grad^T)^-1 (its
  /// structure tensor, mapped into the current image by the predicted warp), s being the median
  /// RMS grey residual of this frame's tracks (the image noise), plus
  /// tracking_noise_floor_px^2 in every direction (interpolation, model error). Residuals are
  /// then Mahalanobis distances: RANSAC inliers within ransac_threshold_sigma, final-fit
  /// inliers within inlier_threshold_sigma (Huber weights beyond half of it). A patch on an
  /// edge (aperture problem: the foot of a bench, a shadow border) counts only across the
  /// edge. false: ransac_threshold_px and inlier_threshold_px. Default true.
  bool noise_weighted_fit = true;
  /// RANSAC inlier threshold (standard deviations of the expected tracking error): loose,
  /// since the two-point model lacks the attitude (vibration moves far ground points by
  /// pixels); doubled up to twice when no hypothesis finds min_inliers. Default 10.
  double ransac_threshold_sigma = 10.0;
  /// Final-fit inlier threshold (standard deviations; 3 is the 99 % quantile of a 2-d normal
  /// residual). Default 3.
  double inlier_threshold_sigma = 3.0;
  /// Floor of the expected tracking error (px, each direction): bilinear interpolation and the
  /// local affine warp err by a few hundredths of a pixel. Default 0.08.
  double tracking_noise_floor_px = 0.08;
  /// With noise_weighted_fit: the ground is the lowest surface in view, so a RANSAC hypothesis
  /// is scored by its inliers minus the points significantly below its plane (a consensus on
  /// an elevated surface, e.g. a band of a bench face, leaves the true ground below it).
  /// Default true.
  bool prefer_lowest_plane = true;
  /// ... "below" means lower by more than this (m) and by inlier_threshold_sigma standard
  /// deviations. Default 0.02.
  double below_plane_margin_m = 0.02;
  /// Gauss-Newton iterations of the final fit. Default 6.
  int fit_iterations = 6;
  /// Also estimate the camera's roll and pitch relative to the ground each frame (vibration).
  /// Default true.
  bool estimate_attitude = true;
  /// Prior standard deviation of roll/pitch about the mounting (rad), which keeps the
  /// attitude bounded. Default 0.035 (2 deg).
  double attitude_prior_rad = 0.035;
  /// Fewer inliers than this: the frame is lost. Default 12.
  int min_inliers = 12;

  // ---- keyframe method: bird's-eye registration of texture-poor ground ----
  /// Register the ground region directly where a keyframe has too few corners. Default true.
  bool bev_enabled = true;
  /// ... fewer corners than this (cells of the grid with a corner). Default 30.
  int bev_below_features = 30;
  /// Bird's-eye patch: length along x (m), from the nearest visible ground (at most to
  /// max_ground_range_m). Default 1.2.
  double bev_length_m = 1.2;
  /// ... width across (m), centred on the body x axis. Default 0.8.
  double bev_width_m = 0.8;
  /// ... ground size of one bird's-eye pixel (m). Default 0.008.
  double bev_resolution_m = 0.008;
  /// High-pass filter of the bird's-eye view: minus its box mean over this size (m); removes
  /// vignetting, exposure and soft shading. Default 0.12.
  double bev_highpass_m = 0.12;
  /// Gaussian low-pass of the image before it is resampled into the bird's-eye view (sigma,
  /// px of the image; 0: none): against aliasing where the grid is coarser than the image
  /// (near ground) and against sensor noise. Default 1.
  double bev_prefilter_sigma_px = 1.0;
  /// Fraction of the keyframe's bird's-eye samples used in the registration: those with the
  /// strongest gradients (flat samples carry little information on the motion: for gradients
  /// of random texture, the strongest 30 % carry about two thirds of it). Default 0.3 (3.3x
  /// faster than 1; on concrete and sand as accurate, within the spread over scenario seeds).
  double bev_keep_fraction = 0.3;
  /// Gauss-Newton iterations of the SE(2) registration at most. Default 10.
  int bev_iterations = 10;
  /// A new bird's-eye keyframe after this distance (m) ... Default 0.15.
  double bev_keyframe_distance_m = 0.15;
  /// ... or this turn (rad). Default 0.17 (10 deg).
  double bev_keyframe_angle_rad = 0.17;
  /// While the ground is registered bird's-eye, corners are looked for again (to go back to
  /// feature tracking where the texture allows) on every this many keyframes (1: on each).
  /// Default 4: the corner detection costs more than ten frames' registrations.
  int bev_corner_check_keyframes = 4;

  // ---- keyframe method: keyframes and prediction ----
  /// A new keyframe is taken when fewer than this fraction of its features are still inliers
  /// (-). Default 0.6.
  double keyframe_min_fraction = 0.6;
  /// ... or fewer inliers than this. Default 30.
  int keyframe_min_inliers = 30;
  /// Predict the motion at constant velocity from the time stamps. Default true.
  bool predict_motion = true;
  /// Fastest plausible speed (m/s); a step implying more is a tracking loss. Default 2.0.
  double max_speed_mps = 2.0;
  /// Fastest plausible turn rate (rad/s). Default 1.5.
  double max_turn_rate_rps = 1.5;

  // ---- keyframe method: coarse start (no motion known) ----
  /// When no motion is known (the first frame tracked after the first image or after a loss)
  /// the patch tracker needs a start within a few pixels, which a slow robot's zero prediction
  /// gives but a car (10-40 px of road motion between frames) does not. With coarse_start,
  /// such a frame first scans a grid of planar motions: forward distances coarse_forward_min_m
  /// .. coarse_forward_max_m in steps of coarse_forward_step_m times heading changes within
  /// +-coarse_yaw_max_rad in steps of coarse_yaw_step_rad; each candidate is scored by the
  /// keyframe patches tracked from where it predicts them (coarse_iterations Lucas-Kanade
  /// iterations each), summing min(residual, klt_max_residual)^2 over the patches (a lost
  /// patch counts klt_max_residual); the best candidate is the prediction for the normal
  /// tracking and fit. The bird's-eye path is not scanned. Default false (the prediction,
  /// zero at the start, as before: the simulated scenarios start at rest).
  bool coarse_start = false;
  double coarse_forward_min_m = -0.2;  ///< see coarse_start. Default -0.2.
  double coarse_forward_max_m = 2.0;   ///< see coarse_start. Default 2.0.
  double coarse_forward_step_m = 0.05;  ///< see coarse_start. Default 0.05.
  double coarse_yaw_max_rad = 0.03;     ///< see coarse_start. Default 0.03 (1.7 deg).
  double coarse_yaw_step_rad = 0.0025;  ///< see coarse_start. Default 0.0025.
  int coarse_iterations = 4;            ///< see coarse_start. Default 4.

  // ---- image checks (both methods) ----
  /// Mean grey level below which a frame is black (lost). Default 8.
  double min_mean_grey = 8.0;
  /// Mean grey level above which a frame is saturated (lost). Default 247.
  double max_mean_grey = 247.0;
  /// Standard deviation of the grey levels below which the ground has no texture (lost).
  /// Default 2.
  double min_grey_std = 2.0;

  /// The paper's method and parameters.
  static MonoGroundOptions seedPreset();
  /// agrivo's default (= MonoGroundOptions{}).
  static MonoGroundOptions defaultPreset();
  /// True when every value is in range; otherwise *why names the field.
  bool isValid(std::string* why = nullptr) const;
};

/// Per-frame result of the mono ground odometer.
struct MonoGroundResult : OdometryResult {
  /// Camera roll and pitch estimated relative to the mounting (rad; 0 when not estimated).
  double roll = 0.0;
  double pitch = 0.0;
  /// RMS pixel residual of the inliers of the final fit (px; 0 when not measured).
  double rms_px = 0.0;
  /// Features tracked this frame (before the fit).
  int features_tracked = 0;
};

class MonoGroundOdometer {
 public:
  /// Throws InvalidArgument for an invalid camera / options, or a T_BS that does not see the
  /// ground.
  MonoGroundOdometer(const Camera& camera, const SE3d& T_BS,
                     const MonoGroundOptions& options = MonoGroundOptions::defaultPreset());
  ~MonoGroundOdometer();
  MonoGroundOdometer(MonoGroundOdometer&&) noexcept;
  MonoGroundOdometer& operator=(MonoGroundOdometer&&) noexcept;

  /// One grey image (any size matching the camera's aspect; the camera is scaled to it;
  /// throws InvalidArgument otherwise) and its stamp (ns, increasing).
  MonoGroundResult process(const ImageViewU8& image, TimeNs t_ns);
  /// The next frame re-initialises the world frame.
  void reset();
  /// Starts counting distance and angle from now.
  void mark();
  const MotionSinceMark& sinceMark() const;
  const MonoGroundOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agrivo
