#include "agrivo/camera/stereo_rig.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "agrivo/core/error.h"

namespace agrivo {
namespace {

// Shortest baseline accepted (m): below it the cameras coincide up to rounding.
constexpr double kMinBaseline = 1e-9;

cv::Mat toCv(const Eigen::Matrix3d& M) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = M(r, c);
  return m;
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> fromCv(const cv::Mat& m) {
  cv::Mat md;
  m.convertTo(md, CV_64F);
  Eigen::Matrix<double, Rows, Cols> M;
  for (int r = 0; r < Rows; ++r)
    for (int c = 0; c < Cols; ++c) M(r, c) = md.at<double>(r, c);
  return M;
}

cv::Mat distortionCv(const Camera& cam) {
  if (cam.model == DistortionModel::kNone) return cv::Mat::zeros(4, 1, CV_64F);
  cv::Mat d(static_cast<int>(cam.distortion.size()), 1, CV_64F);
  for (int i = 0; i < d.rows; ++i) d.at<double>(i) = cam.distortion[static_cast<std::size_t>(i)];
  return d;
}

}  // namespace

bool StereoRig::isValid(std::string* why) const {
  std::string w;
  if (!cam0.isValid(&w)) {
    if (why) *why = "cam0: " + w;
    return false;
  }
  if (!cam1.isValid(&w)) {
    if (why) *why = "cam1: " + w;
    return false;
  }
  const double b = baseline();
  if (!std::isfinite(b) || !(b > kMinBaseline)) {
    if (why) *why = "the baseline must be finite and above 1e-9 m (cameras at one place?)";
    return false;
  }
  return true;
}

SE3d StereoRig::T_S0_S1() const { return T_B_S0.inverse() * T_B_S1; }

double StereoRig::baseline() const { return T_S0_S1().translation().norm(); }

double StereoRig::relativeRotationAngle() const { return T_S0_S1().rotationAngle(); }

double StereoRig::baselineAngleFromX() const {
  const Eigen::Vector3d t = T_S0_S1().translation();
  const double n = t.norm();
  if (!(n > 0.0)) return 0.0;
  return std::acos(std::clamp(t.x() / n, -1.0, 1.0));
}

double StereoRig::rectificationError() const {
  return std::max(relativeRotationAngle(), baselineAngleFromX());
}

bool StereoRig::isRectified(double max_angle) const { return rectificationError() < max_angle; }

StereoRectification rectifyStereo(const StereoRig& rig, const StereoRectifyOptions& options) {
  std::string why;
  if (!rig.isValid(&why)) throw InvalidArgument("rectifyStereo: " + why);
  const bool fish0 = rig.cam0.model == DistortionModel::kEquidistant;
  const bool fish1 = rig.cam1.model == DistortionModel::kEquidistant;
  if (fish0 != fish1)
    throw InvalidArgument("rectifyStereo: one camera is equidistant and the other is not");
  if (options.new_width < 0 || options.new_height < 0)
    throw InvalidArgument("rectifyStereo: new_width/new_height must be >= 0");
  if (!(options.alpha == -1.0 || (options.alpha >= 0.0 && options.alpha <= 1.0)))
    throw InvalidArgument("rectifyStereo: alpha must be -1 or in [0, 1]");
  if (!(options.fisheye_balance >= 0.0 && options.fisheye_balance <= 1.0) ||
      !(options.fisheye_fov_scale > 0.0))
    throw InvalidArgument("rectifyStereo: fisheye_balance must be in [0, 1], fov_scale > 0");

  const cv::Size size_in(rig.cam0.width, rig.cam0.height);
  const cv::Size size_out(options.new_width > 0 ? options.new_width : rig.cam0.width,
                          options.new_height > 0 ? options.new_height : rig.cam0.height);
  // OpenCV's R, T: p_S1 = R p_S0 + T.
  const SE3d T_S1_S0 = rig.T_S0_S1().inverse();
  const cv::Mat R = toCv(T_S1_S0.rotation());
  const Eigen::Vector3d t = T_S1_S0.translation();
  const cv::Mat K0 = toCv(rig.cam0.K()), K1 = toCv(rig.cam1.K());
  const cv::Mat D0 = distortionCv(rig.cam0), D1 = distortionCv(rig.cam1);
  const int flags = options.zero_disparity ? cv::CALIB_ZERO_DISPARITY : 0;
  cv::Mat R1, R2, P1, P2, Q;
  if (fish0) {
    const cv::Vec3d tvec(t.x(), t.y(), t.z());
    cv::fisheye::stereoRectify(K0, D0, K1, D1, size_in, R, tvec, R1, R2, P1, P2, Q, flags, size_out,
                               options.fisheye_balance, options.fisheye_fov_scale);
  } else {
    const cv::Mat T = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
    cv::stereoRectify(K0, D0, K1, D1, size_in, R, T, R1, R2, P1, P2, Q, flags, options.alpha,
                      size_out);
  }

  StereoRectification out;
  out.R_R0_S0 = fromCv<3, 3>(R1);
  out.R_R1_S1 = fromCv<3, 3>(R2);
  out.P0 = fromCv<3, 4>(P1);
  out.P1 = fromCv<3, 4>(P2);
  out.Q = fromCv<4, 4>(Q);
  out.focal = out.P0(0, 0);
  out.vertical = std::abs(out.P1(1, 3)) > std::abs(out.P1(0, 3));
  out.baseline = out.P1.col(3).head<2>().norm() / out.focal;
  out.rect0 = Camera::pinhole(size_out.width, size_out.height, out.P0(0, 0), out.P0(1, 1),
                              out.P0(0, 2), out.P0(1, 2));
  out.rect1 = Camera::pinhole(size_out.width, size_out.height, out.P1(0, 0), out.P1(1, 1),
                              out.P1(0, 2), out.P1(1, 2));
  if (options.compute_maps) {
    out.maps0 =
        computeUndistortMaps(rig.cam0, out.rect0.K(), size_out.width, size_out.height, out.R_R0_S0);
    out.maps1 =
        computeUndistortMaps(rig.cam1, out.rect1.K(), size_out.width, size_out.height, out.R_R1_S1);
  }
  return out;
}

}  // namespace agrivo
