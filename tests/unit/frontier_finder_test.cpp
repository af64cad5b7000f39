// Frontier detection, clustering, splitting and viewpoints on hand-made maps.
#include "faep/frontier/frontier_finder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::frontier::FrontierConfig;
using faep::frontier::FrontierFinder;
using faep::map::MapConfig;
using faep::map::Occupancy;
using faep::map::OccupancyMap;

namespace {

Box3 makeBox(Vec3 lo, Vec3 hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

// Sets every voxel of the exploration box whose centre lies in [lo, hi) to occ.
void fillBox(OccupancyMap* map, Vec3 lo, Vec3 hi, Occupancy occ) {
  const Vec3i n = map->sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3i idx(x, y, z);
        const Vec3 p = map->indexToWorld(idx);
        if (map->isInBox(idx) && (p.array() >= lo.array()).all() && (p.array() < hi.array()).all())
          map->setOccupancy(idx, occ);
      }
}

// Marks every voxel of the box with centre x < x_free_m free; the rest stays unknown.
void fillFreeBelowX(OccupancyMap* map, double x_free_m) {
  const double inf = std::numeric_limits<double>::infinity();
  fillBox(map, Vec3(-inf, -inf, -inf), Vec3(x_free_m, inf, inf), Occupancy::kFree);
}

class FrontierFinderTest : public ::testing::Test {
 protected:
  FrontierFinderTest() {
    MapConfig mc;
    mc.margin_m = 0.5;
    // Box 4 x 8 x 2 m; the known part is x < 2 m.
    map_ = std::make_unique<OccupancyMap>(mc, makeBox(Vec3(0, 0, 0), Vec3(4, 8, 2)));
    fillFreeBelowX(map_.get(), 2.0);
  }
  std::unique_ptr<OccupancyMap> map_;
  faep::sensing::FovModel fov_;
};

TEST_F(FrontierFinderTest, PlaneOfFrontierCellsSplitsIntoTwoClusters) {
  FrontierFinder finder(FrontierConfig{}, fov_);
  const auto update = finder.update(*map_, map_->explorationBox());
  // Frontier cells: the layer x = 1.95 (its +x neighbour is unknown), 80 cells in y, and in z the
  // centres 0.45 ... 1.95 (16 cells; 0.05 ... 0.35 lie in the ignored 0.4 m floor band):
  // 80 * 16 = 1280 cells. The 8 m long plane is more than 2 m from its mean, so it splits once
  // along y into two 4 m halves of 640 cells each.
  const auto all = finder.frontiers().size() + finder.dormant().size();
  ASSERT_EQ(all, 2u);
  size_t cells = 0;
  for (const auto* list : {&finder.frontiers(), &finder.dormant()})
    for (const auto& f : *list) {
      EXPECT_EQ(f.cells.size(), 640u);
      EXPECT_NEAR(f.mean_W.x(), 1.95, 1e-9);
      EXPECT_NEAR(f.mean_W.z(), 1.2, 1e-9);
      cells += f.cells.size();
    }
  EXPECT_EQ(cells, 1280u);
  EXPECT_EQ(update.removed_uids.size(), 0u);
}

TEST_F(FrontierFinderTest, CoveredTriggerCountsTheLostFractionOfACluster) {
  // The two 640-cell halves of the plane x = 1.95 (y < 4 and y > 4). Mapping the slab x in [2, 2.1)
  // for y < 0.7 takes 7 x 16 = 112 cells of the first half off the frontier (17.5 %, below
  // min_view_finish_fraction 0.2 = 128 cells); for y < 1.0, 160 cells (25 %): covered.
  FrontierFinder finder(FrontierConfig{}, fov_);
  finder.update(*map_, map_->explorationBox());
  std::vector<uint64_t> low, high;  // uids of the y < 4 and y > 4 halves
  for (const auto* list : {&finder.frontiers(), &finder.dormant()})
    for (const auto& f : *list) (f.mean_W.y() < 4 ? low : high).push_back(f.uid);
  ASSERT_EQ(low.size(), 1u);
  ASSERT_EQ(high.size(), 1u);
  const double inf = std::numeric_limits<double>::infinity();
  const Box3 changed = makeBox(Vec3(2.0, 0.0, 0.0), Vec3(2.1, 1.0, 2.0));
  fillBox(map_.get(), Vec3(2.0, -inf, -inf), Vec3(2.1, 0.7, inf), Occupancy::kFree);
  EXPECT_FALSE(finder.isCovered(*map_, low[0]));
  EXPECT_FALSE(finder.isAnyCovered(*map_, changed));
  fillBox(map_.get(), Vec3(2.0, -inf, -inf), Vec3(2.1, 1.0, inf), Occupancy::kFree);
  EXPECT_TRUE(finder.isCovered(*map_, low[0]));
  EXPECT_FALSE(finder.isCovered(*map_, high[0]));
  EXPECT_TRUE(finder.isAnyCovered(*map_, changed));
  // FUEL's trigger only looks at clusters the updates touched: a box that meets the other half
  // only (or no update at all) does not fire.
  EXPECT_FALSE(finder.isAnyCovered(*map_, makeBox(Vec3(2.0, 6.0, 0.0), Vec3(2.1, 7.0, 2.0))));
  EXPECT_FALSE(finder.isAnyCovered(*map_, Box3::Empty()));
}

TEST_F(FrontierFinderTest, ViewpointsLookTowardsTheUnknownSide) {
  FrontierFinder finder(FrontierConfig{}, fov_);
  finder.update(*map_, map_->explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 2u);
  for (const auto& f : finder.frontiers()) {
    ASSERT_FALSE(f.viewpoints.empty());
    for (size_t i = 0; i < f.viewpoints.size(); ++i) {
      const auto& vp = f.viewpoints[i];
      EXPECT_LT(vp.p_W.x(), 2.0 - 0.21);                 // known side, clear of the unknown
      EXPECT_LT(std::fabs(vp.yaw_rad), M_PI / 2);          // facing +x, towards the cells
      EXPECT_GT(vp.visible_cells, 15);                     // min_visib_num
      if (i > 0) {
        EXPECT_LE(vp.visible_cells, f.viewpoints[i - 1].visible_cells);  // best first
      }
      EXPECT_NEAR(std::hypot(vp.p_W.x() - f.mean_W.x(), vp.p_W.y() - f.mean_W.y()), 2.0, 0.51);
    }
  }
}

TEST_F(FrontierFinderTest, IncrementalUpdateReplacesOnlyTouchedClusters) {
  FrontierFinder finder(FrontierConfig{}, fov_);
  finder.update(*map_, map_->explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 2u);
  // The cluster with y > 4 keeps its uid; the other one is touched: we observe x in [2, 2.1)
  // for y < 4 (one more layer of free voxels).
  uint64_t upper_uid = 0;
  for (const auto& f : finder.frontiers())
    if (f.mean_W.y() > 4) upper_uid = f.uid;
  ASSERT_NE(upper_uid, 0u);
  fillBox(map_.get(), Vec3(2.0, 0, 0), Vec3(2.1, 3.9, 2), Occupancy::kFree);
  const auto update = finder.update(*map_, makeBox(Vec3(1.9, 0, 0), Vec3(2.1, 3.9, 2)));
  EXPECT_EQ(update.removed_uids.size(), 1u);
  ASSERT_NE(finder.find(upper_uid), nullptr);
  // The new frontier layer is at x = 2.05 for y < 3.9, plus the step's side faces.
  bool found_shifted = false;
  for (const auto* list : {&finder.frontiers(), &finder.dormant()})
    for (const auto& f : *list)
      if (f.uid != upper_uid && f.mean_W.x() > 2.0) found_shifted = true;
  EXPECT_TRUE(found_shifted);
}

TEST_F(FrontierFinderTest, UnreachableClusterIsSetAsideAfterRepeatedFailures) {
  FrontierFinder finder(FrontierConfig{}, fov_);
  finder.update(*map_, map_->explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 2u);
  const uint64_t uid = finder.frontiers().front().uid;
  // Three failures in a row set it aside; a success in between starts the count again.
  EXPECT_FALSE(finder.noteUnreachable(uid, 3));
  EXPECT_FALSE(finder.noteUnreachable(uid, 3));
  finder.noteReachable(uid);
  EXPECT_FALSE(finder.noteUnreachable(uid, 3));
  EXPECT_FALSE(finder.noteUnreachable(uid, 3));
  EXPECT_NE(finder.find(uid), nullptr);
  EXPECT_TRUE(finder.noteUnreachable(uid, 3));
  EXPECT_EQ(finder.frontiers().size(), 1u);
  EXPECT_EQ(finder.dormant().size(), 1u);
  EXPECT_EQ(finder.dormant().front().uid, uid);
}

// An obstacle seen after a cluster was made, next to one of its viewpoints, leaves the cluster's
// cells frontier but makes that viewpoint a goal no search can reach (A*: goal_blocked). A planner
// that picked it would set the whole cluster aside as unreachable (the crash-restore maze run
// ended as no_frontier at 72.5 % coverage so). The cluster is renewed instead: a new uid and
// viewpoints sampled again, all of them traversable; the untouched cluster keeps its uid.
TEST_F(FrontierFinderTest, ViewpointRuledOutByALaterObstacleRenewsItsCluster) {
  FrontierFinder finder(FrontierConfig{}, fov_);
  finder.update(*map_, map_->explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 2u);
  const faep::frontier::Frontier* upper = nullptr;
  const faep::frontier::Frontier* lower = nullptr;
  for (const auto& f : finder.frontiers()) (f.mean_W.y() > 4 ? upper : lower) = &f;
  ASSERT_TRUE(upper != nullptr && lower != nullptr);
  const uint64_t upper_uid = upper->uid, lower_uid = lower->uid;
  const size_t upper_cells = upper->cells.size();
  // The upper cluster's viewpoint farthest from the lower one's: an obstacle voxel 0.1 m beside it
  // (inside the 0.2 m inflation), far from every cell and from the lower cluster's viewpoints.
  Vec3 vp = upper->viewpoints.front().p_W;
  for (const auto& v : upper->viewpoints)
    if (v.p_W.y() > vp.y()) vp = v.p_W;
  const Vec3i obstacle = map_->worldToIndex(vp + Vec3(0, 0.1, 0));
  map_->setOccupancy(obstacle, Occupancy::kOccupied);
  ASSERT_TRUE(map_->isInflatedOccupied(map_->worldToIndex(vp)));
  for (const auto& v : lower->viewpoints) ASSERT_GT((v.p_W - vp).norm(), 1.0);
  const Vec3 c = map_->indexToWorld(obstacle);
  const auto update = finder.update(*map_, makeBox(c - Vec3::Constant(0.05), c + Vec3::Constant(0.05)));

  EXPECT_EQ(finder.find(upper_uid), nullptr);
  ASSERT_EQ(update.removed_uids.size(), 1u);
  EXPECT_EQ(update.removed_uids.front(), upper_uid);
  ASSERT_NE(finder.find(lower_uid), nullptr);
  ASSERT_EQ(finder.frontiers().size(), 2u);
  for (const auto& f : finder.frontiers()) {
    ASSERT_FALSE(f.viewpoints.empty());
    for (const auto& v : f.viewpoints) {
      const Vec3i idx = map_->worldToIndex(v.p_W);
      EXPECT_EQ(map_->occupancy(idx), Occupancy::kFree);
      EXPECT_FALSE(map_->isInflatedOccupied(idx)) << v.p_W.transpose();
    }
    if (f.uid != lower_uid) {
      EXPECT_EQ(update.added_uids, std::vector<uint64_t>{f.uid});
      EXPECT_EQ(f.cells.size(), upper_cells);  // the same cells, still flagged as a cluster's
    }
  }
  // A later search over everything finds no second copy of the renewed cluster's cells.
  finder.update(*map_, map_->explorationBox());
  EXPECT_EQ(finder.frontiers().size() + finder.dormant().size(), 2u);
}

TEST(FrontierFinder, SmallClustersAreDropped) {
  MapConfig mc;
  OccupancyMap map(mc, makeBox(Vec3(0, 0, 0), Vec3(4, 4, 2)));
  // A known 10 x 5 x 2 slab of free voxels inside unknown space: every cell touches the unknown
  // above or below, so all 10*5*2 = 100 cells are frontier -> not > 100: dropped.
  const Vec3i base = map.worldToIndex(Vec3(1.05, 1.05, 1.05));
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 2; ++z) map.setOccupancy(base + Vec3i(x, y, z), Occupancy::kFree);
  faep::sensing::FovModel fov;
  FrontierFinder finder(FrontierConfig{}, fov);
  finder.update(map, map.explorationBox());
  EXPECT_EQ(finder.frontiers().size() + finder.dormant().size(), 0u);
  FrontierConfig loose;
  loose.cluster_min_voxels = 99;
  FrontierFinder finder2(loose, fov);
  finder2.update(map, map.explorationBox());
  EXPECT_EQ(finder2.frontiers().size() + finder2.dormant().size(), 1u);
}

