// JSON <-> configuration (the format of `faep config --dump`) and run reports as JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "faep/sim/explorer.h"

namespace faep::proto {

// The whole configuration as JSON, sections: map, sensing, limits, frontier, astar, tour, motion, heading, replan, planner, nbvp, sim.
nlohmann::json configToJson(const sim::RunConfig& config);
// Applies a partial override onto *config. Unknown sections or keys and mistyped values are errors
// naming the key path (e.g. "map.resolution_m") and what was expected. Ranges are checked by the
// caller with RunConfig::IsValid.
bool applyConfigJson(const nlohmann::json& override_json, sim::RunConfig* config, std::string* why);
// Reads a JSON file and applies it (errors name the file).
bool applyConfigFile(const std::string& path, sim::RunConfig* config, std::string* why);

// The report.json document of a run.
nlohmann::json reportToJson(const sim::RunReport& report);
// Its inverse (progress and flown samples are not in the document and stay empty). Throws
// nlohmann::json::exception when a field has the wrong type.
sim::RunReport reportFromJson(const nlohmann::json& j);

}  // namespace faep::proto
