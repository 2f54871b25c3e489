#pragma once
// Camera height and tilt over the ground from ONE image pair whose relative motion is known
// (ground truth, a survey, a wheel odometer you trust), and the planar motion of a pair measured
// with such a mounting. Pure computation on images: no file access.
//
// Model. The ground is the plane z_B = 0 of the vehicle frame (docs/conventions.md); the camera
// is mounted at T_BS = cameraMountPose(x, y, h, pitch_down, yaw, roll) (camera/ground_plane.h):
// its height h over the plane and its tilt (pitch_down about the vehicle's y axis, roll about
// its forward axis); x, y and yaw do not change the plane seen by the camera and are kept. In camera frame 0 the plane is n_c0 . p = -h with n_c0 = R_BS^T z_B, so a
// pixel u0 of image 0 that sees the ground sees the point p_c0 = -h r / (n_c0 . r) (r: its
// undistorted ray), which camera 1 sees at u1 = project(T_c1_c0 p_c0). This is the plane
// homography of the ground (groundHomography), evaluated through the lens model.
//
// Direct photometric alignment (both functions below). Image 1 is sampled at u1 for every
// textured pixel u0 of image 0 whose ground point lies in a road window (forward range
// [min_range_m, max_range_m], |lateral| <= half_width_m, taken with the starting mounting), and
// the parameters minimise sum rho(I1(u1) - (a I0(u0) + b)) by Gauss-Newton (Levenberg damping)
// with Huber weights (threshold 1.345 x 1.4826 x the median absolute residual), gain a and bias
// b re-estimated in closed form each iteration (exposure changes between the frames). Image
// pyramids (cv::pyrDown, `pyramid_levels`) widen the basin: the coarsest level first, each
// level starting from the previous one's result. Points that are not on the road plane (cars,
// kerbs, walls) do not follow the plane's warp and get small weights.
//
//   fitGroundFromPair(): the camera's motion T_c0_c1 is known (6 DoF). The free parameters are
//     the plane (h, pitch_down, roll). All three are observable from one pair with a
//     translation t: the warp depends on t (n_c0 / h)^T, whose three components are the plane's
//     inverse depth along the camera axes; the forward part of t fixes the height (the image
//     motion of the road scales as |t| / h), the pitch and roll fix how that motion varies
//     from near to far and from left to right.
//   measureGroundPair(): the mounting is known; the free parameters are the vehicle's planar
//     motion T_b0_b1 = (x, y, theta) and, optionally, the camera's roll and pitch at frame 1
//     relative to the mounting (body pitching on the suspension), the model of the mono
//     odometer (odometry/mono_ground.h). The coarsest level starts from the best of a scan of
//     forward motions (scan_forward_min_m .. scan_forward_max_m) so that no prediction is
//     needed, even for the ~1 m between two frames of a car.
//
// Height. The photometric fit gives a height of its own; the height returned (height_m) is the
// one that makes measureGroundPair() of the fit pair, with the fitted tilt, give the known
// translation (GroundPairFit::check, measured without the known motion): for a fixed tilt every
// ground point, and so the measured translation, scales exactly with the height, so
// h = h_photometric |t_known| / |t_measured|. This calibrates the measurement that will use the
// mounting (planar motion plus attitude, no vertical motion), the idea of drive.h's height. The
// two heights differ by what the planar model leaves out (the car's vertical motion over the
// road, a road that is not one plane over the window); a difference above 3 % is reported as a
// problem: the known motion and the images do not agree, or the road is far from a plane.
//
// Limits. The tilt of a road "plane" depends on the window: a cambered road (crowned, sloping
// to the kerbs) gives a roll that changes by up to 2 deg between half widths of 3, 4 and 5 m on
// KITTI 06 (docs/calibration.md).
// Measure with the window the fit used.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::calib {

/// Options of fitGroundFromPair() and measureGroundPair(). Defaults suit a car's forward camera
/// (KITTI: 1.65 m up, road 5-20 m ahead); for a camera near the ground scale the window down.
struct GroundPairOptions {
  /// Road window in the vehicle frame of image 0 (with the starting mounting): forward range
  /// (m) ... min_range_m 0 = from the nearest ground the image sees.
  double min_range_m = 0.0;
  double max_range_m = 20.0;  ///< ... to this distance ahead (m)
  double half_width_m = 4.0;  ///< ... and at most this far to either side (m)
  /// Pyramid levels (1 = full resolution only). Default 4 (1/8 resolution at the top); a
  /// level with fewer than 600 samples is skipped.
  int pyramid_levels = 4;
  /// Gauss-Newton iterations per level at most. Default 100.
  int iterations = 100;
  /// Pixels of image 0 with a gradient magnitude below this (grey levels / px, at that level)
  /// carry no geometric information and are not sampled. Default 2.
  double min_gradient = 2.0;
  /// Sample every k-th pixel in each direction at full resolution (coarser levels: every
  /// pixel). Default 2 (a quarter of the pixels: as accurate on KITTI, four times faster).
  int full_resolution_step = 2;
  /// measureGroundPair(): also estimate the camera's roll and pitch at frame 1 relative to the
  /// mounting (the body pitches on its suspension). Default true.
  bool estimate_attitude = true;
  /// measureGroundPair(): prior standard deviation of that roll and pitch (rad). Default 0.02.
  double attitude_prior_rad = 0.02;
  /// measureGroundPair(): forward motions scanned at the coarsest level when no starting
  /// motion is given (m): from ... Default -0.5.
  double scan_forward_min_m = -0.5;
  double scan_forward_max_m = 3.0;  ///< ... to (m). Default 3.0.
  double scan_forward_step_m = 0.05;  ///< ... in steps of (m). Default 0.05.
  /// fitGroundFromPair(): set the height so that measureGroundPair() gives the known
  /// translation (see the file comment). false: keep the photometric fit's height. Default true.
  bool scale_height_to_motion = true;
  bool isValid(std::string* why = nullptr) const;
};

