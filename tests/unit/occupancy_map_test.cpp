// Occupancy grid: lattice, log-odds fusion of depth frames and point clouds, clipping, inflation,
// explored volume, config checks and the OctoMap round trip. Numbers are checkable by hand.
#include "faep/map/occupancy_map.h"

#include "faep/map/map_snapshot.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <set>

namespace faep::map {
namespace {

double logit(double p) { return std::log(p / (1.0 - p)); }

// A small camera: 8 x 6 px, f = 30 px, principal point (4, 3). At 3 m depth neighbouring pixels are
// 3 / 30 = 0.1 m (one voxel) apart; pixel (4, 3) looks along the optical axis.
sensing::PinholeCamera smallCamera() {
  sensing::PinholeCamera cam;
  cam.width_px = 8;
  cam.height_px = 6;
  cam.fx_px = 30.0;
  cam.fy_px = 30.0;
  cam.cx_px = 4.0;
  cam.cy_px = 3.0;
  return cam;
}

sensing::DepthImage constantDepth(const sensing::PinholeCamera& cam, sensing::DepthEncoding enc, float depth_m) {
  sensing::DepthImage img = sensing::DepthImage::Make(cam.width_px, cam.height_px, enc);
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u) img.setDepthM(u, v, depth_m);
  return img;
}

size_t countState(const OccupancyMap& map, Occupancy occ) {
  size_t n = 0;
  const Vec3i s = map.sizeVoxels();
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) n += map.occupancy(Vec3i(x, y, z)) == occ;
  return n;
}

// x faces on multiples of 0.1 m (x = 3.0 is a face); y and z faces at +-0.05, so the optical axis
// (y = z = 0) runs through voxel centres. No margin: the map is the box, 60 x 41 x 21 voxels.
class OccupancyMapTest : public ::testing::Test {
 protected:
  OccupancyMapTest() : map_(makeConfig(), makeBox()) {}
  static MapConfig makeConfig() {
    MapConfig c;
    c.margin_m = 0.0;
    return c;
  }
  static Box3 makeBox() {
    Box3 b;
    b.min_m = Vec3(-1.0, -2.05, -1.05);
    b.max_m = Vec3(5.0, 2.05, 1.05);
    return b;
  }
  IntegrationConfig skip1() const {
    IntegrationConfig c;
    c.pixel_skip = 1;
    return c;
  }
  // Camera at the origin, body yaw 0: optical z = world +x.
  Pose pose_ = sensing::cameraPoseFromBody(Vec3::Zero(), 0.0);
  sensing::PinholeCamera cam_ = smallCamera();
  OccupancyMap map_;
};

TEST_F(OccupancyMapTest, LatticeAndIndexing) {
  EXPECT_EQ(map_.sizeVoxels(), Vec3i(60, 41, 21));
  EXPECT_NEAR(map_.mapBox().min_m.x(), -1.0, 1e-12);
  EXPECT_NEAR(map_.mapBox().max_m.y(), 2.05, 1e-9);
  EXPECT_EQ(map_.worldToIndex(Vec3(3.05, 0.0, 0.0)), Vec3i(40, 20, 10));
  EXPECT_TRUE(map_.indexToWorld(Vec3i(40, 20, 10)).isApprox(Vec3(3.05, 0.0, 0.0), 1e-9));
  EXPECT_FALSE(map_.isInMap(Vec3(5.01, 0, 0)));
  EXPECT_FALSE(map_.isInMap(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)));
  EXPECT_EQ(map_.occupancy(Vec3i(-1, 0, 0)), Occupancy::kUnknown);
  EXPECT_EQ(map_.occupancy(Vec3(0, 0, 0)), Occupancy::kUnknown);
}

TEST(OccupancyMapLattice, MarginSnapsToVoxels) {
  MapConfig c;  // margin 1.0 m = 10 voxels
  Box3 b;
  b.min_m = Vec3(-8, -15, -0.1);
  b.max_m = Vec3(8, 15, 2);
  OccupancyMap map(c, b);
  EXPECT_EQ(map.sizeVoxels(), Vec3i(180, 320, 41));
  EXPECT_NEAR(map.mapBox().min_m.z(), -1.1, 1e-9);
  EXPECT_TRUE(map.isInBox(map.worldToIndex(Vec3(0, 0, 1))));
  EXPECT_FALSE(map.isInBox(map.worldToIndex(Vec3(8.5, 0, 1))));  // in the margin
  EXPECT_TRUE(map.isInMap(Vec3(8.5, 0, 1)));
  EXPECT_LE(map.bytesPerVoxel(), 8.0);
  // 6 bytes a voxel, plus the class-change stamps: 8 bytes per cell of 8^3 voxels (23 x 40 x 6 cells).
  EXPECT_DOUBLE_EQ(map.bytesPerVoxel(), 6.0 + 8.0 * (23 * 40 * 6) / (180.0 * 320 * 41));
}

