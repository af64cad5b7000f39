// `faep oracle`: the full-knowledge coverage tour of a scene, flown in the simulator, with the
// report of `faep explore` plus the viewpoint count and the tour's lower-bound time.
#include <cstdio>

#include "commands.h"
#include "faep/proto/config_json.h"
#include "faep/sim/oracle.h"
#include "oracle_run.h"
#include "report_files.h"
#include "run_setup.h"

namespace faep::cli {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

OracleRunResult runOracle(const sim::Scene& scene, const sim::RunConfig& config, const sim::RunOptions& options,
                          double target_coverage, const std::string& dir) {
  sim::OracleConfig oc;
  oc.target_coverage = target_coverage;
  auto tour = std::make_shared<sim::OracleTour>();
  std::string why;
  if (!sim::planOracleTour(scene, config, oc, tour.get(), &why)) throw CommandError(why);
  const sim::ScopedOraclePlanner planner(tour, oc);
  sim::RunOptions run_options = options;
  run_options.planner = planner.name();
  sim::Explorer explorer(scene, config, run_options);
  if (!explorer.init(&why)) throw CommandError(why);
  OracleRunResult r;
  r.report = explorer.run();
  r.report.planner = "oracle";
  r.extra = {{"viewpoint_count", tour->viewpoints.size()},
             {"candidate_count", tour->candidate_count},
             {"tour_lower_bound_s", tour->lower_bound_s},
             {"target_coverage", tour->target_coverage},
             {"cover_estimate", tour->cover_estimate},
             {"tour_plan_wall_s", tour->plan_wall_s}};
  writeRunFiles(dir, r.report, explorer.map(), proto::configToJson(config).dump(), nullptr, r.extra);
  r.grid = topDownGrid(explorer.map(), &r.nx, &r.ny);
  r.res = explorer.map().resolution();
  r.box = explorer.map().explorationBox();
  return r;
}

namespace {

struct OracleArgs {
  std::string scene = "office";
  uint64_t seed = 1;
  std::string out = "out/oracle";
  double coverage = -1.0;
  int faep_seeds = 3;
  double time_limit_s = 1200.0;
  std::string compute_time = "zero";
  std::string config;
};

void runOracleCommand(const OracleArgs& args) {
  const sim::RunConfig config = loadRunConfig(args.config);
  sim::RunOptions options;
  options.seed = args.seed;
  options.time_limit_s = args.time_limit_s;
  parseComputeTime(args.compute_time, &options);
  double target = args.coverage;
  if (target < 0) {
    // The planners' coverage: FAEP's median final coverage ratio over seeds 1..faep_seeds.
    std::vector<double> ratios;
    for (int s = 1; s <= args.faep_seeds; ++s) {
      sim::RunConfig c = config;
      sim::RunOptions o = options;
      o.planner = "faep";
      o.seed = static_cast<uint64_t>(s);
      c.planner.nbvp.seed = s;
      const sim::Scene sc = loadSceneOrThrow(args.scene, c, o.seed);
      sim::Explorer e(sc, c, o);
      std::string why;
      if (!e.init(&why)) throw CommandError(why);
      ratios.push_back(e.run().coverage_ratio);
      std::fprintf(stderr, "faep oracle: FAEP seed %d coverage %.4f\n", s, ratios.back());
    }
    target = median(ratios);
  }
  if (!(target > 0 && target <= 1))
    throw CommandError("--coverage = " + std::to_string(target) + " must be in (0, 1]");
  const sim::Scene scene = loadSceneOrThrow(args.scene, config, args.seed);
  const OracleRunResult r = runOracle(scene, config, options, target, args.out);
  std::printf("%s: oracle %s after %.1f s (tour lower bound %.1f s, %d viewpoints), %.1f m flown, coverage %.3f "
              "(target %.3f), %d collisions; report: %s/report.json\n",
              scene.name.c_str(), r.report.termination.c_str(), r.report.exploration_time_s,
              r.extra["tour_lower_bound_s"].get<double>(), r.extra["viewpoint_count"].get<int>(),
              r.report.flight_distance_m, r.report.coverage_ratio, target, r.report.collisions, args.out.c_str());
}

void setupOracle(CLI::App& app) {
  auto args = std::make_shared<OracleArgs>();
  auto* sub = app.add_subcommand("oracle", "Fly the full-knowledge coverage tour of a scene and write its report");
  sub->add_option("--scene", args->scene, "Built-in scene (office, outdoor, maze, city) or a scene manifest/file path")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the procedural scene")->capture_default_str();
  sub->add_option("--out", args->out, "Output folder")->capture_default_str();
  sub->add_option("--coverage", args->coverage,
                  "Coverage ratio the tour covers, in (0, 1]; default: FAEP's median final coverage ratio over "
                  "--faep-seeds runs on the scene (flown first)");
  sub->add_option("--faep-seeds", args->faep_seeds, "FAEP runs (seeds 1..N) that set the default --coverage")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  sub->add_option("--time-limit-s", args->time_limit_s, "Simulated time limit (s)")->capture_default_str();
  sub->add_option("--compute-time", args->compute_time,
                  "Planning latency charged in simulated time: measured, zero or seconds")
      ->capture_default_str();
  sub->add_option("--config", args->config, "JSON file with a partial configuration override (see faep config --dump)");
  sub->callback([args] { runOracleCommand(*args); });
}

}  // namespace

FAEP_COMMAND(oracle, setupOracle);

}  // namespace faep::cli