TEST(FrontierFinder, PartsOfACutClusterOutsideTheSearchBoxAreFoundAgain) {
  MapConfig mc;
  OccupancyMap map(mc, makeBox(Vec3(0, 0, 0), Vec3(4, 4, 2)));
  fillBox(&map, Vec3(0, 0, 0), Vec3(2, 4, 2), Occupancy::kFree);
  FrontierConfig config;
  config.search_margin_xy_m = 0.0;
  config.search_margin_z_m = 0.0;
  faep::sensing::FovModel fov;
  FrontierFinder finder(config, fov);
  finder.update(map, map.explorationBox());
  // One plane x = 1.95: 40 cells in y times 16 in z (0.45 ... 1.95) = 640, at most 1.95 m from its
  // mean in y: not split.
  ASSERT_EQ(finder.frontiers().size() + finder.dormant().size(), 1u);
  // A post in front of the plane at y in [1.9, 2.1) cuts it: those two rows lose their unknown
  // neighbour, and the plane falls into two parts of 19 rows, 19 * 16 = 304 cells each. The update
  // box holds only the two cut rows, so neither part touches the search box.
  fillBox(&map, Vec3(2.0, 1.9, 0), Vec3(2.1, 2.1, 2), Occupancy::kOccupied);
  const auto update = finder.update(map, makeBox(Vec3(1.92, 1.92, 0), Vec3(2.08, 2.08, 2)));
  EXPECT_EQ(update.removed_uids.size(), 1u);
  size_t clusters = 0;
  for (const auto* list : {&finder.frontiers(), &finder.dormant()})
    for (const auto& f : *list) {
      ++clusters;
      EXPECT_EQ(f.cells.size(), 304u);
    }
  EXPECT_EQ(clusters, 2u);
}