TEST_F(OccupancyMapTest, WallAtThreeMetresOneFrame) {
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  const IntegrationResult r = map_.integrateDepth(depth, cam_, pose_, skip1());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.rays_cast, 48);
  EXPECT_EQ(r.pixels_no_return, 0);
  EXPECT_EQ(r.pixels_out_of_range, 0);
  // One hit from unknown: log-odds = logit(0.65) = 0.619, p = 0.65 < p_occ: known, not occupied yet.
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(3.05, 0, 0))), logit(0.65), 2e-4);
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0, 0)), Occupancy::kFree);
  // One miss: logit(0.35).
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(1.55, 0, 0))), logit(0.35), 2e-4);
  EXPECT_TRUE(std::isnan(map_.logOdds(map_.worldToIndex(Vec3(3.15, 0, 0)))));
  // Updated box: the origin and the 48 end points x = 3, y in [-0.3, 0.4], z in [-0.2, 0.3].
  EXPECT_NEAR(r.updated_box.min_m.x(), 0.0, 1e-6);
  EXPECT_NEAR(r.updated_box.max_m.x(), 3.0, 1e-6);
  EXPECT_NEAR(r.updated_box.min_m.y(), -0.3, 1e-6);
  EXPECT_NEAR(r.updated_box.max_m.y(), 0.4, 1e-6);
  EXPECT_NEAR(r.updated_box.min_m.z(), -0.2, 1e-6);
  EXPECT_NEAR(r.updated_box.max_m.z(), 0.3, 1e-6);
}

TEST_F(OccupancyMapTest, WallAtThreeMetresThreeFrames) {
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  // 2 hits: 1.238 < logit(0.8) = 1.386; 3 hits: 1.857 >= 1.386 -> occupied.
  map_.integrateDepth(depth, cam_, pose_, skip1());
  map_.integrateDepth(depth, cam_, pose_, skip1());
  EXPECT_EQ(countState(map_, Occupancy::kOccupied), 0u);
  map_.integrateDepth(depth, cam_, pose_, skip1());
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0, 0)), Occupancy::kOccupied);
  for (double x = 0.05; x < 2.96; x += 0.1) EXPECT_EQ(map_.occupancy(Vec3(x, 0, 0)), Occupancy::kFree) << x;
  for (double x = 3.15; x < 5.0; x += 0.1) EXPECT_EQ(map_.occupancy(Vec3(x, 0, 0)), Occupancy::kUnknown) << x;
  // Every pixel hits its own voxel of the x = [3.0, 3.1) layer: 8 x 6 occupied voxels.
  EXPECT_EQ(countState(map_, Occupancy::kOccupied), 48u);
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0.4, -0.2)), Occupancy::kOccupied);  // pixel (0, 5)
  EXPECT_EQ(map_.occupancy(Vec3(3.05, -0.3, 0.3)), Occupancy::kOccupied);  // pixel (7, 0)
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0.5, 0.0)), Occupancy::kUnknown);
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(3.05, 0, 0))), 3 * logit(0.65), 6e-4);
}

TEST_F(OccupancyMapTest, LogOddsClampAtPMinAndPMax) {
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  for (int i = 0; i < 10; ++i) map_.integrateDepth(depth, cam_, pose_, skip1());
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(3.05, 0, 0))), logit(0.90), 2e-4);
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(1.05, 0, 0))), logit(0.12), 2e-4);
}

TEST_F(OccupancyMapTest, PixelSkipReducesRays) {
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  IntegrationConfig c;
  c.pixel_skip = 2;  // u = 0,2,4,6; v = 0,2,4
  EXPECT_EQ(map_.integrateDepth(depth, cam_, pose_, c).rays_cast, 12);
  c.pixel_skip = 3;  // u = 0,3,6; v = 0,3
  EXPECT_EQ(map_.integrateDepth(depth, cam_, pose_, c).rays_cast, 6);
  c.pixel_skip = 1;
  EXPECT_EQ(map_.integrateDepth(depth, cam_, pose_, c).rays_cast, 48);
}

TEST_F(OccupancyMapTest, RepeatedRayEndsCastOnce) {
  // f = 300 px: at 3 m neighbouring pixels are 1 cm apart, so all 48 rays end in the axis voxel.
  sensing::PinholeCamera narrow = cam_;
  narrow.fx_px = narrow.fy_px = 300.0;
  const auto depth = constantDepth(narrow, sensing::DepthEncoding::k16UC1, 3.0f);
  IntegrationConfig c = skip1();
  EXPECT_EQ(map_.integrateDepth(depth, narrow, pose_, c).rays_cast, 1);
  map_.integrateDepth(depth, narrow, pose_, c);
  map_.integrateDepth(depth, narrow, pose_, c);
  EXPECT_EQ(countState(map_, Occupancy::kOccupied), 1u);
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0, 0)), Occupancy::kOccupied);

  OccupancyMap exact(makeConfig(), makeBox());
  c.skip_repeated_ray_ends = false;
  EXPECT_EQ(exact.integrateDepth(depth, narrow, pose_, c).rays_cast, 48);
  exact.integrateDepth(depth, narrow, pose_, c);
  exact.integrateDepth(depth, narrow, pose_, c);
  EXPECT_EQ(countState(exact, Occupancy::kOccupied), 1u);
  EXPECT_EQ(countState(exact, Occupancy::kFree), countState(map_, Occupancy::kFree));
}

