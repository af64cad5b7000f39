// Shared set-up of commands that run explorations: configuration loading and scene loading.
#pragma once

#include <string>

#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::cli {

// Default configuration with an optional override file applied and validated; throws
// CommandError naming the file, key, value and allowed range on bad input.
sim::RunConfig loadRunConfig(const std::string& config_path);
// Loads a scene by built-in name or path; throws CommandError with the loader's message.
sim::Scene loadSceneOrThrow(const std::string& name_or_path, const sim::RunConfig& config, uint64_t seed);
// Parses --compute-time: "measured", "zero" or a non-negative number of seconds.
void parseComputeTime(const std::string& text, sim::RunOptions* options);

}  // namespace faep::cli
