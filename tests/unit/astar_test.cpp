// Geometric A* and pruning around a wall.
#include "faep/motion/astar.h"

#include <gtest/gtest.h>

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

TEST_F(AstarTest, BlockedGoalAndNoPath) {
  EXPECT_EQ(searchPath(*map_, Vec3(1, 1, 1), Vec3(3.0, 1, 1), AstarConfig{}).status, SearchStatus::kGoalBlocked);
  // Close the gap at y >= 4: now the right half is unreachable.
  for (int y = 0; y < map_->sizeVoxels().y(); ++y)
    for (int z = 0; z < map_->sizeVoxels().z(); ++z)
      map_->setOccupancy(Vec3i(map_->worldToIndex(Vec3(3.0, 0, 0)).x(), y, z), Occupancy::kOccupied);
  EXPECT_EQ(searchPath(*map_, Vec3(1, 1, 1), Vec3(5, 1, 1), AstarConfig{}).status, SearchStatus::kNoPath);
}

}  // namespace
