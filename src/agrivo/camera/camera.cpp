#include "agrivo/camera/camera.h"

#include <Eigen/LU>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <sstream>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"

namespace agrivo {
namespace {

constexpr int kMaxIterations = 50;
// Convergence of the undistortion, in normalised image coordinates (1e-10 ~ 1e-7 px).
constexpr double kUndistortTolerance = 1e-10;
// Samples of the derivative of the radial map between the centre and the point.
constexpr int kMonotonicSamples = 16;

std::size_t expectedMinCoefficients(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return 0;
    case DistortionModel::kRadTan:
      return 4;
    case DistortionModel::kEquidistant:
      return 4;
  }
  return 0;
}

void checkCoefficientCount(const Camera& cam) {
  const std::size_t n = cam.distortion.size();
  const bool ok = cam.model == DistortionModel::kRadTan ? (n == 4 || n == 5)
                                                        : n == expectedMinCoefficients(cam.model);
  AGRIVO_CHECK(ok, "camera model " << toString(cam.model) << " used with " << n
                                   << " distortion coefficients");
}

// Derivative of the radial map with respect to the radius (radtan: r -> r radial(r^2);
// equidistant: theta -> theta_d), as a polynomial in s = r^2 (or theta^2):
//   g(s) = 1 + 3 c0 s + 5 c1 s^2 + 7 c2 s^3 + 9 c3 s^4.
double radialDerivative(const double* c, int n, double s) {
  double g = 0.0;
  double sp = s;
  for (int i = 0; i < n; ++i, sp *= s) g += (2 * i + 3) * c[i] * sp;
  return 1.0 + g;
}

// True when g(s) > 0 on (0, s0], checked at kMonotonicSamples points. Exact when all
// coefficients are non-negative; for the polynomials of real lenses (slowly varying, one
// fold at most) the sampling finds the fold well before the point.
bool radialMapIncreasing(const double* c, int n, double s0) {
  bool all_non_negative = true;
  for (int i = 0; i < n; ++i) all_non_negative = all_non_negative && c[i] >= 0.0;
  if (all_non_negative) return true;
  for (int i = 1; i <= kMonotonicSamples; ++i) {
    if (radialDerivative(c, n, s0 * i / kMonotonicSamples) <= 0.0) return false;
  }
  return true;
}

struct RadTan {
  double k1, k2, p1, p2, k3;
  explicit RadTan(const std::vector<double>& d)
      : k1(d[0]), k2(d[1]), p1(d[2]), p2(d[3]), k3(d.size() > 4 ? d[4] : 0.0) {}
  bool validAt(double r2) const {
    const double radial[3] = {k1, k2, k3};
    return radialMapIncreasing(radial, 3, r2);
  }
  // (x, y) -> (x_d, y_d); J = d(x_d, y_d)/d(x, y).
  Eigen::Vector2d distort(const Eigen::Vector2d& p, Eigen::Matrix2d* J) const {
    const double x = p.x(), y = p.y();
    const double x2 = x * x, y2 = y * y, xy = x * y, r2 = x2 + y2;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Eigen::Vector2d d(x * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x2),
                            y * radial + p1 * (r2 + 2.0 * y2) + 2.0 * p2 * xy);
    if (J) {
      const double dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d radial / d(r^2)
      (*J)(0, 0) = radial + 2.0 * x2 * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
      (*J)(0, 1) = 2.0 * xy * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
      (*J)(1, 0) = 2.0 * xy * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
      (*J)(1, 1) = radial + 2.0 * y2 * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
    }
    return d;
  }
};

// theta -> theta_d and its derivative.
double equidistantThetaD(const double* k, double theta, double* dtheta_d) {
  const double t2 = theta * theta;
  const double poly = 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
  if (dtheta_d) *dtheta_d = radialDerivative(k, 4, t2);
  return theta * poly;
}

}  // namespace

std::string toString(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadTan:
      return "radtan";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "unknown";
}

std::optional<DistortionModel> distortionModelFromString(const std::string& name) {
  std::string s = name;
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (s == "none" || s == "pinhole") return DistortionModel::kNone;
  if (s == "radtan" || s == "radial-tangential" || s == "plumb_bob" || s == "rational_polynomial")
    return DistortionModel::kRadTan;
  if (s == "equidistant" || s == "fisheye" || s == "kannala_brandt")
    return DistortionModel::kEquidistant;
  return std::nullopt;
}

Camera Camera::pinhole(int width_, int height_, double fx_, double fy_, double cx_, double cy_) {
  Camera c;
  c.width = width_;
  c.height = height_;
  c.fx = fx_;
  c.fy = fy_;
  c.cx = cx_;
  c.cy = cy_;
  return c;
}

