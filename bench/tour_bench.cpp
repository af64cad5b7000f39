// The hierarchical tour (tour/hierarchical_tour.h) at the city's cluster counts: N clusters spread
// over a 120 x 120 x 10 m box, the vehicle at its centre, straight-line costs in the fine matrix.
// Counters: coarse_ms (regions, their ATSP, the chains), fine_ms (the fine ATSP), regions.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "faep/tour/hierarchical_tour.h"
#include "faep/tour/tour_planner.h"

namespace {

void BM_HierarchicalTourCity(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double v_max = 2.0;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uxy(-60.0, 60.0), uz(0.5, 9.5);
  std::vector<faep::Vec3> p(n);
  std::vector<double> row0(n);
  const faep::Vec3 vehicle(1.0, 2.0, 1.5);
  for (int i = 0; i < n; ++i) {
    p[i] = faep::Vec3(uxy(rng), uxy(rng), uz(rng));
    row0[i] = (p[i] - vehicle).norm() / v_max;
  }
  const faep::tour::TourConfig tour;
  auto fine_matrix = [&](const std::vector<int>& fine) {
    const int k = static_cast<int>(fine.size());
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(k + 1, k + 1);
    for (int a = 0; a < k; ++a) {
      m(0, a + 1) = row0[fine[a]];
      for (int b = 0; b < k; ++b)
        if (a != b) m(a + 1, b + 1) = (p[fine[a]] - p[fine[b]]).norm() / v_max;
    }
    return m;
  };
  double coarse = 0, fine = 0, regions = 0;
  int runs = 0;
  for (auto _ : state) {
    const faep::tour::HierarchicalTour t =
        faep::tour::solveHierarchicalTour(p, row0, v_max, tour.hierarchy, tour.atsp, fine_matrix);
    if (!t.ok) {
      state.SkipWithError(t.message.c_str());
      return;
    }
    benchmark::DoNotOptimize(t.order.data());
    coarse += t.coarse_ms;
    fine += t.fine_ms;
    regions += t.regions;
    ++runs;
  }
  state.counters["coarse_ms"] = coarse / runs;
  state.counters["fine_ms"] = fine / runs;
  state.counters["regions"] = regions / runs;
}
BENCHMARK(BM_HierarchicalTourCity)->Arg(100)->Arg(500)->Arg(1500)->Arg(2500)->Unit(benchmark::kMillisecond);

}  // namespace