TEST(FrontierFinder, ClusterWithoutViewpointsIsSampledAgainWhenItsSurroundingsAreMapped) {
  MapConfig mc;
  OccupancyMap map(mc, makeBox(Vec3(0, 0, 0), Vec3(4, 4, 2)));
  // A wall x in [1.7, 1.8) with free space x in [1.8, 2.0) behind it: the plane x = 1.95 (640
  // cells) is frontier, and its candidates (x < 1.7 or x > 2.0) are all in unknown space.
  fillBox(&map, Vec3(1.7, 0, 0), Vec3(1.8, 4, 2), Occupancy::kOccupied);
  fillBox(&map, Vec3(1.8, 0, 0), Vec3(2.0, 4, 2), Occupancy::kFree);
  faep::sensing::FovModel fov;
  FrontierFinder finder(FrontierConfig{}, fov);
  finder.update(map, map.explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 0u);
  ASSERT_EQ(finder.dormant().size(), 1u);
  const uint64_t old_uid = finder.dormant().front().uid;
  EXPECT_EQ(finder.dormant().front().cells.size(), 640u);
  // The space in front gets mapped and the wall turns out to be free: the plane's cells do not
  // change (x = 1.85 still has no unknown neighbour), but its candidates are now in free space.
  fillBox(&map, Vec3(0, 0, 0), Vec3(1.8, 4, 2), Occupancy::kFree);
  const auto update = finder.update(map, makeBox(Vec3(0, 0, 0), Vec3(1.8, 4, 2)));
  ASSERT_EQ(finder.frontiers().size(), 1u);
  EXPECT_EQ(finder.dormant().size(), 0u);
  const auto& f = finder.frontiers().front();
  EXPECT_EQ(f.cells.size(), 640u);
  EXPECT_FALSE(f.viewpoints.empty());
  EXPECT_NE(f.uid, old_uid);
  EXPECT_EQ(update.removed_uids, std::vector<uint64_t>{old_uid});
  EXPECT_EQ(update.added_uids, std::vector<uint64_t>{f.uid});
}

