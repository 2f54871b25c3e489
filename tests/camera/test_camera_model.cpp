// Camera models: round trips over the whole image, agreement with OpenCV's projectPoints and
// fisheye::projectPoints, analytic vs numeric Jacobians, validity checks.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "test_cameras.h"

namespace agrivo {
namespace {

using test::opencvLeftCamera;
using test::tumviFisheyeCamera;
using test::wideFisheyeCamera;

// Max reprojection error of unproject -> project over a pixel grid covering the whole image
// (every `step` px, plus the last row and column). Fails the test on any unprojection failure.
double maxRoundTripError(const Camera& cam, int step) {
  double max_err = 0.0;
  std::vector<int> us, vs;
  for (int u = 0; u < cam.width; u += step) us.push_back(u);
  us.push_back(cam.width - 1);
  for (int v = 0; v < cam.height; v += step) vs.push_back(v);
  vs.push_back(cam.height - 1);
  for (int v : vs) {
    for (int u : us) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d ray;
      EXPECT_TRUE(cam.unproject(uv, &ray)) << "pixel " << u << "," << v;
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      Eigen::Vector2d uv2;
      EXPECT_TRUE(cam.project(ray * 3.7, &uv2)) << "pixel " << u << "," << v;
      max_err = std::max(max_err, (uv2 - uv).norm());
    }
  }
  return max_err;
}

TEST(CameraModel, RadTanRoundTripWholeImage) {
  EXPECT_LT(maxRoundTripError(opencvLeftCamera(), 4), 1e-6);
  EXPECT_LT(maxRoundTripError(test::opencvRightCamera(), 4), 1e-6);
  EXPECT_LT(maxRoundTripError(test::eurocCam0(), 4), 1e-6);  // 4 coefficients
}

TEST(CameraModel, RadTanFoldHasNoRay) {
  // OpenCV's left camera without its k3: r_d = r (1 + k1 r^2 + k2 r^4) peaks at r ~ 1.0,
  // r_d ~ 0.696, below the image corner's r_d ~ 0.78. The corner has no ray; the centre has.
  Camera truncated = opencvLeftCamera();
  truncated.distortion.resize(4);
  Eigen::Vector3d ray;
  EXPECT_FALSE(truncated.unproject({0.0, 0.0}, &ray));
  EXPECT_TRUE(truncated.unproject({320.0, 240.0}, &ray));
  Eigen::Vector2d uv;
  EXPECT_FALSE(truncated.project({1.2, 0.0, 1.0}, &uv));
}

TEST(CameraModel, EquidistantRoundTripWholeImage) {
  // TUM VI's corners are ~115 degrees off axis (behind the image plane): needs atan2.
  EXPECT_LT(maxRoundTripError(tumviFisheyeCamera(), 4), 1e-6);
  EXPECT_LT(maxRoundTripError(wideFisheyeCamera(), 4), 1e-6);
}

TEST(CameraModel, PinholeRoundTripWholeImage) {
  EXPECT_LT(maxRoundTripError(Camera::pinhole(640, 480, 600, 610, 319.5, 239.5), 8), 1e-9);
}

TEST(CameraModel, TumviCornerLooksBehindTheImagePlane) {
  Eigen::Vector3d ray;
  ASSERT_TRUE(tumviFisheyeCamera().unproject({0.0, 0.0}, &ray));
  EXPECT_LT(ray.z(), 0.0);
  EXPECT_GT(std::acos(ray.z()), 1.9);  // > 109 degrees
}

// 3D points whose projections cover the image (and a margin), at several depths.
std::vector<Eigen::Vector3d> pointsCoveringImage(const Camera& cam, int step, double max_angle) {
  std::vector<Eigen::Vector3d> pts;
  int i = 0;
  for (int v = -10; v <= cam.height + 10; v += step) {
    for (int u = -10; u <= cam.width + 10; u += step, ++i) {
      Eigen::Vector3d ray;
      if (!cam.unproject(Eigen::Vector2d(u, v), &ray)) continue;
      if (std::acos(ray.z()) > max_angle) continue;
      pts.push_back(ray * (0.5 + 0.37 * (i % 7)));
    }
  }
  return pts;
}

TEST(CameraModel, RadTanAgreesWithCvProjectPoints) {
  for (const Camera& cam : {opencvLeftCamera(), test::opencvRightCamera()}) {
    const std::vector<Eigen::Vector3d> pts = pointsCoveringImage(cam, 16, 1.5);
    ASSERT_GT(pts.size(), 1000u);
    std::vector<cv::Point3d> obj;
    for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
    const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cam.distortion, img);
    double max_err = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(pts[i], &uv));
      max_err = std::max(max_err, (uv - Eigen::Vector2d(img[i].x, img[i].y)).norm());
    }
    EXPECT_LT(max_err, 1e-6);
  }
}

