#pragma once
// The downward stereo odometer of seed 001 (Ericson & Astrand, "Visual Odometry System for
// Agricultural Field Robots", section II) and agrivo's default that improves on it.
//
// Frames (docs/conventions.md): B body (REP-103, origin on the ground under the turning
// centre), S0 / S1 the left / right camera (OpenCV), R0 the (rectified) left camera the
// matching works in. W the world = the body at the first frame.
//
// Seed preset (the paper): one 51x51 window at the image centre; NCC between consecutive left
// images gives the shift d = (d_x, d_y) (px), NCC between left and right of the same instant
// the disparity d_zx (and d_zy, monitored); the travelled distance of the camera is
//   x(k) = -d(k) * b / d_zx(k)        (eq. 4, the scene moves opposite to the camera)
// in the camera's image axes, mapped to the body by R_BS; heading given from outside (0).
//
// Default preset: a grid of windows over the image, each with its own stereo height, matched
// against a keyframe while it overlaps (not chained), searched around the position predicted
// from the last motion; each window gives a 3D point p_B in the keyframe and in the current
// body frame, and a robust rigid fit T_K_V (keyframe <- current) over them gives the step,
// the heading change and the roll / pitch / height change; the camera tilt comes from T_BS.
// That fit is then refined by aligning the keyframe's high-gradient pixels, each with its own
// stereo depth, photometrically with the current image (stereo_direct.h); with a motion
// prediction the alignment starts from it and the windows are matched only when it fails.
//
// Mono-downward mode (an optical mouse): one camera, the ground the plane z_B = 0 seen
// through T_BS (fixed, calibrated height), an SE(2) fit over the windows.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/camera/stereo_rig.h"
#include "agrivo/core/image_view.h"
#include "agrivo/core/time.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/odometry/odometry_types.h"

namespace agrivo {

/// Every parameter of the downward odometer. Defaults (= defaultPreset()) are agrivo's;
/// seedPreset() sets the paper's method. Units as the names say (px, m, deg).
struct StereoDownOptions {
  // ---- windows ----
  /// Side of the square NCC window (px, odd, >= 7). Seed: 51 (~40 x 40 mm at 0.45 m).
  int window_size = 31;
  /// Windows across the image (columns of the grid). Seed: 1 (one window at the centre).
  int windows_x = 5;
  /// Windows along the image (rows of the grid). Seed: 1.
  int windows_y = 4;
  /// Fraction of the image width / height the grid of window centres spans (0..1]; the
  /// centres are spread evenly over it, centred on the image. Seed: unused (one window).
  double grid_extent = 0.75;
  /// Windows whose grey-value standard deviation is below this are not used (no texture).
  double min_texture_std = 2.0;

