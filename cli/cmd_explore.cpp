// `faep explore`: one simulated exploration, in process, with its report files.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "explore_view.h"
#include "faep/proto/config_json.h"
#include "option_checks.h"
#include "report_files.h"
#include "report_view.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

struct ExploreArgs {
  std::string scene = "office";
  std::string planner = "faep";
  uint64_t seed = 1;
  std::string out = "out/explore";
  double time_limit_s = 600.0;
  std::string compute_time = "measured";
  std::string config;
  bool view = false;
  std::string view_address = "127.0.0.1:7448";
  double speed = -1.0;  // unset: 1 with --view, else 0 (as fast as possible)
  double linger_s = 0.0;
  int wait_pages = 0;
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
  const double speed = args.speed >= 0 ? args.speed : (args.view ? 1.0 : 0.0);
  ExploreViewer viewer(args.view ? args.view_address : "", speed);
  viewer.start(scene, explorer, args.planner, args.view ? args.wait_pages : 0);
  explorer.setStepCallback([&viewer](const sim::StepView& v) { viewer.onStep(v); });
  // On a terminal one line rewritten in place; otherwise (logs, CI) a line every 5 s of wall time.
  const bool tty = isatty(fileno(stderr));
  auto last_line = std::chrono::steady_clock::now();
  sim::RunReport report = explorer.run([&](const sim::ProgressSample& p) {
    const auto now = std::chrono::steady_clock::now();
    if (!tty && now - last_line < std::chrono::seconds(5)) return;
    last_line = now;
    std::fprintf(stderr, "%s[%s/%s] t=%6.1f s  explored %7.1f m3  coverage %5.1f %%  frontiers %3d %s", tty ? "\r" : "",
                 scene.name.c_str(), args.planner.c_str(), p.t_s, p.explored_volume_m3, 100.0 * p.coverage_ratio,
                 p.frontiers, tty ? "" : "\n");
    std::fflush(stderr);
  });
  if (tty) std::fprintf(stderr, "\n");
  viewer.finish(explorer, report, args.view ? args.linger_s : 0.0);
  report.planner = args.planner;  // the ablation name, when one was given
  const ReportExtras extras = reportExtras(explorer, report, args.planner, scene.name, viewer.planStageMs());
  writeRunFiles(args.out, report, explorer.map(), proto::configToJson(config).dump(), &extras);
  std::printf("%s: %s after %.1f s, %.1f m flown, coverage %.3f, %d collisions; report: %s/report.json\n",
              scene.name.c_str(), report.termination.c_str(), report.exploration_time_s, report.flight_distance_m,
              report.coverage_ratio, report.collisions, args.out.c_str());
}

void setupExplore(CLI::App& app) {
  auto args = std::make_shared<ExploreArgs>();
  auto* sub = app.add_subcommand("explore", "Run one simulated exploration and write its report");
  sub->add_option("--scene", args->scene, "Built-in scene (office, outdoor, maze, city) or a scene manifest/file path")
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
  auto* view = sub->add_option("--view", args->view_address,
                               "Serve the live viewer page at ADDR (default 127.0.0.1:7448; port 0 = any)")
                   ->expected(0, 1);
  sub->add_option("--speed", args->speed, "Pace the run: simulated seconds per wall second (default 1 with --view, "
                  "else as fast as possible; 0 = as fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));
  sub->add_option("--linger-s", args->linger_s, "With --view: keep serving the final state this long after the run (s)")
      ->check(CLI::Range(0.0, 86400.0));
  sub->add_option("--wait-pages", args->wait_pages, "With --view: start flying once this many pages watch")
      ->check(CLI::Range(0, 64));
  sub->callback([args, view] {
    args->view = view->count() > 0;
    if (args->view && args->view_address.empty()) args->view_address = "127.0.0.1:7448";
    runExplore(*args);
  });
}

}  // namespace

FAEP_COMMAND(explore, setupExplore);

}  // namespace faep::cli
