// The ray code and the loops over time are safe for any finite input (issue #19): map integration
// of frames from absurd origins and points, camera projection of NaN, voxel traversal of huge
// segments, bounded time loops, and the yaw solve of a very long flight. Each case would read out
// of bounds, cast NaN to an index, allocate gigabytes or spin before the fix.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "faep/common/time_steps.h"
#include "faep/common/voxel_ray.h"
#include "faep/heading/yaw_planner.h"
#include "faep/map/occupancy_map.h"
#include "faep/sensing/camera.h"

namespace faep {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

map::OccupancyMap smallMap() {
  map::MapConfig c;
  c.margin_m = 0.0;
  return map::OccupancyMap(c, Box3{Vec3(0, 0, 0), Vec3(2, 2, 2)});
}

sensing::PinholeCamera camera(double f) {
  sensing::PinholeCamera cam;
  cam.width_px = 8;
  cam.height_px = 6;
  cam.fx_px = cam.fy_px = f;
  cam.cx_px = 4;
  cam.cy_px = 3;
  return cam;
}

TEST(RaySafety, PointsFromAbsurdOriginsAreRefusedNotCast) {
  map::OccupancyMap m = smallMap();
  const map::IntegrationConfig ic;
  for (const double x : {-1e308, 2e307, 1e15, kNaN, kInf, -kInf}) {
    const map::IntegrationResult r = m.integratePoints({Vec3(1, 1, 1)}, Vec3(x, 0, 1), ic);
    EXPECT_FALSE(r.ok) << "origin x = " << x;
    EXPECT_EQ(r.rays_cast, 0);
  }
  EXPECT_EQ(m.exploredVolumeM3(), 0.0);
}

TEST(RaySafety, AbsurdPointsBecomeFreeRaysOfMaxRange) {
  map::OccupancyMap m = smallMap();
  map::IntegrationConfig ic;
  ic.max_range_m = 0.5;
  ic.min_range_m = 0.0;
  // A point 1e308 m away along +x from (0.05, 1.05, 1.05): a free ray of 0.5 m, 5 voxels; the plain
  // norm of (1e308, 0, 0) - origin is finite, but of (1e308, 1e308, 0) it overflows.
  const Vec3 o(0.05, 1.05, 1.05);
  const map::IntegrationResult r = m.integratePoints({Vec3(1e308, 1.05, 1.05), Vec3(1e308, 1e308, 1.05)}, o, ic);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.rays_cast, 2);
  EXPECT_EQ(r.pixels_out_of_range, 2);
  EXPECT_EQ(m.occupancy(m.worldToIndex(Vec3(0.45, 1.05, 1.05))), map::Occupancy::kFree);
  EXPECT_EQ(m.occupancy(m.worldToIndex(Vec3(0.65, 1.05, 1.05))), map::Occupancy::kUnknown);
  // Non-finite points count as no return; nothing is traced.
  const map::IntegrationResult n = m.integratePoints({Vec3(kNaN, 0, 0), Vec3(kInf, 1, 1)}, o, ic);
  EXPECT_TRUE(n.ok);
  EXPECT_EQ(n.rays_cast, 0);
  EXPECT_EQ(n.pixels_no_return, 2);
}

TEST(RaySafety, DepthFrameFromAbsurdPositionsIsRefused) {
  map::OccupancyMap m = smallMap();
  const map::IntegrationConfig ic;
  const sensing::PinholeCamera cam = camera(30);
  sensing::DepthImage img = sensing::DepthImage::Make(8, 6, sensing::DepthEncoding::k32FC1);
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 8; ++u) img.setDepthM(u, v, 1.0f);
  for (const double x : {2e307, -1e308, 1e13, kNaN}) {
    Pose T = Pose::Identity();
    T.translation() = Vec3(x, 1, 1);
    const map::IntegrationResult r = m.integrateDepth(img, cam, T, ic);
    EXPECT_FALSE(r.ok) << "x = " << x;
  }
  // A finite but absurd rotation (entries 1e300) sends every end ~1e300 voxels away: nothing traced.
  Pose T = Pose::Identity();
  T.translation() = Vec3(1, 1, 1);
  T.linear() = Eigen::Matrix3d::Constant(1e300);
  const map::IntegrationResult r = m.integrateDepth(img, cam, T, ic);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.rays_cast, 0);
}

