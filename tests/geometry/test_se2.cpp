#include <gtest/gtest.h>

#include "agrivo/geometry/angles.h"
#include "agrivo/geometry/se2.h"

namespace agrivo {

TEST(SE2, ComposeInverse) {
  const SE2d a(1.0, 2.0, 0.5), b(-0.3, 0.7, 2.9);
  const SE2d i = a * a.inverse();
  EXPECT_NEAR(i.x(), 0, 1e-12);
  EXPECT_NEAR(i.y(), 0, 1e-12);
  EXPECT_NEAR(i.theta(), 0, 1e-12);
  EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR((a * b).theta(), normalizeAngle(3.4), 1e-12);  // wraps
}

TEST(SE2, MatchesSE3Lift) {
  const SE2d a(1.0, 2.0, 0.5), b(-0.3, 0.7, -2.0);
  const SE3d ab = a.toSE3() * b.toSE3();
  const SE2d ab2 = SE2d::fromSE3(ab);
  EXPECT_NEAR(ab2.x(), (a * b).x(), 1e-12);
  EXPECT_NEAR(ab2.y(), (a * b).y(), 1e-12);
  EXPECT_NEAR(ab2.theta(), (a * b).theta(), 1e-12);
}

TEST(SE2, ExpLog) {
  const Eigen::Vector3d xi(0.4, -0.1, 0.8);
  EXPECT_LT((SE2d::exp(xi).log() - xi).norm(), 1e-12);
  // Driving 1 m along an arc of 90 deg: radius 2/pi.
  const SE2d T = SE2d::exp({1.0, 0.0, kPi / 2});
  EXPECT_NEAR(T.x(), 2.0 / kPi, 1e-12);
  EXPECT_NEAR(T.y(), 2.0 / kPi, 1e-12);
}

TEST(SE2, InterpolateTakesShortArc) {
  const SE2d a(0, 0, deg2rad(170)), b(2, 0, deg2rad(-170));
  const SE2d m = interpolate(a, b, 0.5);
  EXPECT_NEAR(std::fabs(m.theta()), kPi, 1e-12);
  EXPECT_NEAR(m.x(), 1.0, 1e-12);
}

}  // namespace agrivo
