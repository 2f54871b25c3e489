#include <gtest/gtest.h>

#include <cmath>

#include "agrivo/eval/evaluate.h"
#include "agrivo/eval/metrics.h"
#include "agrivo/geometry/angles.h"
#include "eval_test_util.h"

namespace agrivo {
namespace {

Trajectory straightLine(const std::vector<double>& xs) {
  Trajectory t;
  for (std::size_t i = 0; i < xs.size(); ++i)
    t.poses.push_back({static_cast<TimeNs>(i) * 100'000'000,
                       SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(xs[i], 0, 0))});
  return t;
}

TEST(RpePairs, FramesConsecutiveAndAllPairs) {
  const Trajectory t = test::makeDrive(10);
  RpeOptions o;
  o.delta = 3;
  EXPECT_EQ(selectRpePairs(t, o), (std::vector<IdPair>{{0, 3}, {3, 6}, {6, 9}}));
  o.all_pairs = true;
  EXPECT_EQ(selectRpePairs(t, o).size(), 7u);
  EXPECT_EQ(selectRpePairs(t, o).back(), IdPair(6, 9));
}

TEST(RpePairs, MetersFollowEvoPathSemantics) {
  // Path steps 0.4 m: cumulative 0, .4, .8, 1.2, 1.6, 2.0, 2.4, 2.8
  const Trajectory t = straightLine({0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8, 3.2, 3.6});
  RpeOptions o;
  o.delta = 1.0;
  o.unit = DeltaUnit::kMeters;
  // evo: ids where the accumulated path reaches delta, then restart: 3 (1.2), 6 (1.2), 9 (1.2);
  // pose 0 is not an id.
  EXPECT_EQ(selectRpePairs(t, o), (std::vector<IdPair>{{3, 6}, {6, 9}}));
  o.all_pairs = true;
  o.delta = 0.8;
  const auto all = selectRpePairs(t, o);
  ASSERT_EQ(all.size(), 8u);
  EXPECT_EQ(all.front(), IdPair(0, 2));
  EXPECT_EQ(all.back(), IdPair(7, 9));
}

TEST(RpePairs, SecondsStartAtFirstPose) {
  const Trajectory t = test::makeDrive(25, 1.0, 0.0, 10.0);  // 0.1 s apart
  RpeOptions o;
  o.delta = 1.0;
  o.unit = DeltaUnit::kSeconds;
  EXPECT_EQ(selectRpePairs(t, o), (std::vector<IdPair>{{0, 10}, {10, 20}}));
}

TEST(Rpe, ScaleErrorShowsInTranslation) {
  const Trajectory gt = test::makeDrive(101, 1.0, 0.0, 10.0);  // straight, 0.1 m per pose
  Trajectory est = gt;
  for (auto& p : est.poses) p.T_w_b.translation() *= 1.1;  // 10 % too long
  RpeOptions o;
  o.delta = 10;
  const RpeResult r = computeRpe(gt, est, o);
  ASSERT_EQ(r.pairs.size(), 10u);
  // Each pair: 1 m of GT travel (plus the z wave), 10 % of the relative translation.
  for (std::size_t k = 0; k < r.pairs.size(); ++k) {
    const auto [i, j] = r.pairs[k];
    const double rel = (gt[j].T_w_b.translation() - gt[i].T_w_b.translation()).norm();
    EXPECT_NEAR(r.translation_errors[k], 0.1 * rel, 1e-12);
  }
  EXPECT_NEAR(r.rotation_deg.max, 0.0, 1e-9);
}

TEST(Endpoint, HeadingAndPositionDrift) {
  const Trajectory gt = test::makeDrive(201, 0.5, 0.02, 10.0);
  // Estimate in another world frame, with its final pose off by 0.3 m and 2 deg.
  Trajectory est = gt.transformed(SE3d::fromYaw(1.0, Eigen::Vector3d(5, 5, 0)));
  const SE3d bias = SE3d::fromYaw(deg2rad(2.0), Eigen::Vector3d(0.3, 0, 0));
  est.poses.back().T_w_b = est.poses.back().T_w_b * bias;
  const EndpointResult e = computeEndpointError(gt, est);
  EXPECT_NEAR(e.position_error_m, 0.3, 1e-9);
  EXPECT_NEAR(e.heading_error_deg, 2.0, 1e-9);
  EXPECT_NEAR(e.rotation_error_deg, 2.0, 1e-9);
  EXPECT_NEAR(e.gt_path_length_m, gt.pathLength(), 1e-12);
  EXPECT_NEAR(e.position_error_percent, 100.0 * 0.3 / gt.pathLength(), 1e-9);
  EXPECT_NEAR(e.planar_error_m, 0.3, 1e-9);  // the offset is horizontal
}

TEST(Endpoint, PlanarErrorLeavesOutTheHeight) {
  const Trajectory gt = test::makeDrive(201, 0.5, 0.02, 10.0);
  Trajectory est = gt;
  // The final pose 0.04 m too high and 0.03 m off sideways (in its own frame, yaw only).
  est.poses.back().T_w_b = est.poses.back().T_w_b * SE3d::fromYaw(0.0, Eigen::Vector3d(0, 0.03, 0.04));
  const EndpointResult e = computeEndpointError(gt, est);
  EXPECT_NEAR(e.position_error_m, 0.05, 1e-9);
  EXPECT_NEAR(e.planar_error_m, 0.03, 1e-9);
  EXPECT_NEAR(e.planar_error_percent, 100.0 * 0.03 / gt.pathLength(), 1e-9);
}

TEST(Evaluate, AlignNoneComparesMotionFromTheFirstPose) {
  const Trajectory gt = test::makeDrive(300, 1.0, 0.03, 10.0);
  // The estimate starts at the identity (agrivo's convention), the GT elsewhere.
  const Trajectory est = gt.relativeToFirst();
  const Trajectory gt_moved = gt.transformed(SE3d::fromYaw(0.4, Eigen::Vector3d(10, 20, 1)));
  const EvaluationResult r = evaluateTrajectories(gt_moved, {}, est, {});
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.num_pairs, 300u);
  EXPECT_LT(r.ape.translation.max, 1e-9);
  EXPECT_LT(r.rpe.translation.max, 1e-9);
  EXPECT_LT(r.endpoint.position_error_m, 1e-9);
  EXPECT_FALSE(r.kitti.has_value());  // 30 m < 100 m
}

