// Files of a run's output folder: report.json, progress.csv, trajectory.csv, map.bt, report.html.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "faep/map/occupancy_map.h"
#include "faep/sim/explorer.h"

namespace faep::cli {

// Top-down picture of the map, rows from the box's max y down: per (x, y) column inside the box
// '2' = some occupied voxel, '1' = some known free voxel, '0' = unknown; *nx by *ny characters.
std::string topDownGrid(const map::OccupancyMap& map, int* nx, int* ny);

struct ReportExtras;
// Writes every file of the run into dir (created if needed). Throws CommandError on I/O failure.
// report.json is proto::reportToJson(report) plus `time_split` (timeSplitJson) and the fields of
// `extra` (e.g. the oracle's viewpoint count and tour lower bound). extras (may be null) adds the
// final frontiers, viewpoints, stage timings and 3D view to report.html.
void writeRunFiles(const std::string& dir, const sim::RunReport& report, const map::OccupancyMap& map,
                   const std::string& config_json, const ReportExtras* extras = nullptr,
                   const nlohmann::json& extra = nlohmann::json::object());

// sim::splitTime of the run as {new_space_s, explored_space_s, turning_s, stopped_s} (s).
nlohmann::json timeSplitJson(const sim::RunReport& report);

}  // namespace faep::cli