  // ---- motion search ----
  /// Predict each window's position from the last motion (constant velocity, scaled by the
  /// time since the last frame). Seed: false (search centred on zero shift).
  bool predict_motion = true;
  /// Half-width of the temporal search around the prediction (px). Seed: 32 (the d_max of
  /// eq. 5), around zero shift.
  int search_radius_px = 4;
  /// Half-width of the temporal search when no motion is known yet (first step, after a
  /// loss) (px).
  int initial_search_radius_px = 32;
  /// Coarse search when no motion is known (first step, after a loss): > 1 first matches
  /// every keyframe window over the whole current image downsampled by this factor (area
  /// average), and the shift most windows agree on (within 1.5 coarse px) becomes the
  /// prediction that the initial_search_radius_px search refines at full resolution. This
  /// recovers motions of most of the image per frame (little overlap, e.g. 1 Hz frames);
  /// 1 (default, seed) = off: the initial search covers initial_search_radius_px only.
  int coarse_search_scale = 1;
  /// Side of the windows of the coarse search, in pixels of the downsampled image (odd,
  /// >= 7; covers coarse_search_scale times as many full-resolution pixels).
  int coarse_window_size = 15;
  /// Coarse-to-fine initial search (no prediction: first step, after a loss; needs
  /// predict_motion): each window is first matched over its search area at half resolution
  /// (2x2 averages of the keyframe and current images; the gate sees the same peaks, blurred),
  /// then at full resolution within +-initial_fine_radius_px of that peak; a peak on that
  /// border, or a window without texture at half resolution, is searched at full resolution
  /// as without this. About 12x fewer NCC operations for the default +-32 px. Seed: false.
  bool initial_coarse_to_fine = true;
  /// Half-width of the full-resolution search around the half-resolution peak (px, >= 2).
  int initial_fine_radius_px = 3;
  /// Enlarge the search by this factor per missing frame detected from the time stamps
  /// (radius x (1 + factor x missing)); the seed doubles it for one missing frame.
  double missing_frame_search_growth = 1.0;
  /// A frame is counted missing when its interval exceeds this multiple of the nominal
  /// interval (the median of the last intervals).
  double missing_frame_ratio = 1.5;
  /// Match against a keyframe while enough windows overlap (true) or chain every consecutive
  /// pair (false, seed).
  bool keyframes = true;
  /// A new keyframe is taken when fewer than this fraction of its windows are expected to
  /// stay in the image at the next frame (or were matched now).
  double keyframe_min_fraction = 0.5;
  /// A new keyframe is also taken when the mean NCC peak of the matched windows falls below
  /// this (the view has changed too much: relief parallax, rotation, light). Seed: 0.
  double keyframe_min_peak = 0.85;

  // ---- stereo ----
  /// Smallest camera-to-ground distance searched when no height is known (m): the disparity
  /// search spans f b / max_height_m .. f b / min_height_m. Also the z_min of eq. 5 when no
  /// window was measured.
  double min_height_m = 0.2;
  /// Largest camera-to-ground distance searched when no height is known (m).
  double max_height_m = 1.5;
  /// Half-width of the disparity search around the disparity predicted from the window's
  /// last height (px). Seed: unused (full range every frame).
  int disparity_search_radius_px = 4;
  /// Half-width of a new keyframe's disparity search around the disparity of the last
  /// frame's median height (px), when that frame was well tracked; the whole range when it
  /// was not, or when nothing is found there.
  int keyframe_disparity_radius_px = 24;
  /// Rows searched above and below the epipolar line (px): d_zy, which a calibrated,
  /// synchronised rig keeps near zero. >= 1 (the paraboloid needs three rows). Seed: 3.
  int disparity_rows_px = 1;
  /// Reject a stereo match whose refinement did not converge unless its paraboloid is a
  /// proper peak (top inside the 3x3 cells, curvature along the row > 1e-3). Off by default:
  /// on the simulated plant scenes it removed too many windows (more losses); on
  /// Middlebury it removes a ridge window off by 1.2 % in depth.
  bool strict_stereo_peaks = false;
  /// Stereo matches with |d_zy| above this are rejected (px). Seed: none (monitored only).
  double max_disparity_y_px = 1.5;
  /// Left-right check: the right window matched back into the left image must give the same
  /// disparity within this (px); 0 disables it (default and seed: it rejected too many
  /// windows on plants in the lathe sequences).
  double stereo_lr_check_px = 0.0;

  // ---- peaks ----
  /// Validation gate: local maxima within this NCC of the highest are candidates.
  double gate_range = 0.1;
  /// Validation gate: score = NCC - weight x distance to the expected match (1/px).
  double gate_distance_weight = 0.01;
  /// Matches whose NCC peak is below this are rejected. Seed: -1 (the gate always picks one).
  double min_peak = 0.6;
  /// Lucas-Kanade iterations refining the paraboloid's sub-pixel peak (0: paraboloid only,
  /// seed).
  int refine_iterations = 6;

