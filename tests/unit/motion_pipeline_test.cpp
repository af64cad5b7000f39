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

}  // namespace