TEST(CameraModel, EquidistantAgreesWithCvFisheyeProjectPoints) {
  for (const Camera& cam : {tumviFisheyeCamera(), wideFisheyeCamera()}) {
    // cv::fisheye uses atan(r / z): only points in front of the camera (here < 85 degrees).
    const std::vector<Eigen::Vector3d> pts = pointsCoveringImage(cam, 16, deg2rad(85.0));
    ASSERT_GT(pts.size(), 500u);
    std::vector<cv::Point3d> obj;
    for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
    const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    const cv::Vec4d D(cam.distortion[0], cam.distortion[1], cam.distortion[2], cam.distortion[3]);
    std::vector<cv::Point2d> img;
    cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
    double max_err = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(pts[i], &uv));
      max_err = std::max(max_err, (uv - Eigen::Vector2d(img[i].x, img[i].y)).norm());
    }
    EXPECT_LT(max_err, 1e-6);
  }
}

TEST(CameraModel, AnalyticJacobianMatchesNumeric) {
  const std::vector<Camera> cams = {opencvLeftCamera(), tumviFisheyeCamera(), wideFisheyeCamera(),
                                    Camera::pinhole(640, 480, 600, 610, 319.5, 239.5)};
  for (const Camera& cam : cams) {
    const std::vector<Eigen::Vector3d> pts = pointsCoveringImage(cam, 40, 3.0);
    ASSERT_GT(pts.size(), 50u);
    for (const auto& p : pts) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, &uv, &J));
      const Eigen::Matrix<double, 2, 3> Jn = test::numericProjectJacobian(cam, p);
      EXPECT_LT((J - Jn).norm(), 1e-5 * std::max(1.0, Jn.norm()))
          << toString(cam.model) << " at " << p.transpose() << "\nJ=\n"
          << J << "\nJn=\n"
          << Jn;
    }
  }
  // On the optical axis (the fisheye's pinhole limit) and just off it.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(1e-10, -2e-10, 2),
                                   Eigen::Vector3d(1e-5, 2e-5, 2)}) {
    const Camera cam = tumviFisheyeCamera();
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(cam.project(p, &uv, &J));
    EXPECT_LT((J - test::numericProjectJacobian(cam, p)).norm(), 1e-5);
  }
}

TEST(CameraModel, ProjectRejectsPointsBehindOrBeyondTheValidRegion) {
  Eigen::Vector2d uv(-7, -7);
  EXPECT_FALSE(opencvLeftCamera().project({0.1, 0.1, -1.0}, &uv));
  EXPECT_FALSE(opencvLeftCamera().project({0.1, 0.1, 0.0}, &uv));
  EXPECT_FALSE(Camera::pinhole(640, 480, 600, 600, 320, 240).project({0, 0, -1}, &uv));
  EXPECT_FALSE(tumviFisheyeCamera().project({0, 0, -1}, &uv));  // straight behind
  EXPECT_EQ(uv, Eigen::Vector2d(-7, -7));                       // untouched on failure
  // Barrel distortion k1 = -0.5 folds at r = sqrt(1 / 1.5) = 0.816: beyond it, no projection.
  Camera folded = Camera::pinhole(640, 480, 500, 500, 320, 240);
  folded.model = DistortionModel::kRadTan;
  folded.distortion = {-0.5, 0.0, 0.0, 0.0};
  EXPECT_TRUE(folded.project({0.8, 0.0, 1.0}, &uv));
  EXPECT_FALSE(folded.project({0.83, 0.0, 1.0}, &uv));
  // ... and pixels beyond the largest distorted radius 0.816 * (1 - 0.5 * 2/3) = 0.544 have no ray.
  Eigen::Vector3d ray;
  EXPECT_TRUE(folded.unproject({320 + 500 * 0.54, 240}, &ray));
  EXPECT_FALSE(folded.unproject({320 + 500 * 0.56, 240}, &ray));
  EXPECT_FALSE(folded.unproject({std::nan(""), 240}, &ray));
}

TEST(CameraModel, KnownPinholeProjection) {
  const Camera cam = Camera::pinhole(640, 480, 600, 610, 319.5, 239.5);
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project({0.2, -0.1, 2.0}, &uv));
  EXPECT_NEAR(uv.x(), 319.5 + 600 * 0.1, 1e-12);
  EXPECT_NEAR(uv.y(), 239.5 - 610 * 0.05, 1e-12);
  EXPECT_TRUE(
      cam.K().isApprox((Eigen::Matrix3d() << 600, 0, 319.5, 0, 610, 239.5, 0, 0, 1).finished()));
}

