// The frontier finder samples a viewpoint-less dormant cluster again only where the map changed
// class near its candidates: on walks through built-in scenes, every cluster it skipped gets no
// viewpoint from a full re-sampling either.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "faep/frontier/frontier_finder.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/scene.h"

namespace faep::frontier {
namespace {

bool overlaps(const Box3& a, const Box3& b) {
  return !a.empty() && !b.empty() && (a.min_m.array() <= b.max_m.array()).all() &&
         (b.min_m.array() <= a.max_m.array()).all();
}

// Frames along a walk; every `per_update` frames the finder updates over their bounding box. After
// each update, every viewpoint-less dormant cluster whose ring the box reached (the ones the finder
// sampled before it kept change stamps) is sampled in full: none may have a viewpoint.
void walkAndCheck(const char* scene_name, int frames, int per_update, double step_m) {
  sim::Scene scene;
  std::string why;
  ASSERT_TRUE(sim::loadScene(scene_name, sim::SceneOptions{}, &scene, &why)) << why;
  map::OccupancyMap map(map::MapConfig{}, scene.exploration_box);
  const sim::DepthRenderer renderer(scene.truth, sim::DepthRendererConfig{});
  const sensing::FovModel fov;
  const FrontierConfig config;
  FrontierFinder finder(config, fov);
  const double reach = config.candidate_rmax_m + config.min_candidate_clearance_m;
  Box3 pending = Box3::Empty();
  int reached = 0, skipped = 0, sampled = 0;
  Vec3 p = scene.start_position_W;
  for (int k = 0; k < frames; ++k) {
    const double heading = 0.04 * k;
    const Vec3 next = p + step_m * Vec3(std::cos(heading), std::sin(heading), 0.0);
    if (!scene.truth.collides(next, 0.4)) p = next;
    const Pose T = sensing::cameraPoseFromBody(p, 0.5 * k);
    const map::IntegrationResult r = map.integrateDepth(renderer.render(T), renderer.config().camera, T, {});
    ASSERT_TRUE(r.ok) << r.message;
    pending.expand(r.updated_box);
    if ((k + 1) % per_update != 0) continue;
    const FrontierUpdate u = finder.update(map, pending);
    sampled += u.dormant_sampled;
    for (const Frontier& f : finder.dormant()) {
      if (!f.viewpoints.empty()) continue;
      Box3 ring = f.box_W;
      ring.min_m.array() -= reach;
      ring.max_m.array() += reach;
      if (!overlaps(ring, pending)) continue;
      ++reached;
      if (f.sampled_at != map.classChanges()) ++skipped;  // not sampled by this update
      EXPECT_TRUE(finder.chooseViewpoints(map, f).empty()) << scene_name << " frame " << k << " uid " << f.uid;
    }
    pending = Box3::Empty();
  }
  std::printf("%s: viewpoint-less dormant clusters an update reached: %d, of them not sampled again: %d; "
              "samplings: %d\n", scene_name, reached, skipped, sampled);
  EXPECT_GT(reached, 0);  // the walk has such clusters (else the check above checks nothing)
}

// Sets every voxel of the box whose centre lies in [lo, hi) to occ.
void fillBox(map::OccupancyMap* map, Vec3 lo, Vec3 hi, map::Occupancy occ) {
  const Vec3i n = map->sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3 p = map->indexToWorld(Vec3i(x, y, z));
        if (map->isInBox(Vec3i(x, y, z)) && (p.array() >= lo.array()).all() && (p.array() < hi.array()).all())
          map->setOccupancy(Vec3i(x, y, z), occ);
      }
}

TEST(FrontierIncremental, DormantClusterIsSampledAgainOnlyWhenItsRingChanged) {
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(12, 4, 2);
  map::OccupancyMap map(map::MapConfig{}, box);
  // A wall x in [1.7, 1.8) with free space x in [1.8, 2.0) behind it: the plane x = 1.95 is
  // frontier and its candidates (x < 1.7 or x > 2.0, within 2.71 m) are all in unknown space.
  fillBox(&map, Vec3(1.7, 0, 0), Vec3(1.8, 4, 2), map::Occupancy::kOccupied);
  fillBox(&map, Vec3(1.8, 0, 0), Vec3(2.0, 4, 2), map::Occupancy::kFree);
  FrontierFinder finder(FrontierConfig{}, sensing::FovModel{});
  finder.update(map, map.explorationBox());
  ASSERT_EQ(finder.frontiers().size(), 0u);
  ASSERT_EQ(finder.dormant().size(), 1u);
  const uint64_t uid = finder.dormant().front().uid;
  // Space far beyond the ring (x > 8 m) is mapped; the update's box spans the whole map, so it
  // reaches the ring, but nothing there changed: no sampling, and a full one finds nothing either.
  fillBox(&map, Vec3(8, 0, 0), Vec3(12, 4, 2), map::Occupancy::kFree);
  FrontierUpdate u = finder.update(map, map.explorationBox());
  EXPECT_EQ(u.dormant_sampled, 0);
  ASSERT_EQ(finder.dormant().size(), 1u);
  EXPECT_EQ(finder.dormant().front().uid, uid);
  EXPECT_TRUE(finder.chooseViewpoints(map, finder.dormant().front()).empty());
  // The space in front of the wall gets mapped: the ring changed, the cluster is sampled and back.
  fillBox(&map, Vec3(0, 0, 0), Vec3(1.7, 4, 2), map::Occupancy::kFree);
  u = finder.update(map, map.explorationBox());
  EXPECT_EQ(u.dormant_sampled, 1);
  ASSERT_EQ(finder.frontiers().size(), 1u);
  EXPECT_NE(finder.frontiers().front().uid, uid);
  EXPECT_FALSE(finder.frontiers().front().viewpoints.empty());
}

TEST(FrontierIncremental, SkippedDormantClustersGetNoViewpointFromAFullSampling) {
  walkAndCheck("maze", 300, 20, 0.2);
  walkAndCheck("office", 300, 15, 0.2);
}

}  // namespace
}  // namespace faep::frontier