/// Diagnostics of one photometric alignment.
struct PairAlignment {
  bool converged = false;
  int samples = 0;        ///< pixels sampled at full resolution
  int inliers = 0;        ///< of those, with full Huber weight at the end
  double rms_grey = 0.0;  ///< RMS residual of the inliers at full resolution (grey levels)
  double gain = 1.0, bias = 0.0;  ///< photometric I1 ~ gain I0 + bias
  int iterations = 0;     ///< Gauss-Newton iterations over all levels
};

/// Result of measureGroundPair().
struct GroundPairMotion {
  bool ok = false;
  std::string message;  ///< why not ok
  SE2d T_b0_b1;         ///< planar vehicle motion (x forward, y left, theta CCW) of frame 1 in frame 0
  double roll_rad = 0.0, pitch_rad = 0.0;  ///< camera attitude at frame 1 relative to the mounting
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 1e6;  ///< of (x, y, theta)
  PairAlignment alignment;
};

/// Result of fitGroundFromPair().
struct GroundPairFit {
  bool ok = false;
  std::vector<std::string> problems;  ///< empty when trustworthy
  bool trustworthy = false;
  SE3d T_BS;  ///< fitted mounting: cameraMountPose(x, y, h, pitch_down, yaw, roll), x, y, yaw nominal
  double height_m = 0.0;        ///< fitted height over the road (m)
  double pitch_down_rad = 0.0;  ///< fitted pitch (rad, positive: looking down)
  double roll_rad = 0.0;        ///< fitted roll (rad)
  Eigen::Vector3d std_dev = Eigen::Vector3d::Zero();  ///< 1 sigma of (h, pitch_down, roll)
  PairAlignment alignment;      ///< the fit's alignment
  /// Height of the photometric fit alone (m); height_m differs from it when
  /// scale_height_to_motion (by the measured / known translation ratio below).
  double photometric_height_m = 0.0;
  /// The pair measured with the photometric fit's mounting (measureGroundPair, no known motion).
  GroundPairMotion check;
  double measured_translation_m = 0.0;  ///< |t| of that measurement (m)
  double known_translation_m = 0.0;     ///< |t| of the known motion, planar (m)
  double check_heading_error_rad = 0.0;  ///< heading of that measurement - known heading (rad)
  SE2d known_planar;  ///< the known motion as planar vehicle motion with the fitted T_BS
};

/// The vehicle's planar motion between two camera poses: T_b0_b1 = T_BS T_c0_c1 T_BS^-1,
/// projected to (x, y, yaw) (SE2d::fromSE3).
SE2d planarMotionFromCamera(const SE3d& T_BS, const SE3d& T_c0_c1);

/// Fits height, pitch and roll of the camera over the road from images 0 and 1 (same camera,
/// same size) and the camera's known motion T_c0_c1 (pose of camera 1 in camera 0, e.g.
/// inverse(T_w_c0) * T_w_c1 of a KITTI ground truth), starting from T_BS_nominal. The result
/// keeps the nominal x, y and yaw (one pair of ground images cannot show them). See the file
/// comment. Throws InvalidArgument for invalid camera, images or options.
GroundPairFit fitGroundFromPair(const Camera& camera, const SE3d& T_BS_nominal, const ImageViewU8& image0,
                                const ImageViewU8& image1, const SE3d& T_c0_c1,
                                const GroundPairOptions& options = {});

/// Measures the planar vehicle motion from image 0 to image 1 with a known mounting. Without a
/// starting motion (start == nullptr) the forward motion is scanned first (see the options).
GroundPairMotion measureGroundPair(const Camera& camera, const SE3d& T_BS, const ImageViewU8& image0,
                                   const ImageViewU8& image1, const GroundPairOptions& options = {},
                                   const SE2d* start = nullptr);

}  // namespace agrivo::calib