// A 160 x 120 frame of a room (front wall 4.2 m, side walls 2.2 / 3.0 m, floor 1 m below):
// casting one ray per end voxel finds the same occupied voxels and nearly all free ones.
TEST(OccupancyMapRepeatedEnds, CloseToTracingEveryRay) {
  sensing::PinholeCamera cam;
  cam.width_px = 160;
  cam.height_px = 120;
  cam.fx_px = 95.34;
  cam.fy_px = 103.92;
  cam.cx_px = 80;
  cam.cy_px = 60;
  const Vec3 c_W(0.0, 0.0, 1.0);
  const Pose pose = sensing::cameraPoseFromBody(c_W, 0.3);
  auto depth = sensing::DepthImage::Make(cam.width_px, cam.height_px, sensing::DepthEncoding::k32FC1);
  for (int v = 0; v < cam.height_px; ++v)
    for (int u = 0; u < cam.width_px; ++u) {
      const Vec3 d = pose.linear() * cam.rayAtUnitDepth(u, v);
      double t = 1e9;
      if (d.x() > 1e-9) t = std::min(t, (4.2 - c_W.x()) / d.x());
      if (d.y() > 1e-9) t = std::min(t, (2.2 - c_W.y()) / d.y());
      if (d.y() < -1e-9) t = std::min(t, (-3.0 - c_W.y()) / d.y());
      if (d.z() < -1e-9) t = std::min(t, (0.0 - c_W.z()) / d.z());
      depth.setDepthM(u, v, static_cast<float>(std::min(t, 6.0)));
    }
  MapConfig mc;
  Box3 box;
  box.min_m = Vec3(-5, -5, 0);
  box.max_m = Vec3(5, 5, 2);
  OccupancyMap fast(mc, box), exact(mc, box);
  IntegrationConfig c;
  c.pixel_skip = 1;
  IntegrationConfig every = c;
  every.skip_repeated_ray_ends = false;
  for (int i = 0; i < 3; ++i) {
    fast.integrateDepth(depth, cam, pose, c);
    exact.integrateDepth(depth, cam, pose, every);
  }
  size_t occ_differ = 0, known_fast_only = 0, known_exact = 0, known_exact_only = 0;
  const Vec3i s = fast.sizeVoxels();
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) {
        const Vec3i i(x, y, z);
        occ_differ += (fast.occupancy(i) == Occupancy::kOccupied) != (exact.occupancy(i) == Occupancy::kOccupied);
        known_exact += exact.isKnown(i);
        known_fast_only += fast.isKnown(i) && !exact.isKnown(i);
        known_exact_only += exact.isKnown(i) && !fast.isKnown(i);
      }
  EXPECT_EQ(occ_differ, 0u);
  EXPECT_EQ(known_fast_only, 0u);
  EXPECT_GT(known_exact, 10000u);
  EXPECT_LT(static_cast<double>(known_exact_only), 0.01 * known_exact) << known_exact_only << " of " << known_exact;
}

TEST_F(OccupancyMapTest, MinRangePixelsIgnored) {
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 0.3f);
  const IntegrationResult r = map_.integrateDepth(depth, cam_, pose_, skip1());
  EXPECT_EQ(r.rays_cast, 0);
  EXPECT_EQ(r.pixels_out_of_range, 48);
  EXPECT_EQ(countState(map_, Occupancy::kFree) + countState(map_, Occupancy::kOccupied), 0u);
  EXPECT_DOUBLE_EQ(map_.exploredVolumeM3(), 0.0);
}

// 32FC1: axis pixel NaN, (0,0) zero, (7,5) beyond max range, (1,1) below min range.
sensing::DepthImage mixedFloatFrame(const sensing::PinholeCamera& cam) {
  auto img = constantDepth(cam, sensing::DepthEncoding::k32FC1, 3.0f);
  img.setDepthM(4, 3, std::numeric_limits<float>::quiet_NaN());
  img.setDepthM(0, 0, 0.0f);
  img.setDepthM(7, 5, 6.0f);
  img.setDepthM(1, 1, 0.3f);
  return img;
}

