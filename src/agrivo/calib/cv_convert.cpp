#include "agrivo/calib/cv_convert.h"

#include <opencv2/calib3d.hpp>

#include "agrivo/core/check.h"

namespace agrivo::calib {

cv::Mat toMat(const ImageViewU8& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data),
                 static_cast<std::size_t>(image.stride_bytes));
}

std::vector<cv::Point2f> toCv(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<cv::Point2f> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return out;
}

std::vector<cv::Point3f> toCv(const std::vector<Eigen::Vector3d>& pts) {
  std::vector<cv::Point3f> out;
  out.reserve(pts.size());
  for (const auto& p : pts)
    out.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  return out;
}

std::vector<Eigen::Vector2d> fromCv(const std::vector<cv::Point2f>& pts) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.emplace_back(p.x, p.y);
  return out;
}

cv::Mat cameraMatrix(const Camera& cam) {
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  K.at<double>(0, 0) = cam.fx;
  K.at<double>(1, 1) = cam.fy;
  K.at<double>(0, 2) = cam.cx;
  K.at<double>(1, 2) = cam.cy;
  return K;
}

cv::Mat distortionVector(const Camera& cam) {
  if (cam.model == DistortionModel::kNone) return cv::Mat::zeros(1, 5, CV_64F);
  cv::Mat d(1, static_cast<int>(cam.distortion.size()), CV_64F);
  for (std::size_t k = 0; k < cam.distortion.size(); ++k) d.at<double>(0, static_cast<int>(k)) = cam.distortion[k];
  return d;
}

Camera cameraFromCv(int width, int height, const cv::Mat& K, const cv::Mat& dist, DistortionModel model) {
  Camera cam = Camera::pinhole(width, height, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                               K.at<double>(1, 2));
  cam.model = model;
  cv::Mat d;
  dist.reshape(1, 1).convertTo(d, CV_64F);
  const int n = model == DistortionModel::kEquidistant ? 4 : std::min(5, d.cols);
  AGRIVO_CHECK(d.cols >= (model == DistortionModel::kEquidistant ? 4 : 4), "too few distortion coefficients");
  if (model == DistortionModel::kNone) return cam;
  for (int k = 0; k < n; ++k) cam.distortion.push_back(d.at<double>(0, k));
  return cam;
}

SE3d poseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Mat r64, t64;
  rvec.convertTo(r64, CV_64F);
  tvec.convertTo(t64, CV_64F);
  cv::Rodrigues(r64, R);
  Eigen::Matrix3d Re;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
  const double* t = t64.ptr<double>();
  return SE3d(Re, Eigen::Vector3d(t[0], t[1], t[2]));
}

void poseToRvecTvec(const SE3d& T, cv::Mat* rvec, cv::Mat* tvec) {
  const Eigen::Matrix3d Re = T.rotation();
  cv::Mat R(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = Re(i, j);
  cv::Rodrigues(R, *rvec);
  *tvec = (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(), T.translation().z());
}

}  // namespace agrivo::calib
