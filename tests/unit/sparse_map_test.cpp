// The sparse map layout (map.layout = "sparse"): the same frames give the same answers to every
// map query as the dense layout, an exploration gives the same report, and memory follows the
// observed space (a 200 m box costs little until it is seen).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "faep/map/map_snapshot.h"
#include "faep/map/occupancy_map.h"
#include "faep/proto/report_json.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::map {
namespace {

sim::Scene maze() {
  sim::Scene s;
  std::string why;
  EXPECT_TRUE(sim::loadScene("maze", sim::SceneOptions{}, &s, &why)) << why;
  return s;
}

MapConfig layoutConfig(MapLayout layout) {
  MapConfig c;
  c.layout = layout;
  return c;
}

// Integrates frames rendered on a circle of poses through the maze into `map`.
void integrateCircle(const sim::Scene& scene, OccupancyMap* map, int frames) {
  sim::DepthRendererConfig rc;
  const sim::DepthRenderer renderer(scene.truth, rc);
  IntegrationConfig ic;
  for (int k = 0; k < frames; ++k) {
    const double yaw = 2.0 * M_PI * k / frames;
    const Vec3 p = scene.start_position_W + Vec3(0.3 * std::cos(yaw), 0.3 * std::sin(yaw), 0.1 * (k % 3));
    const Pose T = sensing::cameraPoseFromBody(p, yaw);
    const IntegrationResult r = map->integrateDepth(renderer.render(T), rc.camera, T, ic);
    ASSERT_TRUE(r.ok) << r.message;
  }
}

TEST(SparseMap, SameFramesGiveTheSameAnswersAsDense) {
  const sim::Scene scene = maze();
  OccupancyMap dense(layoutConfig(MapLayout::kDense), scene.exploration_box);
  OccupancyMap sparse(layoutConfig(MapLayout::kSparse), scene.exploration_box);
  integrateCircle(scene, &dense, 12);
  integrateCircle(scene, &sparse, 12);
  dense.updateEsdfAll();
  sparse.updateEsdfAll();
  ASSERT_EQ(dense.voxelCount(), sparse.voxelCount());
  EXPECT_EQ(dense.exploredVolumeM3(), sparse.exploredVolumeM3());
  EXPECT_EQ(dense.knownVoxelCount(), sparse.knownVoxelCount());
  EXPECT_GT(dense.knownVoxelCount(), 10000u);
  size_t occupied = 0, inflated = 0, near = 0;
  for (size_t lin = 0; lin < dense.voxelCount(); ++lin) {
    const Vec3i idx = dense.fromLinear(lin);
    ASSERT_EQ(dense.occupancy(idx), sparse.occupancy(idx)) << lin;
    ASSERT_EQ(dense.isInflatedOccupied(idx), sparse.isInflatedOccupied(idx)) << lin;
    ASSERT_EQ(dense.isFreeUninflatedLinear(lin), sparse.isFreeUninflatedLinear(lin)) << lin;
    ASSERT_EQ(dense.voxelDistance(idx), sparse.voxelDistance(idx)) << lin;
    const float a = dense.logOdds(idx), b = sparse.logOdds(idx);
    ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << lin;
    occupied += dense.isOccupiedLinear(lin);
    inflated += dense.isInflatedOccupied(idx);
    near += dense.voxelDistance(idx) > 0 && dense.voxelDistance(idx) < 1.0;
  }
  EXPECT_GT(occupied, 100u);
  EXPECT_GT(inflated, occupied);
  EXPECT_GT(near, 1000u);
  // Interpolated distances and gradients at random points, snapshots.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const Box3& b = dense.mapBox();
    const Vec3 p = b.min_m + (b.max_m - b.min_m).cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
    Vec3 ga, gb;
    ASSERT_EQ(dense.distance(p, &ga), sparse.distance(p, &gb));
    ASSERT_EQ(ga, gb);
  }
  EXPECT_EQ(serializeMapSnapshot(dense), serializeMapSnapshot(sparse));
  // Local ESDF updates and direct edits keep them equal.
  Box3 box;
  box.min_m = scene.start_position_W - Vec3::Constant(1.0);
  box.max_m = scene.start_position_W + Vec3::Constant(1.0);
  for (OccupancyMap* m : {&dense, &sparse}) {
    m->setOccupancy(m->worldToIndex(scene.start_position_W + Vec3(0.5, 0, 0)), Occupancy::kOccupied);
    m->updateEsdf(box);
  }
  for (size_t lin = 0; lin < dense.voxelCount(); ++lin) {
    const Vec3i idx = dense.fromLinear(lin);
    ASSERT_EQ(dense.voxelDistance(idx), sparse.voxelDistance(idx)) << lin;
    ASSERT_EQ(dense.isInflatedOccupied(idx), sparse.isInflatedOccupied(idx)) << lin;
  }
}

