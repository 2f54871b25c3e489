#include <gtest/gtest.h>

#include "agrivo/core/time.h"

namespace agrivo {

TEST(Time, FormatKeepsAllNanosecondDigits) {
  EXPECT_EQ(formatSecondsNs(1403715273262142976), "1403715273.262142976");
  EXPECT_EQ(formatSecondsNs(0), "0.000000000");
  EXPECT_EQ(formatSecondsNs(5), "0.000000005");
  EXPECT_EQ(formatSecondsNs(-1500000000), "-1.500000000");
}

TEST(Time, ParseIsExactUpToNineDigits) {
  EXPECT_EQ(parseSecondsToNs("1403715273.262142976"), 1403715273262142976);
  EXPECT_EQ(parseSecondsToNs("12.5"), 12'500'000'000);
  EXPECT_EQ(parseSecondsToNs("  7 "), 7'000'000'000);
  EXPECT_EQ(parseSecondsToNs("-0.25"), -250'000'000);
  EXPECT_EQ(parseSecondsToNs("1e-3"), 1'000'000);
  EXPECT_EQ(parseSecondsToNs("1.0000000001"), 1'000'000'000);  // rounded via double
}

TEST(Time, ParseRejectsGarbage) {
  EXPECT_FALSE(parseSecondsToNs(""));
  EXPECT_FALSE(parseSecondsToNs("abc"));
  EXPECT_FALSE(parseSecondsToNs("1.2.3"));
  EXPECT_FALSE(parseSecondsToNs("nan"));
  EXPECT_FALSE(parseSecondsToNs("inf"));
  EXPECT_FALSE(parseSecondsToNs("."));
}

TEST(Time, RoundTripThroughFormat) {
  for (TimeNs t : {TimeNs{1}, TimeNs{999'999'999}, TimeNs{1'000'000'000}, TimeNs{1317384588915486880}})
    EXPECT_EQ(parseSecondsToNs(formatSecondsNs(t)), t);
}

TEST(Time, SecondsConversions) {
  EXPECT_EQ(secondsToNs(1.5), 1'500'000'000);
  EXPECT_DOUBLE_EQ(nsToSeconds(2'250'000'000), 2.25);
}

}  // namespace agrivo
