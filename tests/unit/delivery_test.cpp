// DeliveryEstimator (service/delivery.h): lags from the vehicle's read reports, the charged delivery
// time (floor, 3 x the largest recent lag, cap), late arrivals, repeats and unknown ids.
#include <gtest/gtest.h>

#include "faep/service/delivery.h"

namespace faep::service {
namespace {

TEST(DeliveryEstimator, FloorUntilTheFirstReport) {
  DeliveryEstimator d(0.1, 2.0);
  EXPECT_DOUBLE_EQ(d.deliveryS(), 0.1);
  d.sent(1, 10.0, 10.2);
  EXPECT_DOUBLE_EQ(d.deliveryS(), 0.1);
  EXPECT_DOUBLE_EQ(d.lagMaxS(), 0.0);
}

TEST(DeliveryEstimator, ThreeTimesTheLargestLagWithinFloorAndCap) {
  DeliveryEstimator d(0.1, 2.0);
  d.sent(1, 10.0, 10.2);
  d.sent(2, 11.0, 11.2);
  d.sent(3, 12.0, 12.2);
  EXPECT_TRUE(d.received(1, 10.02));  // lag 0.02: 3 x 0.02 = 0.06 < floor
  EXPECT_NEAR(d.deliveryS(), 0.1, 1e-12);
  EXPECT_TRUE(d.received(2, 11.15));  // lag 0.15 -> 0.45
  EXPECT_NEAR(d.lagMaxS(), 0.15, 1e-12);
  EXPECT_NEAR(d.deliveryS(), 0.45, 1e-12);
  EXPECT_EQ(d.lateArrivals(), 0);
  EXPECT_TRUE(d.received(3, 12.9));  // lag 0.9 -> 2.7, capped at 2; after activation 12.2: late
  EXPECT_DOUBLE_EQ(d.deliveryS(), 2.0);
  EXPECT_EQ(d.lateArrivals(), 1);
  EXPECT_EQ(d.reports(), 3);
}

TEST(DeliveryEstimator, RepeatsUnknownIdsAndNegativeLags) {
  DeliveryEstimator d(0.1, 2.0);
  d.sent(5, 10.0, 10.2);
  EXPECT_FALSE(d.received(4, 10.5));  // never sent
  EXPECT_TRUE(d.received(5, 9.0));    // the vehicle's clock is behind the live clock: lag 0
  EXPECT_FALSE(d.received(5, 10.9));  // a repeat (odometry carries the newest read each time)
  EXPECT_EQ(d.reports(), 1);
  EXPECT_DOUBLE_EQ(d.lagMaxS(), 0.0);
  EXPECT_DOUBLE_EQ(d.deliveryS(), 0.1);
}

TEST(DeliveryEstimator, OldLagsLeaveTheWindowAndOldIdsAreForgotten) {
  DeliveryEstimator d(0.1, 2.0);
  int64_t id = 1;
  d.sent(id, 0.0, 0.2);
  EXPECT_TRUE(d.received(id, 0.5));  // lag 0.5 -> 1.5
  EXPECT_NEAR(d.deliveryS(), 1.5, 1e-12);
  for (size_t i = 0; i < DeliveryEstimator::kLagWindow; ++i) {
    ++id;
    d.sent(id, id * 1.0, id * 1.0 + 0.2);
    EXPECT_TRUE(d.received(id, id * 1.0 + 0.05));  // lag 0.05
  }
  EXPECT_NEAR(d.lagMaxS(), 0.05, 1e-12);  // the 0.5 s lag is 32 reports old
  EXPECT_NEAR(d.deliveryS(), 0.15, 1e-12);
  for (size_t i = 0; i < DeliveryEstimator::kSentWindow; ++i) d.sent(++id, 100.0, 100.2);
  EXPECT_FALSE(d.received(2, 100.0));  // sent 64 trajectories ago: no longer remembered
}

TEST(DeliveryEstimator, ALargerFloorWins) {
  DeliveryEstimator d(3.0, 3.0);  // sim.live_delivery_s 3 s: the cap is the floor
  d.sent(1, 0.0, 3.0);
  EXPECT_TRUE(d.received(1, 0.1));
  EXPECT_DOUBLE_EQ(d.deliveryS(), 3.0);
}

}  // namespace
}  // namespace faep::service