TEST(SparseMap, MemoryFollowsTheObservedSpaceUpTo200m) {
  // A 200 x 200 x 10 m box at 0.1 m: 4.2e8 voxels, 2.9 GB dense.
  Box3 box;
  box.min_m = Vec3(-100, -100, 0);
  box.max_m = Vec3(100, 100, 10);
  OccupancyMap sparse(layoutConfig(MapLayout::kSparse), box);
  EXPECT_GT(sparse.voxelCount(), size_t{400000000});
  const size_t empty_bytes = sparse.mapBytes();
  EXPECT_LT(empty_bytes, size_t{40} << 20);  // page tables only
  // A ring of points 4 m around the origin at 1 m: only the pages along the rays are allocated.
  std::vector<Vec3> points;
  for (int k = 0; k < 720; ++k) points.emplace_back(4 * std::cos(k * M_PI / 360), 4 * std::sin(k * M_PI / 360), 1.0);
  IntegrationConfig ic;
  for (int k = 0; k < 3; ++k) {  // three hits make a voxel occupied
    const IntegrationResult r = sparse.integratePoints(points, Vec3(0, 0, 1), ic);
    ASSERT_TRUE(r.ok) << r.message;
  }
  EXPECT_GT(sparse.knownVoxelCount(), 1000u);
  EXPECT_LT(sparse.mapBytes() - empty_bytes, size_t{64} << 20);
  EXPECT_EQ(sparse.occupancy(Vec3(4.0 * std::cos(0.01), 4.0 * std::sin(0.01), 1.0)), Occupancy::kOccupied);
  EXPECT_EQ(sparse.occupancy(Vec3(2, 0, 1)), Occupancy::kFree);
  EXPECT_EQ(sparse.occupancy(Vec3(50, 50, 1)), Occupancy::kUnknown);
}

TEST(SparseMap, TheLayoutIsAConfigKey) {
  MapLayout l = MapLayout::kDense;
  EXPECT_TRUE(parseMapLayout("sparse", &l));
  EXPECT_EQ(l, MapLayout::kSparse);
  EXPECT_STREQ(toString(l), "sparse");
  EXPECT_FALSE(parseMapLayout("octree", &l));
}

TEST(SparseMap, ExplorationGivesTheSameReportWithEitherLayout) {
  const sim::Scene scene = maze();
  std::string reports[2];
  for (int k = 0; k < 2; ++k) {
    sim::RunConfig config;
    config.map.layout = k == 0 ? MapLayout::kDense : MapLayout::kSparse;
    sim::RunOptions options;
    options.planner = "faep";
    options.seed = 1;
    options.time_limit_s = 25.0;
    options.compute_time = sim::ComputeTimeMode::kZero;
    sim::Explorer explorer(scene, config, options);
    std::string why;
    ASSERT_TRUE(explorer.init(&why)) << why;
    sim::RunReport report = explorer.run();
    EXPECT_GT(report.replans, 0);
    report.wall_time_s = report.realtime_factor = 0;
    report.stage_ms.clear();  // measured wall-clock timings
    reports[k] = proto::reportToJson(report).dump();
    for (const sim::FlownSample& f : report.flown)
      for (int a = 0; a < 3; ++a) reports[k] += " " + std::to_string(f.p_W[a]);
  }
  EXPECT_EQ(reports[0], reports[1]);
}

}  // namespace
}  // namespace faep::map
