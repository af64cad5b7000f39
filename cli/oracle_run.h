// Plans and flies the full-knowledge oracle tour (sim/oracle.h) for `faep oracle` and `faep bench`.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::cli {

struct OracleRunResult {
  sim::RunReport report;
  // The report's oracle fields: viewpoint_count, candidate_count, tour_lower_bound_s,
  // target_coverage, cover_estimate, tour_plan_wall_s.
  nlohmann::json extra;
  std::string grid;  // top-down map (topDownGrid)
  int nx = 0, ny = 0;
  double res = 0.1;
  Box3 box;
};

// The oracle on `scene` to target_coverage, flown with `options` (planner name ignored); writes
// the files of `faep explore` (report.json with the oracle fields) into dir. Throws CommandError.
OracleRunResult runOracle(const sim::Scene& scene, const sim::RunConfig& config, const sim::RunOptions& options,
                          double target_coverage, const std::string& dir);

// The median of the values (the middle one; the mean of the two middle ones for an even count).
double median(std::vector<double> values);

}  // namespace faep::cli
