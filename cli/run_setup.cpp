// Configuration and scene loading for the run commands.
#include "run_setup.h"

#include <cstdlib>

#include "commands.h"
#include "faep/proto/config_json.h"

namespace faep::cli {

sim::RunConfig loadRunConfig(const std::string& config_path) {
  sim::RunConfig config;
  std::string why;
  if (!config_path.empty() && !proto::applyConfigFile(config_path, &config, &why)) throw CommandError(why);
  if (!config.IsValid(&why))
    throw CommandError((config_path.empty() ? std::string("configuration") : config_path) + ": " + why);
  return config;
}

sim::Scene loadSceneOrThrow(const std::string& name_or_path, const sim::RunConfig& config, uint64_t seed) {
  sim::SceneOptions options;
  options.resolution_m = config.map.resolution_m;
  options.seed = seed;
  sim::Scene scene;
  std::string why;
  if (!sim::loadScene(name_or_path, options, &scene, &why)) throw CommandError(why);
  return scene;
}

std::vector<std::string> ablationNames() {
  return {"faep-no-sequence", "faep-no-heading", "faep-no-guided", "faep-no-dynamic-start"};
}

std::string resolvePlannerName(const std::string& name, sim::RunConfig* config) {
  planner::PlannerConfig& p = config->planner;
  if (name == "faep-no-sequence") {
    p.tour.edge_priority = false;
    p.tour.small_area_priority = false;
  } else if (name == "faep-no-heading") {
    p.heading_two_stage = false;
  } else if (name == "faep-no-guided") {
    p.motion.guided_search = false;
  } else if (name == "faep-no-dynamic-start") {
    p.replan.adaptive_start = false;
  } else {
    return name;
  }
  return "faep";
}

void parseComputeTime(const std::string& text, sim::RunOptions* options) {
  if (text == "measured") {
    options->compute_time = sim::ComputeTimeMode::kMeasured;
  } else if (text == "zero") {
    options->compute_time = sim::ComputeTimeMode::kZero;
  } else {
    char* end = nullptr;
    const double s = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(s >= 0) || s > 10)
      throw CommandError("--compute-time '" + text + "' must be 'measured', 'zero' or seconds in [0, 10]");
    options->compute_time = sim::ComputeTimeMode::kFixed;
    options->compute_time_fixed_s = s;
  }
}

}  // namespace faep::cli
