// ATSP solver on the committed TSPLIB instances: default 50 ms budget and a fixed iteration cap.
// Counters: gap_pct (vs the TSPLIB optimum), cost, kicks.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "faep/tour/atsp.h"

namespace {

// Instances live in the source tree; found from this file's path (CMake compiles with absolute
// paths) unless FAEP_TSPLIB_DIR is set. Keeps bench/CMakeLists.txt untouched.
std::string tsplibDir() {
  if (const char* env = std::getenv("FAEP_TSPLIB_DIR")) return std::string(env) + "/";
  std::string here = __FILE__;
  return here.substr(0, here.rfind('/')) + "/../tests/data/tsplib/";
}

struct Instance {
  const char* file;
  double optimum;
};

const Instance kInstances[] = {{"br17.atsp", 39}, {"ftv33.atsp", 1286}, {"ftv38.atsp", 1530}, {"ftv70.atsp", 1950}};

void runInstance(benchmark::State& state, const Instance& inst, bool time_budget) {
  Eigen::MatrixXd cost;
  std::string name, why;
  if (!faep::tour::readTsplibAtsp(tsplibDir() + inst.file, &cost, &name, &why)) {
    state.SkipWithError(why.c_str());
    return;
  }
  faep::tour::AtspConfig cfg;
  if (!time_budget) {
    cfg.time_limit_ms = 0;
    cfg.max_iterations = 3000;
  }
  double gap_sum = 0, cost_sum = 0, kicks = 0, ms = 0;
  int runs = 0;
  for (auto _ : state) {
    cfg.seed = static_cast<uint64_t>(runs + 1);
    const faep::tour::AtspResult r = faep::tour::solveAtsp(cost, faep::tour::AtspMode::kClosedTour, cfg);
    benchmark::DoNotOptimize(r.cost);
    gap_sum += 100.0 * (r.cost - inst.optimum) / inst.optimum;
    cost_sum += r.cost;
    kicks += r.iterations;
    ms += r.elapsed_ms;
    ++runs;
  }
  state.counters["gap_pct"] = gap_sum / runs;
  state.counters["cost"] = cost_sum / runs;
  state.counters["kicks"] = kicks / runs;
  state.counters["solve_ms"] = ms / runs;
  state.counters["n"] = static_cast<double>(cost.rows());
}

void registerAll() {
  for (const Instance& inst : kInstances) {
    const std::string base = std::string(inst.file).substr(0, std::string(inst.file).find('.'));
    benchmark::RegisterBenchmark(("BM_Atsp50ms/" + base).c_str(),
                                 [inst](benchmark::State& s) { runInstance(s, inst, true); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(10);
    benchmark::RegisterBenchmark(("BM_Atsp3000Kicks/" + base).c_str(),
                                 [inst](benchmark::State& s) { runInstance(s, inst, false); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(10);
  }
}

const bool kRegistered = (registerAll(), true);

}  // namespace
