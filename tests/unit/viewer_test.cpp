// The viewer's wire format (hand-checked bytes), the hub's per-page merging and whole state for late
// pages, and the model's voxel deltas on a small map.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "faep/viewer/viewer_hub.h"
#include "faep/viewer/viewer_model.h"
#include "faep/viewer/wire.h"

namespace faep::viewer {
namespace {

TEST(ViewerWire, VoxelDeltaBytesByHand) {
  // Added {300, 5, 6}: sorted 5, 6, 300 -> differences 5, 1, 294 = 0x126 -> varint 0xa6 0x02.
  const std::string m = encodeVoxelDelta({300, 5, 6}, {7}, false);
  const std::string expected = {1, 0, 3, 5, 1, static_cast<char>(0xa6), 0x02, 1, 7};
  EXPECT_EQ(m, expected);
  std::vector<uint32_t> added, removed;
  bool reset = true;
  ASSERT_TRUE(decodeVoxelDelta(m, &added, &removed, &reset));
  EXPECT_FALSE(reset);
  EXPECT_EQ(added, (std::vector<uint32_t>{5, 6, 300}));
  EXPECT_EQ(removed, (std::vector<uint32_t>{7}));
  EXPECT_FALSE(decodeVoxelDelta(m.substr(0, 6), &added, &removed, &reset));  // cut inside a varint
}

TEST(ViewerWire, FrontiersRoundTrip) {
  const std::vector<ClusterCells> in = {{12, true, {3, 1, 2}}, {99999, false, {}}};
  std::vector<ClusterCells> out;
  ASSERT_TRUE(decodeFrontiers(encodeFrontiers(in), &out));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].uid, 12u);
  EXPECT_TRUE(out[0].active);
  EXPECT_EQ(out[0].cells, (std::vector<uint32_t>{1, 2, 3}));
  EXPECT_EQ(out[1].uid, 99999u);
  EXPECT_FALSE(out[1].active);
}

ViewerUpdate voxels(std::vector<uint32_t> added, std::vector<uint32_t> removed, const std::string& live) {
  ViewerUpdate u;
  u.added = std::move(added);
  u.removed = std::move(removed);
  u.live = live;
  return u;
}

TEST(ViewerHub, LatePageGetsWholeStateAndSlowPageGetsMergedChanges) {
  ViewerHub hub("{\"type\":\"hello\"}", 100);
  hub.push(voxels({1, 2, 3}, {}, "{\"type\":\"live\",\"n\":1}"));
  int wakes = 0;
  const int page = hub.attach([&] { ++wakes; });
  std::vector<OutMessage> m = hub.take(page);
  ASSERT_EQ(m.size(), 3u);  // hello, all voxels (reset), live
  EXPECT_EQ(*m[0].data, "{\"type\":\"hello\"}");
  std::vector<uint32_t> added, removed;
  bool reset = false;
  ASSERT_TRUE(decodeVoxelDelta(*m[1].data, &added, &removed, &reset));
  EXPECT_TRUE(reset);
  EXPECT_EQ(added, (std::vector<uint32_t>{1, 2, 3}));
  EXPECT_TRUE(hub.take(page).empty());  // nothing new: the page is idle now
  // Three updates while the page does not take: one voxel message with the net change, latest live.
  hub.push(voxels({4}, {1}, "{\"type\":\"live\",\"n\":2}"));
  hub.push(voxels({5}, {4}, "{\"type\":\"live\",\"n\":3}"));
  hub.push(voxels({1}, {}, "{\"type\":\"live\",\"n\":4}"));
  EXPECT_EQ(wakes, 1);  // woken once, by the first
  m = hub.take(page);
  ASSERT_EQ(m.size(), 2u);
  ASSERT_TRUE(decodeVoxelDelta(*m[0].data, &added, &removed, &reset));
  EXPECT_FALSE(reset);
  EXPECT_EQ(added, (std::vector<uint32_t>{1, 5}));
  EXPECT_EQ(removed, (std::vector<uint32_t>{4}));
  EXPECT_EQ(nlohmann::json::parse(*m[1].data)["n"], 4);
  hub.detach(page);
  EXPECT_EQ(hub.pages(), 0);
}

TEST(ViewerModel, ReportsOccupiedVoxelsAsDeltas) {
  map::MapConfig config;
  Box3 box;
  box.min_m = Vec3(0, 0, 0);
  box.max_m = Vec3(2, 2, 1);
  map::OccupancyMap m(config, box);
  SessionInfo info;
  ViewerModel model(m, info);
  const nlohmann::json hello = nlohmann::json::parse(model.helloJson());
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["size"][2], m.sizeVoxels().z());

  // A planner is needed for frontiers and plans: any registered one on this map.
  planner::PlannerConfig pc;
  std::string why;
  auto planner = planner::makePlanner("faep", pc, sensing::FovModel{}, &why);
  ASSERT_TRUE(planner) << why;
  LiveNumbers live;
  const Vec3i a(12, 12, 12), b(13, 12, 12);
  m.setOccupancy(a, map::Occupancy::kOccupied);
  m.setOccupancy(b, map::Occupancy::kOccupied);
  ViewerUpdate u = model.update(m, Box3::Empty(), *planner, nullptr, live);
  EXPECT_EQ(u.added.size(), 2u);
  EXPECT_TRUE(u.removed.empty());
  ASSERT_TRUE(u.frontiers);  // the first update carries the frontier set and the plan
  ASSERT_TRUE(u.plan);
  EXPECT_EQ(nlohmann::json::parse(u.live)["occupied_voxels"], 2);

  m.setOccupancy(a, map::Occupancy::kFree);
  Box3 around;
  around.expand(m.indexToWorld(a));
  u = model.update(m, around, *planner, nullptr, live);
  EXPECT_TRUE(u.added.empty());
  EXPECT_EQ(u.removed, (std::vector<uint32_t>{static_cast<uint32_t>(m.linearIndex(a))}));
  EXPECT_FALSE(u.frontiers);  // unchanged
  EXPECT_FALSE(u.plan);
  EXPECT_EQ(model.occupiedCount(), 1u);
}

}  // namespace
}  // namespace faep::viewer