TEST_F(OccupancyMapTest, Float32NoReturnAsFree) {
  IntegrationConfig c = skip1();
  c.no_return_as_free = true;
  const IntegrationResult r = map_.integrateDepth(mixedFloatFrame(cam_), cam_, pose_, c);
  EXPECT_EQ(r.pixels_no_return, 2);
  EXPECT_EQ(r.pixels_out_of_range, 2);
  EXPECT_EQ(r.rays_cast, 47);  // all but the min-range pixel
  // The NaN axis pixel clears its ray to 4.5 m and marks nothing occupied.
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0, 0)), Occupancy::kFree);
  EXPECT_NEAR(map_.logOdds(map_.worldToIndex(Vec3(3.05, 0, 0))), logit(0.35), 2e-4);
  EXPECT_EQ(map_.occupancy(Vec3(4.45, 0, 0)), Occupancy::kFree);
  EXPECT_EQ(map_.occupancy(Vec3(4.65, 0, 0)), Occupancy::kUnknown);
  EXPECT_NEAR(r.updated_box.max_m.x(), 4.5, 1e-6);
}

TEST_F(OccupancyMapTest, Float32NoReturnIgnored) {
  IntegrationConfig c = skip1();
  c.no_return_as_free = false;
  const IntegrationResult r = map_.integrateDepth(mixedFloatFrame(cam_), cam_, pose_, c);
  EXPECT_EQ(r.pixels_no_return, 2);
  EXPECT_EQ(r.pixels_out_of_range, 2);
  EXPECT_EQ(r.rays_cast, 44);
  // Beyond x = 1.5 m the axis voxels belong to the axis pixel alone, which was skipped.
  for (double x = 2.05; x < 4.9; x += 0.1) EXPECT_EQ(map_.occupancy(Vec3(x, 0, 0)), Occupancy::kUnknown) << x;
  EXPECT_NEAR(r.updated_box.max_m.x(), 3.0, 1e-6);
}

TEST_F(OccupancyMapTest, RaysLeavingTheMapAreClipped) {
  // Camera 0.5 m before the map's +x face; the wall at 3 m lies outside the map.
  const Pose pose = sensing::cameraPoseFromBody(Vec3(4.5, 0, 0), 0.0);
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  IntegrationResult r;
  IntegrationConfig every_ray = skip1();
  every_ray.skip_repeated_ray_ends = false;  // clipped ends share voxels; trace them all here
  for (int i = 0; i < 3; ++i) r = map_.integrateDepth(depth, cam_, pose, every_ray);
  EXPECT_EQ(r.rays_cast, 48);
  EXPECT_EQ(countState(map_, Occupancy::kOccupied), 0u);  // clipped ends are not surfaces
  EXPECT_EQ(map_.occupancy(Vec3(4.95, 0, 0)), Occupancy::kFree);
  EXPECT_NEAR(r.updated_box.max_m.x(), 5.0, 1e-9);
  EXPECT_GE(r.updated_box.min_m.x(), map_.mapBox().min_m.x());
  EXPECT_LE(r.updated_box.max_m.y(), map_.mapBox().max_m.y());

  // Looking down from above the map: the whole frame misses the grid but the origin box stays inside.
  const Pose up = sensing::cameraPoseFromBody(Vec3(0, 0, 10), 0.0);
  const IntegrationResult r2 = map_.integrateDepth(depth, cam_, up, skip1());
  EXPECT_EQ(r2.rays_cast, 0);
  EXPECT_TRUE(map_.mapBox().contains(r2.updated_box.min_m));
  EXPECT_TRUE(map_.mapBox().contains(r2.updated_box.max_m));
}

TEST_F(OccupancyMapTest, CameraSizeMismatchRejected) {
  const auto depth = sensing::DepthImage::Make(4, 3, sensing::DepthEncoding::k16UC1);
  const IntegrationResult r = map_.integrateDepth(depth, cam_, pose_, skip1());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("4x3"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("8x6"), std::string::npos) << r.message;
  EXPECT_EQ(r.rays_cast, 0);
}

TEST_F(OccupancyMapTest, IntegratePointsSameSemantics) {
  const std::vector<Vec3> pts = {Vec3(3.0, 0, 0), Vec3(0, 10.0, 0), Vec3(0.2, 0, 0),
                                 Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)};
  IntegrationResult r;
  for (int i = 0; i < 3; ++i) r = map_.integratePoints(pts, Vec3::Zero(), IntegrationConfig());
  EXPECT_EQ(r.rays_cast, 2);
  EXPECT_EQ(r.pixels_out_of_range, 2);  // 10 m and 0.2 m
  EXPECT_EQ(r.pixels_no_return, 1);     // NaN
  EXPECT_EQ(map_.occupancy(Vec3(3.05, 0, 0)), Occupancy::kOccupied);
  EXPECT_EQ(map_.occupancy(Vec3(2.95, 0, 0)), Occupancy::kFree);
  // The 10 m point is truncated to a free ray of 4.5 m, clipped by the map at y = 2.05.
  EXPECT_EQ(map_.occupancy(Vec3(0, 1.95, 0)), Occupancy::kFree);
  EXPECT_EQ(countState(map_, Occupancy::kOccupied), 1u);
  EXPECT_NEAR(r.updated_box.max_m.y(), 2.05, 1e-9);
}

