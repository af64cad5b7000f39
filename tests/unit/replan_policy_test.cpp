// FAEP Eq. (15) adaptive start offsets and the replanning thresholds of the FUEL/FAEP planners.
#include <gtest/gtest.h>

#include "faep/planner/planner.h"
#include "faep/planner/tour_exploration_planner.h"

using namespace faep::planner;

TEST(AdaptiveStart, FollowsEquationFifteenOverASequence) {
  // t_i = max(1.3 t_{i-1}, 0.1): planning times 0, 0.05, 0.1, 0.3, 0.02 s give offsets
  // 0.1, 0.1 (0.065 < t_min), 0.13, 0.39, 0.1 (0.026 < t_min).
  const double rho = 1.3, t_min = 0.1;
  const double times[] = {0.0, 0.05, 0.1, 0.3, 0.02};
  const double expected[] = {0.1, 0.1, 0.13, 0.39, 0.1};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(adaptiveStartOffset(times[i], rho, t_min), expected[i], 1e-12) << i;
}

TEST(ReplanConfig, ErrorsNameTheField) {
  ReplanConfig c;
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  c.rho = 0.5;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("replan.rho = 0.5"), std::string::npos) << why;
}

TEST(TourExplorationPlanner, FuelSwitchesOffEveryFaepFeature) {
  PlannerConfig config;
  faep::sensing::FovModel fov;
  TourExplorationPlanner fuel(TourExplorationPlanner::Method::kFuel, config, fov);
  EXPECT_FALSE(fuel.config().tour.edge_priority);
  EXPECT_FALSE(fuel.config().tour.small_area_priority);
  EXPECT_FALSE(fuel.config().motion.guided_search);
  EXPECT_FALSE(fuel.config().heading_two_stage);
  EXPECT_FALSE(fuel.config().replan.adaptive_start);
  // FUEL's own motion and yaw: far viewpoints without a search, the 12-span look-ahead yaw.
  EXPECT_FALSE(fuel.config().motion.far_goal_search);
  EXPECT_TRUE(fuel.config().heading.look_ahead);
  EXPECT_EQ(fuel.config().heading.look_ahead_segments, 12);
  // FUEL's code form of the flight-level cost; FAEP keeps Eq. (2)'s sum.
  EXPECT_TRUE(fuel.config().tour.consistency_inside_max);
  config.heading_two_stage = false;  // one FAEP feature off by configuration
  TourExplorationPlanner faep(TourExplorationPlanner::Method::kFaep, config, fov);
  EXPECT_TRUE(faep.config().tour.edge_priority);
  EXPECT_FALSE(faep.config().tour.consistency_inside_max);
  EXPECT_TRUE(faep.config().motion.guided_search);
  EXPECT_FALSE(faep.config().heading_two_stage);
  EXPECT_TRUE(faep.config().replan.adaptive_start);
  EXPECT_TRUE(faep.config().motion.far_goal_search);  // the guided search also to a cut goal
  EXPECT_FALSE(faep.config().heading.look_ahead);     // Eq. (10) alone, also single-stage
  // limits override the limits inside the motion and heading configs.
  EXPECT_DOUBLE_EQ(faep.config().motion.optimizer.max_vel_mps, config.limits.max_vel_mps);
  EXPECT_DOUBLE_EQ(faep.config().heading.yaw_rate_max_radps, config.limits.yaw_rate_max_radps);
}
