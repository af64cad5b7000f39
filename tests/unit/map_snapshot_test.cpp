// Map snapshots: a round trip restores every voxel's log-odds exactly, with inflation and the
// explored volume rebuilt; blobs of another geometry or cut short are rejected.
#include "faep/map/map_snapshot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace faep::map {
namespace {

OccupancyMap makeMap() {
  MapConfig c;
  c.resolution_m = 0.1;
  c.margin_m = 0.5;
  Box3 box;
  box.min_m = Vec3(-2, -2, 0);
  box.max_m = Vec3(2, 2, 2);
  return OccupancyMap(c, box);
}

void fill(OccupancyMap* m) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.8, 1.8), z(0.1, 1.9);
  IntegrationConfig ic;
  // The same points in every frame: their voxels become occupied (three hits), the rays free.
  std::vector<Vec3> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), z(rng));
  for (int f = 0; f < 5; ++f) m->integratePoints(pts, Vec3(0, 0, 1), ic);
}

TEST(MapSnapshot, RoundTripIsExact) {
  OccupancyMap a = makeMap();
  fill(&a);
  const std::string blob = serializeMapSnapshot(a);
  OccupancyMap b = makeMap();
  std::string why;
  ASSERT_TRUE(deserializeMapSnapshot(blob, &b, &why)) << why;
  EXPECT_DOUBLE_EQ(a.exploredVolumeM3(), b.exploredVolumeM3());
  EXPECT_GT(a.exploredVolumeM3(), 0.0);
  size_t occupied = 0;
  const Vec3i n = a.sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int zz = 0; zz < n.z(); ++zz) {
        const Vec3i i(x, y, zz);
        const float la = a.logOdds(i), lb = b.logOdds(i);
        ASSERT_TRUE((std::isnan(la) && std::isnan(lb)) || la == lb) << x << " " << y << " " << zz;
        ASSERT_EQ(a.isInflatedOccupied(i), b.isInflatedOccupied(i));
        occupied += a.occupancy(i) == Occupancy::kOccupied;
      }
  EXPECT_GT(occupied, 0u);
  // Run-length encoding keeps the blob far below 2 bytes per voxel for a mostly unknown map.
  EXPECT_LT(blob.size(), a.voxelCount());
}

TEST(MapSnapshot, RejectsOtherGeometryAndTruncation) {
  OccupancyMap a = makeMap();
  fill(&a);
  const std::string blob = serializeMapSnapshot(a);
  MapConfig c;
  c.resolution_m = 0.2;
  Box3 box;
  box.min_m = Vec3(-2, -2, 0);
  box.max_m = Vec3(2, 2, 2);
  OccupancyMap other(c, box);
  std::string why;
  EXPECT_FALSE(deserializeMapSnapshot(blob, &other, &why));
  EXPECT_NE(why.find("map snapshot"), std::string::npos);
  OccupancyMap b = makeMap();
  EXPECT_FALSE(deserializeMapSnapshot(blob.substr(0, blob.size() - 3), &b, &why));
  OccupancyMap d = makeMap();
  EXPECT_FALSE(deserializeMapSnapshot("garbage", &d, &why));
}

}  // namespace
}  // namespace faep::map