TEST_F(OccupancyMapTest, ExploredVolumeCountsKnownVoxelsInBox) {
  MapConfig c;  // 1 m margin: margin voxels are not explored volume
  OccupancyMap map(c, makeBox());
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  map.integrateDepth(depth, cam_, pose_, skip1());
  size_t known = 0;
  const Vec3i s = map.sizeVoxels();
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z)
        known += map.isKnown(Vec3i(x, y, z)) && map.isInBox(Vec3i(x, y, z));
  EXPECT_GT(known, 100u);
  EXPECT_NEAR(map.exploredVolumeM3(), known * 1e-3, 1e-9);
  const double before = map.exploredVolumeM3();
  map.setOccupancy(map.worldToIndex(Vec3(5.5, 0, 0)), Occupancy::kFree);  // margin: no change
  EXPECT_NEAR(map.exploredVolumeM3(), before, 1e-12);
  map.setOccupancy(map.worldToIndex(Vec3(1.05, 0, 0)), Occupancy::kUnknown);
  EXPECT_NEAR(map.exploredVolumeM3(), before - 1e-3, 1e-9);
}

TEST_F(OccupancyMapTest, InflationBallOfTwoVoxels) {
  ASSERT_EQ(map_.inflationRadiusVoxels(), 2);  // ceil(0.2 / 0.1)
  const Vec3i c(30, 20, 10);
  map_.setOccupancy(c, Occupancy::kOccupied);
  EXPECT_TRUE(map_.isInflatedOccupied(c));
  EXPECT_TRUE(map_.isInflatedOccupied(Vec3i(c + Vec3i(2, 0, 0))));
  EXPECT_TRUE(map_.isInflatedOccupied(Vec3i(c + Vec3i(1, 1, 1))));   // |o|^2 = 3 <= 4
  EXPECT_FALSE(map_.isInflatedOccupied(Vec3i(c + Vec3i(2, 1, 0))));  // |o|^2 = 5 > 4
  EXPECT_FALSE(map_.isInflatedOccupied(Vec3i(c + Vec3i(3, 0, 0))));
  map_.setOccupancy(c, Occupancy::kFree);
  EXPECT_FALSE(map_.isInflatedOccupied(c));
  EXPECT_FALSE(map_.isInflatedOccupied(Vec3i(c + Vec3i(1, 0, 0))));
}

TEST_F(OccupancyMapTest, InflationMatchesBruteForce) {
  std::mt19937 rng(7);
  const Vec3i s = map_.sizeVoxels();
  std::uniform_int_distribution<int> dx(0, s.x() - 1), dy(0, s.y() - 1), dz(0, s.z() - 1), docc(0, 2);
  for (int i = 0; i < 400; ++i)
    map_.setOccupancy(Vec3i(dx(rng), dy(rng), dz(rng)), static_cast<Occupancy>(docc(rng)));
  // And an integration flips voxels too (wall occupied after three frames, a corner at the edge).
  const auto depth = constantDepth(cam_, sensing::DepthEncoding::k16UC1, 3.0f);
  for (int i = 0; i < 3; ++i) map_.integrateDepth(depth, cam_, pose_, skip1());
  map_.setOccupancy(Vec3i(0, 0, 0), Occupancy::kOccupied);
  const int r = map_.inflationRadiusVoxels();
  int mismatches = 0;
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) {
        bool expect = false;
        for (int a = -r; a <= r && !expect; ++a)
          for (int b = -r; b <= r && !expect; ++b)
            for (int c = -r; c <= r && !expect; ++c)
              if (a * a + b * b + c * c <= r * r &&
                  map_.occupancy(Vec3i(x + a, y + b, z + c)) == Occupancy::kOccupied)
                expect = true;
        mismatches += expect != map_.isInflatedOccupied(Vec3i(x, y, z));
      }
  EXPECT_EQ(mismatches, 0);
}

