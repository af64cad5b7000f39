// NBVP / AEPlanner: the view gain on a hand case and the RRT staying in known free space.
#include "faep/planner/nbvp_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "faep/motion/astar.h"

namespace faep::planner {
namespace {

// A 6 x 4 x 3 m box at 0.1 m; cells for which `free` holds are known free, the rest stays unknown
// unless `occupied` holds.
template <class Free, class Occ>
map::OccupancyMap makeMap(Free free, Occ occupied) {
  map::MapConfig mc;
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(6, 4, 3);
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
  const ViewGain g = evaluateViewGain(m, fov, p, 12, 1);
  EXPECT_EQ(g.visible_unknown, 125);
  EXPECT_NEAR(g.gain_m3, 0.125, 1e-9);
  EXPECT_NEAR(angleDistance(g.yaw_rad, 0.0), 0.0, 1e-9);  // first best heading: facing it
  // Looking away (one heading only, yaw 0 of 1 sample) from the other side: from x = 3.55 at yaw 0
  // the block is behind the camera.
  const ViewGain behind = evaluateViewGain(m, fov, Vec3(3.55, 2.05, 1.55), 1, 1);
  EXPECT_EQ(behind.visible_unknown, 0);
  // At step 3 only lattice voxels (index multiple of 3) count: block indices per axis are the
  // voxels at 2.05..2.45 (x), 1.85..2.25 (y), 1.35..1.75 (z); the map starts at -1 m (margin), so
  // index = (c + 1) / 0.1 - 0.5: x 30..34, y 28..32, z 23..27 -> multiples of 3: {30, 33}, {30},
  // {24, 27}: 4 voxels of 0.027 m^3.
  const ViewGain coarse = evaluateViewGain(m, fov, p, 12, 3);
  EXPECT_EQ(coarse.visible_unknown, 4);
  EXPECT_NEAR(coarse.gain_m3, 4 * 0.027, 1e-9);
}

TEST(NbvpGain, AnOccupiedWallHidesTheBlock) {
  // A wall at x in [1.5, 1.6) across the box between the camera and the block.
  const map::OccupancyMap m = makeMap([](const Vec3& c) { return !inBlock(c); },
                                      [](const Vec3& c) { return c.x() > 1.5 && c.x() < 1.6; });
  const ViewGain g = evaluateViewGain(m, sensing::FovModel{}, Vec3(1.05, 2.05, 1.55), 12, 1);
  EXPECT_EQ(g.visible_unknown, 0);
  EXPECT_EQ(g.gain_m3, 0.0);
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
