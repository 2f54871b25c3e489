#pragma once
// Conversions between agrivo types and OpenCV's calib3d arguments (used inside the calib
// module; not part of its interface).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::calib {

/// A cv::Mat header over the view's pixels (no copy; CV_8UC1).
cv::Mat toMat(const ImageViewU8& image);

std::vector<cv::Point2f> toCv(const std::vector<Eigen::Vector2d>& pts);
std::vector<cv::Point3f> toCv(const std::vector<Eigen::Vector3d>& pts);
std::vector<Eigen::Vector2d> fromCv(const std::vector<cv::Point2f>& pts);

/// Camera matrix K (3x3 CV_64F) and distortion vector (1xN CV_64F) of a camera; the fisheye
/// model gives its k1..k4.
cv::Mat cameraMatrix(const Camera& cam);
cv::Mat distortionVector(const Camera& cam);
/// A camera from OpenCV's K and distortion (radtan: 4, 5 or more coefficients, the first 5
/// kept; equidistant: 4).
Camera cameraFromCv(int width, int height, const cv::Mat& K, const cv::Mat& dist, DistortionModel model);

/// The pose p_c = R(rvec) p + tvec as T_c_obj.
SE3d poseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec);
void poseToRvecTvec(const SE3d& T, cv::Mat* rvec, cv::Mat* tvec);

}  // namespace agrivo::calib
