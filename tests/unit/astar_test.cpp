// Geometric A* and pruning around a wall.
#include "faep/motion/astar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <queue>
#include <random>
#include <vector>

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::map::Occupancy;
using faep::map::OccupancyMap;
using namespace faep::motion;

namespace {

class AstarTest : public ::testing::Test {
 protected:
  AstarTest() {
    faep::map::MapConfig mc;
    mc.margin_m = 0.3;
    Box3 box;
    box.min_m = Vec3(0, 0, 0);
    box.max_m = Vec3(6, 6, 2);
    map_ = std::make_unique<OccupancyMap>(mc, box);
    const Vec3i n = map_->sizeVoxels();
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z) {
          const Vec3i idx(x, y, z);
          const Vec3 p = map_->indexToWorld(idx);
          const bool wall = p.x() > 2.9 && p.x() < 3.1 && p.y() < 4.0;
          const bool outside = !map_->isInBox(idx);
          map_->setOccupancy(idx, wall || outside ? Occupancy::kOccupied : Occupancy::kFree);
        }
  }
  std::unique_ptr<OccupancyMap> map_;
};

TEST_F(AstarTest, StraightLineWhenInSight) {
  const PathResult r = searchPath(*map_, Vec3(1, 5, 1), Vec3(5, 5, 1), AstarConfig{});
  ASSERT_EQ(r.status, SearchStatus::kFound);
  EXPECT_EQ(r.path_W.size(), 2u);
  EXPECT_NEAR(r.length_m, 4.0, 1e-9);
}

TEST_F(AstarTest, GoesAroundTheWall) {
  // The wall spans y in [0, 4) at x = 3 (with 0.2 m inflation: free of inflation from y = 4.25).
  // From (1, 1) to (5, 1) the shortest route climbs to y ~ 4.25 and back:
  // at least 2 * hypot(2, 3.25) = 7.63 m.
  const PathResult r = searchPath(*map_, Vec3(1.05, 1.05, 1.05), Vec3(5.05, 1.05, 1.05), AstarConfig{});
  ASSERT_EQ(r.status, SearchStatus::kFound);
  EXPECT_GT(r.length_m, 7.6);
  EXPECT_LT(r.length_m, 9.0);
  for (const Vec3& p : r.path_W) EXPECT_TRUE(isTraversable(*map_, map_->worldToIndex(p)));
  const auto pruned = prunePath(*map_, r.path_W);
  EXPECT_LT(pruned.size(), r.path_W.size());
  EXPECT_GE(pruned.size(), 3u);  // at least one corner past the wall end
  EXPECT_LE(pathLength(pruned), r.length_m + 1e-9);
  for (size_t i = 1; i < pruned.size(); ++i) EXPECT_TRUE(lineOfSight(*map_, pruned[i - 1], pruned[i]));
}

// The wall's inflation (0.2 m = 2 voxels) covers x in [2.75, 3.25] along y < 4. A start one voxel
// from the wall (x = 2.85, free, inflated) may leave the inflation only outwards: each path voxel
// still inside has fewer obstacles covering it than the one before, so the path never runs along
// the wall inside its inflation (where the vehicle radius may touch it).
TEST_F(AstarTest, StartInsideTheInflationEscapesOutwards) {
  const Vec3 start(2.85, 1.05, 1.05), goal(2.45, 3.05, 1.05);
  ASSERT_EQ(map_->occupancy(start), Occupancy::kFree);
  ASSERT_GT(map_->inflationCount(map_->worldToIndex(start)), 0);
  const PathResult r = searchPath(*map_, start, goal, AstarConfig{});
  ASSERT_EQ(r.status, SearchStatus::kFound);
  int prev = map_->inflationCount(map_->worldToIndex(start));
  bool out = false;
  for (size_t i = 1; i < r.path_W.size(); ++i) {
    const Vec3i idx = map_->worldToIndex(r.path_W[i]);
    if (isTraversable(*map_, idx)) {
      out = true;
      continue;
    }
    EXPECT_FALSE(out) << "back into the inflation at point " << i;
    EXPECT_LT(map_->inflationCount(idx), prev) << "point " << i << " is not farther out";
    prev = map_->inflationCount(idx);
  }
  EXPECT_TRUE(out);
  // The same path, sampled densely as a trajectory is, passes the trajectory rule.
  std::vector<Vec3> samples;
  for (size_t i = 1; i < r.path_W.size(); ++i)
    for (int k = 0; k < 10; ++k) samples.push_back(r.path_W[i - 1] + (r.path_W[i] - r.path_W[i - 1]) * (k / 10.0));
  samples.push_back(goal);
  EXPECT_TRUE(escapesThenTraversable(*map_, samples, AstarConfig{}.start_escape_radius_m));
}

