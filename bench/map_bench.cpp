// Map micro-benchmarks: depth fusion (skip 2 and 1; dense and sparse layouts), OctoMap's
// insertPointCloud on the same points, the local ESDF update FUEL runs after each frame, and a sweep
// of office frames per layout (ms per frame, map bytes per observed voxel).
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "faep/map/occupancy_map.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/scene.h"

namespace {

using faep::Box3;
using faep::Pose;
using faep::Vec3;
using faep::map::IntegrationConfig;
using faep::map::MapConfig;
using faep::map::MapLayout;
using faep::map::OccupancyMap;
using faep::sensing::DepthEncoding;
using faep::sensing::DepthImage;
using faep::sensing::PinholeCamera;

PinholeCamera benchCamera() {
  PinholeCamera cam;  // 640 x 480, fx 381.36, fy 415.69, cx 320, cy 240
  cam.fx_px = 381.36;
  cam.fy_px = 415.69;
  return cam;
}

Box3 benchBox() {  // 30 x 16 x 2 m
  Box3 b;
  b.min_m = Vec3(-15, -8, 0);
  b.max_m = Vec3(15, 8, 2);
  return b;
}

const Vec3 kCameraPos(0.0, 0.0, 1.0);

// A room seen from kCameraPos looking along +x: front wall 4.2 m, side walls at y = +2.2 / -3.0,
// floor z = -1 and ceiling z = 3.2 (beyond the box: clipped rays). Pixels farther than 4.5 m read
// "too far"; a 60 x 150 px open door in the front wall returns nothing.
DepthImage roomFrame(const PinholeCamera& cam, const Pose& T_W_C) {
  DepthImage img = DepthImage::Make(cam.width_px, cam.height_px, DepthEncoding::k16UC1);
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      const Vec3 d = T_W_C.linear() * cam.rayAtUnitDepth(u, v);  // depth-1 ray in world
      double t = 1e9;
      if (d.x() > 1e-9) t = std::min(t, (4.2 - kCameraPos.x()) / d.x());
      if (d.y() > 1e-9) t = std::min(t, (2.2 - kCameraPos.y()) / d.y());
      if (d.y() < -1e-9) t = std::min(t, (-3.0 - kCameraPos.y()) / d.y());
      if (d.z() < -1e-9) t = std::min(t, (-1.0 - kCameraPos.z()) / d.z());
      if (d.z() > 1e-9) t = std::min(t, (3.2 - kCameraPos.z()) / d.z());
      const bool door = u >= 300 && u < 360 && v >= 150 && v < 300;
      img.setDepthM(u, v, door ? 0.0f : static_cast<float>(std::min(t, 6.0)));
    }
  }
  return img;
}

Pose benchPose() { return faep::sensing::cameraPoseFromBody(kCameraPos, 0.0); }

void BM_IntegrateDepth(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  OccupancyMap map(MapConfig(), benchBox());
  IntegrationConfig cfg;
  cfg.pixel_skip = static_cast<int>(state.range(0));
  faep::map::IntegrationResult r;
  for (auto _ : state) {
    r = map.integrateDepth(depth, cam, T_W_C, cfg);
    benchmark::DoNotOptimize(r.rays_cast);
  }
  state.counters["rays"] = r.rays_cast;
  state.counters["no_return"] = r.pixels_no_return;
  state.counters["out_of_range"] = r.pixels_out_of_range;
  state.counters["bytes_per_voxel"] = map.bytesPerVoxel();
  state.counters["voxels"] = static_cast<double>(map.voxelCount());
}
BENCHMARK(BM_IntegrateDepth)->ArgName("skip")->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond);

// The two halves of BM_IntegrateDepth at skip 2: preparing the frame (pixels to ray ends, repeated
// ends dropped; the simulator does it on its render worker) and fusing the prepared frame.
void BM_PrepareDepth(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  const OccupancyMap map(MapConfig(), benchBox());
  const IntegrationConfig cfg;
  faep::map::PreparedDepth prepared;
  for (auto _ : state) {
    map.prepareDepth(depth, cam, T_W_C, cfg, &prepared);
    benchmark::DoNotOptimize(prepared.rays.data());
  }
  state.counters["kept_rays"] = static_cast<double>(prepared.ray_count);
}
BENCHMARK(BM_PrepareDepth)->Unit(benchmark::kMillisecond);