// The count is one byte up to 254 and exact beyond (inflation_m 0.5 m: a ball of 515 voxels, a
// solid cube around a voxel fills it): counts rise past 255 and fall back through it, in both layouts.
TEST(OccupancyMapInflation, CountsPast255AreExact) {
  for (const MapLayout layout : {MapLayout::kDense, MapLayout::kSparse}) {
    MapConfig c;
    c.layout = layout;
    c.inflation_m = 0.5;
    Box3 b;
    b.min_m = Vec3(0, 0, 0);
    b.max_m = Vec3(2, 2, 2);
    OccupancyMap map(c, b);
    const size_t empty_bytes = map.mapBytes();
    const int r = map.inflationRadiusVoxels();
    ASSERT_EQ(r, 5);
    std::vector<Vec3i> cube;
    const Vec3i centre(20, 20, 20);
    for (int x = -6; x <= 6; ++x)
      for (int y = -6; y <= 6; ++y)
        for (int z = -6; z <= 6; ++z) cube.push_back(centre + Vec3i(x, y, z));
    auto brute = [&](const Vec3i& p) {
      int n = 0;
      for (int x = -r; x <= r; ++x)
        for (int y = -r; y <= r; ++y)
          for (int z = -r; z <= r; ++z)
            n += x * x + y * y + z * z <= r * r && map.occupancy(Vec3i(p + Vec3i(x, y, z))) == Occupancy::kOccupied;
      return n;
    };
    auto mismatches = [&]() {
      int bad = 0;
      for (int x = 12; x <= 28; ++x)
        for (int y = 12; y <= 28; y += 2)
          for (int z = 12; z <= 28; z += 4) bad += map.inflationCount(Vec3i(x, y, z)) != brute(Vec3i(x, y, z));
      return bad;
    };
    for (const Vec3i& v : cube) map.setOccupancy(v, Occupancy::kOccupied);
    EXPECT_EQ(map.inflationCount(centre), 515);
    EXPECT_EQ(mismatches(), 0);
    std::mt19937 rng(3);
    std::shuffle(cube.begin(), cube.end(), rng);
    for (size_t i = 0; i < cube.size(); ++i) {
      map.setOccupancy(cube[i], Occupancy::kFree);
      if (i % 300 == 0) {
        EXPECT_EQ(mismatches(), 0) << "after freeing " << i + 1;
      }
    }
    EXPECT_EQ(map.inflationCount(centre), 0);
    EXPECT_EQ(mismatches(), 0);
    if (layout == MapLayout::kDense) {
      EXPECT_EQ(map.mapBytes(), empty_bytes);  // no overflow entry left
    }
  }
}

TEST(OccupancyMapConfig, IsValidNamesTheField) {
  std::string why;
  EXPECT_TRUE(MapConfig().IsValid(&why));
  EXPECT_TRUE(IntegrationConfig().IsValid(&why));
  MapConfig m;
  m.resolution_m = -1;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_EQ(why, "map.resolution_m = -1 must be in (0, 1]");
  m = MapConfig();
  m.p_occ = 0.95;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("map.p_occ = 0.95"), std::string::npos) << why;
  m = MapConfig();
  m.esdf_max_distance_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("map.esdf_max_distance_m"), std::string::npos) << why;
  IntegrationConfig s;
  s.pixel_skip = 0;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "sensing.pixel_skip = 0 must be in [1, 64]");
  s = IntegrationConfig();
  s.min_range_m = 5.0;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_NE(why.find("sensing.min_range_m = 5"), std::string::npos) << why;
}

// .bt round trip in a box whose min corner is a multiple of the resolution (lattices coincide).
TEST(OccupancyMapOctomap, BtRoundTripPreservesCounts) {
  MapConfig c;
  c.margin_m = 0.0;
  Box3 b;
  b.min_m = Vec3(-1, -2, -1);
  b.max_m = Vec3(5, 2, 1);
  OccupancyMap map(c, b);
  const auto cam = smallCamera();
  const auto depth = constantDepth(cam, sensing::DepthEncoding::k16UC1, 3.0f);
  const Pose pose = sensing::cameraPoseFromBody(Vec3(0.05, 0.05, 0.05), 0.0);
  for (int i = 0; i < 3; ++i) map.integrateDepth(depth, cam, pose, IntegrationConfig());
  // Plus a solid free block, which OctoMap prunes into coarse leaves.
  for (int x = 40; x < 56; ++x)
    for (int y = 0; y < 16; ++y)
      for (int z = 0; z < 8; ++z) map.setOccupancy(Vec3i(x, y, z), Occupancy::kFree);
  const size_t occ = countState(map, Occupancy::kOccupied), fr = countState(map, Occupancy::kFree);
  ASSERT_GT(occ, 0u);

  const std::string path = ::testing::TempDir() + "faep_map_roundtrip.bt";
  std::string why;
  ASSERT_TRUE(map.writeBt(path, &why)) << why;
  OccupancyMap back(c, b);
  ASSERT_TRUE(readBtIntoMap(path, &back, &why)) << why;
  EXPECT_EQ(countState(back, Occupancy::kOccupied), occ);
  EXPECT_EQ(countState(back, Occupancy::kFree), fr);
  int differ = 0;
  const Vec3i s = map.sizeVoxels();
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) differ += map.occupancy(Vec3i(x, y, z)) != back.occupancy(Vec3i(x, y, z));
  EXPECT_EQ(differ, 0);
  EXPECT_NEAR(back.exploredVolumeM3(), map.exploredVolumeM3(), 1e-9);
  std::remove(path.c_str());
}

