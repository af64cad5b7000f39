// The full-knowledge oracle on a single closed room: the set cover picks a plausible number of
// viewpoints and reaches its target, the ATSP bound is consistent, and the flown tour covers it.
#include "faep/sim/oracle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "faep/motion/astar.h"
#include "faep/sim/time_split.h"
#include "faep/tour/cost_terms.h"

using faep::Box3;
using faep::Vec3;
using namespace faep::sim;

namespace {

// A closed room 6 x 4 x 2 m (walls, floor and ceiling 0.1 m outside the box), start in the middle.
Scene room() {
  Scene s;
  s.name = "room";
  s.exploration_box.min_m = Vec3(0, 0, 0);
  s.exploration_box.max_m = Vec3(6, 4, 2);
  Box3 bounds;
  bounds.min_m = Vec3(-1.5, -1.5, -1.5);
  bounds.max_m = Vec3(7.5, 5.5, 3.5);
  s.truth = GroundTruth(bounds, 0.1, s.exploration_box.min_m);
  auto slab = [&](Vec3 lo, Vec3 hi) {
    Box3 b;
    b.min_m = lo;
    b.max_m = hi;
    s.truth.fillBox(b);
  };
  slab(Vec3(-0.1, -0.1, -0.1), Vec3(6.1, 4.1, 0.0));  // floor
  slab(Vec3(-0.1, -0.1, 2.0), Vec3(6.1, 4.1, 2.1));   // ceiling
  slab(Vec3(-0.1, -0.1, 0), Vec3(0.0, 4.1, 2));       // x = 0 wall
  slab(Vec3(6.0, -0.1, 0), Vec3(6.1, 4.1, 2));        // x = 6 wall
  slab(Vec3(-0.1, -0.1, 0), Vec3(6.1, 0.0, 2));       // y = 0 wall
  slab(Vec3(-0.1, 4.0, 0), Vec3(6.1, 4.1, 2));        // y = 4 wall
  s.truth.buildSkipField();
  s.start_position_W = Vec3(3, 2, 1);
  s.start_yaw_rad = 0.0;
  return s;
}

TEST(Oracle, SingleRoomSetCoverAndTour) {
  const Scene scene = room();
  RunConfig config;
  OracleConfig oc;
  oc.target_coverage = 0.95;
  OracleTour tour;
  std::string why;
  ASSERT_TRUE(planOracleTour(scene, config, oc, &tour, &why)) << why;
  // Candidates: a 1 m grid, 6 x 4 = 24 positions (the wall-adjacent cell centres are 0.5 m from a
  // wall, outside the 0.2 m inflation), at z = 0.5, 1.0, 1.5 (1.6 = 2 - 0.4 is the top), 8 yaws
  // each: 576 candidates.
  EXPECT_EQ(tour.candidate_count, 24 * 3 * 8);
  // One 80 x 60 deg, 4.5 m view covers a frustum of a few m^3 of the 48 m^3 room: the cover needs
  // more than one view, and a room seen from its middle in 8 yaws needs no more than a dozen.
  EXPECT_GE(tour.viewpoints.size(), 2u);
  EXPECT_LE(tour.viewpoints.size(), 12u);
  EXPECT_GE(tour.cover_estimate, 0.95);
  // The tour's lower bound: at least the yaw-or-distance bound of its first leg, at most every leg's
  // worst case in this room (diagonal 7.2 m at 2 m/s = 3.6 s, or a half turn at 1 rad/s = 3.14 s).
  ASSERT_FALSE(tour.viewpoints.empty());
  const double first_leg = faep::tour::timeLowerBound((tour.viewpoints[0].p_W - scene.start_position_W).norm(), 0.0,
                                                      tour.viewpoints[0].yaw_rad, 2.0, 1.0);
  EXPECT_GE(tour.lower_bound_s, first_leg - 1e-9);
  EXPECT_LE(tour.lower_bound_s, 3.6 * tour.viewpoints.size());
  for (const auto& v : tour.viewpoints) {
    EXPECT_TRUE(scene.exploration_box.contains(v.p_W));
    EXPECT_NEAR(v.p_W.z(), 1.0, 0.51);
  }
}

// Plans the oracle tour of `scene` up to `target` coverage into *tour and flies it (compute time
// zero, 200 s at most); an empty report (no termination) when either fails.
RunReport flyOracle(const Scene& scene, double target, std::shared_ptr<OracleTour>* tour) {
  RunConfig config;
  OracleConfig oc;
  oc.target_coverage = target;
  *tour = std::make_shared<OracleTour>();
  std::string why;
  if (!planOracleTour(scene, config, oc, tour->get(), &why)) {
    ADD_FAILURE() << why;
    return {};
  }
  const ScopedOraclePlanner planner(*tour, oc);
  RunOptions options;
  options.planner = planner.name();
  options.compute_time = ComputeTimeMode::kZero;
  options.time_limit_s = 200;
  Explorer explorer(scene, config, options);
  if (!explorer.init(&why)) {
    ADD_FAILURE() << why;
    return {};
  }
  return explorer.run();
}

TEST(Oracle, FlownTourReachesTheCoverage) {
  std::shared_ptr<OracleTour> tour;
  const RunReport r = flyOracle(room(), 0.95, &tour);
  EXPECT_EQ(r.termination, "no_frontier") << r.termination_detail;
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GE(r.coverage_ratio, 0.93);
  // The flown time cannot beat the tour's lower bound (acceleration limits come on top).
  EXPECT_GE(r.exploration_time_s, tour->lower_bound_s);
  // The time split accounts for the flown time (to one frame).
  ASSERT_FALSE(r.flown.empty());
  const TimeSplit split = splitTime(r);
  EXPECT_NEAR(split.totalS(), r.flown.back().t_s - r.flown.front().t_s, 1e-6);
  EXPECT_GT(split.new_space_s, 0.0);
}

// A start within the inflation of a wall (complex_office's start is one): every trajectory from it
// collides on the full-knowledge map, so the oracle first flies out, then its tour.
TEST(Oracle, StartWithinTheInflationFliesOutFirst) {
  Scene scene = room();
  scene.start_position_W = Vec3(0.18, 2, 1);
  std::shared_ptr<OracleTour> tour;
  const RunReport r = flyOracle(scene, 0.9, &tour);
  ASSERT_TRUE(tour->truth_map);
  EXPECT_FALSE(faep::motion::isTraversable(*tour->truth_map, tour->truth_map->worldToIndex(scene.start_position_W)));
  EXPECT_EQ(r.termination, "no_frontier") << r.termination_detail;
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GE(r.coverage_ratio, 0.85);
}

TEST(Oracle, BadConfigurationNamesTheField) {
  OracleConfig oc;
  oc.target_coverage = 1.5;
  std::string why;
  EXPECT_FALSE(oc.IsValid(&why));
  EXPECT_NE(why.find("coverage = 1.5"), std::string::npos) << why;
}

TEST(TimeSplit, ClassesByHand) {
  // 4 s at 30 Hz-like 0.5 s steps: 1 s stopped, 1 s turning in place (0.5 rad/s), 1 s flying while
  // the volume grows 5 m^3/s (new space), 1 s flying while it grows 0.2 m^3/s (explored space).
  RunReport r;
  for (int i = 0; i <= 8; ++i) {
    FlownSample f;
    f.t_s = 0.5 * i;
    const bool flying = f.t_s >= 2.0;
    f.v_W = flying ? Vec3(1, 0, 0) : Vec3::Zero();
    f.yaw_rad = (f.t_s > 1.0 && f.t_s <= 2.0) ? 0.25 * (i - 2) : (f.t_s > 2.0 ? 0.5 : 0.0);
    r.flown.push_back(f);
  }
  const double vol[] = {0, 0, 1, 6, 6.2};
  for (int k = 0; k <= 4; ++k) r.progress.push_back({static_cast<double>(k), vol[k], 0.0, 0});
  const TimeSplit s = splitTime(r);
  EXPECT_NEAR(s.stopped_s, 1.0, 1e-9);
  EXPECT_NEAR(s.turning_s, 1.0, 1e-9);
  EXPECT_NEAR(s.new_space_s, 1.0, 1e-9);
  EXPECT_NEAR(s.explored_space_s, 1.0, 1e-9);
}

}  // namespace
