// Configuration and report codecs. One field list per config struct serves both directions.
#include "faep/proto/config_json.h"

#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace faep::proto {
namespace {

using nlohmann::json;

template <class B>
void bindMap(B& b, map::MapConfig& c) {
  b("layout", c.layout);
  b("resolution_m", c.resolution_m);
  b("margin_m", c.margin_m);
  b("p_hit", c.p_hit);
  b("p_miss", c.p_miss);
  b("p_min", c.p_min);
  b("p_max", c.p_max);
  b("p_occ", c.p_occ);
  b("inflation_m", c.inflation_m);
  b("esdf_unknown_as_free", c.esdf_unknown_as_free);
  b("esdf_max_distance_m", c.esdf_max_distance_m);
}

template <class B>
void bindSensing(B& b, map::IntegrationConfig& c) {
  b("min_range_m", c.min_range_m);
  b("max_range_m", c.max_range_m);
  b("pixel_skip", c.pixel_skip);
  b("no_return_as_free", c.no_return_as_free);
}

template <class B>
void bindLimits(B& b, planner::Limits& c) {
  b("max_vel_mps", c.max_vel_mps);
  b("max_acc_mps2", c.max_acc_mps2);
  b("yaw_rate_max_radps", c.yaw_rate_max_radps);
  b("yaw_acc_max_radps2", c.yaw_acc_max_radps2);
}

template <class B>
void bindFrontier(B& b, frontier::FrontierConfig& c) {
  b("cluster_min_voxels", c.cluster_min_voxels);
  b("cluster_size_xy_m", c.cluster_size_xy_m);
  b("ignore_below_m", c.ignore_below_m);
  b("search_margin_xy_m", c.search_margin_xy_m);
  b("search_margin_z_m", c.search_margin_z_m);
  b("downsample_leaf_m", c.downsample_leaf_m);
  b("candidate_rmin_m", c.candidate_rmin_m);
  b("candidate_rmax_m", c.candidate_rmax_m);
  b("candidate_rnum", c.candidate_rnum);
  b("candidate_dphi_deg", c.candidate_dphi_deg);
  b("min_candidate_clearance_m", c.min_candidate_clearance_m);
  b("min_visib_num", c.min_visib_num);
  b("fallback_min_visib_num", c.fallback_min_visib_num);
  b("weak_min_unknown_m3", c.weak_min_unknown_m3);
  b("min_view_finish_fraction", c.min_view_finish_fraction);
}

template <class B>
void bindAstar(B& b, motion::AstarConfig& c) {
  b("step_voxels", c.step_voxels);
  b("lambda_heu", c.lambda_heu);
  b("max_expansions", c.max_expansions);
  b("start_escape_radius_m", c.start_escape_radius_m);
}

template <class B>
void bindAtsp(B& b, tour::AtspConfig& c) {
  b("exact_max_nodes", c.exact_max_nodes);
  b("time_limit_ms", c.time_limit_ms);
  b("max_iterations", c.max_iterations);
  b("stall_iterations", c.stall_iterations);
  b("max_restarts", c.max_restarts);
  b("neighbour_count", c.neighbour_count);
  b("or_opt_max_segment", c.or_opt_max_segment);
}

template <class B>
void bindHierarchy(B& b, tour::HierarchyConfig& c) {
  b("min_clusters", c.min_clusters);
  b("fine_clusters", c.fine_clusters);
  b("region_m", c.region_m);
  b("coarse_kicks", c.coarse_kicks);
  b("fine_kicks", c.fine_kicks);
}

template <class B>
void bindTour(B& b, tour::TourConfig& c) {
  b("w_c", c.w_c);
  b("w_b", c.w_b);
  b("w_f", c.w_f);
  b("edge_priority", c.edge_priority);
  b("small_area_priority", c.small_area_priority);
  b("public_code_rules", c.public_code_rules);
  b("consistency_inside_max", c.consistency_inside_max);
  b("b_min_xy_m", c.b_min_xy_m);
  b("b_min_z_m", c.b_min_z_m);
  b("d_thr_m", c.d_thr_m);
  b("h_max_m", c.h_max_m);
  b("bottom_ray_pass_start_free", c.bottom_ray_pass_start_free);
  b("min_candidate_dist_m", c.min_candidate_dist_m);
  b("refine_local", c.refine_local);
  b("refined_num", c.refined_num);
  b("refined_radius_m", c.refined_radius_m);
  b("top_view_num", c.top_view_num);
  b("max_decay", c.max_decay);
  b("pair_step_voxels", c.pair_step_voxels);
  b("pair_max_expansions", c.pair_max_expansions);
  b("pair_lambda_heu", c.pair_lambda_heu);
  b("pair_fail_penalty_m", c.pair_fail_penalty_m);
  b("refine_max_expansions", c.refine_max_expansions);
  b("refine_detour_factor", c.refine_detour_factor);
  b("search_threads", c.search_threads);
  b.section("hierarchy", [&](B& s) { bindHierarchy(s, c.hierarchy); });
  b.section("atsp", [&](B& s) { bindAtsp(s, c.atsp); });
}

template <class B>
void bindKino(B& b, motion::KinoConfig& c) {
  b("max_tau_s", c.max_tau_s);
  b("init_max_tau_s", c.init_max_tau_s);
  b("vel_margin_mps", c.vel_margin_mps);
  b("w_time", c.w_time);
  b("horizon_m", c.horizon_m);
  b("lambda_heu", c.lambda_heu);
  b("resolution_m", c.resolution_m);
  b("check_num", c.check_num);
  b("max_nodes", c.max_nodes);
  b("shot_radius_m", c.shot_radius_m);
  b("lambda_de", c.lambda_de);
  b("lambda_dg", c.lambda_dg);
  b("lambda_dtheta", c.lambda_dtheta);
  b("direct_max_dist_m", c.direct_max_dist_m);
  b("min_inflections", c.min_inflections);
  b("inflection_angle_deg", c.inflection_angle_deg);
}

template <class B>
void bindOptimizer(B& b, motion::BsplineOptimizerConfig& c) {
  b("ld_smooth", c.ld_smooth);
  b("ld_dist", c.ld_dist);
  b("ld_feasi", c.ld_feasi);
  b("ld_start", c.ld_start);
  b("ld_end", c.ld_end);
  b("dist0_m", c.dist0_m);
  b("hard_start", c.hard_start);
  b("hard_end", c.hard_end);
  b("end_at_rest", c.end_at_rest);
  b("min_time", c.min_time);
  b("ld_time", c.ld_time);
  b("w_time_lb", c.w_time_lb);
  b("min_knot_span_s", c.min_knot_span_s);
  b("max_knot_span_s", c.max_knot_span_s);
  b("max_evaluations", c.max_evaluations);
  b("lbfgs_memory", c.lbfgs_memory);
  b("max_time_s", c.max_time_s);
  b("xtol_rel", c.xtol_rel);
  b("max_rounds", c.max_rounds);
}

template <class B>
void bindMotion(B& b, planner::MotionConfig& c) {
  b("guided_search", c.guided_search);
  b("max_goal_distance_m", c.max_goal_distance_m);
  b("far_goal_search", c.far_goal_search);
  b("short_path_m", c.short_path_m);
  b("guided_short_paths", c.guided_short_paths);
  b("guide_step_voxels", c.guide_step_voxels);
  b("knot_span_s", c.knot_span_s);
  b.section("kino", [&](B& s) { bindKino(s, c.kino); });
  b.section("optimizer", [&](B& s) { bindOptimizer(s, c.optimizer); });
}

template <class B>
void bindHeading(B& b, planner::PlannerConfig& c) {
  b("two_stage", c.heading_two_stage);
  b("small_area_only", c.heading_small_area_only);
  b("tau", c.heading.tau);
  b("two_stage_bounds_time", c.heading.two_stage_bounds_time);
  b("early_turn_factor", c.heading.early_turn_factor);
  b("early_turn_min_s", c.heading.early_turn_min_s);
  b("time_bound_scale", c.heading.time_bound_scale);
  b("local_radius_m", c.heading.local_radius_m);
  b("max_bearing_deg", c.heading.max_bearing_deg);
  b("knot_span_s", c.heading.knot_span_s);
  b("gamma_smooth", c.heading.gamma_smooth);
  b("gamma_start", c.heading.gamma_start);
  b("hard_start", c.heading.hard_start);
  b("gamma_end", c.heading.gamma_end);
  b("gamma_feasi", c.heading.gamma_feasi);
  b("gamma_middle", c.heading.gamma_middle);
  b("look_ahead", c.heading.look_ahead);
  b("look_ahead_s", c.heading.look_ahead_s);
  b("relax_time_s", c.heading.relax_time_s);
  b("look_ahead_min_m", c.heading.look_ahead_min_m);
  b("look_ahead_segments", c.heading.look_ahead_segments);
  b("gamma_waypoint", c.heading.gamma_waypoint);
}

template <class B>
void bindReplan(B& b, planner::ReplanConfig& c) {
  b("adaptive_start", c.adaptive_start);
  b("rho", c.rho);
  b("t_min_s", c.t_min_s);
  b("faep_end_threshold_s", c.faep_end_threshold_s);
  b("end_threshold_s", c.end_threshold_s);
  b("covered_threshold_s", c.covered_threshold_s);
  b("covered_any", c.covered_any);
  b("periodic_s", c.periodic_s);
  b("start_offset_s", c.start_offset_s);
  b("safety_horizon_s", c.safety_horizon_s);
}

template <class B>
void bindNbvp(B& b, planner::NbvpConfig& c) {
  b("initial_nodes", c.initial_nodes);
  b("cutoff_nodes", c.cutoff_nodes);
  b("extension_range_m", c.extension_range_m);
  b("degressive_coeff", c.degressive_coeff);
  b("min_gain_m3", c.min_gain_m3);
  b("exhausted_iterations", c.exhausted_iterations);
  b("gain_unknown_depth_m", c.gain_unknown_depth_m);
  b("yaw_samples", c.yaw_samples);
  b("gain_step_voxels", c.gain_step_voxels);
  b("exact_recount_factor", c.exact_recount_factor);
  b("sample_margin_m", c.sample_margin_m);
  b("cache_resolution_m", c.cache_resolution_m);
  b("seed", c.seed);
}

template <class B>
void bindPlanner(B& b, planner::PlannerConfig& c) {
  b("max_segment_length_m", c.max_segment_length_m);
  b("unreachable_attempts", c.unreachable_attempts);
}

template <class B>
void bindCamera(B& b, sensing::PinholeCamera& c) {
  b("width_px", c.width_px);
  b("height_px", c.height_px);
  b("fx_px", c.fx_px);
  b("fy_px", c.fy_px);
  b("cx_px", c.cx_px);
  b("cy_px", c.cy_px);
}

template <class B>
void bindSim(B& b, service::SimConfig& c) {
  b.section("camera", [&](B& sub) { bindCamera(sub, c.camera); });
  b("camera_rate_hz", c.camera_rate_hz);
  b("vehicle_radius_m", c.vehicle_radius_m);
  b("tracking_lag_s", c.tracking_lag_s);
  b("stuck_timeout_s", c.stuck_timeout_s);
  b("retry_interval_s", c.retry_interval_s);
  b("live_delivery_s", c.live_delivery_s);
  b("progress_interval_s", c.progress_interval_s);
  b("render_ahead", c.render_ahead);
}

template <class B>
void bindAll(B& b, service::RunConfig& c) {
  b.section("map", [&](B& s) { bindMap(s, c.map); });
  b.section("sensing", [&](B& s) { bindSensing(s, c.sensing); });
  b.section("limits", [&](B& s) { bindLimits(s, c.planner.limits); });
  b.section("frontier", [&](B& s) { bindFrontier(s, c.planner.frontier); });
  b.section("astar", [&](B& s) { bindAstar(s, c.planner.astar); });
  b.section("tour", [&](B& s) { bindTour(s, c.planner.tour); });
  b.section("motion", [&](B& s) { bindMotion(s, c.planner.motion); });
  b.section("heading", [&](B& s) { bindHeading(s, c.planner); });
  b.section("replan", [&](B& s) { bindReplan(s, c.planner.replan); });
  b.section("planner", [&](B& s) { bindPlanner(s, c.planner); });
  b.section("nbvp", [&](B& s) { bindNbvp(s, c.planner.nbvp); });
  b.section("sim", [&](B& s) { bindSim(s, c.sim); });
}

struct Writer {
  json* out;
  template <class T>
  void operator()(const char* key, T& value) {
    (*out)[key] = value;
  }
  void operator()(const char* key, map::MapLayout& value) { (*out)[key] = map::toString(value); }
  template <class F>
  void section(const char* key, F&& f) {
    Writer sub{&(*out)[key]};
    *sub.out = json::object();
    f(sub);
  }
};

const char* typeName(const json& j) { return j.type_name(); }

struct Reader {
  const json* in;
  std::string path;  // "map." etc.
  std::string* error;
  std::set<std::string> known;

