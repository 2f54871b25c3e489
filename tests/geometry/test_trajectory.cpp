#include <gtest/gtest.h>

#include "agrivo/geometry/trajectory.h"

namespace agrivo {

TEST(Trajectory, PathLengthAndStamps) {
  Trajectory tr;
  tr.poses = {{0, SE3d()}, {10, SE3d::fromYaw(0, {3, 0, 0})}, {20, SE3d::fromYaw(0, {3, 4, 0})}};
  EXPECT_DOUBLE_EQ(tr.pathLength(), 7.0);
  EXPECT_FALSE(tr.firstNonIncreasingStamp());
  tr.poses.push_back({20, SE3d()});
  EXPECT_EQ(tr.firstNonIncreasingStamp(), 3u);
}

TEST(Trajectory, PoseAtInterpolates) {
  Trajectory tr;
  tr.poses = {{100, SE3d::fromYaw(0.0, {0, 0, 0})}, {200, SE3d::fromYaw(1.0, {1, 0, 0})}};
  EXPECT_FALSE(tr.poseAt(99));
  EXPECT_FALSE(tr.poseAt(201));
  const auto p = tr.poseAt(125);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->translation().x(), 0.25, 1e-12);
  EXPECT_NEAR(p->yaw(), 0.25, 1e-12);
}

TEST(Trajectory, RelativeToFirstStartsAtIdentity) {
  Trajectory tr;
  tr.poses = {{0, SE3d::fromYaw(1.0, {5, 5, 0})}, {1, SE3d::fromYaw(1.0, {5, 6, 0})}};
  const Trajectory r = tr.relativeToFirst();
  EXPECT_LT((r[0].T_w_b.matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
  // Moving +y in world while heading 1 rad: in the first body frame that is (sin 1, cos 1).
  EXPECT_NEAR(r[1].T_w_b.translation().x(), std::sin(1.0), 1e-12);
  EXPECT_NEAR(r[1].T_w_b.translation().y(), std::cos(1.0), 1e-12);
}

}  // namespace agrivo