// The trajectory rule by hand, next to the same wall (voxel centres x = 2.85 and 2.75 inflated,
// 2.65 traversable): leaving outwards passes; running along the wall inside the inflation, going
// back in, going deeper, starting on an obstacle or staying inside beyond the radius fails.
TEST_F(AstarTest, EscapeCheckOnTrajectorySamples) {
  const double r = 0.35;
  EXPECT_TRUE(escapesThenTraversable(*map_, {Vec3(2.85, 1.05, 1), Vec3(2.85, 1.05, 1), Vec3(2.75, 1.05, 1), Vec3(2.65, 1.05, 1)}, r));
  EXPECT_FALSE(escapesThenTraversable(*map_, {Vec3(2.75, 1.05, 1), Vec3(2.85, 1.05, 1)}, r));  // deeper
  EXPECT_FALSE(escapesThenTraversable(*map_, {Vec3(2.65, 1.05, 1), Vec3(2.75, 1.05, 1)}, r));  // back in
  EXPECT_FALSE(escapesThenTraversable(*map_, {Vec3(2.95, 1.05, 1), Vec3(2.65, 1.05, 1)}, r));  // on the wall
  // Along the wall at the same depth for 0.5 m: the samples stay at the same count but leave the
  // escape radius while still inside.
  std::vector<Vec3> along;
  for (int k = 0; k <= 50; ++k) along.push_back(Vec3(2.75, 1.05 + 0.01 * k, 1));
  EXPECT_FALSE(escapesThenTraversable(*map_, along, r));
  EXPECT_TRUE(escapesThenTraversable(*map_, {}, r));
  EXPECT_TRUE(escapesThenTraversable(*map_, {Vec3(2.65, 1.05, 1), Vec3(1.05, 1.05, 1)}, r));
}

TEST_F(AstarTest, BlockedGoalAndNoPath) {
  EXPECT_EQ(searchPath(*map_, Vec3(1, 1, 1), Vec3(3.0, 1, 1), AstarConfig{}).status, SearchStatus::kGoalBlocked);
  // Close the gap at y >= 4: now the right half is unreachable.
  for (int y = 0; y < map_->sizeVoxels().y(); ++y)
    for (int z = 0; z < map_->sizeVoxels().z(); ++z)
      map_->setOccupancy(Vec3i(map_->worldToIndex(Vec3(3.0, 0, 0)).x(), y, z), Occupancy::kOccupied);
  EXPECT_EQ(searchPath(*map_, Vec3(1, 1, 1), Vec3(5, 1, 1), AstarConfig{}).status, SearchStatus::kNoPath);
}


// A random map: 4 x 4 x 1.5 m, obstacles (inflated 0.1 m), unknown voxels, an unknown margin.
std::unique_ptr<OccupancyMap> randomMap(unsigned seed) {
  faep::map::MapConfig mc;
  mc.margin_m = 0.2;
  mc.inflation_m = 0.1;
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(4, 4, 1.5);
  auto map = std::make_unique<OccupancyMap>(mc, box);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const Vec3i n = map->sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const double r = u(rng);
        const Vec3i idx(x, y, z);
        if (!map->isInBox(idx)) continue;  // the margin stays unknown
        // Even seeds: a wall at x = 2 m cuts the map in two (unreachable goals).
        const bool wall = seed % 2 == 0 && std::fabs(map->indexToWorld(idx).x() - 2.05) < 0.01;
        map->setOccupancy(idx, wall || r < 0.03 ? Occupancy::kOccupied
                                                : (r < 0.06 ? Occupancy::kUnknown : Occupancy::kFree));
      }
  return map;
}

// Dijkstra over the 26-connected voxel lattice with searchPath's passability rule (traversable;
// from a start inside the inflation also free voxels within start_escape_radius_m of it reached by
// steps that lead outwards, fewer obstacles covering each than the one before): the shortest
// lattice distance from start to every voxel (infinity when unreachable).
std::vector<double> latticeDistances(const OccupancyMap& map, const Vec3i& start, double escape_radius_m) {
  const double res = map.resolution();
  const double escape2 = isTraversable(map, start) ? -1.0 : std::pow(escape_radius_m / res, 2);
  auto passable = [&](const Vec3i& from, const Vec3i& i) {
    if (!map.isInMap(i)) return false;
    if (isTraversable(map, i)) return true;
    return map.occupancy(i) == Occupancy::kFree && (i - start).squaredNorm() <= escape2 &&
           map.inflationCount(i) < map.inflationCount(from);
  };
  std::vector<double> dist(map.voxelCount(), std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  dist[map.linearIndex(start)] = 0;
  open.push({0.0, map.linearIndex(start)});
  while (!open.empty()) {
    const auto [d, lin] = open.top();
    open.pop();
    if (d > dist[lin]) continue;
    const Vec3i cur = map.fromLinear(lin);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Vec3i nb = cur + Vec3i(dx, dy, dz);
          if ((dx == 0 && dy == 0 && dz == 0) || !passable(cur, nb)) continue;
          const double nd = d + res * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          if (nd < dist[map.linearIndex(nb)]) {
            dist[map.linearIndex(nb)] = nd;
            open.push({nd, map.linearIndex(nb)});
          }
        }
  }
  return dist;
}

