// The simulated exploration loop and its measures (DESIGN.md, "Measures").
#include "faep/sim/explorer.h"

#include <cmath>
#include <sstream>

#include "faep/sim/depth_renderer.h"

namespace faep::sim {

bool SimConfig::IsValid(std::string* why) const {
  if (!camera.IsValid(why)) {
    if (why) *why = "sim." + *why;
    return false;
  }
  std::ostringstream os;
  if (!(camera_rate_hz >= 1 && camera_rate_hz <= 200)) os << "sim.camera_rate_hz = " << camera_rate_hz << " must be in [1, 200]";
  else if (!(vehicle_radius_m >= 0 && vehicle_radius_m <= 2)) os << "sim.vehicle_radius_m = " << vehicle_radius_m << " must be in [0, 2]";
  else if (!(tracking_lag_s >= 0 && tracking_lag_s <= 2)) os << "sim.tracking_lag_s = " << tracking_lag_s << " must be in [0, 2]";
  else if (!(stuck_timeout_s > 0)) os << "sim.stuck_timeout_s = " << stuck_timeout_s << " must be > 0";
  else if (!(retry_interval_s >= 0)) os << "sim.retry_interval_s = " << retry_interval_s << " must be >= 0";
  else if (!(progress_interval_s > 0)) os << "sim.progress_interval_s = " << progress_interval_s << " must be > 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool RunConfig::IsValid(std::string* why) const {
  return map.IsValid(why) && sensing.IsValid(why) && planner.IsValid(why) && sim.IsValid(why);
}

const char* toString(ComputeTimeMode m) {
  switch (m) {
    case ComputeTimeMode::kMeasured: return "measured";
    case ComputeTimeMode::kZero: return "zero";
    case ComputeTimeMode::kFixed: return "fixed";
  }
  return "unknown";
}

Explorer::Explorer(const Scene& scene, const RunConfig& config, const RunOptions& options)
    : scene_(scene), config_(config), options_(options) {}

bool Explorer::init(std::string* why) {
  if (!config_.IsValid(why)) return false;
  if (!(options_.time_limit_s > 0)) {
    if (why) *why = "time limit " + std::to_string(options_.time_limit_s) + " s must be > 0";
    return false;
  }
  map_ = std::make_unique<map::OccupancyMap>(config_.map, scene_.exploration_box);
  const auto fov = sensing::FovModel::FromCamera(config_.sim.camera, config_.sensing.max_range_m);
  planner_ = planner::makePlanner(options_.planner, config_.planner, fov, why);
  if (!planner_) return false;
  observable_idx_.clear();
  for (const Vec3& p : observableVoxels(scene_)) observable_idx_.push_back(map_->worldToIndex(p));
  return true;
}

double Explorer::coverageRatio() const {
  if (observable_idx_.empty()) return 0.0;
  size_t known = 0;
  for (const Vec3i& idx : observable_idx_) known += map_->isKnown(idx) ? 1 : 0;
  return static_cast<double>(known) / observable_idx_.size();
}

RunReport Explorer::run(const ProgressCallback& on_progress) {
  Stopwatch wall;
  RunReport report;
  report.scene = scene_.name;
  report.planner = options_.planner;
  report.seed = options_.seed;
  report.observable_voxels = observable_idx_.size();
  report.box_volume_m3 = scene_.exploration_box.volume_m3();

  DepthRendererConfig render_config;
  render_config.camera = config_.sim.camera;
  render_config.max_range_m = config_.sensing.max_range_m;
  DepthRenderer renderer(scene_.truth, render_config);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  const double dt = 1.0 / config_.sim.camera_rate_hz;
  StageTimingLog timings;

  // Vehicle state (the commanded state under perfect tracking).
  planner::VehicleState state;
  state.p_W = scene_.start_position_W;
  state.yaw_rad = scene_.start_yaw_rad;
  std::shared_ptr<const planner::Trajectory> current, pending;
  double pending_activation_s = 0.0;
  double last_success_s = 0.0, next_retry_s = 0.0, next_progress_s = 0.0;
  bool in_collision = false;
  Box3 esdf_dirty = Box3::Empty();  // map changes the ESDF has not seen yet
  double slow_since_s = -1.0;
  Vec3 prev_v = Vec3::Zero();
  report.termination = "time_limit";

  auto sampleProgress = [&](double t) {
    ProgressSample s;
    s.t_s = t;
    s.explored_volume_m3 = map_->exploredVolumeM3();
    s.coverage_ratio = coverageRatio();
    s.frontiers = planner_->frontierCount();
    report.progress.push_back(s);
    if (on_progress) on_progress(s);
  };

  int step = 0;
  double t = 0.0;
  for (;; ++step) {
    t = step * dt;
    if (t > options_.time_limit_s) {
      t = options_.time_limit_s;
      break;
    }
    // 1. Vehicle: switch to a pending trajectory once it is active, then track the command.
    if (pending && t >= pending_activation_s) {
      current = pending;
      pending.reset();
    }
    planner::TrajectoryPoint cmd;
    if (current) {
      cmd = current->sample(t);
    } else {
      cmd.p_W = state.p_W;
      cmd.yaw_rad = state.yaw_rad;
    }
    const Vec3 prev_p = state.p_W;
    const double prev_yaw = state.yaw_rad;
    if (config_.sim.tracking_lag_s > 0 && step > 0) {
      const double k = 1.0 - std::exp(-dt / config_.sim.tracking_lag_s);
      state.p_W += k * (cmd.p_W - state.p_W);
      state.yaw_rad = wrapAngle(state.yaw_rad + k * wrapAngle(cmd.yaw_rad - state.yaw_rad));
      state.v_W = (state.p_W - prev_p) / dt;
      state.yaw_rate_radps = wrapAngle(state.yaw_rad - prev_yaw) / dt;
    } else {
      state.p_W = cmd.p_W;
      state.v_W = cmd.v_W;
      state.a_W = cmd.a_W;
      state.yaw_rad = wrapAngle(cmd.yaw_rad);
      state.yaw_rate_radps = cmd.yaw_rate_radps;
    }
    state.t_s = t;

    // 2. Measures of the flown path. Acceleration by finite differences of velocity, so that a
    //    jump between trajectories shows up.
    if (step > 0) {
      report.flight_distance_m += (state.p_W - prev_p).norm();
      report.max_acc_mps2 = std::max(report.max_acc_mps2, (state.v_W - prev_v).norm() / dt);
    }
    prev_v = state.v_W;
    const double speed = state.v_W.norm();
    report.max_speed_mps = std::max(report.max_speed_mps, speed);
    report.max_yaw_rate_radps = std::max(report.max_yaw_rate_radps, std::fabs(state.yaw_rate_radps));
    if (speed < 0.1) {
      if (slow_since_s < 0) slow_since_s = t;
    } else {
      if (slow_since_s >= 0 && t - slow_since_s > 0.5) ++report.stops;
      slow_since_s = -1.0;
    }
    const bool colliding = scene_.truth.collides(state.p_W, config_.sim.vehicle_radius_m);
    if (colliding && !in_collision) ++report.collisions;
    in_collision = colliding;
    report.flown.push_back({t, state.p_W, state.v_W, state.yaw_rad});

    // 3. Sense and map.
    const Pose T_W_C = sensing::cameraPoseFromBody(state.p_W, state.yaw_rad, T_B_C);
    Stopwatch sw_map;
    const sensing::DepthImage depth = renderer.render(T_W_C, config_.sensing.pixel_skip);
    const double render_ms = sw_map.elapsedMs();
    sw_map.restart();
    const map::IntegrationResult integ = map_->integrateDepth(depth, config_.sim.camera, T_W_C, config_.sensing);
    const double integrate_ms = sw_map.elapsedMs();
    ++report.frames_integrated;
    StageTimes frame_times;
    esdf_dirty.expand(integ.updated_box);
    for (const auto& [stage, ms] : planner_->onMapUpdate(*map_, integ.updated_box)) frame_times[stage] = ms;
    frame_times["render"] = render_ms;
    frame_times["integrate"] = integrate_ms;
    timings.add(frame_times);

    if (t >= next_progress_s) {
      sampleProgress(t);
      next_progress_s += config_.sim.progress_interval_s;
    }

    // 4. Plan when the policy says so.
    if (pending || t < next_retry_s) continue;
    if (!planner_->wantsReplan(*map_, state, current.get())) continue;
    Stopwatch sw_plan;
    if (planner_->needsEsdf() && !esdf_dirty.empty()) {
      // The ESDF is brought up to date lazily, only before planning (FUEL updates it at 20 Hz).
      map_->updateEsdf(esdf_dirty);
      esdf_dirty = Box3::Empty();
    }
    const double esdf_ms = sw_plan.elapsedMs();
    planner::PlanResult plan = planner_->plan(*map_, state, current.get());
    plan.stage_ms["esdf"] = esdf_ms;
    const double plan_wall_s = sw_plan.elapsedMs() / 1000.0;
    if (plan.stage_ms.count("total") == 0) plan.stage_ms["total"] = plan_wall_s * 1000.0;
    timings.add(plan.stage_ms);
    double charged_s = 0.0;
    if (options_.compute_time == ComputeTimeMode::kMeasured) charged_s = plan_wall_s;
    if (options_.compute_time == ComputeTimeMode::kFixed) charged_s = options_.compute_time_fixed_s;
    planner_->setLastPlanningTime(charged_s);
    if (plan.status == planner::PlanStatus::kOk && planner_->dropLatePlans() &&
        t + charged_s > plan.trajectory->startTimeS() + 1e-9) {
      // FAEP: planning took longer than the start offset; drop the plan and plan again.
      ++report.late_plans;
      continue;
    }
    if (plan.status == planner::PlanStatus::kOk) {
      pending = plan.trajectory;
      pending_activation_s = std::max(t + charged_s, pending->startTimeS());
      ++report.replans;
      last_success_s = t;
      continue;
    }
    if (plan.status == planner::PlanStatus::kNoFrontier) {
      // Let the vehicle finish what it flies (it may still be moving), then stop.
      report.termination = "no_frontier";
      report.termination_detail = plan.message;
      break;
    }
    ++report.plan_failures;
    next_retry_s = t + std::max(config_.sim.retry_interval_s, charged_s);
    if (t - last_success_s > config_.sim.stuck_timeout_s) {
      report.termination = "stuck";
      report.termination_detail = plan.message;
      break;
    }
  }
  report.exploration_time_s = t;
  if (slow_since_s >= 0 && t - slow_since_s > 0.5 && report.termination != "no_frontier") ++report.stops;
  sampleProgress(t);
  report.explored_volume_m3 = map_->exploredVolumeM3();
  report.coverage_ratio = coverageRatio();
  report.stage_ms = timings.summary();
  report.wall_time_s = wall.elapsedMs() / 1000.0;
  report.realtime_factor = report.wall_time_s > 0 ? report.exploration_time_s / report.wall_time_s : 0.0;
  return report;
}

}  // namespace faep::sim
