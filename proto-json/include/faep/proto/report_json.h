// A simulated run's report as JSON (the report.json document). Its own target (faep::proto_report)
// because it depends on faep::sim, which the server does not.
#pragma once

#include <nlohmann/json.hpp>

#include "faep/sim/explorer.h"

namespace faep::proto {

// The report.json document of a run.
nlohmann::json reportToJson(const sim::RunReport& report);
// Its inverse (progress and flown samples are not in the document and stay empty). Throws
// nlohmann::json::exception when a field has the wrong type.
sim::RunReport reportFromJson(const nlohmann::json& j);

}  // namespace faep::proto
