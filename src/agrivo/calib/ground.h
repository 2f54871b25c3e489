#pragma once
// The camera's pose over the ground (T_BS): height, pitch, roll and yaw against the
// vehicle's forward axis.
//
//  1. From a board lying flat on the ground at a known place in the vehicle (body) frame,
//     seen in one or more images: each view gives T_BS = T_B_board * T_S_board^-1 (PnP); all
//     views together are refined by Levenberg-Marquardt on the pixel reprojection error of
//     every corner, r = project(T_BS^-1 T_B_board,k p_k) - uv_k, with T_BS <- T_BS exp(delta).
//     The covariance sigma^2 (J^T J)^-1 (sigma^2 = SSE / (2N - 6)) is propagated to height and
//     angles numerically.
//  2. For a downward stereo rig, from the disparity over flat ground: rectify, dense SGBM
//     disparity, triangulate, fit a plane (RANSAC + least squares); the plane gives the height
//     of cam0 and the tilt of the rig; position x, y and the rotation about the vertical are
//     not observable from a plane and are kept from the nominal pose.
//  3. From a recorded straight drive over a known distance (mono), see drive.h.
//
// Angles are those of cameraMountPose (camera/ground_plane.h): pitch_down (90 deg: looking
// straight down), roll about the optical axis's horizontal, yaw of the optical axis from body
// x towards +y. For a camera looking straight down yaw and roll are degenerate (gimbal
// lock); tilt_from_down (angle between the optical axis and -z_B) is reported as well.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/calib/intrinsics.h"
#include "agrivo/camera/stereo_rig.h"
#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::calib {

/// Pose in the body frame of a board lying face up on the ground: board point (0, 0, 0) (its
/// inner corner 0) at (x, y, z_top) (z_top: the height of the printed face, e.g. the board's
/// thickness), board x axis at yaw from body x, board z pointing down (board.h's frame for a
/// board seen from above): R = Rz(yaw) Rx(pi).
SE3d boardOnGround(double x, double y, double yaw, double z_top = 0.0);

/// Height and mounting angles of a camera pose (cameraMountAngles), with tilt_from_down.
struct MountReport {
  double height_m = 0.0;        ///< T_BS z: optical centre above z_B = 0 (m)
  double x_m = 0.0;             ///< T_BS x (m)
  double y_m = 0.0;             ///< T_BS y (m)
  double pitch_down_rad = 0.0;  ///< cameraMountPose pitch (rad)
  double roll_rad = 0.0;        ///< cameraMountPose roll (rad)
  double yaw_rad = 0.0;         ///< cameraMountPose yaw (rad)
  double tilt_from_down_rad = 0.0;  ///< angle between the optical axis and -z_B (rad)
};
MountReport mountReport(const SE3d& T_BS);

/// A view of the board with the board's pose in the body frame at that moment.
struct GroundBoardView {
  CalibrationView view;  ///< detected points (image) and their board coordinates
  SE3d T_B_board;        ///< board pose in the body frame (e.g. boardOnGround(...))
};

/// Options of calibrateGroundFromBoard().
struct GroundBoardOptions {
  int max_iterations = 50;      ///< Levenberg-Marquardt iterations
  double max_rms_px = 1.0;      ///< RMS above this: not trustworthy (px)
  /// A view whose own PnP pose gives a T_BS further than this from the joint solution (m,
  /// translation) suggests a wrongly measured board place: not trustworthy.
  double max_view_disagreement_m = 0.01;
  /// Height standard deviation above this: not trustworthy (m).
  double max_height_std_m = 0.002;
  bool Check(std::string* why) const;
};

/// Result of calibrateGroundFromBoard().
struct GroundBoardResult {
  bool ok = false;
  bool trustworthy = false;
  std::vector<std::string> problems;
  SE3d T_BS;                     ///< the camera pose in the body frame
  MountReport mount;             ///< its height and angles
  double rms_px = 0.0;           ///< reprojection RMS over all views (px)
  std::vector<double> view_rms_px;   ///< per view, with the joint T_BS (px)
  std::vector<SE3d> view_T_BS;       ///< per view, from that view alone (PnP)
  /// Standard deviations of (height m, pitch_down rad, roll rad, yaw rad) from the covariance.
  Eigen::Vector4d std_dev = Eigen::Vector4d::Zero();
  /// Covariance of the 6-vector delta (translation first) of T_BS exp(delta).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

/// Calibrates T_BS from board views (method 1 of the file comment). camera: calibrated
/// intrinsics. Throws InvalidArgument for invalid options or point lists of unequal length.
GroundBoardResult calibrateGroundFromBoard(const Camera& camera, const std::vector<GroundBoardView>& views,
                                           const GroundBoardOptions& options = {});

/// Options of groundFromStereo().
struct StereoGroundOptions {
  int max_disparity_px = 0;    ///< SGBM disparity range (px, rounded up to 16); 0: width / 4
  int block_size = 7;          ///< SGBM block (px, odd)
  int sample_step_px = 4;      ///< use every n-th pixel of the disparity image for the plane
  double ransac_threshold_m = 0.005;  ///< inlier distance from the plane (m)
  int ransac_iterations = 300; ///< RANSAC hypotheses
  double min_inlier_fraction = 0.5;  ///< fewer inliers: not trustworthy (-)
  std::uint64_t seed = 1;      ///< RANSAC sampling seed
  bool Check(std::string* why) const;
};

/// Result of groundFromStereo().
struct StereoGroundResult {
  bool ok = false;
  bool trustworthy = false;
  std::vector<std::string> problems;
  Eigen::Vector3d n_S0 = Eigen::Vector3d::Zero();  ///< unit ground normal in cam0's frame (towards the camera)
  double height_m = 0.0;          ///< distance of cam0's optical centre from the plane (m)
  double tilt_from_down_rad = 0.0;  ///< angle between cam0's optical axis and the plane's downward normal
  int points = 0;                 ///< triangulated points fitted
  double inlier_fraction = 0.0;   ///< RANSAC inliers / points
  double plane_rms_m = 0.0;       ///< RMS distance of the inliers from the plane (m)
  double height_std_m = 0.0;      ///< standard error of the height (m): plane_rms / sqrt(inliers)
  /// T_B_S0 and T_B_S1 with the measured height and tilt: the nominal pose rotated about cam0's
  /// optical centre by the smallest rotation that makes the measured normal the body's z,
  /// then moved vertically to the measured height (x, y and the heading are the nominal's).
  SE3d T_B_S0, T_B_S1;
};

/// Height and tilt of a stereo rig over flat ground (method 2). rig: calibrated cameras with
/// a nominal T_B_S0 (its x, y and heading are kept). Throws InvalidArgument for an invalid rig,
/// options or images of the wrong size.
StereoGroundResult groundFromStereo(const StereoRig& rig, const ImageViewU8& left, const ImageViewU8& right,
                                    const StereoGroundOptions& options = {});

}  // namespace agrivo::calib
