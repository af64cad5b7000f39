// `faep atsp FILE`: solves a TSPLIB ATSP instance and prints one JSON object on stdout.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "commands.h"
#include "faep/tour/atsp.h"
#include "option_checks.h"

namespace {

// Integers print without a fraction (TSPLIB costs are integral); anything else with 17 digits.
std::string jsonNumber(double v) {
  std::ostringstream s;
  if (std::abs(v) < 1e15 && v == std::floor(v)) {
    s << static_cast<long long>(v);
  } else {
    s.precision(17);
    s << v;
  }
  return s.str();
}

struct AtspOptions {
  std::string file;
  double time_limit_ms = 50;
  uint64_t seed = 1;
  int max_iterations = 0;
  bool open = false;
};

void runAtsp(const AtspOptions& o) {
  Eigen::MatrixXd cost;
  std::string name, why;
  if (!faep::tour::readTsplibAtsp(o.file, &cost, &name, &why)) throw faep::cli::CommandError(why);
  faep::tour::AtspConfig cfg;
  cfg.time_limit_ms = o.time_limit_ms;
  cfg.seed = o.seed;
  cfg.max_iterations = o.max_iterations;
  if (!cfg.IsValid(&why)) throw faep::cli::CommandError(why);
  const auto mode = o.open ? faep::tour::AtspMode::kOpenPathFromFirst : faep::tour::AtspMode::kClosedTour;
  const faep::tour::AtspResult r = faep::tour::solveAtsp(cost, mode, cfg);
  if (!r.ok) throw faep::cli::CommandError(o.file + ": " + r.message);
  std::ostringstream out;
  out << "{\"n\": " << cost.rows() << ", \"cost\": " << jsonNumber(r.cost) << ", \"tour\": [";
  for (size_t i = 0; i < r.tour.size(); ++i) out << (i ? ", " : "") << r.tour[i];
  char ms[32];
  std::snprintf(ms, sizeof(ms), "%.3f", r.elapsed_ms);
  out << "], \"ms\": " << ms << "}";
  std::cout << out.str() << std::endl;
}

void setupAtsp(CLI::App& app) {
  auto opts = std::make_shared<AtspOptions>();
  auto* sub = app.add_subcommand("atsp", "Solve a TSPLIB ATSP (FULL_MATRIX) instance; prints JSON {n, cost, tour, ms}");
  sub->add_option("file", opts->file, "TSPLIB file (TYPE ATSP/TSP, EDGE_WEIGHT_FORMAT FULL_MATRIX)")->required();
  sub->add_option("--time-limit-ms", opts->time_limit_ms, "heuristic wall-clock budget in ms (0: iteration caps only)")
      ->capture_default_str()
      ->check(faep::cli::numberIn(0, 600000));
  sub->add_option("--seed", opts->seed, "random seed of the heuristic")
      ->capture_default_str()
      ->check(faep::cli::integerIn(0, faep::cli::kMaxSeed));
  sub->add_option("--max-iterations", opts->max_iterations, "cap on local-search kicks (0 = automatic)")
      ->capture_default_str()
      ->check(faep::cli::integerIn(0, 2147483647));
  sub->add_flag("--open", opts->open, "open path from node 0 instead of a closed tour");
  sub->callback([opts] { runAtsp(*opts); });
}

}  // namespace

FAEP_COMMAND(atsp, setupAtsp);