// A corridor y < 3, a wall y in [3.0, 3.2) with a door x in [3.6, 4.4), and behind it a known strip
// x in [2, 6), y in [3.2, 3.6) of a room that is otherwise unknown up to the box's end at y = 5.2.
class DoorwayTest : public ::testing::Test {
 protected:
  DoorwayTest() : map_(MapConfig{}, makeBox(Vec3(0, 0, 0), Vec3(8, 5.2, 2))) {
    fillBox(&map_, Vec3(0, 0, 0), Vec3(8, 3.0, 2), Occupancy::kFree);
    fillBox(&map_, Vec3(0, 3.0, 0), Vec3(8, 3.2, 2), Occupancy::kOccupied);
    fillBox(&map_, Vec3(3.6, 3.0, 0), Vec3(4.4, 3.2, 2), Occupancy::kFree);
    fillBox(&map_, Vec3(2, 3.2, 0), Vec3(6, 3.6, 2), Occupancy::kFree);
  }
  const faep::frontier::Frontier* only(const FrontierFinder& finder) const {
    const size_t n = finder.frontiers().size() + finder.dormant().size();
    if (n != 1) return nullptr;
    return finder.frontiers().empty() ? &finder.dormant().front() : &finder.frontiers().front();
  }
  OccupancyMap map_;
  faep::sensing::FovModel fov_;
};