  // ---- motion fit ----
  /// Estimate the heading change from the windows (true) or take it from
  /// setExternalHeading() (false, seed: "heading known").
  bool estimate_heading = true;
  /// Stereo fit: windows whose residual after the rigid fit, normalised by the point pair's
  /// covariance (0.1 px matching noise), exceeds max(this, 3 x the median) are outliers.
  double outlier_threshold_sigma = 5.0;
  /// Planar fits (mono mode, seed): windows whose horizontal residual exceeds
  /// min(this, max(4 x 1.48 MAD, this / 4)) are outliers (m). Stereo fit: the first inliers
  /// are the windows whose horizontal translation lies within this of the median one.
  double outlier_threshold_m = 0.002;
  /// Mono mode: the yaw from the windows' directions alone (each window at its own unknown
  /// height: plants and relief do not bias it), the translation's length from the fixed
  /// height on the median window. false: a planar fit of the windows' ground points at the
  /// fixed height (relief turns into yaw).
  bool mono_depth_free_yaw = true;
  /// At least this many windows must enter the fit (>= 1; >= 2 with heading estimate; 4 lets
  /// the outlier test see one bad window among them). Seed: 1.
  int min_windows = 4;

  // ---- direct refinement (stereo, default preset) ----
  /// Refine each step's window fit by aligning the keyframe's high-gradient pixels, each with
  /// its own stereo depth, photometrically with the current left image (full SE(3) and an
  /// affine brightness change; odometry/stereo_direct.h). Windows that straddle a leaf and
  /// the soil have two depths; single pixels rarely do, and those that are wrong lose their
  /// weight. Seed: false. Stereo only (mono mode: ignored).
  bool direct_refinement = true;
  /// With a motion prediction, align directly from it and match the windows only when that
  /// fails (no prediction, too few points, no convergence): the windows' NCC searches are
  /// most of the time otherwise (a keyframe taken on the fast path matches its own windows
  /// only when the fallback needs them). False: every frame matches the windows, and the
  /// direct alignment starts from their fit.
  bool direct_fast_path = true;
  /// Fast path: a new keyframe when a frame's residual rms exceeds this multiple of the
  /// first frame's against the same keyframe (the view has changed: parallax of plants,
  /// occlusions; the windows' keyframe_min_peak rule is not evaluated on the fast path).
  double direct_keyframe_rms_ratio = 1.5;
  /// A keyframe taken while tracking searches each new point's disparity near those of the
  /// previous keyframe's points around it, seen from the new camera (plus a margin; the whole
  /// range where there are none or the peak lies on the range's edge): about 5x fewer ZNCC
  /// candidates. False: every point searches the windows' whole disparity range.
  bool direct_disparity_prior = true;
  /// Side of the cells that each give the direct refinement at most one point (px).
  int direct_cell_px = 8;
  /// Side of the ZNCC window that gives each point its disparity (px, odd, 5..31).
  int direct_stereo_window = 9;
  /// Sobel gradient a point needs (grey levels per px).
  double direct_min_gradient = 4.0;
  /// The alignment works on the images minus their Gaussian blur of this sigma (px), which
  /// removes slow brightness ramps (vignetting, shading) that a global gain cannot model;
  /// 0 switches that off (e.g. for flat-field corrected images).
  double direct_highpass_sigma = 6.0;

  // ---- rig ----
  /// The cameras' optical axes must point within this angle of straight down (deg).
  double max_tilt_deg = 35.0;
  /// Speed warning when the speed exceeds this fraction of v_max (eq. 5).
  double speed_warning_fraction = 0.8;

