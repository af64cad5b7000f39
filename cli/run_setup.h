// Shared set-up of commands that run explorations: configuration loading and scene loading.
#pragma once

#include <string>
#include <vector>

#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::cli {

// Default configuration with an optional override file applied and validated; throws
// CommandError naming the file, key, value and allowed range on bad input.
sim::RunConfig loadRunConfig(const std::string& config_path);
// Loads a scene by built-in name or path; throws CommandError with the loader's message.
sim::Scene loadSceneOrThrow(const std::string& name_or_path, const sim::RunConfig& config, uint64_t seed);
// Planner names that are FAEP with one contribution switched off (the ablation):
// faep-no-sequence, faep-no-heading, faep-no-guided, faep-no-dynamic-start.
std::vector<std::string> ablationNames();
// Resolves a planner name for a run: an ablation name becomes "faep" with its switch turned off in
// *config; any other name is returned unchanged.
std::string resolvePlannerName(const std::string& name, sim::RunConfig* config);
// Parses --compute-time: "measured", "zero" or a non-negative number of seconds.
void parseComputeTime(const std::string& text, sim::RunOptions* options);

}  // namespace faep::cli
