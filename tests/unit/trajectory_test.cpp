// Piecewise trajectories and the classic planner's time parametrisation.
#include <gtest/gtest.h>

#include <cmath>

#include "faep/planner/classic_planner.h"

using faep::Vec3;
using namespace faep::planner;

TEST(Trajectory, StraightRestToRestRespectsLimits) {
  Limits limits;  // 2 m/s, 2 m/s^2, 1 rad/s, 1.57 rad/s^2
  // 4 m along +x with yaw already 0: T = max(1.5 * 4 / 2, sqrt(6 * 4 / 2)) = sqrt(12) = 3.4641 s.
  auto traj = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(4, 0, 1)}, 0.0, 0.0, 10.0, limits);
  EXPECT_NEAR(traj->durationS(), std::sqrt(12.0), 1e-9);
  EXPECT_NEAR(traj->startTimeS(), 10.0, 1e-12);
  const auto mid = traj->sample(10.0 + std::sqrt(12.0) / 2);
  EXPECT_NEAR(mid.p_W.x(), 2.0, 1e-9);
  EXPECT_NEAR(mid.v_W.x(), 1.5 * 4 / std::sqrt(12.0), 1e-9);  // 1.732 m/s <= 2
  EXPECT_NEAR(traj->sample(10.0).a_W.x(), 6 * 4 / 12.0, 1e-9);  // 2 m/s^2 at the start
  const auto end = traj->sample(100.0);
  EXPECT_NEAR(end.p_W.x(), 4.0, 1e-12);
  EXPECT_EQ(end.v_W.norm(), 0.0);
}

TEST(Trajectory, TurnsWhileFlyingAndAtTheEnd) {
  Limits limits;
  // Heading +y from yaw 0 over 2 m: the 90 deg turn (max(1.5 * pi/2 / 1, sqrt(6 * (pi/2) / 1.57))
  // = 2.4499 s) is slower than the flight (max(1.5 * 2 / 2, sqrt(6 * 2 / 2)) = 2.4495 s), so the
  // segment lasts 2.4499 s and ends at the heading; the final yaw equals it: no extra turn.
  auto traj = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(0, 2, 1)}, 0.0, M_PI / 2, 0.0, limits);
  ASSERT_EQ(traj->segments().size(), 1u);
  const double t_turn = std::max(1.5 * M_PI / 2, std::sqrt(6 * (M_PI / 2) / 1.57));
  EXPECT_NEAR(traj->segments()[0].duration_s, t_turn, 1e-9);
  EXPECT_NEAR(traj->sample(t_turn).yaw_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(traj->sample(t_turn / 2).yaw_rate_radps, 1.5 * (M_PI / 2) / t_turn, 1e-9);
  EXPECT_NEAR(traj->sample(t_turn / 2).p_W.y(), 1.0, 1e-9);
  EXPECT_NEAR(traj->sample(1e9).p_W.y(), 2.0, 1e-12);
  // A different final yaw adds a turn in place at the end.
  auto traj2 = timeParametrisePolyline({Vec3(0, 0, 1), Vec3(0, 2, 1)}, 0.0, M_PI, 0.0, limits);
  ASSERT_EQ(traj2->segments().size(), 2u);
  EXPECT_NEAR(traj2->sample(1e9).yaw_rad, M_PI, 1e-9);
}
