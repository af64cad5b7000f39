// JSON <-> configuration (the format of `faep config --dump`). Run reports: report_json.h.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "faep/planner/handover.h"
#include "faep/service/run_config.h"

namespace faep::proto {

// The whole configuration as JSON, sections: map, sensing, limits, frontier, astar, tour, motion, heading, replan, planner, nbvp, sim.
nlohmann::json configToJson(const service::RunConfig& config);
// Applies a partial override onto *config. Unknown sections or keys and mistyped values are errors
// naming the key path (e.g. "map.resolution_m") and what was expected. Ranges are checked by the
// caller with RunConfig::IsValid.
bool applyConfigJson(const nlohmann::json& override_json, service::RunConfig* config, std::string* why);
// Reads a JSON file and applies it (errors name the file).
bool applyConfigFile(const std::string& path, service::RunConfig* config, std::string* why);

// A run's or session's hand-over maxima: {dp_m, dv_mps, da_mps2, dyaw_rad, dyaw_rate_radps,
// count} (report.json and the server's session `stats`).
nlohmann::json handoverMaxToJson(const planner::HandoverMax& h);
planner::HandoverMax handoverMaxFromJson(const nlohmann::json& j);

}  // namespace faep::proto
