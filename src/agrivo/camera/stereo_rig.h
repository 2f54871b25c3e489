#pragma once
// A calibrated stereo pair on the vehicle and its rectification.
//
// Frames: B body (REP-103), S0 the left camera (cam0), S1 the right camera (cam1), both OpenCV
// camera frames (x right, y down, z forward). T_B_S0, T_B_S1: camera poses in the body frame.
// T_S0_S1 = T_B_S0^-1 * T_B_S1 is the pose of the right camera in the left camera frame: for a
// usual rig t_S0_S1 ~ (+baseline, 0, 0). OpenCV's stereoRectify takes R, T with
// p_S1 = R p_S0 + T, i.e. T_S1_S0 = T_S0_S1^-1.
// Rectified frames R0, R1: p_R0 = R_R0_S0 p_S0, p_R1 = R_R1_S1 p_S1 (OpenCV's R1, R2); R0 and
// R1 have the same orientation and differ by the baseline along x (or y for a vertical rig).

#include <Eigen/Core>
#include <string>

#include "agrivo/camera/camera.h"
#include "agrivo/camera/undistort.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {

struct StereoRig {
  Camera cam0;  ///< left camera (cam0)
  Camera cam1;  ///< right camera (cam1)
  SE3d T_B_S0;  ///< pose of cam0 in the body frame
  SE3d T_B_S1;  ///< pose of cam1 in the body frame

  /// True when both cameras are valid and the baseline exceeds 1e-9 m; otherwise *why says why.
  bool isValid(std::string* why = nullptr) const;

  /// Pose of the right camera in the left camera frame: T_S0_S1 = T_B_S0^-1 T_B_S1.
  SE3d T_S0_S1() const;
  /// Distance between the optical centres, |t_S0_S1| (m).
  double baseline() const;
  /// Rotation angle between the two camera frames (rad, in [0, pi]).
  double relativeRotationAngle() const;
  /// Angle between the baseline direction t_S0_S1 and the x axis of cam0 (rad, in [0, pi]).
  double baselineAngleFromX() const;
  /// How far from rectified the geometry is: max(relativeRotationAngle, baselineAngleFromX)
  /// (rad). Zero for an ideal horizontal rig.
  double rectificationError() const;
  /// True when rectificationError() < max_angle (rad). Default 1e-4 rad: 0.07 px at
  /// f = 700 px. Only the geometry is judged: equal intrinsics and no distortion are also
  /// needed before the raw images can be matched along rows.
  bool isRectified(double max_angle = 1e-4) const;
};

/// Options of rectifyStereo (cv::stereoRectify / cv::fisheye::stereoRectify).
struct StereoRectifyOptions {
  /// cv::stereoRectify free scaling: 0 keeps only valid pixels, 1 keeps every source pixel,
  /// -1 OpenCV's default. Ignored for fisheye rigs (see fisheye_balance).
  double alpha = 0.0;
  /// CALIB_ZERO_DISPARITY: both rectified images share the principal point, so points at
  /// infinity have zero disparity.
  bool zero_disparity = true;
  int new_width = 0;   ///< rectified image width (px); 0: cam0's width
  int new_height = 0;  ///< rectified image height (px); 0: cam0's height
  /// cv::fisheye::stereoRectify balance in [0, 1] (0: no invalid pixels, 1: whole field).
  double fisheye_balance = 0.0;
  /// cv::fisheye::stereoRectify fov_scale (> 0): divisor of the new focal length.
  double fisheye_fov_scale = 1.0;
  /// Compute the remap tables (maps0, maps1); they cost ~width*height projections each.
  bool compute_maps = true;
};

/// Result of rectifyStereo. Pixels of a rectified image are those of an ideal pinhole camera.
struct StereoRectification {
  Eigen::Matrix3d R_R0_S0 = Eigen::Matrix3d::Identity();  ///< p_R0 = R_R0_S0 p_S0 (OpenCV R1)
  Eigen::Matrix3d R_R1_S1 = Eigen::Matrix3d::Identity();  ///< p_R1 = R_R1_S1 p_S1 (OpenCV R2)
  /// OpenCV P1: [u0 v0 1]^T ~ P0 [p_R0; 1], P0 = [K_rect | 0].
  Eigen::Matrix<double, 3, 4> P0 = Eigen::Matrix<double, 3, 4>::Zero();
  /// OpenCV P2: [u1 v1 1]^T ~ P1 [p_R0; 1] (points in the rectified LEFT frame),
  /// P1 = [K_rect1 | K_rect1 t_R1_R0], t_R1_R0 = (-baseline, 0, 0) for a horizontal rig.
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero();
  /// OpenCV Q: [X Y Z W]^T = Q [u v disparity 1]^T, p_R0 = (X, Y, Z) / W.
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  double focal = 0.0;     ///< rectified focal length (px), P0(0,0)
  double baseline = 0.0;  ///< rectified baseline (m): |P1(0:2, 3)| / focal
  bool vertical = false;  ///< true when OpenCV rectified along columns (|ty| > |tx|)
  Camera rect0;           ///< ideal pinhole camera of the rectified left image (K from P0)
  Camera rect1;           ///< ideal pinhole camera of the rectified right image (K from P1)
  UndistortMaps maps0;    ///< remap tables: rectified left pixel -> raw cam0 pixel
  UndistortMaps maps1;    ///< remap tables: rectified right pixel -> raw cam1 pixel
};

/// Rectifies the rig with cv::stereoRectify (pinhole / radtan cameras) or
/// cv::fisheye::stereoRectify (both equidistant); the maps come from agrivo's own camera
/// models (computeUndistortMaps). Throws InvalidArgument when the rig is not valid, the
/// options are out of range, or one camera is fisheye and the other is not.
StereoRectification rectifyStereo(const StereoRig& rig, const StereoRectifyOptions& options = {});

}  // namespace agrivo
