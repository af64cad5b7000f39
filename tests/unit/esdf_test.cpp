// ESDF of the occupancy grid: exact distances against brute force, a plane, saturation, unknown
// handling, local updates, and the trilinear distance / gradient queries.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "faep/map/occupancy_map.h"

namespace faep::map {
namespace {

// 4 x 4 x 2 m, no margin: 40 x 40 x 20 voxels, faces on multiples of 0.1 m. Everything free.
class EsdfTest : public ::testing::Test {
 protected:
  EsdfTest() : map_(makeConfig(), makeBox()) {
    const Vec3i s = map_.sizeVoxels();
    for (int x = 0; x < s.x(); ++x)
      for (int y = 0; y < s.y(); ++y)
        for (int z = 0; z < s.z(); ++z) map_.setOccupancy(Vec3i(x, y, z), Occupancy::kFree);
  }
  static MapConfig makeConfig() {
    MapConfig c;
    c.margin_m = 0.0;
    c.esdf_max_distance_m = 2.0;
    return c;
  }
  static Box3 makeBox() {
    Box3 b;
    b.max_m = Vec3(4, 4, 2);
    return b;
  }
  void occupyPlaneX(int x) {
    const Vec3i s = map_.sizeVoxels();
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) map_.setOccupancy(Vec3i(x, y, z), Occupancy::kOccupied);
  }
  // Centre-to-centre distance to the nearest obstacle voxel, saturated: the definition.
  double bruteForce(const Vec3i& q) const {
    const Vec3i s = map_.sizeVoxels();
    double best = 1e9;
    for (int x = 0; x < s.x(); ++x)
      for (int y = 0; y < s.y(); ++y)
        for (int z = 0; z < s.z(); ++z) {
          const Occupancy o = map_.occupancy(Vec3i(x, y, z));
          const bool obstacle = o == Occupancy::kOccupied ||
                                (o == Occupancy::kUnknown && !map_.config().esdf_unknown_as_free);
          if (obstacle) best = std::min(best, (Vec3i(x, y, z) - q).cast<double>().norm() * map_.resolution());
        }
    return std::min(best, map_.config().esdf_max_distance_m);
  }
  OccupancyMap map_;
};

TEST_F(EsdfTest, DistanceFromAPlane) {
  occupyPlaneX(10);  // x in [1.0, 1.1), centres at 1.05
  map_.updateEsdfAll();
  // 0.5 m from the plane's centres: exactly five voxels.
  EXPECT_NEAR(map_.distance(Vec3(1.55, 2.05, 1.05)), 0.5, 0.05);
  EXPECT_NEAR(map_.distance(Vec3(1.55, 2.05, 1.05)), 0.5, 1e-6);
  EXPECT_NEAR(map_.distance(Vec3(0.55, 2.05, 1.05)), 0.5, 1e-6);
  // Between centres the interpolation is linear in x.
  EXPECT_NEAR(map_.distance(Vec3(1.6, 2.02, 1.03)), 0.55, 1e-6);
  Vec3 g;
  map_.distance(Vec3(1.6, 2.02, 1.03), &g);
  EXPECT_NEAR(g.x(), 1.0, 1e-6);  // away from the plane
  EXPECT_NEAR(g.y(), 0.0, 1e-9);
  EXPECT_NEAR(g.z(), 0.0, 1e-9);
  map_.distance(Vec3(0.6, 2.02, 1.03), &g);
  EXPECT_NEAR(g.x(), -1.0, 1e-6);
  EXPECT_EQ(map_.voxelDistance(Vec3i(10, 5, 5)), 0.0);
}

TEST_F(EsdfTest, SaturatesAtMaxDistance) {
  occupyPlaneX(10);
  map_.updateEsdfAll();
  EXPECT_NEAR(map_.voxelDistance(Vec3i(29, 5, 5)), 1.9, 1e-6);
  EXPECT_NEAR(map_.voxelDistance(Vec3i(30, 5, 5)), 2.0, 1e-6);
  EXPECT_NEAR(map_.voxelDistance(Vec3i(39, 5, 5)), 2.0, 1e-6);  // 2.9 m away
  Vec3 g;
  EXPECT_NEAR(map_.distance(Vec3(3.55, 2.05, 1.05), &g), 2.0, 1e-6);
  EXPECT_NEAR(g.norm(), 0.0, 1e-9);
}

TEST_F(EsdfTest, MatchesBruteForceWithRandomObstacles) {
  std::mt19937 rng(3);
  const Vec3i s = map_.sizeVoxels();
  std::uniform_int_distribution<int> dx(0, s.x() - 1), dy(0, s.y() - 1), dz(0, s.z() - 1);
  for (int i = 0; i < 12; ++i) map_.setOccupancy(Vec3i(dx(rng), dy(rng), dz(rng)), Occupancy::kOccupied);
  map_.updateEsdfAll();
  int wrong = 0;
  for (int i = 0; i < 400; ++i) {
    const Vec3i q(dx(rng), dy(rng), dz(rng));
    wrong += std::fabs(map_.voxelDistance(q) - bruteForce(q)) > 1e-5;
  }
  EXPECT_EQ(wrong, 0);
}

TEST_F(EsdfTest, LocalUpdateIsExactInsideTheBox) {
  map_.setOccupancy(Vec3i(5, 5, 5), Occupancy::kOccupied);
  map_.updateEsdfAll();
  // A new obstacle far away from the old one; update only a 1 m box around it.
  map_.setOccupancy(Vec3i(30, 30, 10), Occupancy::kOccupied);
  Box3 box;
  box.min_m = Vec3(2.5, 2.5, 0.5);
  box.max_m = Vec3(3.5, 3.5, 1.5);
  map_.updateEsdf(box);
  const Vec3i lo = map_.worldToIndex(box.min_m), hi = map_.worldToIndex(box.max_m);
  int wrong = 0;
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int z = lo.z(); z <= hi.z(); ++z) wrong += std::fabs(map_.voxelDistance(Vec3i(x, y, z)) - bruteForce(Vec3i(x, y, z))) > 1e-5;
  EXPECT_EQ(wrong, 0);
  EXPECT_NEAR(map_.voxelDistance(Vec3i(30, 30, 10)), 0.0, 1e-9);
  EXPECT_NEAR(map_.voxelDistance(Vec3i(33, 34, 10)), 0.5, 1e-6);  // 3-4-5
  EXPECT_NEAR(map_.voxelDistance(Vec3i(30, 30, 15)), 0.5, 1e-6);  // in the box, 5 voxels above
  // Outside the box only obstacles are read: its voxels keep the old transform (saturated here,
  // although the new obstacle is 1.0 m away).
  EXPECT_NEAR(map_.voxelDistance(Vec3i(30, 30, 0)), 2.0, 1e-6);
  EXPECT_NEAR(map_.voxelDistance(Vec3i(6, 5, 5)), 0.1, 1e-6);
}