TEST(RaySafety, FocalLengthsOutsideOneToAMillionPixelsAreInvalid) {
  std::string why;
  for (const double f : {0.0, -1.0, 1e-307, 0.5, 2e6, 1e308, kNaN, kInf}) {
    EXPECT_FALSE(camera(f).IsValid(&why)) << "f = " << f;
    EXPECT_NE(why.find("must be in [1, 1e6]"), std::string::npos) << why;
  }
  EXPECT_TRUE(camera(1.0).IsValid(&why));
  EXPECT_TRUE(camera(1e6).IsValid(&why));
}

TEST(RaySafety, ProjectionOfNonFinitePointsFails) {
  const sensing::PinholeCamera cam = camera(30);
  double u = -7, v = -7;
  EXPECT_FALSE(cam.project(Vec3(kNaN, 0, 1), &u, &v));
  EXPECT_FALSE(cam.project(Vec3(0, kInf, 1), &u, &v));
  EXPECT_FALSE(cam.project(Vec3(1e308, 0, 1e-300), &u, &v));
  EXPECT_EQ(u, -7);
  EXPECT_TRUE(cam.project(Vec3(0, 0, 1), &u, &v));
  EXPECT_DOUBLE_EQ(u, 4.0);
  const sensing::FovModel fov = sensing::FovModel::FromCamera(cam, 4.5);
  EXPECT_FALSE(fov.inside(Vec3(0, 0, 0), 0.0, Vec3(kNaN, 0, 0)));
  EXPECT_FALSE(fov.inside(Vec3(0, 0, 0), kNaN, Vec3(1, 0, 0)));
  EXPECT_TRUE(fov.inside(Vec3(0, 0, 0), 0.0, Vec3(1, 0, 0)));
}

TEST(RaySafety, VoxelTraversalOfHugeOrNonFiniteSegmentsStopsAtOnce) {
  int visited = 0;
  auto count = [&](const Vec3i&) { return ++visited < 100000000; };
  for (const Vec3& b : {Vec3(1e308, 0, 0), Vec3(kNaN, 0, 0), Vec3(0, -kInf, 0), Vec3(2e9, 0, 0)}) {
    EXPECT_FALSE(traverseVoxels(Vec3::Zero(), 0.1, Vec3(0.05, 0.05, 0.05), b, count));
    EXPECT_EQ(visited, 0);
  }
  // An ordinary segment: 1 m along x at 0.1 m is 11 voxels.
  EXPECT_TRUE(traverseVoxels(Vec3::Zero(), 0.1, Vec3(0.05, 0.05, 0.05), Vec3(1.05, 0.05, 0.05), count));
  EXPECT_EQ(visited, 11);
}

TEST(RaySafety, TimeLoopsEndWhereTheStepNoLongerAdvances) {
  // At 1e15 s the spacing of doubles is 0.125 s: t + 0.05 == t, a plain loop never ends.
  int n = 0;
  EXPECT_TRUE(forEachTime(1e15, 1e15 + 3.0, 0.05, [&](double) { return ++n, true; }));
  EXPECT_EQ(n, 1);
  // A duration of 1e150 s is cut at the cap.
  n = 0;
  EXPECT_TRUE(forEachTime(0.0, 1e150, 0.05, [&](double) { return ++n, true; }, 1000));
  EXPECT_EQ(n, 1000);
  // Ordinary use: the times a plain loop would give, accumulated the same way; early stop.
  std::vector<double> ts;
  forEachTime(0.0, 0.2, 0.05, [&](double t) { return ts.push_back(t), true; });
  std::vector<double> plain;
  for (double t = 0.0; t < 0.2; t += 0.05) plain.push_back(t);
  EXPECT_EQ(ts, plain);
  EXPECT_FALSE(forEachTime(0.0, 1.0, 0.05, [&](double t) { return t < 0.3; }));
  // Zero, negative and NaN steps: no iteration at all.
  for (const double dt : {0.0, -1.0, kNaN}) EXPECT_TRUE(forEachTime(0.0, 1.0, dt, [&](double) { return false; }));
}

TEST(RaySafety, YawSolveOfAVeryLongFlightStaysBounded) {
  // A 1e5 s turn at a 0.25 s knot span would be 4e5 segments (a dense 1.2e6 x 4e5 matrix); the cap
  // of 400 segments keeps it at a few MB and the solve succeeds.
  heading::HeadingConfig cfg;
  const heading::YawPlan p = heading::planYaw(0.0, 1.0, 1e5, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_LE(p.yaw.numControlPoints(), 403);
  EXPECT_NEAR(p.yaw.evaluate(p.yaw.durationS())(0), 1.0, 0.05);
  // Absurd durations are refused, not allocated.
  EXPECT_FALSE(heading::planYaw(0.0, 1.0, 1e308 * 10, cfg).ok());
}

}  // namespace
}  // namespace faep
