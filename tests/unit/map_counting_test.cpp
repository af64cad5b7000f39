// The map's counted voxel set (known voxels of a given set, kept as they change), its class-change
// stamps, and the sparse per-frame marks, whose pages go back to a free list after each frame.
#include <gtest/gtest.h>

#include <random>

#include "faep/map/map_snapshot.h"
#include "faep/map/occupancy_map.h"
#include "faep/map/voxel_pages.h"

namespace faep::map {
namespace {

Box3 box4() {
  Box3 box;
  box.min_m = Vec3(-2, -2, 0);
  box.max_m = Vec3(2, 2, 2);
  return box;
}

// Every third voxel of the grid.
std::vector<uint64_t> everyThird(size_t n) {
  std::vector<uint64_t> bits((n + 63) / 64, 0);
  for (size_t i = 0; i < n; i += 3) bits[i >> 6] |= uint64_t{1} << (i & 63);
  return bits;
}

size_t scanKnown(const OccupancyMap& m, const std::vector<uint64_t>& bits) {
  size_t known = 0;
  for (size_t i = 0; i < m.voxelCount(); ++i)
    if (((bits[i >> 6] >> (i & 63)) & 1) && m.isKnownLinear(i)) ++known;
  return known;
}

void integrateRandom(OccupancyMap* m, unsigned seed, int frames) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.8, 1.8), z(0.1, 1.9);
  std::vector<Vec3> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), z(rng));
  for (int f = 0; f < frames; ++f) ASSERT_TRUE(m->integratePoints(pts, Vec3(0, 0, 1), IntegrationConfig{}).ok);
}

TEST(MapCounting, CountedVoxelsEqualAScanOfTheSet) {
  for (MapLayout layout : {MapLayout::kDense, MapLayout::kSparse}) {
    MapConfig c;
    c.layout = layout;
    OccupancyMap m(c, box4());
    integrateRandom(&m, 1, 2);  // some voxels known before the set is given
    const std::vector<uint64_t> bits = everyThird(m.voxelCount());
    m.setCountedVoxels(bits);
    EXPECT_EQ(m.knownCountedVoxels(), scanKnown(m, bits));
    EXPECT_GT(m.knownCountedVoxels(), 0u);
    integrateRandom(&m, 2, 4);
    EXPECT_EQ(m.knownCountedVoxels(), scanKnown(m, bits));
    m.setOccupancy(m.fromLinear(0), Occupancy::kFree);  // voxel 0 is in the set
    m.setOccupancy(m.fromLinear(3), Occupancy::kUnknown);
    EXPECT_EQ(m.knownCountedVoxels(), scanKnown(m, bits));
    // A snapshot restored into a map holding the set counts the same.
    OccupancyMap restored(c, box4());
    restored.setCountedVoxels(bits);
    EXPECT_EQ(restored.knownCountedVoxels(), 0u);
    std::string why;
    ASSERT_TRUE(deserializeMapSnapshot(serializeMapSnapshot(m), &restored, &why)) << why;
    EXPECT_EQ(restored.knownCountedVoxels(), m.knownCountedVoxels());
  }
}

TEST(MapCounting, ClassChangesAreStampedWhereTheyHappen) {
  OccupancyMap m(MapConfig{}, box4());  // 0.1 m voxels, cells of 0.8 m
  auto around = [](Vec3 c, double r) {
    Box3 b;
    b.min_m = c - Vec3::Constant(r);
    b.max_m = c + Vec3::Constant(r);
    return b;
  };
  const uint64_t n0 = m.classChanges();
  m.setOccupancy(m.worldToIndex(Vec3(1.05, 1.05, 1.05)), Occupancy::kFree);  // unknown -> free
  EXPECT_EQ(m.classChanges(), n0 + 1);
  EXPECT_TRUE(m.changedSince(around(Vec3(1.05, 1.05, 1.05), 0.01), n0));
  EXPECT_FALSE(m.changedSince(around(Vec3(-1.5, -1.5, 1.0), 0.3), n0));  // other cells
  EXPECT_FALSE(m.changedSince(around(Vec3(1.05, 1.05, 1.05), 0.01), m.classChanges()));
  EXPECT_FALSE(m.changedSince(Box3::Empty(), n0));
  const uint64_t n1 = m.classChanges();
  m.setOccupancy(m.worldToIndex(Vec3(1.05, 1.05, 1.05)), Occupancy::kFree);  // free again: no change
  EXPECT_EQ(m.classChanges(), n1);
  m.setOccupancy(m.worldToIndex(Vec3(1.05, 1.05, 1.05)), Occupancy::kOccupied);  // free -> occupied
  EXPECT_TRUE(m.changedSince(around(Vec3(1.05, 1.05, 1.05), 0.01), n1));
  // A box past the grid's edge still meets the border cells; one wholly outside meets none.
  m.setOccupancy(Vec3i(0, 0, 0), Occupancy::kOccupied);
  EXPECT_TRUE(m.changedSince(around(m.indexToWorld(Vec3i(0, 0, 0)) - Vec3::Constant(1.0), 1.05), n1));
  EXPECT_FALSE(m.changedSince(around(Vec3(-50, -50, -50), 1.0), n0));
}

TEST(MapCounting, RecycledPagesReadAsTheFillAndAreReused) {
  VoxelPages<uint8_t> pages;
  pages.reset(1 << 16, 8, 0);  // 256 pages of 256
  for (size_t i = 0; i < (1 << 16); i += 1024) pages.set(i, 7);  // 64 pages
  EXPECT_EQ(pages.allocatedPages(), 64u);
  const size_t bytes = pages.bytes();
  for (size_t i = 0; i < (1 << 16); i += 1024) pages.set(i, 0);  // the caller resets what it wrote
  pages.recycle();
  EXPECT_EQ(pages.allocatedPages(), 0u);
  EXPECT_FALSE(pages.allocated(0));
  EXPECT_EQ(pages.get(0), 0);
  // Other pages than before: the recycled ones serve them, nothing more is held.
  for (size_t i = 512; i < (1 << 16); i += 1024) pages.set(i, 9);
  EXPECT_EQ(pages.allocatedPages(), 64u);
  EXPECT_EQ(pages.bytes(), bytes);
  EXPECT_EQ(pages.get(512), 9);
  EXPECT_EQ(pages.get(513), 0);
  EXPECT_EQ(pages.get(0), 0);
}

TEST(MapCounting, SparseMarksDoNotGrowWithTheFramesSeen) {
  // The same frame from two far-apart places: the marks of the second reuse the first one's pages,
  // so the map grows by the log-odds and inflation pages only, as in a single frame.
  MapConfig c;
  c.layout = MapLayout::kSparse;
  Box3 box;
  box.min_m = Vec3(-20, -2, 0);
  box.max_m = Vec3(20, 2, 2);
  OccupancyMap m(c, box);
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(-18 + 0.01 * i, 1.5, 1.0);
  const size_t empty = m.mapBytes();
  ASSERT_TRUE(m.integratePoints(pts, Vec3(-18, 0, 1), IntegrationConfig{}).ok);
  const size_t one = m.mapBytes() - empty;
  for (Vec3& p : pts) p.x() += 34;
  ASSERT_TRUE(m.integratePoints(pts, Vec3(16, 0, 1), IntegrationConfig{}).ok);
  const size_t two = m.mapBytes() - empty;
  EXPECT_GT(one, 0u);
  EXPECT_LT(two, 2 * one);  // without recycling: exactly twice (marks pages of both places)
}

}  // namespace
}  // namespace faep::map
