// Tests of faep::sim::DepthRenderer: known walls give hand-checkable depths.
#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "faep/sim/depth_renderer.h"

namespace faep::sim {
namespace {

Box3 makeBox(const Vec3& lo, const Vec3& hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

uint16_t mm(const sensing::DepthImage& img, int u, int v) {
  return static_cast<uint16_t>(std::lround(img.depthM(u, v) * 1000.0f));
}

// A wall whose face is the plane x = wall_x_m, camera at the origin looking along +x.
class DepthRendererTest : public ::testing::Test {
 protected:
  static GroundTruth wallAt(double wall_x_m) {
    GroundTruth t(makeBox(Vec3(-1, -6, -6), Vec3(8, 6, 6)), 0.1);
    t.fillBox(makeBox(Vec3(wall_x_m, -6, -6), Vec3(wall_x_m + 0.2, 6, 6)));
    return t;
  }
  DepthRendererConfig config_;
};

TEST_F(DepthRendererTest, PlanePerpendicularToTheAxisIsFlatDepth) {
  const GroundTruth truth = wallAt(3.0);
  DepthRenderer renderer(truth, config_);
  const auto img = renderer.render(sensing::cameraPoseFromBody(Vec3::Zero(), 0.0));
  std::string why;
  ASSERT_TRUE(img.IsValid(&why)) << why;
  EXPECT_EQ(img.encoding, sensing::DepthEncoding::k16UC1);
  EXPECT_EQ(mm(img, 320, 240), 3000);
  // Corner rays travel 3 * |(0.84, 0.58, 1)| = 4.35 m < 4.5 m: every pixel sees the wall at
  // optical depth 3 m exactly.
  int not_3000 = 0;
  for (int v = 0; v < img.height_px; ++v)
    for (int u = 0; u < img.width_px; ++u) not_3000 += mm(img, u, v) == 3000 ? 0 : 1;
  EXPECT_EQ(not_3000, 0);
}

TEST_F(DepthRendererTest, BeyondRangeIsZero) {
  const GroundTruth far = wallAt(5.0);
  const auto img = DepthRenderer(far, config_).render(sensing::cameraPoseFromBody(Vec3::Zero(), 0.0));
  for (int v = 0; v < img.height_px; v += 7)
    for (int u = 0; u < img.width_px; u += 7) ASSERT_EQ(mm(img, u, v), 0) << u << "," << v;
  // At 4 m the centre returns but the corners (4 * 1.45 = 5.8 m along the ray) do not.
  const GroundTruth mid = wallAt(4.0);
  const auto img2 = DepthRenderer(mid, config_).render(sensing::cameraPoseFromBody(Vec3::Zero(), 0.0));
  EXPECT_EQ(mm(img2, 320, 240), 4000);
  EXPECT_EQ(mm(img2, 0, 0), 0);
  // Ray through (u, 240) has length 4 * sqrt(1 + ((u - 320) / fx)^2) <= 4.5 m for |u - 320| <= 196.
  EXPECT_EQ(mm(img2, 320 + 190, 240), 4000);
  EXPECT_EQ(mm(img2, 320 + 200, 240), 0);
}

TEST_F(DepthRendererTest, OffAxisCameraSeesOpticalDepth) {
  const GroundTruth truth = wallAt(3.0);
  DepthRenderer renderer(truth, config_);
  // Yawed 30 deg: the centre ray meets the wall after 3 / cos 30 = 3.464 m, all of it along z.
  const auto img = renderer.render(sensing::cameraPoseFromBody(Vec3::Zero(), M_PI / 6));
  EXPECT_NEAR(mm(img, 320, 240), std::round(3000.0 / std::cos(M_PI / 6)), 1.0);
  // Pixel (u, v): the unit ray d_C, rotated into the world, reaches x = 3 at range 3 / d_W.x; its
  // optical depth is that range times d_C.z.
  const Pose T_W_C = sensing::cameraPoseFromBody(Vec3::Zero(), M_PI / 6);
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{100, 50}, {400, 300}, {600, 470}, {320, 0}}) {
    const Vec3 d_C = config_.camera.rayAtUnitDepth(u, v).normalized();
    const Vec3 d_W = T_W_C.linear() * d_C;
    const double range = 3.0 / d_W.x();
    const double expected = range <= config_.max_range_m ? std::round(1000.0 * range * d_C.z()) : 0.0;
    EXPECT_NEAR(mm(img, u, v), expected, 1.0) << u << "," << v;
  }
}

TEST_F(DepthRendererTest, PixelStrideRendersEveryNthPixel) {
  const GroundTruth truth = wallAt(3.0);
  const auto img = DepthRenderer(truth, config_).render(sensing::cameraPoseFromBody(Vec3::Zero(), 0.0), 2);
  EXPECT_EQ(mm(img, 0, 0), 3000);
  EXPECT_EQ(mm(img, 2, 4), 3000);
  EXPECT_EQ(mm(img, 1, 0), 0);
  EXPECT_EQ(mm(img, 2, 3), 0);
}

TEST_F(DepthRendererTest, CameraInsideAnObstacleSeesNothing) {
  const GroundTruth truth = wallAt(-0.1);  // wall [-0.1, 0.1] contains the camera
  const auto img = DepthRenderer(truth, config_).render(sensing::cameraPoseFromBody(Vec3::Zero(), 0.0));
  EXPECT_EQ(mm(img, 320, 240), 0);
}

TEST_F(DepthRendererTest, OfficeStartViewHasReturns) {
  Scene s;
  std::string why;
  ASSERT_TRUE(loadScene("office", SceneOptions{}, &s, &why)) << why;
  const auto img = DepthRenderer(s.truth, config_).render(sensing::cameraPoseFromBody(s.start_position_W, s.start_yaw_rad));
  int returns = 0;
  for (int v = 0; v < img.height_px; ++v)
    for (int u = 0; u < img.width_px; ++u) returns += mm(img, u, v) > 0 ? 1 : 0;
  // Floor, ceiling and corridor walls are within range; the corridor end (28 m) is not.
  EXPECT_GT(returns, img.width_px * img.height_px / 2);
  EXPECT_EQ(mm(img, 320, 240), 0);
  // Straight down the optical axis but 1 m up to the ceiling: pixel row 0 sees the ceiling at
  // range 1 / sin(30 deg) (its face at z = 2), depth = range * cos(30 deg) = 1.732 m.
  EXPECT_NEAR(mm(img, 320, 0), 1732, 1);
}

// The ahead renderer hands out the worker's frame only for exactly the requested pose; any other
// pose (or no request) is rendered on the spot. Either way the frame equals render(pose): at 3 m
// the centre pixel reads 3000 mm, at 2.5 m 2500 mm.
TEST_F(DepthRendererTest, AheadRendererUsesTheWorkerFrameOnlyForTheRequestedPose) {
  const GroundTruth truth = wallAt(3.0);
  DepthRenderer renderer(truth, config_);
  const Pose at_origin = sensing::cameraPoseFromBody(Vec3::Zero(), 0.0);
  const Pose forward = sensing::cameraPoseFromBody(Vec3(0.5, 0, 0), 0.0);
  AheadRenderer ahead(renderer, 2, true);
  double ms = -1;
  bool from_worker = true;

  sensing::DepthImage img = ahead.take(at_origin, &ms, &from_worker);  // nothing requested
  EXPECT_FALSE(from_worker);
  EXPECT_GE(ms, 0.0);
  EXPECT_EQ(img.data, renderer.render(at_origin, 2).data);
  EXPECT_EQ(mm(img, 320, 240), 3000);

  ahead.request(forward);
  img = ahead.take(forward, &ms, &from_worker);
  EXPECT_TRUE(from_worker);
  EXPECT_EQ(img.data, renderer.render(forward, 2).data);
  EXPECT_EQ(mm(img, 320, 240), 2500);

  ahead.request(forward);  // the vehicle went elsewhere: the worker's frame is not used
  img = ahead.take(at_origin, &ms, &from_worker);
  EXPECT_FALSE(from_worker);
  EXPECT_EQ(mm(img, 320, 240), 3000);

  AheadRenderer inline_only(renderer, 2, false);  // no worker
  inline_only.request(forward);
  img = inline_only.take(forward, &ms, &from_worker);
  EXPECT_FALSE(from_worker);
  EXPECT_EQ(mm(img, 320, 240), 2500);
}

// The FramePrep hook runs on the thread that rendered the frame, with that frame and its pose, and
// its output reaches take()'s caller only with that frame.
TEST_F(DepthRendererTest, AheadRendererPreparesEachFrameWhereItWasRendered) {
  const GroundTruth truth = wallAt(3.0);
  DepthRenderer renderer(truth, config_);
  const Pose at_origin = sensing::cameraPoseFromBody(Vec3::Zero(), 0.0);
  const Pose forward = sensing::cameraPoseFromBody(Vec3(0.5, 0, 0), 0.0);
  std::mutex m;
  std::vector<std::thread::id> prep_threads;
  // The "preparation" records the centre pixel's depth (mm) and the pose's x (cm) in ray_count.
  auto prep = [&](const sensing::DepthImage& frame, const Pose& pose, map::PreparedDepth* out, bool) {
    out->ray_count = static_cast<size_t>(mm(frame, 320, 240)) * 1000 + static_cast<size_t>(std::lround(pose.translation().x() * 100));
    std::lock_guard<std::mutex> lock(m);
    prep_threads.push_back(std::this_thread::get_id());
  };
  AheadRenderer ahead(renderer, 2, true, prep);
  map::PreparedDepth prepared;
  double ms = -1, prep_ms = -1;
  bool from_worker = false, waited = true;

  ahead.request(forward);
  ahead.take(forward, &ms, &from_worker, &prepared, &prep_ms, &waited);
  EXPECT_TRUE(from_worker);
  EXPECT_EQ(prepared.ray_count, 2500u * 1000 + 50);
  EXPECT_GE(prep_ms, 0.0);
  ASSERT_EQ(prep_threads.size(), 1u);
  EXPECT_NE(prep_threads[0], std::this_thread::get_id());

  ahead.request(forward);  // not the pose taken: rendered and prepared again, here
  ahead.take(at_origin, &ms, &from_worker, &prepared, &prep_ms, &waited);
  EXPECT_FALSE(from_worker);
  EXPECT_EQ(prepared.ray_count, 3000u * 1000 + 0);
  {
    std::lock_guard<std::mutex> lock(m);
    ASSERT_GE(prep_threads.size(), 2u);  // the worker may or may not have started the dropped one
    EXPECT_EQ(prep_threads.back(), std::this_thread::get_id());
  }

  // Several frames ahead: taken in order; a new list keeps the frames it shares with the old one.
  const Pose p1 = sensing::cameraPoseFromBody(Vec3(0.1, 0, 0), 0.0);
  const Pose p2 = sensing::cameraPoseFromBody(Vec3(0.2, 0, 0), 0.0);
  const Pose p3 = sensing::cameraPoseFromBody(Vec3(0.3, 0, 0), 0.0);
  AheadRenderer deep(renderer, 2, true, prep, 3);
  deep.request(std::vector<Pose>{p1, p2, p3});
  deep.request(std::vector<Pose>{p1, p2, forward});  // the third changed
  for (const auto& [pose, depth_mm] : std::vector<std::pair<Pose, int>>{{p1, 2900}, {p2, 2800}, {forward, 2500}}) {
    const sensing::DepthImage img = deep.take(pose, &ms, &from_worker, &prepared, &prep_ms, &waited);
    EXPECT_TRUE(from_worker);
    EXPECT_EQ(mm(img, 320, 240), depth_mm);
    EXPECT_EQ(prepared.ray_count, static_cast<size_t>(depth_mm) * 1000 + static_cast<size_t>(std::lround(pose.translation().x() * 100)));
  }
  deep.take(p3, &ms, &from_worker, &prepared, &prep_ms, &waited);  // nothing requested any more
  EXPECT_FALSE(from_worker);
}

}  // namespace
}  // namespace faep::sim