Camera Camera::pinhole(int width_, int height_, const Eigen::Matrix3d& K_) {
  if (K_(0, 1) != 0.0 || K_(1, 0) != 0.0 || K_(2, 0) != 0.0 || K_(2, 1) != 0.0 || K_(2, 2) != 1.0)
    throw InvalidArgument("Camera::pinhole: K must be [fx 0 cx; 0 fy cy; 0 0 1]");
  return pinhole(width_, height_, K_(0, 0), K_(1, 1), K_(0, 2), K_(1, 2));
}

bool Camera::isValid(std::string* why) const {
  std::ostringstream os;
  if (width <= 0 || height <= 0) {
    os << "image size " << width << "x" << height << " is not positive";
  } else if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0) {
    os << "focal lengths fx=" << fx << ", fy=" << fy << " must be finite and positive";
  } else if (const double side = std::max(width, height); fx > kMaxFocalPerSide * side || fy > kMaxFocalPerSide * side) {
    os << "focal lengths fx=" << fx << ", fy=" << fy << " exceed " << kMaxFocalPerSide
       << " x the image's larger side (a field of view under 0.006 deg: not a camera's)";
  } else if (!std::isfinite(cx) || !std::isfinite(cy)) {
    os << "principal point cx=" << cx << ", cy=" << cy << " must be finite";
  } else if (std::fabs(cx - 0.5 * width) > kMaxPrincipalOffset * width ||
             std::fabs(cy - 0.5 * height) > kMaxPrincipalOffset * height) {
    os << "principal point cx=" << cx << ", cy=" << cy << " lies more than " << kMaxPrincipalOffset
       << " image sizes from the image's centre";
  } else if (model == DistortionModel::kRadTan && distortion.size() != 4 &&
             distortion.size() != 5) {
    os << "radtan needs 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), got "
       << distortion.size();
  } else if (model == DistortionModel::kEquidistant && distortion.size() != 4) {
    os << "equidistant needs 4 distortion coefficients (k1 k2 k3 k4), got " << distortion.size();
  } else if (model == DistortionModel::kNone && !distortion.empty()) {
    os << "model none takes no distortion coefficients, got " << distortion.size();
  } else {
    for (std::size_t i = 0; i < distortion.size(); ++i) {
      if (!std::isfinite(distortion[i])) {
        os << "distortion coefficient " << i << " is not finite (" << distortion[i] << ")";
        break;
      }
    }
  }
  const std::string msg = os.str();
  if (msg.empty()) return true;
  if (why) *why = msg;
  return false;
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

bool Camera::project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
                     Eigen::Matrix<double, 2, 3>* J) const {
  AGRIVO_CHECK(uv != nullptr, "Camera::project: uv must not be null");
  checkCoefficientCount(*this);
  const double X = p_c.x(), Y = p_c.y(), Z = p_c.z();
  if (!std::isfinite(X) || !std::isfinite(Y) || !std::isfinite(Z)) return false;

  if (model == DistortionModel::kNone || model == DistortionModel::kRadTan) {
    if (Z <= 0.0) return false;
    const double iz = 1.0 / Z;
    const Eigen::Vector2d xy(X * iz, Y * iz);
    Eigen::Vector2d xd = xy;
    Eigen::Matrix2d J_d = Eigen::Matrix2d::Identity();
    if (model == DistortionModel::kRadTan) {
      const RadTan rt(distortion);
      if (!rt.validAt(xy.squaredNorm())) return false;
      xd = rt.distort(xy, J ? &J_d : nullptr);
    }
    *uv = Eigen::Vector2d(fx * xd.x() + cx, fy * xd.y() + cy);
    if (J) {
      Eigen::Matrix<double, 2, 3> J_xy;  // d(x, y)/d(X, Y, Z)
      J_xy << iz, 0.0, -X * iz * iz, 0.0, iz, -Y * iz * iz;
      const Eigen::Matrix<double, 2, 3> J_xd = J_d * J_xy;
      J->row(0) = fx * J_xd.row(0);
      J->row(1) = fy * J_xd.row(1);
    }
    return true;
  }

  // Equidistant (Kannala-Brandt).
  const double* k = distortion.data();
  const double r2 = X * X + Y * Y;
  const double r = std::sqrt(r2);
  const double theta = std::atan2(r, Z);
  if (theta >= std::numbers::pi) return false;  // exactly behind the camera
  if (!radialMapIncreasing(k, 4, theta * theta)) return false;
  // Near the axis theta_d / r -> 1 / Z: the pinhole limit (error O(theta^2), below 1e-18).
  if (Z > 0.0 && r < 1e-9 * Z) {
    const double iz = 1.0 / Z;
    *uv = Eigen::Vector2d(fx * X * iz + cx, fy * Y * iz + cy);
    if (J) *J << fx * iz, 0.0, -fx * X * iz * iz, 0.0, fy * iz, -fy * Y * iz * iz;
    return true;
  }
  if (r == 0.0) return false;
  double dtheta_d = 0.0;
  const double theta_d = equidistantThetaD(k, theta, &dtheta_d);
  const double s = theta_d / r;  // x_d = s X, y_d = s Y
  *uv = Eigen::Vector2d(fx * s * X + cx, fy * s * Y + cy);
  if (J) {
    const double rho2 = r2 + Z * Z;
    // dtheta/dX = Z X / (r rho^2), dtheta/dY = Z Y / (r rho^2), dtheta/dZ = -r / rho^2.
    const double a = dtheta_d * Z / (r2 * rho2) - theta_d / (r2 * r);  // ds/dX = a X
    const double ds_dX = a * X, ds_dY = a * Y, ds_dZ = -dtheta_d / rho2;
    *J << fx * (s + X * ds_dX), fx * X * ds_dY, fx * X * ds_dZ,  //
        fy * Y * ds_dX, fy * (s + Y * ds_dY), fy * Y * ds_dZ;
  }
  return true;
}