// With an admissible heuristic (lambda_heu = 1) and no budget, A* on the voxel lattice returns the
// shortest lattice path: its length equals Dijkstra's distance to the goal (start and goal at voxel
// centres), or is shorter when start and goal see each other; and it finds a path exactly when
// Dijkstra reaches the goal. Starts include voxels next to the map border and inside the
// inflation (the start-escape rule).
TEST(AstarRandomMaps, ShortestLatticePathAsDijkstra) {
  int found = 0, no_path = 0, compared = 0, from_traversable = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const auto map = randomMap(seed);
    std::mt19937 rng(100 + seed);
    const Vec3i n = map->sizeVoxels();
    std::uniform_int_distribution<int> ux(0, n.x() - 1), uy(0, n.y() - 1), uz(0, n.z() - 1);
    AstarConfig ac;
    ac.lambda_heu = 1.0;
    ac.max_expansions = 0;
    for (int q = 0; q < 40; ++q) {
      Vec3i s(ux(rng), uy(rng), uz(rng)), g(ux(rng), uy(rng), uz(rng));
      if (map->occupancy(s) != Occupancy::kFree || !isTraversable(*map, g) || s == g) continue;
      const std::vector<double> dist = latticeDistances(*map, s, ac.start_escape_radius_m);
      const Vec3 s_W = map->indexToWorld(s), g_W = map->indexToWorld(g);
      const PathResult r = searchPath(*map, s_W, g_W, ac);
      const double d = dist[map->linearIndex(g)];
      if (std::isinf(d)) {
        EXPECT_EQ(r.status, SearchStatus::kNoPath) << "seed " << seed << " query " << q;
        ++no_path;
        continue;
      }
      ASSERT_EQ(r.status, SearchStatus::kFound) << "seed " << seed << " query " << q;
      ++found;
      // A start outside the inflation has no escape: the path never enters it.
      if (isTraversable(*map, s)) {
        for (const Vec3& p : r.path_W)
          EXPECT_TRUE(isTraversable(*map, map->worldToIndex(p))) << "seed " << seed << " query " << q;
        ++from_traversable;
      }
      if (lineOfSight(*map, s_W, g_W)) {
        EXPECT_LE(r.length_m, d + 1e-9);
      } else {
        EXPECT_NEAR(r.length_m, d, 1e-9) << "seed " << seed << " query " << q;
        ++compared;
      }
    }
  }
  // The instances exercise both outcomes and real detours.
  EXPECT_GT(found, 40);
  EXPECT_GT(compared, 20);
  EXPECT_GT(no_path, 0);
  EXPECT_GT(from_traversable, 20);
}

// On a coarse lattice (step 3) every move of the returned path is a lattice move whose voxels are
// traversable, and the same query twice gives the same path and expansion count.
TEST(AstarRandomMaps, CoarseLatticePathsAreClearAndRepeatable) {
  const auto map = randomMap(7);
  std::mt19937 rng(7);
  const Vec3i n = map->sizeVoxels();
  std::uniform_int_distribution<int> ux(0, n.x() - 1), uy(0, n.y() - 1), uz(0, n.z() - 1);
  AstarConfig ac;
  ac.step_voxels = 3;
  ac.lambda_heu = 10.0;
  ac.max_expansions = 1000;
  int found = 0;
  for (int q = 0; q < 60; ++q) {
    const Vec3i s(ux(rng), uy(rng), uz(rng)), g(ux(rng), uy(rng), uz(rng));
    if (!isTraversable(*map, s) || !isTraversable(*map, g)) continue;
    const PathResult r = searchPath(*map, map->indexToWorld(s), map->indexToWorld(g), ac);
    const PathResult again = searchPath(*map, map->indexToWorld(s), map->indexToWorld(g), ac);
    EXPECT_EQ(r.status, again.status);
    EXPECT_EQ(r.expansions, again.expansions);
    EXPECT_EQ(r.path_W, again.path_W);
    if (r.status != SearchStatus::kFound || r.path_W.size() <= 2) continue;
    ++found;
    // Interior moves (not the first and last connection): 3 voxels along one of the 26 directions.
    for (size_t i = 1; i + 2 < r.path_W.size(); ++i) {
      const Vec3i a = map->worldToIndex(r.path_W[i]), b = map->worldToIndex(r.path_W[i + 1]);
      const Vec3i d = b - a;
      EXPECT_EQ(d.cwiseAbs().maxCoeff(), 3);
      for (int k = 0; k < 3; ++k) EXPECT_TRUE(d[k] == 0 || std::abs(d[k]) == 3);
      for (int j = 1; j <= 3; ++j) EXPECT_TRUE(isTraversable(*map, a + j * (d / 3)));
    }
  }
  EXPECT_GT(found, 10);
}

}  // namespace
