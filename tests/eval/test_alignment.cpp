#include <gtest/gtest.h>

#include "agrivo/eval/alignment.h"
#include "agrivo/eval/metrics.h"
#include "eval_test_util.h"

namespace agrivo {
namespace {

TEST(Alignment, Sim3RecoversKnownTransform) {
  const Trajectory gt = test::makeDrive(200);
  const SE3d T = SE3d::fromRollPitchYaw(0.1, -0.2, 0.7, Eigen::Vector3d(3, -2, 1));
  const double s = 0.8;
  Trajectory est;  // est = inverse similarity of gt: p_est = (R^T (p_gt - t)) / s
  for (const auto& p : gt.poses) {
    const SE3d Ti = T.inverse() * p.T_w_b;
    est.poses.push_back({p.t_ns, SE3d(Ti.quaternion(), Ti.translation() / s)});
  }
  const auto a = estimateAlignment(est, gt, AlignmentMethod::kSim3);
  ASSERT_TRUE(a.has_value());
  EXPECT_NEAR(a->scale, s, 1e-9);
  EXPECT_NEAR((a->T_gt_est.translation() - T.translation()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(a->T_gt_est.quaternion().angularDistance(T.quaternion()), 0.0, 1e-9);
  const Trajectory aligned = applyAlignment(est, *a);
  const ApeResult ape = computeApe(gt, aligned);
  EXPECT_LT(ape.translation.max, 1e-9);
  EXPECT_LT(ape.rotation_deg.max, 1e-6);
}

TEST(Alignment, SE3KeepsScale) {
  const Trajectory gt = test::makeDrive(100);
  const SE3d T = SE3d::fromYaw(0.3, Eigen::Vector3d(1, 2, 3));
  const Trajectory est = gt.transformed(T);
  const auto a = estimateAlignment(est, gt, AlignmentMethod::kSE3);
  ASSERT_TRUE(a.has_value());
  EXPECT_DOUBLE_EQ(a->scale, 1.0);
  EXPECT_LT(computeApe(gt, applyAlignment(est, *a)).translation.max, 1e-9);
}

TEST(Alignment, SE2FitsOnlyYawAndXY) {
  const Trajectory gt = test::makeDrive(100);
  const SE3d T = SE3d::fromYaw(-1.1, Eigen::Vector3d(4, -5, 0.7));  // z offset stays
  const Trajectory est = gt.transformed(T.inverse());
  const auto a = estimateAlignment(est, gt, AlignmentMethod::kSE2);
  ASSERT_TRUE(a.has_value());
  EXPECT_NEAR(a->T_gt_est.yaw(), -1.1, 1e-9);
  EXPECT_NEAR(a->T_gt_est.translation().z(), 0.0, 1e-12);
  const Trajectory aligned = applyAlignment(est, *a);
  // Residual is the z offset the planar fit does not model.
  const ApeResult ape = computeApe(gt, aligned);
  EXPECT_NEAR(ape.translation.mean, 0.7, 1e-6);
}

TEST(Alignment, TooFewOrDegeneratePointsGiveNullopt) {
  const Trajectory gt = test::makeDrive(2);
  EXPECT_FALSE(estimateAlignment(gt, gt, AlignmentMethod::kSE3).has_value());
  Trajectory still{{gt[0], gt[0], gt[0], gt[0]}};
  EXPECT_FALSE(estimateAlignment(still, still, AlignmentMethod::kSim3).has_value());
  EXPECT_TRUE(estimateAlignment(gt, gt, AlignmentMethod::kNone).has_value());
}

TEST(Alignment, NamesRoundTrip) {
  for (auto m : {AlignmentMethod::kNone, AlignmentMethod::kSE2, AlignmentMethod::kSE3,
                 AlignmentMethod::kSim3})
    EXPECT_EQ(parseAlignmentMethod(toString(m)), m);
  EXPECT_FALSE(parseAlignmentMethod("7dof").has_value());
}

}  // namespace
}  // namespace agrivo