bool Camera::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const {
  AGRIVO_CHECK(ray != nullptr, "Camera::unproject: ray must not be null");
  checkCoefficientCount(*this);
  if (!uv.allFinite()) return false;
  const Eigen::Vector2d xd((uv.x() - cx) / fx, (uv.y() - cy) / fy);

  if (model == DistortionModel::kNone) {
    *ray = Eigen::Vector3d(xd.x(), xd.y(), 1.0).normalized();
    return true;
  }

  if (model == DistortionModel::kRadTan) {
    // Newton on distort(x) = x_d from x = x_d, with step halving when the residual grows.
    const RadTan rt(distortion);
    Eigen::Vector2d x = xd;
    Eigen::Matrix2d J;
    Eigen::Vector2d f = rt.distort(x, &J) - xd;
    bool converged = f.norm() < kUndistortTolerance;
    for (int it = 0; it < kMaxIterations && !converged; ++it) {
      const double det = J.determinant();
      if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
      Eigen::Vector2d step = J.inverse() * f;
      double fnorm = f.norm();
      Eigen::Vector2d x_new, f_new;
      Eigen::Matrix2d J_new;
      for (int halving = 0; halving < 20; ++halving) {
        x_new = x - step;
        f_new = rt.distort(x_new, &J_new) - xd;
        if (f_new.norm() < fnorm) break;
        step *= 0.5;
      }
      x = x_new;
      f = f_new;
      J = J_new;
      fnorm = f.norm();
      converged = fnorm < kUndistortTolerance || step.norm() < 1e-15 * (1.0 + x.norm());
    }
    if (!x.allFinite() || f.norm() >= kUndistortTolerance) return false;
    if (!rt.validAt(x.squaredNorm())) return false;
    *ray = Eigen::Vector3d(x.x(), x.y(), 1.0).normalized();
    return true;
  }

  // Equidistant: solve theta_d(theta) = |x_d| by Newton.
  const double* k = distortion.data();
  const double theta_d = xd.norm();
  if (theta_d < 1e-12) {
    *ray = Eigen::Vector3d(xd.x(), xd.y(), 1.0).normalized();
    return true;
  }
  double theta = std::min(theta_d, 3.0);
  double dtheta_d = 0.0;
  double f = equidistantThetaD(k, theta, &dtheta_d) - theta_d;
  for (int it = 0; it < kMaxIterations && std::abs(f) >= kUndistortTolerance; ++it) {
    if (!(dtheta_d > 1e-12)) return false;
    double step = f / dtheta_d;
    double theta_new = theta, f_new = f;
    for (int halving = 0; halving < 20; ++halving) {
      theta_new = theta - step;
      f_new = equidistantThetaD(k, theta_new, &dtheta_d) - theta_d;
      if (std::abs(f_new) < std::abs(f)) break;
      step *= 0.5;
    }
    theta = theta_new;
    f = f_new;
    equidistantThetaD(k, theta, &dtheta_d);
  }
  if (!std::isfinite(theta) || std::abs(f) >= kUndistortTolerance) return false;
  if (theta <= 0.0 || theta >= std::numbers::pi) return false;
  if (!radialMapIncreasing(k, 4, theta * theta)) return false;
  const double sin_over = std::sin(theta) / theta_d;
  *ray = Eigen::Vector3d(xd.x() * sin_over, xd.y() * sin_over, std::cos(theta)).normalized();
  return true;
}

Camera Camera::scaled(int new_width, int new_height) const {
  if (width <= 0 || height <= 0 || new_width <= 0 || new_height <= 0) {
    std::ostringstream os;
    os << "Camera::scaled: sizes must be positive (camera " << width << "x" << height
       << ", requested " << new_width << "x" << new_height << ")";
    throw InvalidArgument(os.str());
  }
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  Camera c = *this;
  c.width = new_width;
  c.height = new_height;
  c.fx = fx * sx;
  c.fy = fy * sy;
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

bool Camera::inImage(const Eigen::Vector2d& uv) const {
  return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width - 0.5 && uv.y() < height - 0.5;
}

}  // namespace agrivo
