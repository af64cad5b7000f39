// Motion micro-benchmarks: kinodynamic search across a 6 m room with a wall, B-spline optimisation
// of a 10 m path, yaw planning (analytic box worlds), and the tour's pair A* on the office map.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "faep/heading/yaw_planner.h"
#include "faep/map/occupancy_map.h"
#include "faep/motion/astar.h"
#include "faep/motion/bspline_optimizer.h"
#include "faep/motion/kinodynamic_astar.h"
#include "faep/motion/uniform_bspline.h"
#include "faep/sim/scene.h"

namespace {

using faep::Box3;
using faep::Vec3;
using namespace faep::motion;

// Free = inside bounds and farther than 0.2 m from every box; exact distance to the boxes.
class Boxes : public CollisionEnv {
 public:
  Box3 bounds;
  std::vector<Box3> boxes;
  bool isFree(const Vec3& p) const override { return bounds.contains(p) && distance(p, nullptr) > 0.2; }
  double distance(const Vec3& p, Vec3* grad) const override {
    double best = 2.0;
    Vec3 g = Vec3::Zero();
    for (const Box3& b : boxes) {
      const Vec3 q = p.cwiseMax(b.min_m).cwiseMin(b.max_m);
      const double d = (p - q).norm();
      if (d < best) {
        best = d;
        g = d > 0 ? Vec3((p - q) / d) : Vec3::Zero();
      }
    }
    if (grad) *grad = g;
    return best;
  }
};

Box3 box(const Vec3& lo, const Vec3& hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

Boxes wallRoom() {
  Boxes env;
  env.bounds = box(Vec3(0, 0, 0), Vec3(6, 6, 2));
  env.boxes = {box(Vec3(2.9, 0, -1), Vec3(3.1, 4.0, 3))};
  return env;
}

void BM_KinodynamicSearchWallRoom(benchmark::State& state) {
  const Boxes env = wallRoom();
  KinoConfig cfg;
  cfg.horizon_m = 50;
  const KinodynamicAstar astar(cfg);
  int expansions = 0;
  for (auto _ : state) {
    const KinoResult r = astar.search(env, Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), Vec3(5, 1, 1), Vec3::Zero());
    if (r.status != KinoStatus::kReachEnd) state.SkipWithError("search failed");
    expansions = r.expansions;
    benchmark::DoNotOptimize(r.segments.data());
  }
  state.counters["expansions"] = expansions;
}
BENCHMARK(BM_KinodynamicSearchWallRoom)->Unit(benchmark::kMillisecond);

void BM_GuidedSearchLCorridor(benchmark::State& state) {
  Boxes env;
  env.bounds = box(Vec3(0, 0, 0), Vec3(6, 6, 2));
  env.boxes = {box(Vec3(-1, 1.5, -1), Vec3(4.5, 7, 3))};
  const std::vector<Vec3> guide = {Vec3(0.75, 0.75, 1), Vec3(5.25, 0.75, 1), Vec3(5.25, 5.5, 1)};
  KinoConfig cfg;
  cfg.horizon_m = 50;
  for (auto _ : state) {
    const KinoResult r =
        planGuidedKinodynamic(env, guide.front(), Vec3::Zero(), Vec3::Zero(), guide.back(), Vec3::Zero(), guide, cfg);
    if (r.status != KinoStatus::kReachEnd) state.SkipWithError("guided search failed");
    benchmark::DoNotOptimize(r.segments.data());
  }
}
BENCHMARK(BM_GuidedSearchLCorridor)->Unit(benchmark::kMillisecond);

// A 10 m path: straight along x at y = 0.3 m from a row of pillars, sampled every 0.35 s at 1.5 m/s.
void BM_BsplineOptimize10m(benchmark::State& state) {
  Boxes env;
  env.bounds = box(Vec3(-1, -3, 0), Vec3(11, 3, 2));
  for (int i = 0; i < 5; ++i) env.boxes.push_back(box(Vec3(1 + 2 * i, 0.6, -1), Vec3(1.3 + 2 * i, 0.9, 3)));
  const double dt = 0.35, v = 1.5;
  std::vector<Vec3> pts;
  for (double s = 0; s <= 10.0 + 1e-9; s += v * dt) pts.push_back(Vec3(s, 0.3, 1));
  const UniformBspline init = UniformBspline::fromPoints(pts, Vec3(v, 0, 0), Vec3(v, 0, 0), Vec3::Zero(), Vec3::Zero(), dt);
  BoundaryState start;
  start.p_W = pts.front();
  start.v_W = Vec3(v, 0, 0);
  const BsplineOptimizer opt(BsplineOptimizerConfig{});
  int evaluations = 0;
  for (auto _ : state) {
    const OptimizerResult r = opt.optimize(env, init, start, pts.back(), Vec3(v, 0, 0));
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r.cost_final);
  }
  state.counters["control_points"] = init.numControlPoints();
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_BsplineOptimize10m)->Unit(benchmark::kMillisecond);