TEST(EsdfUnknown, UnknownIsObstacleUnlessConfigured) {
  MapConfig c;
  c.margin_m = 0.0;
  Box3 b;
  b.max_m = Vec3(2, 2, 2);
  {
    OccupancyMap map(c, b);  // all unknown
    map.setOccupancy(Vec3i(10, 10, 10), Occupancy::kFree);
    map.updateEsdfAll();
    EXPECT_NEAR(map.voxelDistance(Vec3i(10, 10, 10)), 0.1, 1e-6);
    EXPECT_NEAR(map.voxelDistance(Vec3i(11, 10, 10)), 0.0, 1e-9);
  }
  {
    c.esdf_unknown_as_free = true;
    OccupancyMap map(c, b);
    EXPECT_NEAR(map.voxelDistance(Vec3i(10, 10, 10)), 2.0, 1e-6);  // before any update too
    map.setOccupancy(Vec3i(10, 10, 10), Occupancy::kOccupied);
    map.updateEsdfAll();
    EXPECT_NEAR(map.voxelDistance(Vec3i(10, 10, 10)), 0.0, 1e-9);
    EXPECT_NEAR(map.voxelDistance(Vec3i(13, 14, 10)), 0.5, 1e-6);
    EXPECT_NEAR(map.voxelDistance(Vec3i(0, 0, 0)), std::min(2.0, std::sqrt(300.0) * 0.1), 1e-6);
  }
}

TEST_F(EsdfTest, OutsideTheMapIsZero) {
  map_.updateEsdfAll();
  Vec3 g(1, 1, 1);
  EXPECT_EQ(map_.distance(Vec3(-0.5, 1, 1), &g), 0.0);
  EXPECT_EQ(g.norm(), 0.0);
  EXPECT_EQ(map_.voxelDistance(Vec3i(-1, 0, 0)), 0.0);
}

TEST_F(EsdfTest, GradientMatchesFiniteDifferences) {
  map_.setOccupancy(Vec3i(20, 20, 10), Occupancy::kOccupied);
  map_.setOccupancy(Vec3i(14, 25, 6), Occupancy::kOccupied);
  map_.updateEsdfAll();
  const Vec3 p(1.873, 2.211, 0.917);
  Vec3 g;
  map_.distance(p, &g);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * h;
    const double fd = (map_.distance(p + e) - map_.distance(p - e)) / (2 * h);
    EXPECT_NEAR(g[k], fd, 1e-5) << k;
  }
}

}  // namespace
}  // namespace faep::map
