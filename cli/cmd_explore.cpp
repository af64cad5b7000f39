// `faep explore`: one simulated exploration, in process, with its report files.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "commands.h"
#include "faep/proto/config_json.h"
#include "option_checks.h"
#include "report_files.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

struct ExploreArgs {
  std::string scene = "office";
  std::string planner = "classic";
  uint64_t seed = 1;
  std::string out = "out/explore";
  double time_limit_s = 600.0;
  std::string compute_time = "measured";
  std::string config;
};

void runExplore(const ExploreArgs& args) {
  sim::RunConfig config = loadRunConfig(args.config);
  sim::RunOptions options;
  options.planner = resolvePlannerName(args.planner, &config);
  config.planner.nbvp.seed = static_cast<int>(args.seed);
  options.seed = args.seed;
  options.time_limit_s = args.time_limit_s;
  parseComputeTime(args.compute_time, &options);
  const sim::Scene scene = loadSceneOrThrow(args.scene, config, args.seed);

  sim::Explorer explorer(scene, config, options);
  std::string why;
  if (!explorer.init(&why)) throw CommandError(why);
  const bool tty = isatty(fileno(stderr));
  sim::RunReport report = explorer.run([&](const sim::ProgressSample& p) {
    if (!tty) return;
    std::fprintf(stderr, "\r[%s/%s] t=%6.1f s  explored %7.1f m3  coverage %5.1f %%  frontiers %3d ", scene.name.c_str(),
                 args.planner.c_str(), p.t_s, p.explored_volume_m3, 100.0 * p.coverage_ratio, p.frontiers);
    std::fflush(stderr);
  });
  if (tty) std::fprintf(stderr, "\n");
  report.planner = args.planner;  // the ablation name, when one was given
  writeRunFiles(args.out, report, explorer.map(), proto::configToJson(config).dump());
  std::printf("%s: %s after %.1f s, %.1f m flown, coverage %.3f, %d collisions; report: %s/report.json\n",
              scene.name.c_str(), report.termination.c_str(), report.exploration_time_s, report.flight_distance_m,
              report.coverage_ratio, report.collisions, args.out.c_str());
}

void setupExplore(CLI::App& app) {
  auto args = std::make_shared<ExploreArgs>();
  auto* sub = app.add_subcommand("explore", "Run one simulated exploration and write its report");
  sub->add_option("--scene", args->scene, "Built-in scene (office, outdoor, maze) or a scene manifest/file path")
      ->capture_default_str();
  sub->add_option("--planner", args->planner, "Planner: classic, fuel, faep, nbvp, aeplanner, or an ablation: faep-no-sequence, "
                  "faep-no-heading, faep-no-guided, faep-no-dynamic-start")->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the procedural scene and the planner")
      ->capture_default_str()
      ->check(integerIn(0, kMaxSeed));
  sub->add_option("--out", args->out, "Output folder")->capture_default_str();
  sub->add_option("--time-limit-s", args->time_limit_s, "Simulated time limit (s)")
      ->capture_default_str()
      ->check(numberIn(0, kMaxSimTimeS, true));
  sub->add_option("--compute-time", args->compute_time,
                  "Planning latency charged in simulated time: measured, zero or seconds")
      ->capture_default_str();
  sub->add_option("--config", args->config, "JSON file with a partial configuration override (see faep config --dump)");
  sub->callback([args] { runExplore(*args); });
}

}  // namespace

FAEP_COMMAND(explore, setupExplore);

}  // namespace faep::cli