// A 0.2 m OctoMap read into a 0.1 m map: each coarse leaf fills the 2 x 2 x 2 voxels it covers.
TEST(OccupancyMapOctomap, CoarseLeavesAreExpanded) {
  const std::string path = ::testing::TempDir() + "faep_map_coarse.bt";
  {
    octomap::OcTree coarse(0.2);
    coarse.updateNode(octomap::point3d(1.1f, 1.1f, 1.1f), true);    // leaf [1.0, 1.2)^3
    coarse.updateNode(octomap::point3d(0.5f, 0.1f, 0.3f), false);   // leaf [0.4,0.6)x[0,0.2)x[0.2,0.4)
    ASSERT_TRUE(coarse.writeBinary(path));
  }
  MapConfig c;
  c.margin_m = 0.0;
  Box3 b;
  b.max_m = Vec3(2, 2, 2);
  OccupancyMap map(c, b);
  std::string why;
  ASSERT_TRUE(readBtIntoMap(path, &map, &why)) << why;
  EXPECT_EQ(countState(map, Occupancy::kOccupied), 8u);
  EXPECT_EQ(countState(map, Occupancy::kFree), 8u);
  EXPECT_EQ(map.occupancy(Vec3(1.05, 1.15, 1.05)), Occupancy::kOccupied);
  EXPECT_EQ(map.occupancy(Vec3(1.25, 1.15, 1.05)), Occupancy::kUnknown);
  EXPECT_EQ(map.occupancy(Vec3(0.45, 0.15, 0.25)), Occupancy::kFree);
  std::remove(path.c_str());
}

TEST(OccupancyMapOctomap, ReadFailuresSayWhy) {
  MapConfig c;
  Box3 b;
  b.max_m = Vec3(1, 1, 1);
  OccupancyMap map(c, b);
  std::string why;
  EXPECT_FALSE(readBtIntoMap("/nonexistent/dir/x.bt", &map, &why));
  EXPECT_NE(why.find("/nonexistent/dir/x.bt"), std::string::npos) << why;
  const std::string garbage = ::testing::TempDir() + "faep_garbage.bt";
  {
    std::ofstream f(garbage);
    f << "this is not an octree\n";
  }
  EXPECT_FALSE(readBtIntoMap(garbage, &map, &why));
  EXPECT_NE(why.find(garbage), std::string::npos) << why;
  std::remove(garbage.c_str());
  EXPECT_FALSE(map.writeBt("/nonexistent/dir/y.bt", &why));
  EXPECT_NE(why.find("/nonexistent/dir/y.bt"), std::string::npos) << why;
}

// ---------------------------------------------------------------------------------------------
// Prepared frames (PreparedDepth): one ray per end voxel, every hit kept, split anywhere.

// A 64 x 48 camera (80 x 60 degrees) at (0.3, -0.2, 1.25), yaw 0.7, max range 2.2 m: every ray
// end lies inside the grid (box (-3,-3,0)-(3,3,2.5) plus a 1 m margin). Depths come in 4 x 4
// pixel blocks with a little noise (so ends repeat), and some pixels return nothing, lie beyond
// max range or closer than min range.
struct PreparedScene {
  sensing::PinholeCamera cam;
  Pose pose = sensing::cameraPoseFromBody(Vec3(0.3, -0.2, 1.25), 0.7);
  IntegrationConfig config;
  Box3 box;
  sensing::DepthImage depth;
  PreparedScene() {
    cam.width_px = 64;
    cam.height_px = 48;
    cam.fx_px = 32.0 / std::tan(40.0 * M_PI / 180.0);
    cam.fy_px = 24.0 / std::tan(30.0 * M_PI / 180.0);
    cam.cx_px = 32.0;
    cam.cy_px = 24.0;
    config.pixel_skip = 1;
    config.max_range_m = 2.2;
    box.min_m = Vec3(-3, -3, 0);
    box.max_m = Vec3(3, 3, 2.5);
    depth = sensing::DepthImage::Make(cam.width_px, cam.height_px, sensing::DepthEncoding::k32FC1);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> block_depth(0.6, 2.1), noise(-0.02, 0.02), u01(0, 1);
    std::vector<double> blocks(16 * 12);
    for (double& b : blocks) b = block_depth(rng);
    for (int v = 0; v < cam.height_px; ++v)
      for (int u = 0; u < cam.width_px; ++u) {
        const double r = u01(rng);
        double d = blocks[(v / 4) * 16 + u / 4] + noise(rng);
        if (r < 0.15) d = 0.0;        // no return: a free ray of max range
        else if (r < 0.20) d = 3.0;   // beyond max range: free as well
        else if (r < 0.25) d = 0.3;   // closer than min range: ignored
        depth.setDepthM(u, v, static_cast<float>(d));
      }
  }
};

