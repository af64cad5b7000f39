// Live mode's ingestion map (service::LiveIngest): wherever the hand-overs fall, and with one thread
// fusing frames while another hands them over, the planning session's map ends equal voxel for
// voxel to that of a session that fused every frame itself, and every frame is counted.
#include "faep/service/live_ingest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "faep/map/map_snapshot.h"
#include "faep/sim/depth_renderer.h"

namespace faep::sim {
namespace {

using service::FrameUpdate;
using service::LiveIngest;
using service::PlanningSession;
using service::PlanningSessionConfig;

Box3 makeBox(const Vec3& lo, const Vec3& hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

class LiveIngestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A 6 x 6 x 2.5 m room (0.2 m walls) with a pillar and a low box, seen by a 64 x 48 camera
    // (the default 80 x 60 deg field of view) turning on a circle of radius 1.5 m.
    truth_ = GroundTruth(makeBox(Vec3(-3.5, -3.5, -0.5), Vec3(3.5, 3.5, 3.0)), 0.1);
    truth_.fillBox(makeBox(Vec3(-3.2, -3.2, -0.2), Vec3(3.2, 3.2, 0.0)));   // floor
    truth_.fillBox(makeBox(Vec3(-3.2, -3.2, 2.5), Vec3(3.2, 3.2, 2.7)));    // ceiling
    truth_.fillBox(makeBox(Vec3(-3.2, -3.2, 0.0), Vec3(-3.0, 3.2, 2.5)));   // walls
    truth_.fillBox(makeBox(Vec3(3.0, -3.2, 0.0), Vec3(3.2, 3.2, 2.5)));
    truth_.fillBox(makeBox(Vec3(-3.2, -3.2, 0.0), Vec3(3.2, -3.0, 2.5)));
    truth_.fillBox(makeBox(Vec3(-3.2, 3.0, 0.0), Vec3(3.2, 3.2, 2.5)));
    truth_.fillBox(makeBox(Vec3(0.3, -0.3, 0.0), Vec3(0.7, 0.3, 2.5)));    // pillar
    truth_.fillBox(makeBox(Vec3(-2.0, 1.0, 0.0), Vec3(-1.2, 1.8, 0.6)));   // low box
    config_.exploration_box = makeBox(Vec3(-3, -3, 0), Vec3(3, 3, 2.5));
    config_.camera.width_px = 64;
    config_.camera.height_px = 48;
    config_.camera.fx_px = 32.0 / std::tan(40.0 * M_PI / 180.0);
    config_.camera.fy_px = 24.0 / std::tan(30.0 * M_PI / 180.0);
    config_.camera.cx_px = 32.0;
    config_.camera.cy_px = 24.0;
    config_.sensing.pixel_skip = 1;
    DepthRendererConfig rc;
    rc.camera = config_.camera;
    rc.max_range_m = config_.sensing.max_range_m;
    const DepthRenderer renderer(truth_, rc);
    for (int i = 0; i < kFrames; ++i) {
      const double a = 2.0 * M_PI * i / kFrames;
      const Vec3 p(1.5 * std::cos(a) - 0.5, 1.5 * std::sin(a), 1.0 + 0.3 * std::sin(3 * a));
      const Pose T_W_C = sensing::cameraPoseFromBody(p, a + 0.7);
      poses_.push_back(T_W_C);
      frames_.push_back(renderer.render(T_W_C));
    }
  }

  // A session that fused every frame itself (the lockstep way).
  std::unique_ptr<PlanningSession> directSession() const {
    auto s = std::make_unique<PlanningSession>(config_);
    std::string why;
    EXPECT_TRUE(s->init(&why)) << why;
    for (int i = 0; i < kFrames; ++i) EXPECT_TRUE(s->integrateDepth(frames_[i], poses_[i]).ok);
    return s;
  }

