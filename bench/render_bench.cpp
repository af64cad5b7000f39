// Benchmarks of the simulator: depth rendering in the office scene, procedural generation,
// mesh voxelisation.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "faep/sim/depth_renderer.h"

namespace {

using faep::Vec3;
using namespace faep::sim;

const Scene& officeScene() {
  static const Scene scene = [] {
    Scene s;
    std::string why;
    if (!loadScene("office", SceneOptions{}, &s, &why)) std::abort();
    return s;
  }();
  return scene;
}

// 640x480, 4.5 m range, from the office start pose (corridor, walls and rooms in view) and a
// pose inside a room looking at a wall.
void BM_RenderDepth(benchmark::State& state) {
  const Scene& s = officeScene();
  DepthRenderer renderer(s.truth, DepthRendererConfig{});
  const auto T_W_C = faep::sensing::cameraPoseFromBody(s.start_position_W, s.start_yaw_rad);
  const int stride = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto img = renderer.render(T_W_C, stride);
    benchmark::DoNotOptimize(img.data.data());
  }
  state.counters["rays"] = benchmark::Counter(640.0 * 480.0 / (stride * stride), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderDepth)->ArgName("stride")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_LoadOffice(benchmark::State& state) {
  uint64_t seed = 1;
  for (auto _ : state) {
    Scene s;
    std::string why;
    SceneOptions o;
    o.seed = seed++;
    benchmark::DoNotOptimize(loadScene("office", o, &s, &why));
  }
}
BENCHMARK(BM_LoadOffice)->Unit(benchmark::kMillisecond);

// 60k random small triangles (edges up to 0.3 m) in a 20 x 20 x 4 m volume at 0.1 m.
void BM_VoxeliseMesh60k(benchmark::State& state) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-10, 10), off(-0.3, 0.3);
  std::vector<std::array<Vec3, 3>> tris(60000);
  for (auto& t : tris) {
    t[0] = Vec3(pos(rng), pos(rng), 0.2 * std::abs(pos(rng)));
    t[1] = t[0] + Vec3(off(rng), off(rng), off(rng));
    t[2] = t[0] + Vec3(off(rng), off(rng), off(rng));
  }
  faep::Box3 b;
  b.min_m = Vec3(-11, -11, -1);
  b.max_m = Vec3(11, 11, 3);
  for (auto _ : state) {
    GroundTruth truth(b, 0.1);
    for (const auto& t : tris) truth.fillTriangle(t[0], t[1], t[2]);
    benchmark::DoNotOptimize(truth.occupancyBytes().data());
  }
}
BENCHMARK(BM_VoxeliseMesh60k)->Unit(benchmark::kMillisecond);

}  // namespace
