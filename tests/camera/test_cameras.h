#pragma once
// Test intrinsics shipped beside the camera models (basalt-headers style).
#include <Eigen/Core>
#include <cmath>

#include "agrivo/camera/camera.h"

namespace agrivo::test {

/// OpenCV's stored calibration of the left camera of samples/data/left*.jpg
/// (/work/shared/data/opencv/chessboard_stereo/left_intrinsics.yml), 640x480, radtan k1 k2 p1 p2
/// k3.
inline Camera opencvLeftCamera() {
  Camera c = Camera::pinhole(640, 480, 535.91573396163199, 535.91573396163199, 342.28315473308373,
                             235.57082909788173);
  c.model = DistortionModel::kRadTan;
  c.distortion = {-0.26637260909660682, -0.038588898922304653, 0.0017831947042852964,
                  -0.00028122100441115472, 0.23839153080878486};
  return c;
}

/// The right camera of the same rig as calibrated in REFERENCE_rerun_opencv4.6.txt
/// (FIX_ASPECT_RATIO), 640x480, radtan with 5 coefficients.
inline Camera opencvRightCamera() {
  Camera c = Camera::pinhole(640, 480, 541.638998, 541.638998, 327.284005, 247.070294);
  c.model = DistortionModel::kRadTan;
  c.distortion = {-0.28104547, 0.09907072, -0.00056276, 0.00064251, -0.01806529};
  return c;
}

/// EuRoC MAV cam0 (sensor.yaml of the ASL datasets), 752x480, radtan with 4 coefficients.
inline Camera eurocCam0() {
  Camera c = Camera::pinhole(752, 480, 458.654, 457.296, 367.215, 248.375);
  c.model = DistortionModel::kRadTan;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return c;
}

/// A Kannala-Brandt fisheye like TUM VI's cam0 (512x512, ~195 degree field of view: the image
/// corners look more than 90 degrees off the axis).
inline Camera tumviFisheyeCamera() {
  Camera c = Camera::pinhole(512, 512, 190.97847715128717, 190.9733070521226, 254.93170605935475,
                             256.8974428996504);
  c.model = DistortionModel::kEquidistant;
  c.distortion = {0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202,
                  0.00020293673591811182};
  return c;
}

/// A fisheye with larger coefficients (narrower lens, 640x480).
inline Camera wideFisheyeCamera() {
  Camera c = Camera::pinhole(640, 480, 285.0, 286.0, 321.3, 238.7);
  c.model = DistortionModel::kEquidistant;
  c.distortion = {-0.0131, 0.0487, -0.0436, 0.0112};
  return c;
}

/// Numeric Jacobian d(uv)/d(p) by central differences.
inline Eigen::Matrix<double, 2, 3> numericProjectJacobian(const Camera& cam,
                                                          const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 2, 3> J;
  for (int i = 0; i < 3; ++i) {
    const double h = 1e-6 * std::max(1.0, p.norm());
    Eigen::Vector3d pp = p, pm = p;
    pp[i] += h;
    pm[i] -= h;
    Eigen::Vector2d up, um;
    cam.project(pp, &up);
    cam.project(pm, &um);
    J.col(i) = (up - um) / (2.0 * h);
  }
  return J;
}

}  // namespace agrivo::test
