// PROTOCOL.md's depth semantics, from the page: a depth value is z-depth along the optical axis,
// pixel (u, v) is the ray ((u - cx) / fx, (v - cy) / fy, 1) with the top-left pixel's centre at
// (0, 0), 0 is no return, max range is compared as z-depth and free rays have Euclidean length.
#include <gtest/gtest.h>

#include <cstring>

#include "faep/map/occupancy_map.h"

namespace faep::map {
namespace {

class DepthSemantics : public ::testing::Test {
 protected:
  // A 3 x 1 camera with fx = fy = 1 and cx = 1: columns 0, 1, 2 look along optical x = -1, 0, +1
  // per metre of depth. It sits at (0.05, 0.05, 1.05) (a voxel centre) looking along world +x
  // (optical x = world -y, optical y = world -z).
  DepthSemantics() : map_(MapConfig{}, Box3{Vec3(-1, -6, 0), Vec3(7, 6, 2)}) {
    cam_.width_px = 3;
    cam_.height_px = 1;
    cam_.fx_px = cam_.fy_px = 1.0;
    cam_.cx_px = 1.0;
    cam_.cy_px = 0.0;
    T_W_C_.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    T_W_C_.translation() = Vec3(0.05, 0.05, 1.05);
    cfg_.pixel_skip = 1;
  }
  void integrate(std::initializer_list<uint16_t> mm, int times = 4) {
    sensing::DepthImage img;
    img.encoding = sensing::DepthEncoding::k16UC1;
    img.width_px = 3;
    img.height_px = 1;
    img.data.resize(6);
    std::vector<uint16_t> v(mm);
    std::memcpy(img.data.data(), v.data(), 6);
    for (int i = 0; i < times; ++i) ASSERT_TRUE(map_.integrateDepth(img, cam_, T_W_C_, cfg_).ok);
  }
  OccupancyMap map_;
  sensing::PinholeCamera cam_;
  Pose T_W_C_ = Pose::Identity();
  IntegrationConfig cfg_;
};

TEST_F(DepthSemantics, ValueIsZDepthAndPixelCentresAreIntegers) {
  integrate({2000, 2000, 2000});
  // Column 0: 2 x (-1, 0, 1) in the camera = world (2.05, 2.05, 1.05): z-depth 2 m.
  EXPECT_EQ(map_.occupancy(Vec3(2.05, 2.05, 1.05)), Occupancy::kOccupied);
  EXPECT_EQ(map_.occupancy(Vec3(2.05, 0.05, 1.05)), Occupancy::kOccupied);
  EXPECT_EQ(map_.occupancy(Vec3(2.05, -1.95, 1.05)), Occupancy::kOccupied);
  // Read as ray length, column 0's hit would be 2 / sqrt(2) along each axis: that voxel is free.
  EXPECT_EQ(map_.occupancy(Vec3(1.45, 1.45, 1.05)), Occupancy::kFree);
  // A pixel-corner convention (u + 0.5) would put column 0 at optical x = -0.5: not hit.
  EXPECT_NE(map_.occupancy(Vec3(2.05, 1.05, 1.05)), Occupancy::kOccupied);
}

TEST_F(DepthSemantics, MaxRangeIsComparedAsZDepth) {
  // Column 0 at z-depth 4 m (<= max_range 4.5) is a hit although its ray is 5.66 m long.
  integrate({4000, 0, 0});
  EXPECT_EQ(map_.occupancy(Vec3(4.05, 4.05, 1.05)), Occupancy::kOccupied);
}

TEST_F(DepthSemantics, NoReturnAndBeyondRangeClearEuclideanMaxRange) {
  // Column 1 (the optical axis) without a return clears 4.5 m; column 2 at 6 m (beyond range) too.
  integrate({0, 0, 6000}, 1);
  EXPECT_EQ(map_.occupancy(Vec3(4.35, 0.05, 1.05)), Occupancy::kFree);
  EXPECT_EQ(map_.occupancy(Vec3(4.75, 0.05, 1.05)), Occupancy::kUnknown);
  // Column 2's free ray ends at 4.5 m Euclidean (3.18 m per axis), not at z-depth 4.5 or 6.
  EXPECT_EQ(map_.occupancy(Vec3(3.05, -2.95, 1.05)), Occupancy::kFree);
  EXPECT_EQ(map_.occupancy(Vec3(3.55, -3.45, 1.05)), Occupancy::kUnknown);
}

TEST_F(DepthSemantics, BelowMinRangeIsIgnored) {
  integrate({0, 300, 0}, 1);  // 0.3 m < min_range 0.5 on the axis: nothing, not even free space
  EXPECT_EQ(map_.occupancy(Vec3(0.25, 0.05, 1.05)), Occupancy::kUnknown);
  EXPECT_EQ(map_.occupancy(Vec3(0.35, 0.05, 1.05)), Occupancy::kUnknown);
}

}  // namespace
}  // namespace faep::map