  bool failed() const { return !error->empty(); }
  void fail(const std::string& key, const std::string& expected, const json& got) {
    if (failed()) return;
    std::ostringstream os;
    os << "config key '" << path << key << "' must be " << expected << ", got " << typeName(got) << " " << got.dump();
    *error = os.str();
  }
  void operator()(const char* key, double& value) {
    known.insert(key);
    auto it = in->find(key);
    if (it == in->end()) return;
    if (!it->is_number()) return fail(key, "a number", *it);
    value = it->get<double>();
  }
  void operator()(const char* key, int& value) {
    known.insert(key);
    auto it = in->find(key);
    if (it == in->end()) return;
    if (!it->is_number_integer()) return fail(key, "an integer", *it);
    // Range first, then the conversion: 2^32 + 2 must not be read as 2.
    const bool fits = it->is_number_unsigned()
                          ? it->get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int>::max())
                          : it->get<int64_t>() >= std::numeric_limits<int>::min() &&
                                it->get<int64_t>() <= std::numeric_limits<int>::max();
    if (!fits) return fail(key, "an integer in [-2147483648, 2147483647]", *it);
    value = static_cast<int>(it->get<int64_t>());
  }
  void operator()(const char* key, map::MapLayout& value) {
    known.insert(key);
    auto it = in->find(key);
    if (it == in->end()) return;
    if (!it->is_string() || !map::parseMapLayout(it->get<std::string>(), &value))
      return fail(key, "\"dense\" or \"sparse\"", *it);
  }
  void operator()(const char* key, bool& value) {
    known.insert(key);
    auto it = in->find(key);
    if (it == in->end()) return;
    if (!it->is_boolean()) return fail(key, "true or false", *it);
    value = it->get<bool>();
  }
  template <class F>
  void section(const char* key, F&& f) {
    known.insert(key);
    auto it = in->find(key);
    if (it == in->end() || failed()) return;
    if (!it->is_object()) return fail(key, "an object", *it);
    Reader sub{&*it, path + key + ".", error, {}};
    f(sub);
    sub.checkUnknown();
  }
  void checkUnknown() {
    if (failed()) return;
    for (auto it = in->begin(); it != in->end(); ++it) {
      if (known.count(it.key())) continue;
      std::string names;
      for (const auto& k : known) names += (names.empty() ? "" : ", ") + k;
      *error = "unknown config key '" + path + it.key() + "'; known keys" +
               (path.empty() ? "" : " in '" + path.substr(0, path.size() - 1) + "'") + ": " + names;
      return;
    }
  }
};

}  // namespace