TEST_F(DoorwayTest, ClusterBehindTheWallHasWeakViewpointsWhenARoomIsBehindIt) {
  // The strip's frontier cells: its far row (40) and its two ends (3 each) per layer, 16 layers:
  // 46 * 16 = 736. From the corridor only the few seen through the door are in sight.
  FrontierConfig strict;
  strict.fallback_min_visib_num = strict.min_visib_num;  // no weak viewpoints
  FrontierFinder without(strict, fov_);
  without.update(map_, map_.explorationBox());
  const auto* f0 = only(without);
  ASSERT_NE(f0, nullptr);
  EXPECT_EQ(f0->cells.size(), 736u);
  EXPECT_TRUE(f0->viewpoints.empty());
  EXPECT_EQ(without.frontiers().size(), 0u);

  FrontierFinder with(FrontierConfig{}, fov_);
  with.update(map_, map_.explorationBox());
  ASSERT_EQ(with.frontiers().size(), 1u);
  const auto& f = with.frontiers().front();
  ASSERT_FALSE(f.viewpoints.empty());
  for (const auto& vp : f.viewpoints) {
    EXPECT_LT(vp.p_W.y(), 3.0);  // in the corridor
    EXPECT_GT(vp.visible_cells, 5);
    EXPECT_LE(vp.visible_cells, 15);
  }
}

TEST_F(DoorwayTest, WeakViewpointsNeedTheUnknownVolumeBehind) {
  // The unknown space the strip borders: the room's 80 x 20 columns less the strip's 40 x 4, times
  // 16 layers above the 0.4 m floor band: 1440 * 16 = 23040 voxels = 23.04 m^3.
  FrontierConfig enough;
  enough.weak_min_unknown_m3 = 23.0;
  FrontierFinder a(enough, fov_);
  a.update(map_, map_.explorationBox());
  EXPECT_EQ(a.frontiers().size(), 1u);
  FrontierConfig too_much;
  too_much.weak_min_unknown_m3 = 23.1;
  FrontierFinder b(too_much, fov_);
  b.update(map_, map_.explorationBox());
  EXPECT_EQ(b.frontiers().size(), 0u);
  EXPECT_EQ(b.dormant().size(), 1u);
}

TEST(FrontierConfig, InvalidFieldIsNamed) {
  FrontierConfig c;
  c.min_view_finish_fraction = 1.5;
  std::string why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("frontier.min_view_finish_fraction = 1.5"), std::string::npos) << why;
}

}  // namespace