TEST(Evaluate, ReportsNoAssociationAsFailure) {
  const Trajectory gt = test::makeDrive(10);
  Trajectory est = gt;
  for (auto& p : est.poses) p.t_ns += 5'000'000'000;
  const EvaluationResult r = evaluateTrajectories(gt, {}, est, {});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("matching time stamps"), std::string::npos);
}

TEST(Evaluate, KittiMetricForLongRuns) {
  const Trajectory gt = test::makeDrive(1500, 1.0, 0.01, 10.0);  // 150 m
  Trajectory est = gt;
  for (auto& p : est.poses) p.T_w_b.translation() *= 1.02;  // 2 % scale error
  EvaluationOptions o;
  const EvaluationResult r = evaluateTrajectories(gt, {}, est, {}, o);
  ASSERT_TRUE(r.ok);
  ASSERT_TRUE(r.kitti.has_value());
  EXPECT_GT(r.kitti->segments.size(), 0u);
  // |t(E)| = 0.02 * chord(f, l) for each sub-sequence.
  double expected = 0.0;
  for (const auto& seg : r.kitti->segments)
    expected += 0.02 *
                (gt[static_cast<std::size_t>(seg.last_frame)].T_w_b.translation() -
                 gt[static_cast<std::size_t>(seg.first_frame)].T_w_b.translation())
                    .norm() /
                seg.length_m;
  EXPECT_NEAR(r.kitti->translation_percent,
              100.0 * expected / static_cast<double>(r.kitti->segments.size()), 1e-9);
  EXPECT_NEAR(r.kitti->rotation_deg_per_100m, 0.0, 1e-6);
  // Sim(3) alignment removes the scale error.
  o.alignment = AlignmentMethod::kSim3;
  const EvaluationResult s = evaluateTrajectories(gt, {}, est, {}, o);
  ASSERT_TRUE(s.ok);
  EXPECT_NEAR(s.alignment.scale, 1.0 / 1.02, 1e-9);
  EXPECT_LT(s.ape.translation.max, 1e-9);
  EXPECT_LT(s.kitti->translation_percent, 1e-6);
}

}  // namespace
}  // namespace agrivo
