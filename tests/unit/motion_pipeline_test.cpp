// The motion stage end to end on an open map: every trajectory it returns keeps the yaw rate
// within the limit, whatever the turn and the hop length.
#include "faep/planner/motion_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "faep/motion/environment.h"

namespace {

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::map::MapConfig;
using faep::map::Occupancy;
using faep::map::OccupancyMap;
namespace planner = faep::planner;

// Largest |yaw rate| bound of a yaw spline: its derivative's control points (convex hull).
double hullRate(const faep::motion::UniformBspline& yaw) {
  const Eigen::MatrixXd& q = yaw.controlPoints();
  double peak = 0.0;
  for (int i = 0; i + 1 < q.cols(); ++i) peak = std::max(peak, std::fabs(q(0, i + 1) - q(0, i)) / yaw.knotSpanS());
  return peak;
}

OccupancyMap openMap() {
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(10, 10, 3);
  OccupancyMap map(MapConfig{}, box);
  const Vec3i n = map.sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z)
        if (map.isInBox(Vec3i(x, y, z))) map.setOccupancy(Vec3i(x, y, z), Occupancy::kFree);
  map.updateEsdfAll();
  return map;
}

TEST(MotionPipeline, YawRateStaysWithinTheLimitOnShortHopsWithLargeTurns) {
  const OccupancyMap map = openMap();
  const faep::motion::MapEnv env(map);
  planner::MotionConfig config;
  faep::motion::AstarConfig astar;
  faep::heading::HeadingConfig heading;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int planned = 0;
  for (int i = 0; i < 40; ++i) {
    planner::MotionRequest req;
    req.p_W = Vec3(5, 5, 1.2);
    const double hop = 0.5 + 3.0 * u(rng), dir = 2 * M_PI * u(rng);
    req.goal_W = req.p_W + hop * Vec3(std::cos(dir), std::sin(dir), 0.0);
    req.v_W = 1.5 * u(rng) * Vec3(std::cos(dir + 1.0), std::sin(dir + 1.0), 0.0);
    req.yaw_rad = M_PI * (2 * u(rng) - 1);
    req.yaw_rate_radps = 0.8 * (2 * u(rng) - 1);
    req.goal_yaw_rad = req.yaw_rad + (2.0 + 1.1 * u(rng)) * (u(rng) < 0.5 ? -1 : 1);
    const planner::MotionOutcome out = planner::planMotion(map, env, req, config, astar, heading);
    if (out.status != planner::MotionStatus::kOk) continue;
    ++planned;
    EXPECT_LE(hullRate(out.trajectory->yaw()), heading.yaw_rate_max_radps + 1e-9) << "request " << i;
  }
  EXPECT_GE(planned, 30);
}

// A start yaw rate over the limit (a vehicle that overshoots, odometry carried forward): the
// hard start cannot be stretched below it, so the plan starts at the limit (a step of the excess)
// and stays within the flown tolerance (+5 %). Before: 51 s to 2.3e16 s of yaw for this 1.2 rad
// turn. Still long (up to 6 min): a start at the limit that must turn back is stretched until the
// spans next to the pinned start come within the limit.
TEST(MotionPipeline, StartYawRateOverTheLimitIsClampedNotStretchedForever) {
  const OccupancyMap map = openMap();
  const faep::motion::MapEnv env(map);
  faep::motion::AstarConfig astar;
  faep::heading::HeadingConfig heading;
  for (const bool fuel : {false, true}) {
    planner::MotionConfig config;
    heading.look_ahead = fuel;
    for (const double rate0 : {1.02, -1.3, 3.0}) {
      planner::MotionRequest req;
      req.p_W = Vec3(5, 5, 1.2);
      req.goal_W = Vec3(7, 5.5, 1.2);
      req.yaw_rad = 0.3;
      req.yaw_rate_radps = rate0 * heading.yaw_rate_max_radps;
      req.goal_yaw_rad = 1.5;
      const planner::MotionOutcome out = planner::planMotion(map, env, req, config, astar, heading);
      ASSERT_EQ(out.status, planner::MotionStatus::kOk) << out.message;
      EXPECT_LE(hullRate(out.trajectory->yaw()), 1.05 * heading.yaw_rate_max_radps) << rate0;
      EXPECT_LT(out.trajectory->durationS(), 600.0) << rate0;
      EXPECT_NEAR(out.trajectory->sample(out.trajectory->startTimeS()).yaw_rate_radps,
                  std::copysign(heading.yaw_rate_max_radps, rate0), 1e-6) << rate0;
    }
  }
}

