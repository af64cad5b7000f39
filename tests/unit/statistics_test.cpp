// The benchmark table's statistics on hand numbers.
#include "faep/common/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace faep {
namespace {

TEST(Statistics, MeanSampleStdMaxMin) {
  // Sum 40 over 8 values: mean 5; squared deviations 9+1+1+1+0+0+4+16 = 32; sample std sqrt(32/7).
  const SummaryStats s = summarize({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.count, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.std_dev, std::sqrt(32.0 / 7.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.max, 9.0);
  EXPECT_DOUBLE_EQ(s.min, 2.0);
}

TEST(Statistics, ThreeRunsLikeTheTable) {
  // 110.5, 121.8, 120.2: mean 117.5; deviations -7, 4.3, 2.7; sum of squares 49 + 18.49 + 7.29 = 74.78;
  // sample std sqrt(74.78 / 2) = 6.1147...
  const SummaryStats s = summarize({110.5, 121.8, 120.2});
  EXPECT_NEAR(s.mean, 117.5, 1e-12);
  EXPECT_NEAR(s.std_dev, std::sqrt(74.78 / 2.0), 1e-9);
  EXPECT_DOUBLE_EQ(s.max, 121.8);
  EXPECT_DOUBLE_EQ(s.min, 110.5);
}

TEST(Statistics, OneValueHasZeroStdAndEmptyIsZero) {
  const SummaryStats one = summarize({3.5});
  EXPECT_EQ(one.count, 1);
  EXPECT_DOUBLE_EQ(one.mean, 3.5);
  EXPECT_DOUBLE_EQ(one.std_dev, 0.0);
  EXPECT_DOUBLE_EQ(one.max, 3.5);
  EXPECT_DOUBLE_EQ(one.min, 3.5);
  const SummaryStats none = summarize({});
  EXPECT_EQ(none.count, 0);
  EXPECT_DOUBLE_EQ(none.mean, 0.0);
}

}  // namespace
}  // namespace faep