void BM_TwoStageHeading(benchmark::State& state) {
  using namespace faep::heading;
  const HeadingConfig cfg;
  HeadingDecision d;
  d.two_stage = true;
  d.yaw_middle_rad = M_PI / 2;
  d.times = calculateTwoMinTime(0.0, M_PI / 2, M_PI, cfg.yaw_rate_max_radps);
  const TwoStageTime ts = twoStageMinTime(d.times, cfg.tau);
  d.t_min_s = ts.t_min_s;
  d.ratio = ts.ratio;
  for (auto _ : state) {
    const YawPlan p = planTwoStageHeading(d, 0.0, M_PI, ts.t_min_s, cfg);
    benchmark::DoNotOptimize(p.yaw.controlPoints().data());
  }
}
BENCHMARK(BM_TwoStageHeading)->Unit(benchmark::kMillisecond);

void BM_SingleStageYaw(benchmark::State& state) {
  const faep::heading::HeadingConfig cfg;
  for (auto _ : state) {
    const auto p = faep::heading::planYaw(0.0, 2.0, 3.0, cfg);
    benchmark::DoNotOptimize(p.yaw.controlPoints().data());
  }
}
BENCHMARK(BM_SingleStageYaw)->Unit(benchmark::kMillisecond);

}  // namespace

// The tour's pair searches (tour.pair_*: 0.3 m lattice, lambda_heu 10, 1000 expansions) on the
// built-in office, fully known: 200 fixed random pairs of traversable points per iteration. Found
// and budget-exceeded searches both count (the counters say how many of each).
namespace {

void BM_TourPairSearchesOffice(benchmark::State& state) {
  faep::sim::Scene scene;
  std::string why;
  if (!faep::sim::loadScene("office", faep::sim::SceneOptions{}, &scene, &why)) {
    state.SkipWithError(why.c_str());
    return;
  }
  faep::map::OccupancyMap map(faep::map::MapConfig{}, scene.exploration_box);
  const faep::Vec3i n = map.sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const faep::Vec3i idx(x, y, z);
        map.setOccupancy(idx, scene.truth.occupied(map.indexToWorld(idx)) ? faep::map::Occupancy::kOccupied
                                                                          : faep::map::Occupancy::kFree);
      }
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> ux(0, n.x() - 1), uy(0, n.y() - 1), uz(0, n.z() - 1);
  std::vector<std::pair<faep::Vec3, faep::Vec3>> pairs;
  while (pairs.size() < 200) {
    const faep::Vec3i a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
    if (!isTraversable(map, a) || !isTraversable(map, b) || !map.isInBox(a) || !map.isInBox(b)) continue;
    if ((a - b).cast<double>().norm() * map.resolution() > 12.0) continue;  // cluster pairs are local
    pairs.emplace_back(map.indexToWorld(a), map.indexToWorld(b));
  }
  AstarConfig ac;
  ac.step_voxels = 3;
  ac.lambda_heu = 10.0;
  ac.max_expansions = 1000;
  int found = 0, failed = 0;
  long expansions = 0;
  for (auto _ : state) {
    found = failed = 0;
    expansions = 0;
    for (const auto& [a, b] : pairs) {
      const PathResult r = searchPath(map, a, b, ac);
      (r.status == SearchStatus::kFound ? found : failed) += 1;
      expansions += r.expansions;
    }
  }
  state.counters["found"] = found;
  state.counters["failed"] = failed;
  state.counters["expansions"] = static_cast<double>(expansions);
}
BENCHMARK(BM_TourPairSearchesOffice)->Unit(benchmark::kMillisecond);

}  // namespace
