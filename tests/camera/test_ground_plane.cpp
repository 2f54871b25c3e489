// Ground plane: pixel <-> ground point, known answers for forward and downward cameras, tilted
// and raised planes, and the plane-induced homography between two vehicle poses.
#include <gtest/gtest.h>

#include <cmath>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "test_cameras.h"

namespace agrivo {
namespace {

// 640x480, f ~ 600 px, on a mast 0.9 m high, 0.2 m ahead of the body origin, 20 deg down.
const Camera kForwardCam = Camera::pinhole(640, 480, 600.0, 602.0, 319.5, 239.5);
const SE3d kForwardMount = cameraMountPose(0.2, 0.0, 0.9, deg2rad(20.0));

TEST(GroundPlane, DefaultIsZEqualsZero) {
  const GroundPlane g;
  EXPECT_EQ(g.n_B, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(g.d, 0.0);
  EXPECT_DOUBLE_EQ(g.signedDistance({1, 2, 0.3}), 0.3);
}

TEST(GroundPlane, ConstructorNormalises) {
  const GroundPlane g(Eigen::Vector3d(0, 0, 2), 0.4);
  EXPECT_TRUE(g.n_B.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_DOUBLE_EQ(g.d, 0.2);
  EXPECT_THROW(GroundPlane(Eigen::Vector3d::Zero(), 0.0), InvalidArgument);
  EXPECT_THROW(GroundPlane(Eigen::Vector3d::UnitZ(), std::nan("")), InvalidArgument);
}

TEST(GroundPlane, AtHeightAndTilt) {
  const GroundPlane raised = GroundPlane::atHeight(0.1);
  EXPECT_DOUBLE_EQ(raised.signedDistance({5, -3, 0.1}), 0.0);
  const double pitch = deg2rad(10.0), roll = deg2rad(-4.0);
  const GroundPlane slope = GroundPlane::fromRollPitch(0.0, pitch);
  // pitch > 0: z = -tan(pitch) x.
  EXPECT_NEAR(slope.signedDistance({2.0, 0.7, -2.0 * std::tan(pitch)}), 0.0, 1e-15);
  const GroundPlane side = GroundPlane::fromRollPitch(roll, 0.0, 0.05);
  // roll: z = z0 + tan(roll) y.
  EXPECT_NEAR(side.signedDistance({1.0, 2.0, 0.05 + 2.0 * std::tan(roll)}), 0.0, 1e-15);
  const GroundPlane both = GroundPlane::fromRollPitch(roll, pitch, 0.05);
  EXPECT_NEAR(both.n_B.norm(), 1.0, 1e-15);
  EXPECT_NEAR(both.signedDistance({0, 0, 0.05}), 0.0, 1e-15);
  EXPECT_NEAR(both.n_B.x(), std::sin(pitch) * std::cos(roll), 1e-15);
  EXPECT_NEAR(both.n_B.y(), -std::sin(roll), 1e-15);
}

TEST(GroundPlane, ExpressInCamera) {
  Eigen::Vector3d n_S;
  double d_S = 0.0;
  GroundPlane().expressIn(kForwardMount, &n_S, &d_S);
  EXPECT_NEAR(d_S, -0.9, 1e-15);  // minus the camera height
  // The camera's optical axis points 20 degrees below the horizon: n_S . z_S = -sin(20 deg).
  EXPECT_NEAR(n_S.z(), -std::sin(deg2rad(20.0)), 1e-15);
  EXPECT_NEAR(n_S.norm(), 1.0, 1e-15);
}

TEST(GroundPlane, CameraMountPose) {
  const SE3d down = cameraMountPose(0.1, 0.0, 0.453, deg2rad(90.0));
  const Eigen::Matrix3d R = down.rotation();
  EXPECT_TRUE(R.col(2).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));  // looks down
  EXPECT_TRUE(R.col(0).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));  // image right = body right
  EXPECT_TRUE(R.col(1).isApprox(-Eigen::Vector3d::UnitX(), 1e-12));  // image down = backwards
  const SE3d fwd = cameraMountPose(0, 0, 1, 0.0, deg2rad(90.0));     // looking left
  EXPECT_TRUE(fwd.rotation().col(2).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(GroundPlane, PrincipalRayOfForwardCameraHitsKnownPoint) {
  const auto p = pixelToGround(kForwardCam, kForwardMount, {319.5, 239.5});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 0.2 + 0.9 / std::tan(deg2rad(20.0)), 1e-12);
  EXPECT_NEAR(p->y(), 0.0, 1e-12);
  EXPECT_NEAR(p->z(), 0.0, 1e-12);
}

TEST(GroundPlane, KnownGroundPointLandsAtItsPixel) {
  // Ground point (3.0, 0.5, 0): relative to the camera (2.8, 0.5, -0.9) in the body frame.
  // Camera axes in the body frame: x_S = -y_B, y_S = (-sin a, 0, -cos a), z_S = (cos a, 0, -sin a).
  const double a = deg2rad(20.0);
  const double X = -0.5, Y = -2.8 * std::sin(a) + 0.9 * std::cos(a),
               Z = 2.8 * std::cos(a) + 0.9 * std::sin(a);
  const Eigen::Vector2d expected(319.5 + 600.0 * X / Z, 239.5 + 602.0 * Y / Z);
  const auto uv = groundToPixel(kForwardCam, kForwardMount, {3.0, 0.5, 0.0});
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR((*uv - expected).norm(), 0.0, 1e-9);
  const auto back = pixelToGround(kForwardCam, kForwardMount, expected);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR((*back - Eigen::Vector3d(3.0, 0.5, 0.0)).norm(), 0.0, 1e-9);
}

TEST(GroundPlane, PixelGroundPixelRoundTrip) {
  // Pinhole and a distorted camera, over every 8th pixel below the horizon.
  for (const Camera& cam : {kForwardCam, test::opencvLeftCamera()}) {
    int hits = 0, misses = 0;
    for (int v = 0; v < cam.height; v += 8) {
      for (int u = 0; u < cam.width; u += 8) {
        const Eigen::Vector2d uv(u, v);
        const auto p = pixelToGround(cam, kForwardMount, uv);
        if (!p) {
          ++misses;
          continue;
        }
        ++hits;
        EXPECT_NEAR(p->z(), 0.0, 1e-9);
        EXPECT_GT(p->x(), 0.2);  // ahead of the camera
        const auto uv2 = groundToPixel(cam, kForwardMount, *p);
        ASSERT_TRUE(uv2.has_value());
        EXPECT_LT((*uv2 - uv).norm(), 1e-6);
      }
    }
    EXPECT_GT(hits, 3000);
    EXPECT_GT(misses, 0);  // the top rows look above the horizon
  }
}

TEST(GroundPlane, AboveTheHorizonMisses) {
  // Horizon: 600 * tan(20 deg) = 218.4 px above the principal point, i.e. row 21.1.
  EXPECT_FALSE(pixelToGround(kForwardCam, kForwardMount, {319.5, 0.0}).has_value());
  EXPECT_FALSE(pixelToGround(kForwardCam, kForwardMount, {319.5, 20.0}).has_value());
  EXPECT_TRUE(pixelToGround(kForwardCam, kForwardMount, {319.5, 23.0}).has_value());
  // A camera below a raised plane looking down never sees it.
  EXPECT_FALSE(pixelToGround(kForwardCam, kForwardMount, {319.5, 400.0}, GroundPlane::atHeight(1.0))
                   .has_value());
  // A ray parallel to the plane.
  EXPECT_FALSE(rayToGround(SE3d(), Eigen::Vector3d(1, 0, 0)).has_value());
  // A point behind the camera has no pixel.
  EXPECT_FALSE(groundToPixel(kForwardCam, kForwardMount, {-1.0, 0.0, 0.0}).has_value());
}

TEST(GroundPlane, DownwardCameraSeesTenMillimetreMove) {
  const double h = 0.453, f = 574.0;
  const Camera cam = Camera::pinhole(640, 480, f, f, 319.5, 239.5);
  const SE3d T_BS = cameraMountPose(0.0, 0.0, h, deg2rad(90.0));
  const SE3d T_b1_b2 = SE3d::fromYaw(0.0, Eigen::Vector3d(0.01, 0.0, 0.0));  // 10 mm forward
  const double expected_shift = f * 0.01 / h;                                // 12.671 px
  for (const Eigen::Vector2d& uv1 :
       {Eigen::Vector2d(319.5, 239.5), Eigen::Vector2d(40, 400), Eigen::Vector2d(600, 30)}) {
    const auto p_b1 = pixelToGround(cam, T_BS, uv1);
    ASSERT_TRUE(p_b1.has_value());
    const auto uv2 = groundToPixel(cam, T_BS, T_b1_b2.inverse() * *p_b1);
    ASSERT_TRUE(uv2.has_value());
    // The ground moves backwards in the body frame: down the image (image down = -x_B).
    EXPECT_NEAR(uv2->x() - uv1.x(), 0.0, 1e-9);
    EXPECT_NEAR(uv2->y() - uv1.y(), expected_shift, 1e-9);
  }
  // The same from the homography (a pure translation of the image).
  const Eigen::Matrix3d H = normalizeHomography(groundHomography(cam.K(), T_BS, T_b1_b2));
  Eigen::Matrix3d expected = Eigen::Matrix3d::Identity();
  expected(1, 2) = expected_shift;
  EXPECT_LT((H - expected).norm(), 1e-9);
}

TEST(GroundPlane, RaisedAndTiltedPlanesUnderADownwardCamera) {
  const double h = 0.453, f = 574.0;
  const Camera cam = Camera::pinhole(640, 480, f, f, 319.5, 239.5);
  const SE3d T_BS = cameraMountPose(0.0, 0.0, h, deg2rad(90.0));
  const auto raised = pixelToGround(cam, T_BS, {319.5, 239.5}, GroundPlane::atHeight(0.1));
  ASSERT_TRUE(raised.has_value());
  EXPECT_NEAR((*raised - Eigen::Vector3d(0, 0, 0.1)).norm(), 0.0, 1e-12);
  // Slope z = -tan(p) x seen along the image column through the principal point: a pixel
  // a = (v - cy) / f below the centre looks along (-a, 0, -1); it meets the slope at
  // s = h / (1 + a tan p), x = -a s.
  const double pitch = deg2rad(12.0);
  const GroundPlane slope = GroundPlane::fromRollPitch(0.0, pitch);
  for (double v : {30.0, 239.5, 470.0}) {
    const double a = (v - 239.5) / f;
    const double s = h / (1.0 + a * std::tan(pitch));
    const auto p = pixelToGround(cam, T_BS, {319.5, v}, slope);
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(p->x(), -a * s, 1e-12);
    EXPECT_NEAR(p->z(), h - s, 1e-12);
    EXPECT_NEAR(slope.signedDistance(*p), 0.0, 1e-12);
  }
}

TEST(GroundPlane, HomographyMapsProjectedGroundPoints) {
  const Camera& cam = kForwardCam;
  const std::vector<SE3d> motions = {
      SE3d::fromYaw(deg2rad(5.0), Eigen::Vector3d(0.3, 0.05, 0.0)),
      SE3d::fromRollPitchYaw(deg2rad(1.0), deg2rad(-2.0), deg2rad(-3.0),
                             Eigen::Vector3d(0.2, -0.04, 0.01))};
  const std::vector<GroundPlane> planes = {GroundPlane(), GroundPlane::atHeight(-0.03),
                                           GroundPlane::fromRollPitch(0.02, -0.05, 0.01)};
  for (const SE3d& T_b1_b2 : motions) {
    for (const GroundPlane& plane : planes) {
      const Eigen::Matrix3d H = groundHomography(cam.K(), kForwardMount, T_b1_b2, plane);
      int n = 0;
      for (double x = 1.5; x <= 6.0; x += 0.5) {
        for (double y = -1.5; y <= 1.5; y += 0.5) {
          // A point of the plane (z from the plane equation), seen from both poses.
          const double z = (plane.d - plane.n_B.x() * x - plane.n_B.y() * y) / plane.n_B.z();
          const Eigen::Vector3d p_b1(x, y, z);
          const auto uv1 = groundToPixel(cam, kForwardMount, p_b1);
          const auto uv2 = groundToPixel(cam, kForwardMount, T_b1_b2.inverse() * p_b1);
          if (!uv1 || !uv2) continue;
          const auto mapped = applyHomography(H, *uv1);
          ASSERT_TRUE(mapped.has_value());
          EXPECT_LT((*mapped - *uv2).norm(), 1e-9);
          ++n;
        }
      }
      EXPECT_GT(n, 50);
    }
  }
}

TEST(GroundPlane, EuclideanHomographyIsExactOnThePlane) {
  // p_c2 = H p_c1 (equality, not just up to scale) for points on n . p_c1 = d.
  const SE3d T_c2_c1 = SE3d::fromRollPitchYaw(0.1, -0.2, 0.3, Eigen::Vector3d(0.3, -0.1, 0.2));
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.6, 0.75).normalized();
  const double d = 0.4;
  const Eigen::Matrix3d H = euclideanHomography(T_c2_c1, n, d);
  const Eigen::Vector3d p_c1 =
      Eigen::Vector3d(0.1, 0.2, 0.0) + n * (d - n.dot(Eigen::Vector3d(0.1, 0.2, 0.0)));
  ASSERT_NEAR(n.dot(p_c1), d, 1e-15);
  EXPECT_LT((H * p_c1 - T_c2_c1 * p_c1).norm(), 1e-15);
  EXPECT_THROW(euclideanHomography(T_c2_c1, n, 0.0), InvalidArgument);
  EXPECT_THROW(normalizeHomography(Eigen::Matrix3d::Zero()), InvalidArgument);
  EXPECT_FALSE(applyHomography(Eigen::Matrix3d::Zero(), {1, 2}).has_value());
}

}  // namespace
}  // namespace agrivo