TEST(MotionPipeline, FarGoalIsCutAtFiveMetresAndSearchedOnlyWithFarGoalSearch) {
  // A viewpoint 8 m away in the open: the goal is cut 5 m along the guide path, i.e. at (6, 5, 1.2).
  // With far_goal_search (FAEP) a kinodynamic path is searched to the cut point; without it
  // (FUEL's planExploreMotion) the cut guide path goes to the optimiser as it is.
  const OccupancyMap map = openMap();
  const faep::motion::MapEnv env(map);
  faep::motion::AstarConfig astar;
  faep::heading::HeadingConfig heading;
  planner::MotionRequest req;
  req.p_W = Vec3(1, 5, 1.2);
  req.goal_W = Vec3(9, 5, 1.2);
  for (const bool search : {true, false}) {
    planner::MotionConfig config;
    config.far_goal_search = search;
    const planner::MotionOutcome out = planner::planMotion(map, env, req, config, astar, heading);
    ASSERT_EQ(out.status, planner::MotionStatus::kOk) << out.message;
    EXPECT_EQ(out.used_search, search);
    const Vec3 end = out.trajectory->sample(out.trajectory->endTimeS()).p_W;
    EXPECT_NEAR(end.x(), 6.0, 0.6) << "far_goal_search " << search;  // the soft end may stop short
    EXPECT_NEAR(end.y(), 5.0, 0.1);
  }
  // 3 m away: searched either way.
  req.goal_W = Vec3(4, 5, 1.2);
  planner::MotionConfig fuel;
  fuel.far_goal_search = false;
  EXPECT_TRUE(planner::planMotion(map, env, req, fuel, astar, heading).used_search);
}

TEST(MotionPipeline, LookAheadHeadingHasFuelsTwelveYawSpans) {
  // FUEL's planYawExplore splits the yaw over the trajectory into 12 spans whatever its duration;
  // without the look-ahead (FAEP's Eq. (10)) the spans are at most knot_span_s = 0.25 s.
  const OccupancyMap map = openMap();
  const faep::motion::MapEnv env(map);
  faep::motion::AstarConfig astar;
  planner::MotionConfig config;
  planner::MotionRequest req;
  req.p_W = Vec3(1, 5, 1.2);
  req.goal_W = Vec3(5, 5, 1.2);
  for (const bool look_ahead : {true, false}) {
    faep::heading::HeadingConfig heading;
    heading.look_ahead = look_ahead;
    const planner::MotionOutcome out = planner::planMotion(map, env, req, config, astar, heading);
    ASSERT_EQ(out.status, planner::MotionStatus::kOk) << out.message;
    const faep::motion::UniformBspline& yaw = out.trajectory->yaw();
    const int spans = static_cast<int>(std::lround(yaw.durationS() / yaw.knotSpanS()));
    if (look_ahead) {
      EXPECT_EQ(spans, 12);
    } else {
      EXPECT_LE(yaw.knotSpanS(), 0.25 + 1e-9);
      EXPECT_GT(spans, 12);  // a 4 m hop from rest takes well over 3 s
    }
  }
}

