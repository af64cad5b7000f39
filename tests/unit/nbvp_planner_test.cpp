// NBVP / AEPlanner: the view gain on hand cases (with the unknown-depth truncation), the RRT staying
// in known free space, and the termination rule.
#include "faep/planner/nbvp_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "faep/motion/astar.h"

namespace faep::planner {
namespace {

// A box from the origin to box_max (default 6 x 4 x 3 m) at 0.1 m; cells (also in the 1 m margin)
// for which `free` holds are known free, the rest stays unknown unless `occupied` holds.
template <class Free, class Occ>
map::OccupancyMap makeMap(Free free, Occ occupied, const Vec3& box_max = Vec3(6, 4, 3)) {
  map::MapConfig mc;
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = box_max;
  map::OccupancyMap m(mc, box);
  const Vec3i n = m.sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3i idx(x, y, z);
        const Vec3 c = m.indexToWorld(idx);
        if (occupied(c)) m.setOccupancy(idx, map::Occupancy::kOccupied);
        else if (free(c)) m.setOccupancy(idx, map::Occupancy::kFree);
      }
  return m;
}

GainOptions opts(int yaw_samples, int step_voxels, int max_unknown_voxels = 1000) {
  GainOptions o;
  o.yaw_samples = yaw_samples;
  o.step_voxels = step_voxels;
  o.max_unknown_voxels = max_unknown_voxels;
  return o;
}

// The unknown block: x in [2.0, 2.5), y in [1.8, 2.3), z in [1.3, 1.8): 5 x 5 x 5 = 125 voxels.
bool inBlock(const Vec3& c) {
  return c.x() > 2.0 && c.x() < 2.5 && c.y() > 1.8 && c.y() < 2.3 && c.z() > 1.3 && c.z() < 1.8;
}

TEST(NbvpGain, CountsTheUnknownBlockInsideTheFov) {
  // Everything in the box is known free except the block. From (1.05, 2.05, 1.55) the block spans
  // x 0.95..1.45 m ahead, |y|, |z| <= 0.25 m: inside the 80 x 60 deg frustum at yaw 0 (tan 40 deg
  // = 0.84, tan 30 deg = 0.58), so all 125 voxels count: 0.125 m^3 at step 1.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inBlock(c); }, [](const Vec3&) { return false; });
  const sensing::FovModel fov;
  const Vec3 p(1.05, 2.05, 1.55);
  const ViewGain g = evaluateViewGain(m, fov, p, opts(12, 1));
  EXPECT_EQ(g.visible_unknown, 125);
  EXPECT_NEAR(g.gain_m3, 0.125, 1e-9);
  EXPECT_NEAR(angleDistance(g.yaw_rad, 0.0), 0.0, 1e-9);  // first best heading: facing it
  // Looking away (one heading only, yaw 0 of 1 sample) from the other side: from x = 3.55 at yaw 0
  // the block is behind the camera.
  const ViewGain behind = evaluateViewGain(m, fov, Vec3(3.55, 2.05, 1.55), opts(1, 1));
  EXPECT_EQ(behind.visible_unknown, 0);
  // At step 3 only lattice voxels (index multiple of 3) count: block indices per axis are the
  // voxels at 2.05..2.45 (x), 1.85..2.25 (y), 1.35..1.75 (z); the map starts at -1 m (margin), so
  // index = (c + 1) / 0.1 - 0.5: x 30..34, y 28..32, z 23..27 -> multiples of 3: {30, 33}, {30},
  // {24, 27}: 4 voxels of 0.027 m^3.
  const ViewGain coarse = evaluateViewGain(m, fov, p, opts(12, 3));
  EXPECT_EQ(coarse.visible_unknown, 4);
  EXPECT_NEAR(coarse.gain_m3, 4 * 0.027, 1e-9);
}

TEST(NbvpGain, AnOccupiedWallHidesTheBlock) {
  // A wall at x in [1.5, 1.6) across the box between the camera and the block.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inBlock(c); },
                                      [](const Vec3& c) { return c.x() > 1.5 && c.x() < 1.6; });
  const ViewGain g = evaluateViewGain(m, sensing::FovModel{}, Vec3(1.05, 2.05, 1.55), opts(12, 1));
  EXPECT_EQ(g.visible_unknown, 0);
  EXPECT_EQ(g.gain_m3, 0.0);
}