TEST(PreparedDepth, OneRayPerEndVoxelAndEveryHitKept) {
  const PreparedScene sc;
  OccupancyMap map(MapConfig(), sc.box);
  // Expected by hand: the end voxel of every pixel's ray (depth along optical z, pushed 1e-8 of
  // the ray further for hits; free rays are max range long).
  std::set<int64_t> ends, hit_ends;
  const Vec3 min = map.mapBox().min_m;
  const Vec3i n = map.sizeVoxels();
  for (int v = 0; v < sc.cam.height_px; ++v)
    for (int u = 0; u < sc.cam.width_px; ++u) {
      const double d = sc.depth.depthM(u, v);
      if (d > 0 && d < sc.config.min_range_m) continue;
      const Vec3 ray_C((u - sc.cam.cx_px) / sc.cam.fx_px, (v - sc.cam.cy_px) / sc.cam.fy_px, 1.0);
      const bool hit = d > 0 && d <= sc.config.max_range_m;
      const double len = hit ? d * (1.0 + 1e-8) : sc.config.max_range_m / ray_C.norm();
      const Vec3 p = sc.pose.translation() + len * (sc.pose.linear() * ray_C);
      const Vec3 q = (p - min) / 0.1;
      const int64_t x = static_cast<int64_t>(std::floor(q.x())), y = static_cast<int64_t>(std::floor(q.y())),
                    z = static_cast<int64_t>(std::floor(q.z()));
      ASSERT_TRUE(x >= 0 && y >= 0 && z >= 0 && x < n.x() && y < n.y() && z < n.z());
      const int64_t key = (x * n.y() + y) * n.z() + z;
      ends.insert(key);
      if (hit) hit_ends.insert(key);
    }
  ASSERT_GT(ends.size(), 500u);
  ASSERT_LT(ends.size(), static_cast<size_t>(sc.cam.width_px * sc.cam.height_px) / 2);  // ends do repeat

  const IntegrationResult r = map.integrateDepth(sc.depth, sc.cam, sc.pose, sc.config);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(static_cast<size_t>(r.rays_cast), ends.size());
  // One frame: a voxel that got a hit reads logit(0.65) = 0.619, any other observed one
  // logit(0.35) = -0.619. Every hit end voxel has the hit, even where the first ray was free.
  size_t hit_voxels = 0;
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const float lo = map.logOdds(Vec3i(x, y, z));
        if (std::isnan(lo) || lo < 0) continue;
        ++hit_voxels;
        EXPECT_NEAR(lo, logit(0.65), 1e-3);
        EXPECT_TRUE(hit_ends.count((static_cast<int64_t>(x) * n.y() + y) * n.z() + z)) << x << " " << y << " " << z;
      }
  EXPECT_EQ(hit_voxels, hit_ends.size());
}

TEST(PreparedDepth, SplitAnywhereGivesTheSameMap) {
  const PreparedScene sc;
  OccupancyMap whole(MapConfig(), sc.box);
  std::vector<IntegrationResult> expected;
  // Three frames from three poses, so later frames meet known voxels.
  const Pose poses[3] = {sc.pose, sensing::cameraPoseFromBody(Vec3(-0.5, 0.4, 1.0), -2.0),
                         sensing::cameraPoseFromBody(Vec3(1.0, 1.0, 1.5), 3.0)};
  for (const Pose& p : poses) expected.push_back(whole.integrateDepth(sc.depth, sc.cam, p, sc.config));
  for (const int split : {0, 1, 17, 47, 48, 1000}) {
    OccupancyMap map(MapConfig(), sc.box);
    PreparedDepth frame;
    for (int i = 0; i < 3; ++i) {
      map.prepareDepth(sc.depth, sc.cam, poses[i], sc.config, &frame, split);
      EXPECT_EQ(frame.rows_done, std::min(split, 48));
      EXPECT_EQ(frame.complete(), split >= 48);
      map.continueDepth(sc.depth, &frame);
      const IntegrationResult r = map.integratePrepared(frame);
      ASSERT_TRUE(r.ok) << r.message;
      EXPECT_EQ(r.rays_cast, expected[i].rays_cast) << "split " << split;
      EXPECT_EQ(r.pixels_no_return, expected[i].pixels_no_return);
      EXPECT_EQ(r.pixels_out_of_range, expected[i].pixels_out_of_range);
      EXPECT_EQ(r.updated_box.min_m, expected[i].updated_box.min_m);
      EXPECT_EQ(r.updated_box.max_m, expected[i].updated_box.max_m);
    }
    EXPECT_EQ(serializeMapSnapshot(map), serializeMapSnapshot(whole)) << "split " << split;
  }
}

TEST(PreparedDepth, RejectsPartFramesAndOtherGrids) {
  const PreparedScene sc;
  OccupancyMap map(MapConfig(), sc.box);
  PreparedDepth frame;
  map.prepareDepth(sc.depth, sc.cam, sc.pose, sc.config, &frame, 10);
  IntegrationResult r = map.integratePrepared(frame);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("partly prepared"), std::string::npos) << r.message;

  Box3 other = sc.box;
  other.max_m.x() += 1.0;
  OccupancyMap bigger(MapConfig(), other);
  map.continueDepth(sc.depth, &frame);
  r = bigger.integratePrepared(frame);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("another map grid"), std::string::npos) << r.message;
  EXPECT_EQ(bigger.exploredVolumeM3(), 0.0);

  // Rejected input travels with the frame.
  const auto small = sensing::DepthImage::Make(4, 3, sensing::DepthEncoding::k16UC1);
  map.prepareDepth(small, sc.cam, sc.pose, sc.config, &frame);
  r = map.integratePrepared(frame);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("4x3"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace faep::map
