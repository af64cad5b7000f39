// The run report codec (report_json.h): every RunReport field but the progress and flown samples.
#include "faep/proto/report_json.h"

#include "faep/proto/config_json.h"

namespace faep::proto {

using nlohmann::json;

json reportToJson(const sim::RunReport& r) {
  json j;
  j["scene"] = r.scene;
  j["planner"] = r.planner;
  j["seed"] = r.seed;
  j["exploration_time_s"] = r.exploration_time_s;
  j["flight_distance_m"] = r.flight_distance_m;
  j["explored_volume_m3"] = r.explored_volume_m3;
  j["coverage_ratio"] = r.coverage_ratio;
  j["termination"] = r.termination;
  j["termination_detail"] = r.termination_detail;
  j["collisions"] = r.collisions;
  j["replans"] = r.replans;
  j["plan_failures"] = r.plan_failures;
  j["late_plans"] = r.late_plans;
  j["late_arrivals"] = r.late_arrivals;
  j["stops"] = r.stops;
  json stages = json::object();
  for (const auto& [name, s] : r.stage_ms)
    stages[name] = {{"mean", s.mean_ms}, {"p95", s.p95_ms}, {"max", s.max_ms}, {"count", s.count}};
  j["stage_ms"] = stages;
  // Wall-clock budgets (ATSP time limit, optimiser time limit): planning calls in which one ran
  // past its limit, and the most it ran past (ms), from the "budget_overrun.<name>" stages.
  json overruns = {{"atsp", {{"count", 0}, {"max_ms", 0.0}}}, {"bspline_opt", {{"count", 0}, {"max_ms", 0.0}}}};
  const std::string prefix = "budget_overrun.";
  for (const auto& [name, s] : r.stage_ms)
    if (name.rfind(prefix, 0) == 0) overruns[name.substr(prefix.size())] = {{"count", s.count}, {"max_ms", s.max_ms}};
  j["budget_overruns"] = overruns;
  j["max_speed_mps"] = r.max_speed_mps;
  j["max_acc_mps2"] = r.max_acc_mps2;
  j["max_yaw_rate_radps"] = r.max_yaw_rate_radps;
  j["handover_max"] = handoverMaxToJson(r.handover_max);
  j["wall_time_s"] = r.wall_time_s;
  j["realtime_factor"] = r.realtime_factor;
  j["frames_integrated"] = r.frames_integrated;
  j["frames_rendered_ahead"] = r.frames_rendered_ahead;
  j["observable_voxels"] = r.observable_voxels;
  j["unreachable_volume_m3"] = r.unreachable_volume_m3;
  j["box_volume_m3"] = r.box_volume_m3;
  return j;
}

sim::RunReport reportFromJson(const json& j) {
  sim::RunReport r;
  r.scene = j.at("scene").get<std::string>();
  r.planner = j.at("planner").get<std::string>();
  r.seed = j.at("seed").get<uint64_t>();
  r.exploration_time_s = j.at("exploration_time_s").get<double>();
  r.flight_distance_m = j.at("flight_distance_m").get<double>();
  r.explored_volume_m3 = j.at("explored_volume_m3").get<double>();
  r.coverage_ratio = j.at("coverage_ratio").get<double>();
  r.termination = j.at("termination").get<std::string>();
  r.termination_detail = j.value("termination_detail", "");
  r.collisions = j.at("collisions").get<int>();
  r.replans = j.value("replans", 0);
  r.plan_failures = j.value("plan_failures", 0);
  r.late_plans = j.value("late_plans", 0);
  r.late_arrivals = j.value("late_arrivals", 0);
  r.stops = j.value("stops", 0);
  const json stages = j.value("stage_ms", json::object());  // named: items() of a temporary dangles
  for (const auto& [name, s] : stages.items())
    r.stage_ms[name] = StageStats{s.at("mean").get<double>(), s.at("p95").get<double>(), s.at("max").get<double>(),
                                  s.at("count").get<int>()};
  r.max_speed_mps = j.value("max_speed_mps", 0.0);
  r.max_acc_mps2 = j.value("max_acc_mps2", 0.0);
  r.max_yaw_rate_radps = j.value("max_yaw_rate_radps", 0.0);
  if (j.contains("handover_max")) r.handover_max = handoverMaxFromJson(j.at("handover_max"));
  r.wall_time_s = j.value("wall_time_s", 0.0);
  r.realtime_factor = j.value("realtime_factor", 0.0);
  r.frames_integrated = j.value("frames_integrated", 0);
  r.frames_rendered_ahead = j.value("frames_rendered_ahead", 0);
  r.observable_voxels = j.value("observable_voxels", size_t{0});
  r.unreachable_volume_m3 = j.value("unreachable_volume_m3", 0.0);
  r.box_volume_m3 = j.value("box_volume_m3", 0.0);
  return r;
}

}  // namespace faep::proto
