// Building a session from session.create's params (session_factory.h): the run configuration, the
// mode and compute time, the camera, the map-size limit. Not here: registering it, threads, sockets.
#include "session_factory.h"

#include <algorithm>
#include <cmath>

#include "faep/proto/config_json.h"
#include "faep/planner/planner.h"
#include "faep/proto/ranges.h"
#include "faep/service/run_config.h"

namespace faep::server {

using proto::ErrorClass;
using proto::json;

SessionRecipe checkSession(const json& params, const ServerOptions& options) {
  // Configuration: the format of `faep config --dump`, applied onto the defaults.
  service::RunConfig run;
  if (proto::has(params, "config")) {
    std::string why;
    if (!params["config"].is_object())
      proto::fail(ErrorClass::kInvalidParams, "params.config: expected an object", {{"field", "params.config"}});
    if (!proto::applyConfigJson(params["config"], &run, &why))
      proto::fail(ErrorClass::kInvalidConfig, "params.config: " + why, {{"field", "params.config"}});
  }
  service::RunOptions ro;
  ro.planner = proto::has(params, "planner") ? proto::getString(params, "params", "planner") : "faep";
  const std::string mode = proto::has(params, "mode") ? proto::getString(params, "params", "mode") : "lockstep";
  if (mode != "live" && mode != "lockstep")
    proto::fail(ErrorClass::kInvalidParams, "params.mode: must be \"live\" or \"lockstep\", got \"" + mode + "\"",
                {{"field", "params.mode"}});
  ro.compute_time = mode == "live" ? service::ComputeTimeMode::kMeasured : service::ComputeTimeMode::kZero;
  if (proto::has(params, "compute_time") && mode == "lockstep") {
    const json& ct = params["compute_time"];
    if (ct.is_string() && ct == "zero") ro.compute_time = service::ComputeTimeMode::kZero;
    else if (ct.is_string() && ct == "measured") ro.compute_time = service::ComputeTimeMode::kMeasured;
    else if (ct.is_number() && ct.get<double>() >= 0) {
      ro.compute_time = service::ComputeTimeMode::kFixed;
      ro.compute_time_fixed_s = ct.get<double>();
    } else {
      proto::fail(ErrorClass::kInvalidParams, "params.compute_time: \"zero\", \"measured\" or seconds >= 0",
                  {{"field", "params.compute_time"}});
    }
  }
  const Box3 box = proto::getBox(params, "params", "exploration_box");
  auto cfg = service::PlanningSessionConfig::FromRun(run, ro, box);
  if (mode == "live") cfg.delivery_s = run.sim.live_delivery_s;  // lockstep replies carry the plan at once
  if (proto::has(params, "camera")) {
    cfg.camera = proto::getCamera(params["camera"], "params.camera");
    run.sim.camera = cfg.camera;
  }
  if (proto::has(params, "body_to_camera")) cfg.T_B_C = proto::getPose(params, "params", "body_to_camera");
  std::string why;
  if (!run.IsValid(&why)) proto::fail(ErrorClass::kInvalidConfig, why, {{"field", "params.config"}});
  {
    const double res = cfg.map.resolution_m;
    double voxels = 1.0;
    for (int k = 0; k < 3; ++k) voxels *= std::ceil((box.max_m[k] - box.min_m[k] + 2 * cfg.map.margin_m) / res);
    if (voxels > static_cast<double>(options.max_map_voxels))
      proto::fail(ErrorClass::kInvalidParams,
                  "params.exploration_box: the map would have " + std::to_string(static_cast<uint64_t>(voxels)) +
                      " voxels ((box + margin) / resolution^3), more than the server's limit of " +
                      std::to_string(options.max_map_voxels) + " (--max-map-voxels)",
                  {{"field", "params.exploration_box"}, {"voxels", voxels}, {"limit_voxels", options.max_map_voxels}});
  }
  // Errors name the request's field: the box and the camera are params, the rest is configuration.
  if (!cfg.IsValid(&why)) {
    if (why.rfind("exploration_box", 0) == 0)
      proto::fail(ErrorClass::kInvalidParams, "params." + why, {{"field", "params.exploration_box"}});
    if (why.rfind("camera.", 0) == 0)
      proto::fail(ErrorClass::kInvalidParams, "params." + why, {{"field", "params.camera"}});
    proto::fail(ErrorClass::kInvalidConfig, why, {{"field", "params.config"}});
  }
  SessionRecipe r;
  r.create_params_json = params.dump();
  r.observer = options.observer;
  r.mode = mode;
  r.planner_name = ro.planner;
  r.sample_rate_hz = proto::getNumberOr(params, "params", "sample_rate_hz", 20.0);
  if (!(r.sample_rate_hz >= 0 && r.sample_rate_hz <= 1000))
    proto::fail(ErrorClass::kInvalidParams, "params.sample_rate_hz: must be in [0, 1000]", {{"field", "params.sample_rate_hz"}});
  r.status_interval_s = proto::getNumberOr(params, "params", "status_interval_s", 1.0);
  if (!(r.status_interval_s > 0))
    proto::fail(ErrorClass::kInvalidParams, "params.status_interval_s: must be > 0", {{"field", "params.status_interval_s"}});
  const auto names = planner::plannerNames();
  if (std::find(names.begin(), names.end(), ro.planner) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    proto::fail(ErrorClass::kInvalidParams, "params.planner: unknown planner '" + ro.planner.substr(0, 64) + "' (known: " + list + ")",
                {{"field", "params.planner"}});
  }
  r.cfg = cfg;
  r.config_json = proto::configToJson(run);
  return r;
}

std::shared_ptr<Session> buildSession(const SessionRecipe& r) {
  auto s = std::make_shared<Session>();
  s->create_params_json = r.create_params_json;
  s->observer = r.observer;
  s->mode = r.mode;
  s->planner_name = r.planner_name;
  s->sample_rate_hz = r.sample_rate_hz;
  s->status_interval_s = r.status_interval_s;
  s->planning = std::make_unique<service::PlanningSession>(r.cfg);
  std::string why;
  if (!s->planning->init(&why)) {
    const ErrorClass c = why.find("planner") != std::string::npos ? ErrorClass::kInvalidParams : ErrorClass::kInvalidConfig;
    proto::fail(c, why, {{"field", c == ErrorClass::kInvalidParams ? "params.planner" : "params.config"}});
  }
  if (r.mode == "live") {
    s->ingest = std::make_unique<service::LiveIngest>(r.cfg);
    // At most 2 s (or the configured delivery time if longer) whatever the vehicle reports.
    s->delivery = std::make_unique<service::DeliveryEstimator>(r.cfg.delivery_s, std::max(2.0, r.cfg.delivery_s));
  }
  s->reach = proto::reachOf(s->planning->map().mapBox());
  s->frame_spec = proto::frameSpecToJson(s->planning->config().camera, s->planning->config().sensing.pixel_skip,
                                         r.config_json.at("sim").value("camera_rate_hz", 30.0));
  return s;
}

std::shared_ptr<Session> buildSession(const json& params, const ServerOptions& options, json* config_out) {
  const SessionRecipe r = checkSession(params, options);
  *config_out = r.config_json;
  return buildSession(r);
}

}  // namespace faep::server