TEST(NbvpGain, TheBlockIsShallowEnoughForTheDefaultTruncation) {
  // The block is 5 voxels deep and the rays to it run within 17 deg of the x axis, so no ray
  // crosses more than 5 + 1 + 1 block voxels: the default truncation (10 voxels = 1 m) keeps all
  // 125, a truncation at 4 voxels loses the far ones.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inBlock(c); }, [](const Vec3&) { return false; });
  const Vec3 p(1.05, 2.05, 1.55);
  EXPECT_EQ(evaluateViewGain(m, sensing::FovModel{}, p, opts(12, 1, 10)).visible_unknown, 125);
  const ViewGain shallow = evaluateViewGain(m, sensing::FovModel{}, p, opts(12, 1, 4));
  EXPECT_LT(shallow.visible_unknown, 125);
  // The first layer (x = 2.05, 25 voxels) is always in.
  EXPECT_GE(shallow.visible_unknown, 25);
}

// One row of unknown voxels on the camera's axis: y = 2.05, z = 1.55, x = 2.05 ... 3.95 (20
// voxels), everything else known free. The ray to the k-th voxel (k = 1 ... 20) runs along the
// row and meets k unknown voxels, itself included.
bool inRow(const Vec3& c) {
  return c.x() > 2.0 && c.x() < 4.0 && std::fabs(c.y() - 2.05) < 0.01 && std::fabs(c.z() - 1.55) < 0.01;
}

TEST(NbvpGain, UnknownDepthTruncationOnARow) {
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inRow(c); }, [](const Vec3&) { return false; });
  const sensing::FovModel fov;
  const Vec3 p(1.05, 2.05, 1.55);  // 0.95 m before the row, looking along it at yaw 0
  // No truncation: all 20 (the farthest is 2.9 m away, within the 4.5 m range).
  EXPECT_EQ(evaluateViewGain(m, fov, p, opts(1, 1, 1000)).visible_unknown, 20);
  // At most 10 unknown voxels per ray (1 m, the default): the first 10, x = 2.05 ... 2.95.
  std::vector<Vec3> counted;
  const ViewGain g = evaluateViewGain(m, fov, p, opts(1, 1, 10), &counted);
  EXPECT_EQ(g.visible_unknown, 10);
  EXPECT_NEAR(g.gain_m3, 10 * 0.001, 1e-12);
  ASSERT_EQ(counted.size(), 10u);
  for (const Vec3& c : counted) EXPECT_LT(c.x(), 3.0) << c.transpose();
  EXPECT_EQ(evaluateViewGain(m, fov, p, opts(1, 1, 3)).visible_unknown, 3);
  // The default options truncate at 10 as well (step 1 to count every voxel).
  GainOptions o;
  o.step_voxels = 1;
  EXPECT_EQ(evaluateViewGain(m, fov, p, o).visible_unknown, 10);
}

TEST(NbvpGain, AnOccupiedVoxelInTheRowStopsTheRays) {
  // The 8th voxel of the row (x = 2.75) is occupied: 7 unknown voxels before it count, none after
  // it, whatever the truncation.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inRow(c); },
                                      [](const Vec3& c) { return inRow(c) && std::fabs(c.x() - 2.75) < 0.01; });
  const Vec3 p(1.05, 2.05, 1.55);
  EXPECT_EQ(evaluateViewGain(m, sensing::FovModel{}, p, opts(1, 1, 1000)).visible_unknown, 7);
  EXPECT_EQ(evaluateViewGain(m, sensing::FovModel{}, p, opts(1, 1, 5)).visible_unknown, 5);
}