// The face renderer (default) and the per-pixel voxel traversal give identical frames from random
// poses in the office (both return the first occupied voxel's entry face).
TEST(DepthRendererMethods, FacesEqualRaycastInTheOffice) {
  faep::sim::Scene s;
  std::string why;
  ASSERT_TRUE(faep::sim::loadScene("office", faep::sim::SceneOptions{}, &s, &why)) << why;
  faep::sim::DepthRendererConfig faces_config;
  faep::sim::DepthRendererConfig ray_config;
  ray_config.use_raycast = true;
  faep::sim::DepthRenderer faces(s.truth, faces_config), rays(s.truth, ray_config);
  EXPECT_GT(faces.rectangleCount(), 0u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-14, 14), uy(-7.5, 7.5), uz(0.3, 1.8), uyaw(-3.1, 3.1);
  int frames = 0;
  while (frames < 8) {
    const faep::Vec3 p(ux(rng), uy(rng), uz(rng));
    if (s.truth.collides(p, 0.2)) continue;
    const auto T = faep::sensing::cameraPoseFromBody(p, uyaw(rng));
    const int stride = frames % 2 == 0 ? 2 : 3;
    const auto a = faces.render(T, stride), b = rays.render(T, stride);
    ASSERT_EQ(a.data, b.data) << "frame " << frames << " at " << p.transpose();
    ++frames;
  }
}
