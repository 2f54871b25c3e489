// Undistortion / rectification maps from agrivo's models against OpenCV's
// initUndistortRectifyMap and fisheye::initUndistortRectifyMap.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/camera/undistort.h"
#include "agrivo/core/error.h"
#include "test_cameras.h"

namespace agrivo {
namespace {

cv::Mat toCv(const Eigen::Matrix3d& M) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = M(r, c);
  return m;
}

Eigen::Matrix3d smallRotation() {
  return Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
}

// Max |ours - theirs| over pixels where ours is valid; counts the valid pixels.
double maxMapDifference(const UndistortMaps& ours, const cv::Mat& mx, const cv::Mat& my,
                        int* valid) {
  double max_diff = 0.0;
  *valid = 0;
  for (int v = 0; v < ours.map_x.rows; ++v) {
    for (int u = 0; u < ours.map_x.cols; ++u) {
      const float ox = ours.map_x.at<float>(v, u), oy = ours.map_y.at<float>(v, u);
      if (ox == UndistortMaps::kInvalid && oy == UndistortMaps::kInvalid) continue;
      ++*valid;
      max_diff = std::max({max_diff, std::abs(double(ox) - double(mx.at<float>(v, u))),
                           std::abs(double(oy) - double(my.at<float>(v, u)))});
    }
  }
  return max_diff;
}

TEST(Undistort, RadTanMapsAgreeWithOpenCv) {
  const Camera cam = test::opencvLeftCamera();
  Eigen::Matrix3d K_new;
  K_new << 500.0, 0, 330.0, 0, 505.0, 245.0, 0, 0, 1;
  for (const Eigen::Matrix3d& R : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), smallRotation()}) {
    const UndistortMaps ours = computeUndistortMaps(cam, K_new, 600, 450, R);
    ASSERT_EQ(ours.map_x.type(), CV_32FC1);
    ASSERT_EQ(ours.map_x.size(), cv::Size(600, 450));
    cv::Mat mx, my;
    cv::initUndistortRectifyMap(toCv(cam.K()), cam.distortion, toCv(R), toCv(K_new),
                                cv::Size(600, 450), CV_32FC1, mx, my);
    int valid = 0;
    EXPECT_LT(maxMapDifference(ours, mx, my, &valid), 1e-3);
    EXPECT_EQ(valid, 600 * 450);  // this lens does not fold inside the field of view
  }
}

TEST(Undistort, FisheyeMapsAgreeWithOpenCv) {
  for (const Camera& cam : {test::tumviFisheyeCamera(), test::wideFisheyeCamera()}) {
    // A narrower ideal camera (all rays within ~70 degrees, where cv::fisheye is defined).
    Eigen::Matrix3d K_new;
    K_new << 0.6 * cam.fx, 0, cam.cx, 0, 0.6 * cam.fy, cam.cy, 0, 0, 1;
    for (const Eigen::Matrix3d& R :
         {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), smallRotation()}) {
      const UndistortMaps ours = computeUndistortMaps(cam, K_new, cam.width, cam.height, R);
      cv::Mat mx, my;
      const cv::Vec4d D(cam.distortion[0], cam.distortion[1], cam.distortion[2], cam.distortion[3]);
      cv::fisheye::initUndistortRectifyMap(toCv(cam.K()), D, toCv(R), toCv(K_new),
                                           cv::Size(cam.width, cam.height), CV_32FC1, mx, my);
      int valid = 0;
      EXPECT_LT(maxMapDifference(ours, mx, my, &valid), 1e-3);
      EXPECT_EQ(valid, cam.width * cam.height);
    }
  }
}

TEST(Undistort, PinholeIdentityMap) {
  const Camera cam = Camera::pinhole(64, 48, 50, 50, 31.5, 23.5);
  const UndistortMaps maps = computeUndistortMaps(cam);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      EXPECT_NEAR(maps.map_x.at<float>(v, u), u, 1e-4);
      EXPECT_NEAR(maps.map_y.at<float>(v, u), v, 1e-4);
    }
  }
  const Camera ideal = undistortedCamera(cam.K(), 64, 48);
  EXPECT_EQ(ideal.model, DistortionModel::kNone);
  EXPECT_EQ(ideal.K(), cam.K());
}

TEST(Undistort, UnprojectableRaysAreMarkedInvalid) {
  // A 170-degree ideal view of a pinhole camera: rays beyond 90 degrees cannot exist, but
  // a rotation of 100 degrees puts half of the new image behind the source camera.
  const Camera cam = Camera::pinhole(64, 48, 50, 50, 31.5, 23.5);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.75, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const UndistortMaps maps = computeUndistortMaps(cam, cam.K(), 64, 48, R);
  EXPECT_EQ(maps.map_x.at<float>(24, 32), UndistortMaps::kInvalid);
}

TEST(Undistort, RemapUndistortsAnImage) {
  // Render a distorted image of a synthetic pattern and check that remapping recovers the
  // ideal image (within interpolation error) at the pattern's known positions.
  const Camera cam = test::opencvLeftCamera();
  const UndistortMaps maps = computeUndistortMaps(cam);
  cv::Mat distorted(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  // A single bright blob at the distorted position of ideal pixel (100, 80).
  Eigen::Vector3d ray;
  ASSERT_TRUE(Camera::pinhole(640, 480, cam.K()).unproject({100, 80}, &ray));
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(ray, &uv));
  cv::circle(distorted, cv::Point(int(std::lround(uv.x())), int(std::lround(uv.y()))), 3, 255,
             cv::FILLED);
  cv::Mat ideal;
  cv::remap(distorted, ideal, maps.map_x, maps.map_y, cv::INTER_LINEAR);
  cv::Point max_loc;
  cv::minMaxLoc(ideal, nullptr, nullptr, nullptr, &max_loc);
  EXPECT_LE(std::abs(max_loc.x - 100), 2);
  EXPECT_LE(std::abs(max_loc.y - 80), 2);
}

TEST(Undistort, BadArgumentsThrow) {
  const Camera cam = test::opencvLeftCamera();
  EXPECT_THROW(computeUndistortMaps(cam, cam.K(), 0, 10), InvalidArgument);
  EXPECT_THROW(computeUndistortMaps(cam, Eigen::Matrix3d::Zero(), 10, 10), InvalidArgument);
  EXPECT_THROW(computeUndistortMaps(Camera()), InvalidArgument);
}

}  // namespace
}  // namespace agrivo