  /// The paper's method and parameters.
  static StereoDownOptions seedPreset();
  /// agrivo's default (= StereoDownOptions{}).
  static StereoDownOptions defaultPreset();
  /// True when every value is in range; otherwise *why names the field.
  bool isValid(std::string* why = nullptr) const;
};

/// One window's measurement in a frame (pixels of the working, rectified left image).
struct StereoDownWindow {
  Eigen::Vector2d uv_ref = Eigen::Vector2d::Zero();  ///< centre in the reference image (px)
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();      ///< centre matched in this image (px)
  double disparity_px = 0.0;    ///< d_zx at this frame (px; 0 in mono mode)
  double disparity_y_px = 0.0;  ///< d_zy at this frame (px)
  double depth_m = 0.0;         ///< distance along the optical axis (m)
  double peak = 0.0;            ///< NCC of the temporal match
  double peak_ratio = 0.0;      ///< second-best / best local maximum of the temporal match
  bool used = false;            ///< entered the final fit
};

/// Result of one frame.
struct StereoDownResult : OdometryResult {
  /// Height of the left camera above the ground (m): median over the windows of the vertical
  /// distance (body z) between the camera centre and the window's ground point. Mono: from T_BS.
  double height_m = 0.0;
  double disparity_x_px = 0.0;  ///< mean d_zx of the used windows (px)
  double disparity_y_px = 0.0;  ///< mean d_zy of the used windows (px): ~0 for a good rig
  Eigen::Vector2d shift_px = Eigen::Vector2d::Zero();  ///< mean temporal shift vs the reference (px)
  double peak_height = 0.0;  ///< mean NCC peak of the used windows' temporal matches
  double peak_ratio = 0.0;   ///< mean second / first peak of those (0 = unambiguous)
  int windows_used = 0;      ///< windows in the fit (= features_used)
  int windows_total = 0;     ///< windows of the reference
  double search_radius_px = 0.0;  ///< temporal search half-width used this frame (px)
  /// Eq. 5: v_max = fps * z_min * d_max / f, with fps from this frame's interval, z_min the
  /// lowest window depth (or the option's min_height_m), d_max the search radius (seed) or
  /// the largest frame-to-frame motion the keyframe overlap allows (default) (m/s).
  double v_max_mps = 0.0;
  double speed_mps = 0.0;          ///< speed of this step (m/s)
  bool near_speed_limit = false;   ///< speed > speed_warning_fraction * v_max
  bool used_external_heading = false;  ///< heading change from setExternalHeading()
  /// Direct refinement (options.direct_refinement): whether it refined this step, the
  /// keyframe's points in view and those that kept a weight (inliers).
  bool direct_used = false;
  int direct_points = 0;
  int direct_inliers = 0;
  std::vector<StereoDownWindow> windows;  ///< per-window measurements of this frame
};

class StereoDownOdometer {
 public:
  /// Stereo: rig.cam0 = left, rig.cam1 = right, with T_B_S0 / T_B_S1. Throws InvalidArgument
  /// for an invalid rig/options or cameras that do not look at the ground. A rig that is not
  /// ideal (rotated cameras, distortion, different intrinsics) is rectified (cv remap).
  StereoDownOdometer(const StereoRig& rig,
                     const StereoDownOptions& options = StereoDownOptions::defaultPreset());
  /// Mono-downward mode (optical mouse): one camera, fixed calibrated height from T_BS.
  StereoDownOdometer(const Camera& camera, const SE3d& T_BS,
                     const StereoDownOptions& options = StereoDownOptions::defaultPreset());
  ~StereoDownOdometer();
  StereoDownOdometer(StereoDownOdometer&&) noexcept;
  StereoDownOdometer& operator=(StereoDownOdometer&&) noexcept;

  bool stereo() const;
  /// Stereo frame. Throws InvalidArgument for images of the wrong size or a stamp that does
  /// not increase; in mono mode (CheckError).
  StereoDownResult process(const ImageViewU8& left, const ImageViewU8& right, TimeNs t_ns);
  /// Mono-mode frame.
  StereoDownResult process(const ImageViewU8& image, TimeNs t_ns);
  /// Forgets everything: the next frame starts at the world origin.
  void reset();
  /// Starts counting distance and angle from the current pose.
  void mark();
  const MotionSinceMark& sinceMark() const;
  const StereoDownOptions& options() const;
  /// Heading from outside (rad, world frame), used when options.estimate_heading is false
  /// (seed preset: "heading known"); 0 unless given.
  void setExternalHeading(double theta_rad);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agrivo