TEST(NbvpGain, CountsOnlyVoxelsInsideTheExplorationBox) {
  // The box is known free, the 1 m margin around it unknown. From 0.45 m inside the -x face,
  // facing it (yaw pi), the margin fills the view, but it lies outside the box: nothing counts.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return (c.array() > 0).all() && (c.array() < Vec3(6, 4, 3).array()).all(); },
                                      [](const Vec3&) { return false; });
  const Vec3 p(0.45, 2.05, 1.55);
  EXPECT_EQ(evaluateViewGain(m, sensing::FovModel{}, p, opts(12, 1, 1000)).visible_unknown, 0);
  // The same view of a map where the margin's first 0.5 m (x in [-0.5, 0)) is free and the box's
  // x < 0.3 is unknown: the box part counts (a slab 3 voxels deep in view), the margin does not.
  const map::OccupancyMap m2 = makeMap([](const Vec3& c) { return c.x() > 0.3 || (c.x() > -0.5 && c.x() < 0); },
                                       [](const Vec3&) { return false; });
  std::vector<Vec3> counted;
  GainOptions o = opts(2, 1, 1000);  // headings 0 and pi
  const ViewGain g = evaluateViewGain(m2, sensing::FovModel{}, p, o, &counted);
  EXPECT_GT(g.visible_unknown, 0);
  EXPECT_NEAR(angleDistance(g.yaw_rad, M_PI), 0.0, 1e-9);
  for (const Vec3& c : counted) {
    EXPECT_TRUE(m2.isInBox(c)) << c.transpose();
    EXPECT_LT(c.x(), 0.3) << c.transpose();
  }
}

TEST(NbvpTermination, ConsecutiveExhaustedIterations) {
  ExhaustionCounter k(3);
  EXPECT_FALSE(k.record(true));
  EXPECT_FALSE(k.record(true));
  EXPECT_FALSE(k.record(false));  // a tree with gain resets the streak
  EXPECT_EQ(k.streak(), 0);
  EXPECT_FALSE(k.record(true));
  EXPECT_FALSE(k.record(true));
  EXPECT_TRUE(k.record(true));  // three in a row
  EXPECT_EQ(k.streak(), 3);
  ExhaustionCounter once(1);
  EXPECT_TRUE(once.record(true));  // NBVP's published behaviour: the first exhausted tree ends it
}

// A 12 x 4 x 3 m box, everything known free except an unknown 1 m cube at x 10..11 (the cube's
// faces are a frontier cluster), far beyond the reach of a two-node tree rooted at x = 1.5.
bool inCube(const Vec3& c) {
  return c.x() > 10 && c.x() < 11 && c.y() > 1.5 && c.y() < 2.5 && c.z() > 1 && c.z() < 2;
}

PlannerConfig smallTreeConfig() {
  PlannerConfig config;
  config.nbvp.initial_nodes = 2;
  config.nbvp.cutoff_nodes = 2;
  config.nbvp.min_gain_m3 = 0.1;
  config.nbvp.exhausted_iterations = 3;
  return config;
}

VehicleState stateAt(const Vec3& p) {
  VehicleState s;
  s.p_W = p;
  return s;
}

TEST(NbvpTermination, NbvpEndsAfterKExhaustedTreesOnAKnownMap) {
  for (auto method : {NbvPlanner::Method::kNbvp, NbvPlanner::Method::kAeplanner}) {
    map::OccupancyMap m = makeMap([](const Vec3&) { return true; }, [](const Vec3&) { return false; });
    m.updateEsdfAll();
    NbvPlanner planner(method, smallTreeConfig(), sensing::FovModel{});
    planner.onMapUpdate(m, m.mapBox());
    EXPECT_EQ(planner.frontierCount(), 0);
    const VehicleState s = stateAt(Vec3(1.5, 2.0, 1.5));
    // Nothing unknown anywhere: exhausted at every iteration, complete at the third.
    EXPECT_EQ(planner.plan(m, s, nullptr).status, PlanStatus::kFailed);
    EXPECT_EQ(planner.plan(m, s, nullptr).status, PlanStatus::kFailed);
    const PlanResult r = planner.plan(m, s, nullptr);
    EXPECT_EQ(r.status, PlanStatus::kNoFrontier) << r.message;
    EXPECT_NE(r.message.find("exploration complete"), std::string::npos) << r.message;
  }
}

