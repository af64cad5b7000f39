// Algorithm 1's ViewpointsInLocal through the FAEP planner's own call path: the list plan() hands
// to the motion stage holds V_n and one viewpoint per other cluster.
#include <gtest/gtest.h>

#include <set>

#include "faep/planner/tour_exploration_planner.h"

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::map::Occupancy;
using faep::map::OccupancyMap;
using namespace faep::planner;

namespace {

// Box 16 x 8 x 2 m, known free for x < 4 and unknown beyond: a frontier plane at x = 3.95 that the
// finder splits into clusters of at most 2 m.
std::unique_ptr<OccupancyMap> halfKnownMap() {
  faep::map::MapConfig mc;
  mc.margin_m = 0.5;
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(16, 8, 2);
  auto map = std::make_unique<OccupancyMap>(mc, box);
  const Vec3i n = map->sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3i idx(x, y, z);
        if (map->isInBox(idx) && map->indexToWorld(idx).x() < 4.0) map->setOccupancy(idx, Occupancy::kFree);
      }
  return map;
}

bool samePoint(const faep::heading::Viewpoint& a, const faep::frontier::Viewpoint& b) {
  return (a.p_W - b.p_W).norm() < 1e-12 && a.yaw_rad == b.yaw_rad;
}

// A FAEP planner (every cluster a ViewpointsInLocal candidate) that planned once from (2, 4, 1).
std::unique_ptr<TourExplorationPlanner> plannedOnce(const OccupancyMap& map, VehicleState* state) {
  PlannerConfig config;
  config.heading_small_area_only = false;
  auto faep = std::make_unique<TourExplorationPlanner>(TourExplorationPlanner::Method::kFaep, config,
                                                       faep::sensing::FovModel{});
  faep->onMapUpdate(map, map.explorationBox());
  state->p_W = Vec3(2, 4, 1);
  faep->plan(map, *state, nullptr);
  return faep;
}

TEST(HeadingViewpoints, PlanPassesVnAndEachClusterOnce) {
  auto map = halfKnownMap();
  VehicleState state;
  const auto planner = plannedOnce(*map, &state);
  const TourExplorationPlanner& faep = *planner;
  const auto& clusters = faep.frontiers().frontiers();
  ASSERT_GE(clusters.size(), 2u);
  const auto& vps = faep.lastHeadingViewpoints();
  // V_n plus one viewpoint per other cluster: exactly one entry per cluster, none twice.
  ASSERT_EQ(vps.size(), clusters.size());
  std::set<const faep::frontier::Frontier*> owners;
  for (const auto& v : vps)
    for (const auto& f : clusters)
      for (const auto& c : f.viewpoints)
        if (samePoint(v, c)) owners.insert(&f);
  EXPECT_EQ(owners.size(), clusters.size());
}

TEST(HeadingViewpoints, RefinedClusterCountsOnceAndVnCounts) {
  auto map = halfKnownMap();
  VehicleState state;
  const auto planner = plannedOnce(*map, &state);
  const TourExplorationPlanner& faep = *planner;
  const auto& clusters = faep.frontiers().frontiers();
  ASSERT_GE(clusters.size(), 2u);
  ASSERT_GE(clusters[1].viewpoints.size(), 2u);
  // A decision by hand: target A = clusters[0]; B = clusters[1] refined to its second viewpoint.
  faep::tour::TourDecision d;
  d.target_uid = clusters[0].uid;
  d.next = clusters[0].viewpoints.front();
  d.order = {clusters[0].uid, clusters[1].uid};
  d.refined = {clusters[0].viewpoints.front(), clusters[1].viewpoints[1]};
  const auto vps = faep.headingViewpoints(*map, d, state.p_W);
  ASSERT_EQ(vps.size(), clusters.size());
  EXPECT_TRUE(samePoint(vps[0], d.next));                    // V_n first
  EXPECT_TRUE(samePoint(vps[1], clusters[1].viewpoints[1]));  // B's refined viewpoint, B's best not added
  for (size_t i = 2; i < vps.size(); ++i) EXPECT_FALSE(samePoint(vps[i], clusters[1].viewpoints.front()));
  // Only V_n and B: ViewpointsInLocal (no radius or bearing limit here) counts N_v = 2 > 1, the two
  // stages; V_n alone gives N_v = 1, one stage. Before, B counted twice without V_n.
  faep::heading::HeadingConfig hc;
  hc.local_radius_m = 100.0;
  hc.max_bearing_deg = 180.0;
  const faep::heading::Viewpoint vn = vps[0];
  EXPECT_EQ(faep::heading::decideHeading(state.p_W, 0.0, vn, {vps[0], vps[1]}, nullptr, hc).num_local, 2);
  EXPECT_TRUE(faep::heading::decideHeading(state.p_W, 0.0, vn, {vps[0], vps[1]}, nullptr, hc).two_stage);
  EXPECT_FALSE(faep::heading::decideHeading(state.p_W, 0.0, vn, {vps[0]}, nullptr, hc).two_stage);
}

}  // namespace
