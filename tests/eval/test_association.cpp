#include <gtest/gtest.h>

#include "agrivo/eval/association.h"
#include "eval_test_util.h"

namespace agrivo {
namespace {

TEST(Association, NearestStampWithinMaxDiff) {
  const Trajectory gt = test::makeDrive(100, 1.0, 0.0, 100.0);  // 100 Hz
  Trajectory est;
  // est at 10 Hz, 3 ms late: every est pose matches the gt pose 3 ms earlier.
  for (std::size_t i = 0; i < 10; ++i)
    est.poses.push_back({gt[i * 10].t_ns + 3'000'000, gt[i * 10].T_w_b});
  const AssociatedTrajectories a = associateByTime(gt, est);
  ASSERT_EQ(a.size(), 10u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.gt_index[k], k * 10);
    EXPECT_EQ(a.est_index[k], k);
  }
  AssociationOptions strict;
  strict.max_diff_s = 0.002;
  EXPECT_EQ(associateByTime(gt, est, strict).size(), 0u);
}

TEST(Association, OffsetShiftsTheEstimate) {
  const Trajectory gt = test::makeDrive(50, 1.0, 0.0, 10.0);
  Trajectory est = gt;
  for (auto& p : est.poses) p.t_ns += 550'000'000;  // 0.55 s late
  EXPECT_EQ(associateByTime(gt, est).size(), 0u);
  AssociationOptions o;
  o.offset_s = -0.55;
  const AssociatedTrajectories a = associateByTime(gt, est, o);
  ASSERT_EQ(a.size(), 50u);
  EXPECT_EQ(a.gt_index[7], 7u);
  EXPECT_EQ(a.est_index[7], 7u);
  // Same when the estimate is the longer one.
  Trajectory gt_short;
  gt_short.poses.assign(gt.poses.begin(), gt.poses.begin() + 20);
  const AssociatedTrajectories b = associateByTime(gt_short, est, o);
  ASSERT_EQ(b.size(), 20u);
  EXPECT_EQ(b.est_index[19], 19u);
}

TEST(Association, ByFrameIdSkipsMissingFrames) {
  const Trajectory gt = test::makeDrive(10);
  std::vector<std::int64_t> gt_ids;
  for (std::int64_t i = 0; i < 10; ++i) gt_ids.push_back(i);
  const Trajectory est{{gt[2], gt[3], gt[7]}};
  const AssociatedTrajectories a = associateByFrameId(gt, gt_ids, est, {2, 3, 7});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.gt_index[2], 7u);
  EXPECT_EQ(a.est_index[2], 2u);
}

}  // namespace
}  // namespace agrivo