  static void expectSameMap(const map::OccupancyMap& a, const map::OccupancyMap& b) {
    EXPECT_EQ(map::serializeMapSnapshot(a), map::serializeMapSnapshot(b)) << "log-odds differ";
    EXPECT_DOUBLE_EQ(a.exploredVolumeM3(), b.exploredVolumeM3());
    size_t inflated = 0;
    const Vec3i n = a.sizeVoxels();
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z) {
          const Vec3i i(x, y, z);
          ASSERT_EQ(a.isInflatedOccupied(i), b.isInflatedOccupied(i)) << x << " " << y << " " << z;
          inflated += a.isInflatedOccupied(i);
        }
    EXPECT_GT(inflated, 0u);
  }

  static constexpr int kFrames = 24;
  GroundTruth truth_;
  PlanningSessionConfig config_;
  std::vector<Pose> poses_;
  std::vector<sensing::DepthImage> frames_;
};

TEST_F(LiveIngestTest, HandOversInBatchesGiveTheSameMap) {
  const auto direct = directSession();
  PlanningSession planning(config_);
  std::string why;
  ASSERT_TRUE(planning.init(&why)) << why;
  LiveIngest ingest(config_);
  // Hand-overs after 1, 2, 3, ... frames, and one with nothing new in between.
  int handed = 0, next_handover = 1, since = 0;
  for (int i = 0; i < kFrames; ++i) {
    const FrameUpdate u = ingest.integrateDepth(frames_[i], poses_[i]);
    ASSERT_TRUE(u.ok) << u.message;
    EXPECT_EQ(u.stage_ms.count("integrate"), 1u);
    if (++since == next_handover || i == kFrames - 1) {
      EXPECT_EQ(ingest.pendingFrames(), since);
      const LiveIngest::HandOver h = ingest.handOver(&planning);
      EXPECT_EQ(h.frames, since);
      EXPECT_EQ(h.update.stage_ms.count("map_sync"), 1u);
      handed += h.frames;
      since = 0;
      ++next_handover;
      EXPECT_EQ(ingest.handOver(&planning).frames, 0) << "nothing new: nothing handed over";
    }
  }
  EXPECT_EQ(handed, kFrames);
  EXPECT_EQ(ingest.frames(), kFrames);
  EXPECT_EQ(planning.framesIntegrated(), kFrames);
  EXPECT_EQ(ingest.pendingFrames(), 0);
  EXPECT_DOUBLE_EQ(ingest.exploredVolumeM3(), direct->map().exploredVolumeM3());
  expectSameMap(direct->map(), ingest.map());
  expectSameMap(direct->map(), planning.map());
  EXPECT_GT(planning.planner().frontierCount(), 0);
}

TEST_F(LiveIngestTest, FusingWhileAnotherThreadHandsOverLosesNothing) {
  const auto direct = directSession();
  PlanningSession planning(config_);
  std::string why;
  ASSERT_TRUE(planning.init(&why)) << why;
  LiveIngest ingest(config_);
  std::thread fuser([&] {
    for (int i = 0; i < kFrames; ++i) ingest.integrateDepth(frames_[i], poses_[i]);
  });
  // The planning side hands over (and updates frontiers) until every frame has come through;
  // how the frames fall into hand-overs depends on the scheduling, the end result must not.
  int handed = 0, handovers = 0;
  while (handed < kFrames) {
    const LiveIngest::HandOver h = ingest.handOver(&planning);
    handed += h.frames;
    handovers += h.frames > 0;
    if (h.frames == 0) std::this_thread::yield();
  }
  fuser.join();
  EXPECT_EQ(handed, kFrames);
  EXPECT_GE(handovers, 1);
  EXPECT_EQ(ingest.handOver(&planning).frames, 0);
  EXPECT_EQ(planning.framesIntegrated(), kFrames);
  expectSameMap(direct->map(), planning.map());
}

TEST_F(LiveIngestTest, RejectedFramesAreNotCounted) {
  LiveIngest ingest(config_);
  sensing::DepthImage wrong = frames_[0];
  wrong.width_px = 32;  // does not match the camera
  const FrameUpdate u = ingest.integrateDepth(wrong, poses_[0]);
  EXPECT_FALSE(u.ok);
  EXPECT_FALSE(u.message.empty());
  EXPECT_EQ(ingest.frames(), 0);
  EXPECT_EQ(ingest.pendingFrames(), 0);
}

}  // namespace
}  // namespace faep::sim