TEST(CameraModel, ValidityChecks) {
  std::string why;
  EXPECT_TRUE(opencvLeftCamera().isValid(&why)) << why;
  EXPECT_TRUE(tumviFisheyeCamera().isValid(&why)) << why;
  EXPECT_TRUE(Camera::pinhole(10, 10, 1, 1, 0, 0).isValid());

  auto expectInvalid = [](const Camera& c, const std::string& needle) {
    std::string msg;
    EXPECT_FALSE(c.isValid(&msg));
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_FALSE(c.isValid(nullptr));
  };
  Camera c = opencvLeftCamera();
  c.fx = 0;
  expectInvalid(c, "focal");
  c = opencvLeftCamera();
  c.fy = std::nan("");
  expectInvalid(c, "focal");
  c = opencvLeftCamera();
  c.fx = -500;
  expectInvalid(c, "focal");
  c = opencvLeftCamera();
  c.fx = INFINITY;
  expectInvalid(c, "focal");
  c = opencvLeftCamera();
  c.fx = 1e300;  // finite, but no lens's
  expectInvalid(c, "exceed 10000 x the image's larger side");
  c.fx = 1e4 * 640;  // the largest taken: 0.0057 deg across 640 px
  EXPECT_TRUE(c.isValid(&why)) << why;
  c = opencvLeftCamera();
  c.cx = -1e9;
  expectInvalid(c, "more than 10 image sizes from the image's centre");
  c.cx = 0.5 * c.width + 10.0 * c.width;
  EXPECT_TRUE(c.isValid(&why)) << why;
  c = opencvLeftCamera();
  c.width = 0;
  expectInvalid(c, "size");
  c = opencvLeftCamera();
  c.height = -3;
  expectInvalid(c, "size");
  c = opencvLeftCamera();
  c.cy = INFINITY;
  expectInvalid(c, "principal");
  c = opencvLeftCamera();
  c.distortion.resize(3);
  expectInvalid(c, "radtan");
  c.distortion.resize(6);
  expectInvalid(c, "radtan");
  c = tumviFisheyeCamera();
  c.distortion.resize(5);
  expectInvalid(c, "equidistant");
  c = Camera::pinhole(10, 10, 1, 1, 0, 0);
  c.distortion = {0.1};
  expectInvalid(c, "none");
  c = opencvLeftCamera();
  c.distortion[2] = std::nan("");
  expectInvalid(c, "coefficient 2");
}

TEST(CameraModel, WrongCoefficientCountIsAProgrammerError) {
  Camera c = opencvLeftCamera();
  c.distortion.resize(2);
  Eigen::Vector2d uv;
  Eigen::Vector3d ray;
  EXPECT_THROW(c.project({0, 0, 1}, &uv), CheckError);
  EXPECT_THROW(c.unproject({0, 0}, &ray), CheckError);
}

TEST(CameraModel, ModelNames) {
  for (DistortionModel m :
       {DistortionModel::kNone, DistortionModel::kRadTan, DistortionModel::kEquidistant})
    EXPECT_EQ(distortionModelFromString(toString(m)), m);
  EXPECT_EQ(distortionModelFromString("Plumb_Bob"), DistortionModel::kRadTan);
  EXPECT_EQ(distortionModelFromString("radial-tangential"), DistortionModel::kRadTan);
  EXPECT_EQ(distortionModelFromString("rational_polynomial"), DistortionModel::kRadTan);
  EXPECT_EQ(distortionModelFromString("FISHEYE"), DistortionModel::kEquidistant);
  EXPECT_EQ(distortionModelFromString("kannala_brandt"), DistortionModel::kEquidistant);
  EXPECT_EQ(distortionModelFromString("pinhole"), DistortionModel::kNone);
  EXPECT_FALSE(distortionModelFromString("omni").has_value());
}

TEST(CameraModel, ScaledKeepsRaysWithPixelCentreConvention) {
  const Camera cam = opencvLeftCamera();
  const Camera half = cam.scaled(320, 240);
  EXPECT_DOUBLE_EQ(half.fx, cam.fx / 2);
  EXPECT_DOUBLE_EQ(half.cx, (cam.cx + 0.5) / 2 - 0.5);
  // The same ray lands on the same place of the scene: u' = (u + 0.5) s - 0.5.
  const Eigen::Vector3d p(0.3, -0.2, 1.5);
  Eigen::Vector2d uv, uv_half;
  ASSERT_TRUE(cam.project(p, &uv));
  ASSERT_TRUE(half.project(p, &uv_half));
  EXPECT_NEAR(uv_half.x(), (uv.x() + 0.5) / 2 - 0.5, 1e-12);
  EXPECT_NEAR(uv_half.y(), (uv.y() + 0.5) / 2 - 0.5, 1e-12);
  EXPECT_EQ(half.distortion, cam.distortion);
  EXPECT_THROW(cam.scaled(0, 240), InvalidArgument);
  EXPECT_THROW(Camera().scaled(10, 10), InvalidArgument);
}

TEST(CameraModel, InImageUsesPixelEdges) {
  const Camera cam = Camera::pinhole(640, 480, 500, 500, 319.5, 239.5);
  EXPECT_TRUE(cam.inImage({-0.5, -0.5}));
  EXPECT_TRUE(cam.inImage({639.49, 479.49}));
  EXPECT_FALSE(cam.inImage({639.5, 10}));
  EXPECT_FALSE(cam.inImage({10, -0.51}));
}

TEST(CameraModel, PinholeFromKRejectsSkew) {
  Eigen::Matrix3d K;
  K << 500, 1, 320, 0, 500, 240, 0, 0, 1;
  EXPECT_THROW(Camera::pinhole(640, 480, K), InvalidArgument);
  K(0, 1) = 0;
  const Camera c = Camera::pinhole(640, 480, K);
  EXPECT_EQ(c.K(), K);
}

}  // namespace
}  // namespace agrivo