TEST(NbvpTermination, AeplannerFliesToAReachableFrontierNbvpDoesNot) {
  map::OccupancyMap m = makeMap([](const Vec3& c) { return !inCube(c); }, [](const Vec3&) { return false; },
                                Vec3(12, 4, 3));
  m.updateEsdfAll();
  const VehicleState s = stateAt(Vec3(1.5, 2.0, 1.5));
  NbvPlanner aep(NbvPlanner::Method::kAeplanner, smallTreeConfig(), sensing::FovModel{});
  aep.onMapUpdate(m, m.mapBox());
  ASSERT_GE(aep.frontierCount(), 1);
  for (int i = 0; i < 4; ++i) {
    const PlanResult r = aep.plan(m, s, nullptr);
    ASSERT_EQ(r.status, PlanStatus::kOk) << r.message;  // the global step, never exhausted
    EXPECT_GT(r.stage_ms.count("global"), 0u);
    const auto end = r.trajectory->sample(r.trajectory->endTimeS());
    EXPECT_GT(end.p_W.x(), 6.0);
    // Each flight ends at rest (motion.optimizer.end_at_rest): nothing left for one control step to kill.
    EXPECT_LT(end.v_W.norm(), 1e-6);
    EXPECT_LT(end.a_W.norm(), 1e-6);
  }
  // NBVP has no global step: its tree sees nothing, so it ends although the cube is unknown.
  NbvPlanner nbvp(NbvPlanner::Method::kNbvp, smallTreeConfig(), sensing::FovModel{});
  nbvp.onMapUpdate(m, m.mapBox());
  EXPECT_EQ(nbvp.frontierCount(), 0);  // NBVP keeps no frontiers
  EXPECT_EQ(nbvp.plan(m, s, nullptr).status, PlanStatus::kFailed);
  EXPECT_EQ(nbvp.plan(m, s, nullptr).status, PlanStatus::kFailed);
  EXPECT_EQ(nbvp.plan(m, s, nullptr).status, PlanStatus::kNoFrontier);
}

TEST(NbvpTermination, AeplannerEndsWhenTheFrontierIsUnreachable) {
  // The same cube behind an occupied wall at x 6.0 .. 6.2 across the whole map: the frontier
  // viewpoints (1.5 .. 2.5 m from the cube) cannot be reached, so the global step drops them and
  // the exploration is complete after three exhausted iterations.
  map::OccupancyMap m = makeMap([](const Vec3& c) { return !inCube(c); },
                                [](const Vec3& c) { return c.x() > 6.0 && c.x() < 6.2; }, Vec3(12, 4, 3));
  m.updateEsdfAll();
  const VehicleState s = stateAt(Vec3(1.5, 2.0, 1.5));
  NbvPlanner aep(NbvPlanner::Method::kAeplanner, smallTreeConfig(), sensing::FovModel{});
  aep.onMapUpdate(m, m.mapBox());
  ASSERT_GE(aep.frontierCount(), 1);
  EXPECT_EQ(aep.plan(m, s, nullptr).status, PlanStatus::kFailed);
  EXPECT_EQ(aep.frontierCount(), 0);  // parked until the cube's cells change
  EXPECT_EQ(aep.plan(m, s, nullptr).status, PlanStatus::kFailed);
  const PlanResult r = aep.plan(m, s, nullptr);
  EXPECT_EQ(r.status, PlanStatus::kNoFrontier) << r.message;
}