json configToJson(const service::RunConfig& config) {
  json out = json::object();
  service::RunConfig copy = config;
  Writer w{&out};
  bindAll(w, copy);
  return out;
}

bool applyConfigJson(const json& override_json, service::RunConfig* config, std::string* why) {
  std::string error;
  if (!override_json.is_object()) {
    error = std::string("configuration must be a JSON object, got ") + override_json.type_name();
  } else {
    service::RunConfig copy = *config;
    Reader r{&override_json, "", &error, {}};
    bindAll(r, copy);
    r.checkUnknown();
    if (error.empty()) *config = copy;
  }
  if (error.empty()) return true;
  if (why) *why = error;
  return false;
}

bool applyConfigFile(const std::string& path, service::RunConfig* config, std::string* why) {
  std::ifstream in(path);
  if (!in) {
    if (why) *why = "cannot read config file '" + path + "'";
    return false;
  }
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    if (why) *why = path + ": invalid JSON: " + e.what();
    return false;
  }
  std::string err;
  if (!applyConfigJson(j, config, &err)) {
    if (why) *why = path + ": " + err;
    return false;
  }
  return true;
}

json handoverMaxToJson(const planner::HandoverMax& h) {
  return {{"dp_m", h.max.dp_m},       {"dv_mps", h.max.dv_mps},     {"da_mps2", h.max.da_mps2},
          {"dyaw_rad", h.max.dyaw_rad}, {"dyaw_rate_radps", h.max.dyaw_rate_radps}, {"count", h.count}};
}

planner::HandoverMax handoverMaxFromJson(const json& j) {
  planner::HandoverMax h;
  h.max.dp_m = j.value("dp_m", 0.0);
  h.max.dv_mps = j.value("dv_mps", 0.0);
  h.max.da_mps2 = j.value("da_mps2", 0.0);
  h.max.dyaw_rad = j.value("dyaw_rad", 0.0);
  h.max.dyaw_rate_radps = j.value("dyaw_rate_radps", 0.0);
  h.count = j.value("count", 0);
  return h;
}

}  // namespace faep::proto