// The built-in office, seed 1 (false, with the benchmark marked as failed, when it does not load).
bool loadOffice(benchmark::State& state, faep::sim::Scene* scene) {
  std::string why;
  if (faep::sim::loadScene("office", faep::sim::SceneOptions{}, scene, &why)) return true;
  state.SkipWithError(why.c_str());
  return false;
}

// The same on office frames rendered by the simulator (what `faep explore` prepares): eight poses
// along the corridor and into rooms, one frame per iteration in turn.
void BM_PrepareDepthOffice(benchmark::State& state) {
  faep::sim::Scene scene;
  if (!loadOffice(state, &scene)) return;
  const faep::sim::DepthRenderer renderer(scene.truth, faep::sim::DepthRendererConfig{});
  const PinholeCamera cam = renderer.config().camera;
  const OccupancyMap map(MapConfig(), scene.exploration_box);
  const IntegrationConfig cfg;
  std::vector<std::pair<DepthImage, Pose>> frames;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p = scene.start_position_W + Vec3(1.5 * i, (i % 3) - 1.0, 0.0);
    const Pose T = faep::sensing::cameraPoseFromBody(p, scene.start_yaw_rad + 0.8 * i);
    frames.emplace_back(renderer.render(T, cfg.pixel_skip), T);
  }
  faep::map::PreparedDepth prepared;
  size_t i = 0, kept = 0;
  for (auto _ : state) {
    const auto& [depth, T] = frames[i++ % frames.size()];
    map.prepareDepth(depth, cam, T, cfg, &prepared);
    kept += prepared.ray_count;
    benchmark::DoNotOptimize(prepared.rays.data());
  }
  state.counters["kept_rays"] = static_cast<double>(kept) / static_cast<double>(std::max<size_t>(1, i));
}
BENCHMARK(BM_PrepareDepthOffice)->Unit(benchmark::kMillisecond);

void BM_IntegratePrepared(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  OccupancyMap map(MapConfig(), benchBox());
  faep::map::PreparedDepth prepared;
  map.prepareDepth(depth, cam, T_W_C, IntegrationConfig(), &prepared);
  faep::map::IntegrationResult r;
  for (auto _ : state) {
    r = map.integratePrepared(prepared);
    benchmark::DoNotOptimize(r.rays_cast);
  }
  state.counters["rays"] = r.rays_cast;
}
BENCHMARK(BM_IntegratePrepared)->Unit(benchmark::kMillisecond);

// Every ray traced (skip_repeated_ray_ends = false): the exact, slower mode.
void BM_IntegrateDepthEveryRay(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  OccupancyMap map(MapConfig(), benchBox());
  IntegrationConfig cfg;
  cfg.pixel_skip = static_cast<int>(state.range(0));
  cfg.skip_repeated_ray_ends = false;
  faep::map::IntegrationResult r;
  for (auto _ : state) {
    r = map.integrateDepth(depth, cam, T_W_C, cfg);
    benchmark::DoNotOptimize(r.rays_cast);
  }
  state.counters["rays"] = r.rays_cast;
}
BENCHMARK(BM_IntegrateDepthEveryRay)->ArgName("skip")->Arg(2)->Unit(benchmark::kMillisecond);

// The same rays as BM_IntegrateDepth/skip:2, as world points for OctoMap. No-return and too-far
// pixels become points beyond max range, which OctoMap (like us) turns into free rays of 4.5 m.
void BM_OctomapInsertPointCloud(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  octomap::Pointcloud cloud;
  for (int v = 0; v < cam.height_px; v += 2) {
    for (int u = 0; u < cam.width_px; u += 2) {
      float d = depth.depthM(u, v);
      if (d > 0 && d < 0.5f) continue;
      if (d <= 0 || d > 4.5f) d = 5.0f;
      const Vec3 p = T_W_C * (cam.rayAtUnitDepth(u, v) * d);
      cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    }
  }
  octomap::OcTree tree(0.1);
  const octomap::point3d origin(kCameraPos.x(), kCameraPos.y(), kCameraPos.z());
  for (auto _ : state) {
    tree.insertPointCloud(cloud, origin, 4.5);
    benchmark::ClobberMemory();
  }
  state.counters["points"] = static_cast<double>(cloud.size());
}
BENCHMARK(BM_OctomapInsertPointCloud)->Unit(benchmark::kMillisecond);

