#include <gtest/gtest.h>

#include <cmath>

#include "agrivo/odometry/odometry_types.h"

namespace agrivo {
namespace {

TEST(TrackingStatus, Names) {
  EXPECT_EQ(toString(TrackingStatus::kInitializing), "initializing");
  EXPECT_EQ(toString(TrackingStatus::kTracking), "tracking");
  EXPECT_EQ(toString(TrackingStatus::kLost), "lost");
}

TEST(MotionSinceMark, PathLengthAndTurnAreIntegratedFromSteps) {
  MotionSinceMark m;
  SE2d pose(1.0, 2.0, 0.3);
  m.mark(pose);
  EXPECT_EQ(m.distance(), 0.0);
  // A square of side 0.5 m driven counter-clockwise: four sides, four +90 deg turns.
  const SE2d side(0.5, 0.0, M_PI / 2);
  for (int i = 0; i < 4; ++i) {
    pose = pose * side;
    m.add(side, pose);
  }
  EXPECT_NEAR(m.distance(), 2.0, 1e-12);
  EXPECT_NEAR(m.angle(), 2 * M_PI, 1e-12);  // not wrapped
  EXPECT_NEAR(m.displacement(), 0.0, 1e-12);
  m.mark(pose);
  EXPECT_EQ(m.distance(), 0.0);
  EXPECT_EQ(m.angle(), 0.0);
}

}  // namespace
}  // namespace agrivo
