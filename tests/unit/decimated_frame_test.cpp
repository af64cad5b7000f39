// Decimated depth frames: the camera of a frame that keeps every pixel_skip-th column and row
// (hand-checkable intrinsics), and such a frame fuses into exactly the map of the full frame at
// that pixel_skip, voxel by voxel (odd sizes, 16UC1 and 32FC1, skips 2 and 3).
#include "faep/map/occupancy_map.h"

#include <gtest/gtest.h>

#include <cmath>

namespace faep {
namespace {

TEST(DecimatedFrame, CameraIsTheSampledPixels) {
  sensing::PinholeCamera cam;  // 640 x 480, fx 381.3612, fy 415.6922, c (320, 240)
  const sensing::PinholeCamera d = cam.decimatedBy(2);
  EXPECT_EQ(d.width_px, 320);
  EXPECT_EQ(d.height_px, 240);
  EXPECT_DOUBLE_EQ(d.fx_px, 190.6806);
  EXPECT_DOUBLE_EQ(d.fy_px, 207.8461);
  EXPECT_DOUBLE_EQ(d.cx_px, 160.0);
  EXPECT_DOUBLE_EQ(d.cy_px, 120.0);
  cam.width_px = 65;  // columns 0, 3, ..., 63: 22 of them; rows 0, 3, ..., 48: 17
  cam.height_px = 49;
  const sensing::PinholeCamera t = cam.decimatedBy(3);
  EXPECT_EQ(t.width_px, 22);
  EXPECT_EQ(t.height_px, 17);
  EXPECT_DOUBLE_EQ(t.cx_px, 320.0 / 3);
  EXPECT_EQ(cam.decimatedBy(1).width_px, 65);
  // Pixel (i, j) of the decimated camera looks along pixel (3 i, 3 j) of the full one.
  const Vec3 a = t.rayAtUnitDepth(5, 7), b = cam.rayAtUnitDepth(15, 21);
  EXPECT_NEAR((a - b).norm(), 0.0, 1e-12);
}

// Depths that vary per pixel, some without a return, some beyond range.
sensing::DepthImage pattern(int w, int h, sensing::DepthEncoding enc) {
  sensing::DepthImage img = sensing::DepthImage::Make(w, h, enc);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int k = (u * 7 + v * 13) % 41;
      img.setDepthM(u, v, k == 0 ? 0.0f : k == 1 ? 9.0f : 0.6f + 0.07f * k);
    }
  return img;
}

sensing::DepthImage decimate(const sensing::DepthImage& full, int skip) {
  const int w = (full.width_px + skip - 1) / skip, h = (full.height_px + skip - 1) / skip;
  sensing::DepthImage d = sensing::DepthImage::Make(w, h, full.encoding);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) d.setDepthM(i, j, full.depthM(i * skip, j * skip));
  return d;
}

void expectSameMap(int skip, int w, int h, sensing::DepthEncoding enc) {
  map::MapConfig mc;
  Box3 box;
  box.min_m = Vec3(-1, -3, -1.5);
  box.max_m = Vec3(5, 3, 1.5);
  map::OccupancyMap full(mc, box), dec(mc, box);
  sensing::PinholeCamera cam;
  cam.width_px = w;
  cam.height_px = h;
  cam.fx_px = cam.fy_px = 0.8 * w;
  cam.cx_px = 0.5 * w - 0.25;
  cam.cy_px = 0.5 * h + 0.25;
  map::IntegrationConfig ic;
  ic.pixel_skip = skip;
  const sensing::DepthImage img = pattern(w, h, enc), small = decimate(img, skip);
  for (double yaw : {0.0, 0.4}) {
    const Pose T = sensing::cameraPoseFromBody(Vec3(0.1, 0.2, 0.0), yaw);
    const auto a = full.integrateDepth(img, cam, T, ic);
    const auto b = dec.integrateDepth(small, cam, T, ic);
    ASSERT_TRUE(a.ok) << a.message;
    ASSERT_TRUE(b.ok) << b.message;
    EXPECT_EQ(a.rays_cast, b.rays_cast);
    EXPECT_GT(a.rays_cast, 0);
  }
  size_t differing = 0, known = 0;
  const Vec3i n = full.sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const float la = full.logOdds(Vec3i(x, y, z)), lb = dec.logOdds(Vec3i(x, y, z));
        known += std::isnan(la) ? 0 : 1;
        differing += (std::isnan(la) != std::isnan(lb) || (!std::isnan(la) && la != lb)) ? 1 : 0;
      }
  EXPECT_GT(known, 1000u);
  EXPECT_EQ(differing, 0u) << "skip " << skip << ", " << w << " x " << h;
  EXPECT_EQ(full.exploredVolumeM3(), dec.exploredVolumeM3());
}

TEST(DecimatedFrame, MapsVoxelByVoxelAsTheFullFrame) {
  expectSameMap(2, 64, 48, sensing::DepthEncoding::k16UC1);
  expectSameMap(2, 63, 47, sensing::DepthEncoding::k32FC1);
  expectSameMap(3, 65, 49, sensing::DepthEncoding::k16UC1);
}

TEST(DecimatedFrame, AnyOtherSizeIsRefusedNamingBoth) {
  map::OccupancyMap m(map::MapConfig{}, Box3{Vec3(-1, -1, -1), Vec3(1, 1, 1)});
  sensing::PinholeCamera cam;
  map::IntegrationConfig ic;  // pixel_skip 2: 640 x 480 or 320 x 240
  const auto r = m.integrateDepth(sensing::DepthImage::Make(321, 240, sensing::DepthEncoding::k16UC1), cam,
                                  sensing::cameraPoseFromBody(Vec3::Zero(), 0.0), ic);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("depth image is 321x240 but the camera is 640x480 (decimated by pixel_skip 2: 320x240)"),
            std::string::npos)
      << r.message;
}

}  // namespace
}  // namespace faep
