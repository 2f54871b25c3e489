#pragma once
// Camera models as small value types. Pixel convention (docs/conventions.md): pixel (u, v)
// = (column, row); the centre of the top-left pixel is (0, 0), as in OpenCV and EuRoC.
// Camera frame: OpenCV (x right, y down, z along the optical axis).
//
// Projection of p_c = (X, Y, Z) in the camera frame (no skew):
//   kNone:        x = X / Z, y = Y / Z                                   (Z > 0)
//   kRadTan:      x, y as above, r^2 = x^2 + y^2,
//                 radial = 1 + k1 r^2 + k2 r^4 + k3 r^6 (k3 = 0 with 4 coefficients),
//                 x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2),
//                 y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y          (= cv::projectPoints)
//   kEquidistant: r = sqrt(X^2 + Y^2), theta = atan2(r, Z) (angle to the optical axis),
//                 theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//                 x_d = theta_d X / r, y_d = theta_d Y / r   (= cv::fisheye for Z > 0;
//                 atan2 also allows fields of view beyond 180 degrees, as Kalibr does)
//   then u = fx x_d + cx, v = fy y_d + cy.
// A point is projectable only where the radial map (r -> r radial(r), or theta -> theta_d)
// is strictly increasing from the centre out to the point, so that every pixel has one ray.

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
  int width = 0;              ///< image width (px)
  int height = 0;             ///< image height (px)
  double fx = 0.0, fy = 0.0;  ///< focal lengths (px)
  double cx = 0.0, cy = 0.0;  ///< principal point (px, pixel-centre convention above)
  DistortionModel model = DistortionModel::kNone;
  /// kRadTan: k1, k2, p1, p2 and optionally k3 (4 or 5 values); kEquidistant: k1..k4;
  /// kNone: empty.
  std::vector<double> distortion;

  /// An ideal pinhole camera (model kNone) with the given intrinsics and size.
  static Camera pinhole(int width, int height, double fx, double fy, double cx, double cy);
  /// An ideal pinhole camera from a matrix K (skew K(0,1) must be zero).
  static Camera pinhole(int width, int height, const Eigen::Matrix3d& K);

  /// True when the parameters describe a usable camera; otherwise *why says what is wrong
  /// (non-finite or non-positive focal length, wrong number of coefficients, ...). Values no
  /// lens has are refused too, as the typos they are: focal lengths above kMaxFocalPerSide x
  /// the image's larger side, a principal point more than kMaxPrincipalOffset image sizes
  /// from the image's centre.
  bool isValid(std::string* why = nullptr) const;
  static constexpr double kMaxFocalPerSide = 1e4;   ///< a field of view of 0.0057 deg (-)
  static constexpr double kMaxPrincipalOffset = 10;  ///< image sizes (-)

  /// Pinhole matrix K = [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;

  /// Projects a point in the camera frame to a distorted pixel. Returns false when the point
  /// is behind the camera (z <= 0 for the pinhole model; beyond the model's valid angle for
  /// the fisheye) or the distortion is not invertible there. J (optional) = d(uv)/d(p_c).
  /// uv and J are left unchanged when false is returned. The coefficient count must match
  /// the model (AGRIVO_CHECK); the other isValid() conditions are the caller's business.
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const;

  /// Unprojects a distorted pixel to a unit-norm ray in the camera frame. Returns false
  /// where the undistortion does not converge (Newton iteration on the distortion, at most
  /// 50 steps, residual below 1e-10 in normalised coordinates, i.e. ~1e-7 px), or where the
  /// solution lies outside the region in which project() is valid. Pixels outside the image
  /// are allowed. ray is left unchanged when false is returned.
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const;

  /// Camera scaled to another image size (intrinsics scaled, distortion unchanged). With the
  /// pixel-centre convention: fx' = fx sx, cx' = (cx + 0.5) sx - 0.5, sx = new_width / width
  /// (likewise for y). Throws InvalidArgument when a size is not positive.
  Camera scaled(int new_width, int new_height) const;

  /// True when the pixel lies inside the image: -0.5 <= u < width - 0.5, same for v.
  bool inImage(const Eigen::Vector2d& uv) const;
};

}  // namespace agrivo
