// Piecewise trajectories and the classic planner's time parametrisation.
#include <gtest/gtest.h>

#include <cmath>

#include "faep/planner/classic_planner.h"

using faep::Vec3;
using namespace faep::planner;

TEST(Trajectory, StraightRestToRestRespectsLimits) {
  Limits limits;  // 2 m/s, 2 m/s^2, 1 rad/s, 1.57 rad/s^2
  // 4 m along +x with yaw already 0, zero acceleration at both ends (addSmoothStraight):
  // T = max(2 * 4 / 2, sqrt(8 * 4 / 2)) = 4 s; peak speed 2 d / T = 2 m/s at T / 2, peak
  // acceleration 8 d / T^2 = 2 m/s^2 at T / 4.
  auto traj = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(4, 0, 1)}, 0.0, 0.0, 10.0, limits);
  EXPECT_NEAR(traj->durationS(), 4.0, 1e-9);
  EXPECT_NEAR(traj->startTimeS(), 10.0, 1e-12);
  const auto mid = traj->sample(12.0);
  EXPECT_NEAR(mid.p_W.x(), 2.0, 1e-9);
  EXPECT_NEAR(mid.v_W.x(), 2.0, 1e-9);
  EXPECT_NEAR(traj->sample(10.0).a_W.x(), 0.0, 1e-12);  // joins a hover without an acceleration step
  EXPECT_NEAR(traj->sample(11.0).a_W.x(), 2.0, 1e-9);
  const auto end = traj->sample(100.0);
  EXPECT_NEAR(end.p_W.x(), 4.0, 1e-12);
  EXPECT_EQ(end.v_W.norm(), 0.0);
}

TEST(Trajectory, TurnsWhileFlyingAndAtTheEnd) {
  Limits limits;
  // Heading +y from yaw 0 over 2 m: the flight (max(2 * 2 / 2, sqrt(8 * 2 / 2)) = 2.8284 s) is
  // slower than the 90 deg turn (max(1.5 * pi/2 / 1, sqrt(6 * (pi/2) / 1.57)) = 2.4499 s), so the
  // straight (three pieces) lasts 2.8284 s and ends at the heading; the final yaw equals it.
  auto traj = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(0, 2, 1)}, 0.0, M_PI / 2, 0.0, limits);
  ASSERT_EQ(traj->segments().size(), 3u);
  const double T = std::sqrt(8.0);
  EXPECT_NEAR(traj->durationS(), T, 1e-9);
  EXPECT_NEAR(traj->sample(T).yaw_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(traj->sample(T / 2).yaw_rate_radps, 1.5 * (M_PI / 2) / T, 1e-9);
  EXPECT_NEAR(traj->sample(T / 2).p_W.y(), 1.0, 1e-9);
  EXPECT_NEAR(traj->sample(1e9).p_W.y(), 2.0, 1e-12);
  // A different final yaw adds a turn in place at the end.
  auto traj2 = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(0, 2, 1)}, 0.0, M_PI, 0.0, limits);
  ASSERT_EQ(traj2->segments().size(), 4u);
  EXPECT_NEAR(traj2->sample(1e9).yaw_rad, M_PI, 1e-9);
}
