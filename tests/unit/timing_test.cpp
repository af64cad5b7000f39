// Stage statistics and angle helpers.
#include <gtest/gtest.h>

#include <cmath>

#include "faep/common/timing.h"
#include "faep/common/types.h"

TEST(StageTimingLog, MeanNearestRankP95AndMax) {
  faep::StageTimingLog log;
  for (int i = 1; i <= 20; ++i) log.add("tour", i);
  const auto s = log.summary().at("tour");
  EXPECT_DOUBLE_EQ(s.mean_ms, 10.5);
  EXPECT_DOUBLE_EQ(s.p95_ms, 19.0);  // rank ceil(0.95 * 20) = 19
  EXPECT_DOUBLE_EQ(s.max_ms, 20.0);
  EXPECT_EQ(s.count, 20);
}

TEST(StageTimingLog, LatestIsEachStagesLastSample) {
  faep::StageTimingLog log;
  log.add({{"tour", 3.0}, {"refine", 1.0}});
  log.add({{"tour", 5.0}});
  const faep::StageTimes last = log.latest();
  EXPECT_DOUBLE_EQ(last.at("tour"), 5.0);
  EXPECT_DOUBLE_EQ(last.at("refine"), 1.0);
  EXPECT_EQ(last.size(), 2u);
}

TEST(Angles, WrapAndDistance) {
  EXPECT_NEAR(faep::wrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(faep::wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(faep::angleDistance(0.1, 2 * M_PI - 0.1), 0.2, 1e-12);
}