// heading.early_turn_factor: a 1.5 rad turn on a 4 m hop from rest (T_min 1.5 s) turns within
// about 1.3 T_min and then holds the goal yaw while the vehicle flies on; off, the turn spans
// the whole trajectory. heading.time_bound_scale 0 frees the position from the turn's bound.
TEST(MotionPipeline, EarlyTurnReachesTheGoalYawBeforeTheEnd) {
  const OccupancyMap map = openMap();
  const faep::motion::MapEnv env(map);
  planner::MotionConfig config;
  faep::motion::AstarConfig astar;
  planner::MotionRequest req;
  req.p_W = Vec3(3, 5, 1.2);
  req.goal_W = Vec3(7, 5, 1.2);
  req.yaw_rad = 0.0;
  req.goal_yaw_rad = 1.5;
  faep::heading::HeadingConfig paper;
  paper.look_ahead = false;  // FAEP's heading, Eq. (10) alone
  const planner::MotionOutcome off = planner::planMotion(map, env, req, config, astar, paper);
  ASSERT_EQ(off.status, planner::MotionStatus::kOk) << off.message;
  EXPECT_NEAR(off.trajectory->yaw().durationS(), off.trajectory->position().durationS(), 1e-9);

  faep::heading::HeadingConfig early = paper;
  early.early_turn_factor = 1.3;
  const planner::MotionOutcome on = planner::planMotion(map, env, req, config, astar, early);
  ASSERT_EQ(on.status, planner::MotionStatus::kOk) << on.message;
  const double t_pos = on.trajectory->position().durationS(), t_yaw = on.trajectory->yaw().durationS();
  ASSERT_GT(t_pos, 2.5);  // 4 m from rest to rest at 2 m/s, 2 m/s^2
  EXPECT_GE(t_yaw, 1.3 * 1.5 - 1e-9);  // the turn's bound, T_min = 1.5 rad / 1 rad/s
  EXPECT_LT(t_yaw, t_pos - 0.3);
  EXPECT_LE(hullRate(on.trajectory->yaw()), early.yaw_rate_max_radps + 1e-9);
  // Past the turn the yaw holds the goal yaw while the position still moves.
  const double t0 = on.trajectory->startTimeS();
  const planner::TrajectoryPoint mid = on.trajectory->sample(t0 + 0.5 * (t_yaw + t_pos));
  EXPECT_NEAR(mid.yaw_rad, 1.5, 0.02);
  EXPECT_EQ(mid.yaw_rate_radps, 0.0);
  EXPECT_GT(mid.v_W.norm(), 0.3);
  // Off, the yaw at that time is still turning.
  EXPECT_GT(std::fabs(off.trajectory->sample(t0 + 0.5 * t_yaw).yaw_rate_radps), 0.1);

  // No turn at all (T_min = 0): the yaw holds over early_turn_min_s and the plan still succeeds.
  req.goal_yaw_rad = req.yaw_rad;
  const planner::MotionOutcome no_turn = planner::planMotion(map, env, req, config, astar, early);
  ASSERT_EQ(no_turn.status, planner::MotionStatus::kOk) << no_turn.message;
  EXPECT_NEAR(no_turn.trajectory->yaw().durationS(), early.early_turn_min_s, 0.05);
  EXPECT_NEAR(no_turn.trajectory->sample(no_turn.trajectory->endTimeS()).yaw_rad, 0.0, 0.02);

  // A short hop with a large turn: the position needs less time than the turn; with
  // time_bound_scale 0 it is no longer held to the turn's 3 s.
  req.goal_W = Vec3(4, 5, 1.2);
  req.goal_yaw_rad = 3.0;
  const planner::MotionOutcome bound = planner::planMotion(map, env, req, config, astar, paper);
  faep::heading::HeadingConfig free_pos = paper;
  free_pos.time_bound_scale = 0.0;
  const planner::MotionOutcome unbound = planner::planMotion(map, env, req, config, astar, free_pos);
  ASSERT_EQ(bound.status, planner::MotionStatus::kOk) << bound.message;
  ASSERT_EQ(unbound.status, planner::MotionStatus::kOk) << unbound.message;
  EXPECT_GE(bound.trajectory->position().durationS(), 3.0 - 0.05);
  EXPECT_LT(unbound.trajectory->position().durationS(), 2.5);
  EXPECT_GE(unbound.trajectory->yaw().durationS(), 3.0 - 1e-9);  // the turn still takes its time
}

}  // namespace
