#pragma once
// Undistortion / rectification maps from a calibrated Camera to an ideal pinhole camera,
// computed from agrivo's own camera model (camera.h), in the layout of
// cv::initUndistortRectifyMap: two CV_32FC1 maps for cv::remap.
//
// For every pixel (u, v) of the new (ideal) image:
//   p_src = R_new_src^T * K_new^-1 * [u, v, 1]^T     (ray in the source camera frame)
//   (map_x(v, u), map_y(v, u)) = src.project(p_src)  (distorted pixel in the source image)
// R_new_src rotates source-camera coordinates into the new camera frame (OpenCV's R argument,
// e.g. a stereo rectification rotation); identity for plain undistortion.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "agrivo/camera/camera.h"

namespace agrivo {

/// A map pair for cv::remap(src, dst, map_x, map_y, ...).
struct UndistortMaps {
  cv::Mat map_x;  ///< CV_32FC1, new_height x new_width: source column of each new pixel
  cv::Mat map_y;  ///< CV_32FC1, new_height x new_width: source row of each new pixel
  /// Value written where the ray cannot be projected into the source camera (behind it or
  /// outside the model's valid region): outside any image, so cv::remap uses its border.
  static constexpr float kInvalid = -1.0f;
};

/// Maps from the new pinhole camera (K_new, new_width x new_height, rotated by R_new_src) to
/// the distorted source image; see the formula at the top of the file. Throws
/// InvalidArgument when src is not valid, a size is not positive, or K_new is singular.
UndistortMaps computeUndistortMaps(const Camera& src, const Eigen::Matrix3d& K_new, int new_width,
                                   int new_height,
                                   const Eigen::Matrix3d& R_new_src = Eigen::Matrix3d::Identity());

/// Same, to an ideal camera with src's own K and size (what cv::undistort does by default).
UndistortMaps computeUndistortMaps(const Camera& src);

/// The ideal pinhole camera that images produced by such maps are seen with.
Camera undistortedCamera(const Eigen::Matrix3d& K_new, int new_width, int new_height);

}  // namespace agrivo
