// Stereo rigs: relative pose, baseline, rectification with a known small misalignment.
#include <gtest/gtest.h>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/camera/stereo_rig.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "test_cameras.h"

namespace agrivo {
namespace {

// A rig with a known small misalignment: cam1 0.12 m to the right of cam0, a little high and
// back, rotated by ~0.3 degrees.
const SE3d kT_S0_S1(
    Eigen::Matrix3d(Eigen::AngleAxisd(deg2rad(0.3), Eigen::Vector3d(0.4, -0.8, 0.45).normalized())),
    Eigen::Vector3d(0.12, 0.002, -0.0015));

StereoRig makeRig(const Camera& c0, const Camera& c1, const SE3d& T_S0_S1) {
  StereoRig rig;
  rig.cam0 = c0;
  rig.cam1 = c1;
  rig.T_B_S0 = cameraMountPose(0.5, 0.06, 0.8, deg2rad(30.0));
  rig.T_B_S1 = rig.T_B_S0 * T_S0_S1;
  return rig;
}

Eigen::Vector2d dehomogenise(const Eigen::Vector3d& h) { return h.head<2>() / h.z(); }

// Points in front of the rig (cam0 frame), 1 to 8 m away, spread over the field of view.
std::vector<Eigen::Vector3d> scenePoints() {
  std::vector<Eigen::Vector3d> pts;
  for (double z = 1.0; z <= 8.0; z += 1.75)
    for (double x = -0.5; x <= 0.5; x += 0.25)
      for (double y = -0.35; y <= 0.35; y += 0.175) pts.emplace_back(x * z, y * z, z);
  return pts;
}

void checkRectification(const StereoRig& rig, const StereoRectification& rect) {
  const SE3d T_S1_S0 = rig.T_S0_S1().inverse();
  for (const Eigen::Vector3d& p_S0 : scenePoints()) {
    const Eigen::Vector3d p_R0 = rect.R_R0_S0 * p_S0;
    const Eigen::Vector3d p_R1 = rect.R_R1_S1 * (T_S1_S0 * p_S0);
    const Eigen::Vector2d uv0 = dehomogenise(rect.P0 * p_R0.homogeneous());
    const Eigen::Vector2d uv1 = dehomogenise(rect.P1 * p_R0.homogeneous());
    // P1 applied to left-rectified points == the right rectified camera on its own points.
    const Eigen::Vector2d uv1_direct = dehomogenise(rect.rect1.K() * p_R1);
    EXPECT_LT((uv1 - uv1_direct).norm(), 1e-6);
    // Same row (horizontal rig), positive disparity.
    EXPECT_NEAR(uv0.y(), uv1.y(), 1e-6);
    const double disparity = uv0.x() - uv1.x();
    EXPECT_GT(disparity, 0.0);
    // Q reprojects (u, v, disparity) to the point, and Z = f b / disparity.
    const Eigen::Vector4d X = rect.Q * Eigen::Vector4d(uv0.x(), uv0.y(), disparity, 1.0);
    EXPECT_LT((X.head<3>() / X.w() - p_R0).norm(), 1e-9 * p_R0.norm());
    EXPECT_NEAR(p_R0.z(), rect.focal * rect.baseline / disparity, 1e-9 * p_R0.z());
  }
}

TEST(StereoRig, RelativePoseBaselineAndAngle) {
  const StereoRig rig = makeRig(test::opencvLeftCamera(), test::opencvRightCamera(), kT_S0_S1);
  EXPECT_TRUE(rig.isValid());
  EXPECT_LT((rig.T_S0_S1().matrix() - kT_S0_S1.matrix()).norm(), 1e-12);
  EXPECT_NEAR(rig.baseline(), kT_S0_S1.translation().norm(), 1e-12);
  EXPECT_NEAR(rig.relativeRotationAngle(), deg2rad(0.3), 1e-12);
  EXPECT_NEAR(rig.baselineAngleFromX(), std::acos(0.12 / kT_S0_S1.translation().norm()), 1e-12);
  EXPECT_FALSE(rig.isRectified());
  EXPECT_GT(rig.rectificationError(), deg2rad(0.29));
}

TEST(StereoRig, RectifiesAMisalignedRadTanRig) {
  const StereoRig rig = makeRig(test::opencvLeftCamera(), test::opencvRightCamera(), kT_S0_S1);
  const StereoRectification rect = rectifyStereo(rig);
  EXPECT_FALSE(rect.vertical);
  EXPECT_NEAR(rect.baseline, rig.baseline(), 1e-9);
  EXPECT_GT(rect.focal, 300.0);
  EXPECT_EQ(rect.rect0.width, 640);
  checkRectification(rig, rect);
  // Rectified rotations are proper rotations.
  EXPECT_NEAR(rect.R_R0_S0.determinant(), 1.0, 1e-12);
  EXPECT_LT((rect.R_R0_S0 * rect.R_R0_S0.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);

  // Maps: rectified pixel -> raw pixel, consistent with the rectifying rotation.
  ASSERT_EQ(rect.maps0.map_x.size(), cv::Size(640, 480));
  for (const auto& [maps, cam, R] : {std::tuple{&rect.maps0, &rig.cam0, rect.R_R0_S0},
                                     std::tuple{&rect.maps1, &rig.cam1, rect.R_R1_S1}}) {
    const Camera& rect_cam = (cam == &rig.cam0) ? rect.rect0 : rect.rect1;
    for (int v = 40; v < 480; v += 100) {
      for (int u = 40; u < 640; u += 100) {
        const Eigen::Vector2d raw(maps->map_x.at<float>(v, u), maps->map_y.at<float>(v, u));
        Eigen::Vector3d ray;
        ASSERT_TRUE(cam->unproject(raw, &ray));
        Eigen::Vector2d uv;
        ASSERT_TRUE(rect_cam.project(R * ray, &uv));
        EXPECT_LT((uv - Eigen::Vector2d(u, v)).norm(), 1e-3);
      }
    }
  }
}

TEST(StereoRig, RectifiesAMisalignedFisheyeRig) {
  const StereoRig rig = makeRig(test::wideFisheyeCamera(), test::wideFisheyeCamera(), kT_S0_S1);
  StereoRectifyOptions opt;
  opt.compute_maps = false;
  const StereoRectification rect = rectifyStereo(rig, opt);
  EXPECT_NEAR(rect.baseline, rig.baseline(), 1e-9);
  EXPECT_TRUE(rect.maps0.map_x.empty());
  checkRectification(rig, rect);
}

TEST(StereoRig, IdealRigIsAlreadyRectified) {
  const Camera cam = Camera::pinhole(640, 480, 500, 500, 319.5, 239.5);
  const StereoRig rig = makeRig(cam, cam, SE3d(Eigen::Matrix3d::Identity(), {0.1, 0, 0}));
  EXPECT_TRUE(rig.isRectified());
  EXPECT_NEAR(rig.rectificationError(), 0.0, 1e-12);
  EXPECT_NEAR(rig.baseline(), 0.1, 1e-15);
  const StereoRectification rect = rectifyStereo(rig);
  EXPECT_LT((rect.R_R0_S0 - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_LT((rect.R_R1_S1 - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(rect.baseline, 0.1, 1e-12);
  checkRectification(rig, rect);
}

TEST(StereoRig, InvalidRigsAreRejected) {
  std::string why;
  StereoRig rig = makeRig(test::opencvLeftCamera(), test::tumviFisheyeCamera(), kT_S0_S1);
  EXPECT_THROW(rectifyStereo(rig), InvalidArgument);  // mixed models
  rig = makeRig(test::opencvLeftCamera(), test::opencvLeftCamera(), SE3d());
  EXPECT_FALSE(rig.isValid(&why));
  EXPECT_NE(why.find("baseline"), std::string::npos);
  EXPECT_THROW(rectifyStereo(rig), InvalidArgument);
  rig = makeRig(Camera(), test::opencvLeftCamera(), kT_S0_S1);
  EXPECT_FALSE(rig.isValid(&why));
  EXPECT_NE(why.find("cam0"), std::string::npos);
  rig = makeRig(test::opencvLeftCamera(), test::opencvLeftCamera(), kT_S0_S1);
  StereoRectifyOptions opt;
  opt.alpha = 2.0;
  EXPECT_THROW(rectifyStereo(rig, opt), InvalidArgument);
}

}  // namespace
}  // namespace agrivo
