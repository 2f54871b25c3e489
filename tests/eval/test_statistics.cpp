#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "agrivo/eval/statistics.h"

namespace agrivo {
namespace {

TEST(Statistics, KnownValues) {
  const std::vector<double> e{1.0, 2.0, 3.0, 4.0};
  const ErrorStatistics s = computeStatistics(e);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std (numpy ddof = 0)
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(Statistics, OddCountMedianIsMiddleValue) {
  const std::vector<double> e{5.0, 1.0, 3.0};
  EXPECT_DOUBLE_EQ(computeStatistics(e).median, 3.0);
}

TEST(Statistics, EmptyIsAllZero) {
  const ErrorStatistics s = computeStatistics(std::vector<double>{});
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.rmse, 0.0);
  EXPECT_EQ(s.max, 0.0);
}

}  // namespace
}  // namespace agrivo
