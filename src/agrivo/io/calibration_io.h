#pragma once
// Camera calibration files: reading the common formats into agrivo::Camera plus the camera's
// pose on the vehicle, and writing them back.
//
// Formats read (readCameraCalibration() tells them apart by content):
//   - EuRoC / ASL / Kalibr-style sensor.yaml: intrinsics [fu, fv, cu, cv], distortion_model,
//     distortion_coefficients, resolution [w, h], T_BS {rows, cols, data}, rate_hz.
//   - OpenCV FileStorage YAML ("%YAML:1.0", camera_matrix / distortion_coefficients as
//     !!opencv-matrix, image_width, image_height), as written by OpenCV's calibration samples.
//   - OpenCV FileStorage XML with the same keys (read with cv::FileStorage).
//   - ROS camera_info YAML (camera_calibration_parsers): image_width, image_height,
//     camera_name, camera_matrix {rows, cols, data}, distortion_model, distortion_coefficients.
//
// Every failure throws agrivo::IoError naming the file, the line where it is known, and the
// offending key.

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {

/// The file format of a calibration.
enum class CalibrationFormat {
  kUnknown,        ///< not read from a file (or not recognised)
  kSensorYaml,     ///< EuRoC / ASL / Kalibr-style sensor.yaml
  kOpenCvYaml,     ///< OpenCV FileStorage YAML
  kOpenCvXml,      ///< OpenCV FileStorage XML
  kRosCameraInfo,  ///< ROS camera_info YAML
  kKittiCalib,     ///< KITTI odometry calib.txt (projection matrices P0..P3)
};

/// "sensor.yaml", "opencv-yaml", "opencv-xml", "ros-camera-info", "kitti-calib", "unknown".
std::string toString(CalibrationFormat format);

/// One calibrated camera and where it sits on the vehicle.
struct CameraCalibration {
  std::string name;  ///< camera name (sensor.yaml comment, ROS camera_name, ...); may be empty
  Camera camera;     ///< intrinsics, distortion and image size
  /// Camera pose in the body frame: p_B = T_BS * p_S (S = camera, OpenCV axes). Identity when
  /// the file has none (see has_T_BS).
  SE3d T_BS;
  bool has_T_BS = false;  ///< true when the file gave T_BS (or the height / pitch were given)
  /// True when the body frame is agrivo's ground frame (REP-103, origin on the ground under
  /// the turning centre), so T_BS's z is the camera height. EuRoC's body frame is the IMU.
  bool ground_referenced = false;
  double rate_hz = 0.0;  ///< nominal frame rate (Hz); 0 when the file does not say
  /// ROS / KITTI rectified projection matrix P (3x4), when the file has one.
  std::optional<Eigen::Matrix<double, 3, 4>> projection;
  std::filesystem::path source;                            ///< file it was read from
  CalibrationFormat format = CalibrationFormat::kUnknown;  ///< format of that file
  /// Things read but not representable, e.g. rational_polynomial k4..k6 that were dropped.
  std::vector<std::string> warnings;
};

/// Reads a calibration file of any supported format (decided by the content, and by the
/// extension for XML). Validates it: camera.isValid(), resolution present, T_BS a proper
/// rigid transform. Throws IoError naming the file, line and key on any problem.
CameraCalibration readCameraCalibration(const std::filesystem::path& path);

/// Reads an EuRoC / ASL / Kalibr-style sensor.yaml.
CameraCalibration readSensorYaml(const std::filesystem::path& path);
/// Reads an OpenCV FileStorage YAML calibration (camera_matrix, distortion_coefficients,
/// image_width, image_height; optional T_BS as a 4x4 !!opencv-matrix, rate_hz, camera_name).
CameraCalibration readOpenCvYaml(const std::filesystem::path& path);
/// Reads an OpenCV FileStorage XML calibration (same keys as readOpenCvYaml).
CameraCalibration readOpenCvXml(const std::filesystem::path& path);
/// Reads a ROS camera_info YAML.
CameraCalibration readRosCameraInfo(const std::filesystem::path& path);

/// Writes an EuRoC-layout sensor.yaml. With opencv_directive (the default) the first line is
/// "%YAML:1.0" as in the EuRoC files: cv::FileStorage needs it (OpenCV-based VIO readers),
/// yaml-cpp and our reader accept it, PyYAML rejects it. Without it the file is plain YAML for
/// PyYAML-based tools (Kalibr). kNone distortion is written as radtan [0, 0, 0, 0] (Kalibr
/// knows no "none"). Adds "body_frame: ground" when calib.ground_referenced. Throws IoError
/// when the file cannot be written and InvalidArgument when calib.camera is not valid.
void writeSensorYaml(const std::filesystem::path& path, const CameraCalibration& calib,
                     bool opencv_directive = true);
/// Writes an OpenCV FileStorage YAML ("%YAML:1.0" header, !!opencv-matrix) readable by
/// cv::FileStorage and by readOpenCvYaml; T_BS is written as a 4x4 matrix when has_T_BS.
void writeOpenCvYaml(const std::filesystem::path& path, const CameraCalibration& calib);

/// Where a camera sits over the ground when a format (KITTI) does not say: the small YAML
/// file kitti_extrinsics.yaml with keys height_m (required), pitch_deg, roll_deg, yaw_deg.
struct CameraMounting {
  double height_m = 0.0;   ///< optical centre above the ground (m), > 0
  double pitch_deg = 0.0;  ///< tilt of the optical axis below the horizon (deg), 90 = down
  double roll_deg = 0.0;   ///< roll about the optical axis, REP-103 sense (deg)
  double yaw_deg = 0.0;    ///< heading of the optical axis from body x, towards +y (deg)
  double x_m = 0.0;        ///< optical centre ahead of the turning centre (m)
  double y_m = 0.0;        ///< optical centre left of the turning centre (m)
};

/// Reads a CameraMounting YAML (kitti_extrinsics.yaml). Throws IoError on a missing file,
/// malformed YAML, a missing height_m, or a non-finite or non-positive height.
CameraMounting readCameraMounting(const std::filesystem::path& path);

/// Camera pose in the ground body frame for a mounting: cameraMountPose(x_m, y_m, height_m,
/// pitch, yaw, roll) of agrivo/camera/ground_plane.h (positive pitch tilts the optical axis
/// down; 90 deg looks straight down).
SE3d cameraPoseFromMounting(const CameraMounting& mounting);

}  // namespace agrivo
