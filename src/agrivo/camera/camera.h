#pragma once
// Camera models as small value types. Pixel convention (docs/conventions.md): pixel (u, v)
// = (column, row); the centre of the top-left pixel is (0, 0), as in OpenCV and EuRoC.
// Camera frame: OpenCV (x right, y down, z along the optical axis).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace agrivo {

enum class DistortionModel {
  kNone,         ///< ideal pinhole
  kRadTan,       ///< Brown-Conrady / Bouguet: k1, k2, p1, p2 [, k3] (OpenCV's order)
  kEquidistant,  ///< Kannala-Brandt fisheye as in OpenCV cv::fisheye and Kalibr: k1..k4
};

/// "none" / "radtan" / "equidistant" (the names of EuRoC/Kalibr sensor.yaml).
std::string toString(DistortionModel model);
/// Accepts "none", "pinhole", "radtan", "radial-tangential", "plumb_bob", "rational_polynomial"
/// (first five coefficients), "equidistant", "fisheye", "kannala_brandt" (case-insensitive).
std::optional<DistortionModel> distortionModelFromString(const std::string& name);

/// A calibrated camera: intrinsics, distortion and image size.
struct Camera {
  int width = 0;   ///< image width (px)
  int height = 0;  ///< image height (px)
  double fx = 0.0, fy = 0.0;  ///< focal lengths (px)
  double cx = 0.0, cy = 0.0;  ///< principal point (px, pixel-centre convention above)
  DistortionModel model = DistortionModel::kNone;
  /// kRadTan: k1, k2, p1, p2 and optionally k3 (4 or 5 values); kEquidistant: k1..k4;
  /// kNone: empty.
  std::vector<double> distortion;

  /// True when the parameters describe a usable camera; otherwise *why says what is wrong
  /// (non-finite or non-positive focal length, wrong number of coefficients, ...).
  bool isValid(std::string* why = nullptr) const;

  /// Pinhole matrix K.
  Eigen::Matrix3d K() const;

  /// Projects a point in the camera frame to a distorted pixel. Returns false when the point
  /// is behind the camera (z <= 0 for the pinhole model; beyond the model's valid angle for
  /// the fisheye) or the distortion is not invertible there. J (optional) = d(uv)/d(p_c).
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const;

  /// Unprojects a distorted pixel to a unit-norm ray in the camera frame. Returns false
  /// where the undistortion does not converge.
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const;

  /// Camera scaled to another image size (intrinsics scaled, distortion unchanged).
  Camera scaled(int new_width, int new_height) const;
};

}  // namespace agrivo