// ESDF over a 9 x 9 x 3 m box around the camera (grown by esdf_max_distance_m inside the update),
// after a few frames turning on the spot.
void BM_EsdfUpdateLocal(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  OccupancyMap map(MapConfig(), benchBox());
  IntegrationConfig cfg;
  for (int k = 0; k < 8; ++k) {
    const Pose T_W_C = faep::sensing::cameraPoseFromBody(kCameraPos, k * M_PI / 4);
    const DepthImage depth = roomFrame(cam, benchPose());  // same room image, other headings
    for (int i = 0; i < 3; ++i) map.integrateDepth(depth, cam, T_W_C, cfg);
  }
  Box3 box;
  box.min_m = kCameraPos - Vec3(4.5, 4.5, 1.5);
  box.max_m = kCameraPos + Vec3(4.5, 4.5, 1.5);
  for (auto _ : state) {
    map.updateEsdf(box);
    benchmark::DoNotOptimize(map.voxelDistance(map.worldToIndex(kCameraPos)));
  }
  state.counters["bytes_per_voxel"] = map.bytesPerVoxel();
  state.counters["explored_m3"] = map.exploredVolumeM3();
}
BENCHMARK(BM_EsdfUpdateLocal)->Unit(benchmark::kMillisecond);

MapConfig layoutConfig(int64_t layout) {
  MapConfig c;
  c.layout = layout == 0 ? MapLayout::kDense : MapLayout::kSparse;
  return c;
}

// BM_IntegrateDepth/skip:2 per map layout (0 dense, 1 sparse), the room frame fused again and again.
void BM_IntegrateDepthLayout(benchmark::State& state) {
  const PinholeCamera cam = benchCamera();
  const Pose T_W_C = benchPose();
  const DepthImage depth = roomFrame(cam, T_W_C);
  OccupancyMap map(layoutConfig(state.range(0)), benchBox());
  const IntegrationConfig cfg;
  for (auto _ : state) benchmark::DoNotOptimize(map.integrateDepth(depth, cam, T_W_C, cfg).rays_cast);
  state.counters["map_bytes"] = static_cast<double>(map.mapBytes());
}
BENCHMARK(BM_IntegrateDepthLayout)->ArgName("layout")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The office seen from a 2 m lattice of free positions at 1 m height, four headings each (about
// 300 frames, rendered once); each iteration fuses them all into a fresh map of the given layout.
// Counters: ms per frame, map bytes, known (observed) voxels and bytes per observed voxel.
void BM_OfficeSweep(benchmark::State& state) {
  faep::sim::Scene scene;
  if (!loadOffice(state, &scene)) return;
  const faep::sim::DepthRenderer renderer(scene.truth, faep::sim::DepthRendererConfig{});
  const PinholeCamera cam = renderer.config().camera;
  const IntegrationConfig cfg;
  std::vector<std::pair<DepthImage, Pose>> frames;
  const Box3& b = scene.exploration_box;
  for (double x = b.min_m.x() + 1; x < b.max_m.x(); x += 2.0)
    for (double y = b.min_m.y() + 1; y < b.max_m.y(); y += 2.0) {
      if (scene.truth.collides(Vec3(x, y, 1.0), 0.4)) continue;
      for (int k = 0; k < 4; ++k) {
        const Pose T = faep::sensing::cameraPoseFromBody(Vec3(x, y, 1.0), k * M_PI / 2);
        frames.emplace_back(renderer.render(T, cfg.pixel_skip), T);
      }
    }
  size_t bytes = 0, known = 0;
  for (auto _ : state) {
    OccupancyMap map(layoutConfig(state.range(0)), scene.exploration_box);
    for (const auto& [depth, T] : frames) benchmark::DoNotOptimize(map.integrateDepth(depth, cam, T, cfg).rays_cast);
    bytes = map.mapBytes();
    known = map.knownVoxelCount();
  }
  state.counters["frames"] = static_cast<double>(frames.size());
  state.counters["ms_per_frame"] = benchmark::Counter(static_cast<double>(frames.size()) * 1e-3,
                                                      benchmark::Counter::kIsIterationInvariantRate |
                                                          benchmark::Counter::kInvert);
  state.counters["map_MB"] = static_cast<double>(bytes) / (1 << 20);
  state.counters["known_voxels"] = static_cast<double>(known);
  state.counters["bytes_per_observed_voxel"] = known ? static_cast<double>(bytes) / known : 0.0;
}
BENCHMARK(BM_OfficeSweep)->ArgName("layout")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
