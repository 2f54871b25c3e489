#include <gtest/gtest.h>

#include <random>

#include "agrivo/geometry/angles.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {
namespace {
SE3d randomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  SE3d::Vector6d xi;
  for (int i = 0; i < 6; ++i) xi[i] = n(rng);
  return SE3d::exp(xi);
}
void expectNear(const SE3d& a, const SE3d& b, double tol = 1e-9) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << a.matrix() << "\n vs \n" << b.matrix();
}
}  // namespace

TEST(SE3, ComposeInverseIsIdentity) {
  std::mt19937 rng(1);
  for (int i = 0; i < 50; ++i) {
    const SE3d T = randomPose(rng);
    expectNear(T * T.inverse(), SE3d());
    expectNear(T.inverse() * T, SE3d());
  }
}

TEST(SE3, ComposeMatchesMatrices) {
  std::mt19937 rng(2);
  const SE3d A = randomPose(rng), B = randomPose(rng);
  EXPECT_LT(((A * B).matrix() - A.matrix() * B.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::Vector3d p(0.3, -1.0, 2.0);
  EXPECT_LT(((A * B) * p - A * (B * p)).norm(), 1e-12);
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const SE3d T = randomPose(rng);
    expectNear(SE3d::exp(T.log()), T, 1e-9);
  }
  // Pure translation and tiny rotations.
  SE3d::Vector6d xi;
  xi << 1, 2, 3, 1e-10, 0, 0;
  EXPECT_LT((SE3d::exp(xi).log() - xi).norm(), 1e-12);
}

TEST(SE3, YawAndRollPitchYaw) {
  const SE3d T = SE3d::fromRollPitchYaw(0.1, -0.2, 2.5, {1, 2, 3});
  const Eigen::Vector3d rpy = T.rollPitchYaw();
  EXPECT_NEAR(rpy[0], 0.1, 1e-12);
  EXPECT_NEAR(rpy[1], -0.2, 1e-12);
  EXPECT_NEAR(rpy[2], 2.5, 1e-12);
  EXPECT_NEAR(T.yaw(), 2.5, 1e-12);
  EXPECT_NEAR(SE3d::fromYaw(-3.0).yaw(), -3.0, 1e-12);
  EXPECT_NEAR(SE3d::fromYaw(0.7).rotationAngle(), 0.7, 1e-12);
}

TEST(SE3, QuaternionAndMatrixConversions) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  const SE3d T(q, {4, 5, 6});
  expectNear(SE3d::fromMatrix(T.matrix()), T);
  expectNear(SE3d::fromMatrix3x4(T.matrix3x4()), T);
  EXPECT_NEAR(std::fabs(T.quaternion().dot(q)), 1.0, 1e-12);
  // A slightly non-orthonormal rotation is projected to the nearest rotation.
  Eigen::Matrix4d M = T.matrix();
  M(0, 0) += 1e-6;
  EXPECT_NEAR((SE3d::fromMatrix(M).rotation() * SE3d::fromMatrix(M).rotation().transpose() -
               Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

TEST(SE3, InterpolateEndsAndMiddle) {
  const SE3d a = SE3d::fromYaw(0.0, {0, 0, 0});
  const SE3d b = SE3d::fromYaw(1.0, {2, 0, 0});
  expectNear(interpolate(a, b, 0.0), a);
  expectNear(interpolate(a, b, 1.0), b);
  const SE3d m = interpolate(a, b, 0.5);
  EXPECT_NEAR(m.yaw(), 0.5, 1e-12);
  EXPECT_NEAR(m.translation().x(), 1.0, 1e-12);
}

TEST(Angles, Normalize) {
  EXPECT_NEAR(normalizeAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(normalizeAngle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(normalizeAngle(0.5 + 4 * kPi), 0.5, 1e-12);
  EXPECT_NEAR(rad2deg(deg2rad(33.0)), 33.0, 1e-12);
}

}  // namespace agrivo