TEST(NbvpTree, StaysInKnownFreeSpace) {
  // Known free: x in [1, 5], y in [1, 3], z in [0.5, 2.5], with an occupied pillar at
  // x in [2.8, 3.2], y in [1, 2.2]; everything else unknown.
  auto pillar = [](const Vec3& c) { return c.x() > 2.8 && c.x() < 3.2 && c.y() > 1.0 && c.y() < 2.2 && c.z() < 2.5; };
  const map::OccupancyMap m = makeMap(
      [](const Vec3& c) { return c.x() > 1 && c.x() < 5 && c.y() > 1 && c.y() < 3 && c.z() > 0.5 && c.z() < 2.5; },
      pillar);
  PlannerConfig config;
  config.nbvp.initial_nodes = 120;
  config.nbvp.cutoff_nodes = 120;
  NbvPlanner planner(NbvPlanner::Method::kNbvp, config, sensing::FovModel{});
  const Vec3 root(1.8, 2.0, 1.5);
  const std::vector<RrtNode> tree = planner.growTree(m, root, 0.0);
  ASSERT_GT(tree.size(), 60u);
  EXPECT_EQ(tree.front().p_W, root);
  bool passed_pillar = false;
  for (size_t i = 1; i < tree.size(); ++i) {
    const RrtNode& n = tree[i];
    ASSERT_GE(n.parent, 0);
    const RrtNode& par = tree[n.parent];
    EXPECT_TRUE(motion::isTraversable(m, m.worldToIndex(n.p_W))) << n.p_W.transpose();
    EXPECT_TRUE(motion::lineOfSight(m, par.p_W, n.p_W)) << par.p_W.transpose() << " -> " << n.p_W.transpose();
    EXPECT_LE((n.p_W - par.p_W).norm(), config.nbvp.extension_range_m + 1e-9);
    EXPECT_NEAR(n.cost_m, par.cost_m + (n.p_W - par.p_W).norm(), 1e-9);
    EXPECT_NEAR(n.score, par.score + n.gain_m3 * std::exp(-0.5 * n.cost_m), 1e-9);
    EXPECT_GE(n.gain_m3, 0.0);
    if (n.p_W.x() > 3.3) passed_pillar = true;
  }
  EXPECT_TRUE(passed_pillar);  // the tree grows around the pillar
}

TEST(NbvpTree, GainsNearTheThresholdAreRecountedOnEveryVoxel) {
  // Known free except an unknown 0.7 x 0.7 x 0.8 m block (392 voxels, 0.392 m^3) at x 3.0 .. 3.7:
  // gains of nodes that see it lie around 0.39 m^3, within [0.5 / 2, 0.5 x 2): each such node
  // carries the exact count (step 1), not the lattice estimate (a multiple of 0.027 m^3).
  auto block = [](const Vec3& c) {
    return c.x() > 3.0 && c.x() < 3.7 && c.y() > 1.7 && c.y() < 2.4 && c.z() > 1.1 && c.z() < 1.9;
  };
  const map::OccupancyMap m = makeMap([&](const Vec3& c) { return !block(c); }, [](const Vec3&) { return false; });
  PlannerConfig config;
  config.nbvp.initial_nodes = 40;
  config.nbvp.cutoff_nodes = 40;
  NbvPlanner planner(NbvPlanner::Method::kNbvp, config, sensing::FovModel{});
  const std::vector<RrtNode> tree = planner.growTree(m, Vec3(1.5, 2.0, 1.5), 0.0);
  GainOptions exact;
  exact.step_voxels = 1;
  int in_band = 0;
  for (size_t i = 1; i < tree.size(); ++i) {
    const RrtNode& n = tree[i];
    EXPECT_LE(n.gain_m3, 0.392 + 1e-9);
    if (n.gain_m3 < 0.25 || n.gain_m3 >= 1.0) continue;
    ++in_band;
    EXPECT_NEAR(n.gain_m3, evaluateViewGain(m, sensing::FovModel{}, n.p_W, exact).gain_m3, 1e-12) << n.p_W.transpose();
  }
  EXPECT_GT(in_band, 0);
  EXPECT_GT(planner.exactRecounts(), 0);
}

TEST(NbvpPlanner, RegisteredByName) {
  std::string why;
  for (const char* name : {"nbvp", "aeplanner"}) {
    auto p = makePlanner(name, PlannerConfig{}, sensing::FovModel{}, &why);
    ASSERT_NE(p, nullptr) << why;
    EXPECT_EQ(p->name(), name);
  }
}

}  // namespace
}  // namespace faep::planner
