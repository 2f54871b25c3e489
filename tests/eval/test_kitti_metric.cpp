#include <gtest/gtest.h>

#include "agrivo/eval/kitti_metric.h"
#include "agrivo/geometry/angles.h"
#include "eval_test_util.h"

namespace agrivo {
namespace {

std::vector<std::int64_t> iota(std::size_t n, std::int64_t first = 0) {
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < n; ++i) ids.push_back(first + static_cast<std::int64_t>(i));
  return ids;
}

TEST(KittiMetric, SubSequencesFollowTheDevkit) {
  // Straight at exactly 1 m per frame, no z wave: 0..250 m.
  Trajectory gt;
  for (int i = 0; i <= 250; ++i)
    gt.poses.push_back({i, SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(i, 0, 0))});
  KittiMetricOptions o;
  const KittiMetricResult perfect = computeKittiMetric(gt, gt, iota(gt.size()), o);
  // last frame = first frame with dist > dist(first) + L, i.e. first + L + 1 (<= 250):
  // L = 100: first = 0..140 step 10 (15), L = 200: first = 0..40 (5).
  ASSERT_EQ(perfect.segments.size(), 20u);
  EXPECT_EQ(perfect.segments[0].last_frame, 101);
  EXPECT_EQ(perfect.length_count[0], 15u);
  EXPECT_EQ(perfect.length_count[1], 5u);
  EXPECT_EQ(perfect.translation_percent, 0.0);

  // Estimate 1 % too long.
  Trajectory est;
  for (const auto& p : gt.poses) est.poses.push_back({p.t_ns, p.T_w_b});
  const KittiMetricResult scaled = [&] {
    Trajectory e = est;
    for (auto& p : e.poses) p.T_w_b.translation() *= 1.01;
    return computeKittiMetric(gt, e, iota(gt.size()), o);
  }();
  // |t(E)| = |(1.01 - 1) * (L + 1)| per segment of true length L + 1.
  double expected = 0.0;
  for (const auto& s : scaled.segments) expected += 0.01 * (s.length_m + 1.0) / s.length_m;
  EXPECT_NEAR(scaled.translation_percent, 100.0 * expected / 20.0, 1e-9);
}

TEST(KittiMetric, OnlyListedFramesAreUsed) {
  const Trajectory gt = test::makeDrive(2000, 1.0, 0.01, 10.0);
  // Estimate missing the first 12 frames: sub-sequences can start at 20, 30, ...
  Trajectory est{{gt.poses.begin() + 12, gt.poses.end()}};
  const KittiMetricResult r = computeKittiMetric(gt, est, iota(est.size(), 12));
  ASSERT_FALSE(r.segments.empty());
  EXPECT_EQ(r.segments.front().first_frame, 20);
  EXPECT_NEAR(r.translation_percent, 0.0, 1e-9);
}

TEST(KittiOdometry, RecoversSim3AndMatchesAte) {
  const Trajectory gt = test::makeDrive(1500, 1.0, 0.01, 10.0);
  Trajectory est = gt.relativeToFirst();
  for (auto& p : est.poses) p.T_w_b.translation() *= 0.5;  // monocular: wrong scale
  const auto r = evaluateKittiOdometry(gt, est, iota(est.size()), AlignmentMethod::kSim3);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->alignment.scale, 2.0, 1e-9);
  EXPECT_LT(r->ate_rmse_m, 1e-9);
  EXPECT_LT(r->kitti.translation_percent, 1e-6);
  EXPECT_LT(r->rpe_translation_mean_m, 1e-9);
}

}  // namespace
}  // namespace agrivo
