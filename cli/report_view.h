// What report.html shows beyond report.json: a floor-plan grid (floor and ceiling left out), the
// final frontiers and viewpoints, per-plan stage timings and the 3D view's snapshot.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/sim/explorer.h"

namespace faep::cli {

// Top-down floor plan of the exploration box: per (x, y) column, rows from the box's max y down,
// the highest occupied voxel between the floor and the ceiling as a height code (a character
// '2' + layer above z_lo), '1' = known free there, '0' = unknown. Floor and ceiling are the lowest
// and highest layers of slabs: layers whose occupied voxels cover over 30 % of the box's columns.
struct FloorPlan {
  int nx = 0, ny = 0;
  double res = 0.1;
  double z_lo_m = 0.0, z_hi_m = 0.0;  // the layers drawn: [z_lo, z_hi)
  std::string cells;
  double obstacle_fraction = 0.0;  // columns drawn as obstacles
};
FloorPlan floorPlan(const map::OccupancyMap& map);

struct ReportExtras {
  std::vector<std::pair<double, StageTimes>> plan_stage_ms;  // (t_s, timings) per plan
  std::vector<std::vector<double>> frontier_xy;              // per active cluster: x0, y0, x1, y1, ...
  std::vector<std::vector<double>> viewpoints;               // per viewpoint: x, y, z, yaw
  // The 3D view's messages ((binary, data)), as a page would get them.
  std::vector<std::pair<bool, std::string>> view_messages;
};

// Extras from a finished run (the session's final planner state, the flown path).
ReportExtras reportExtras(const sim::Explorer& explorer, const sim::RunReport& report, const std::string& planner_label,
                          const std::string& scene_name, std::vector<std::pair<double, StageTimes>> plan_stage_ms);

// report.html: self-contained (its scripts, three.js from libjs-three and the data inline).
void writeReportHtml(std::ostream& out, const sim::RunReport& report, const nlohmann::json& report_json,
                     const map::OccupancyMap& map, const std::string& config_json, const ReportExtras* extras);

}  // namespace faep::cli
