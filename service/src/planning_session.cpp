// The per-vehicle planning session (map + planner + replanning policy); see planning_session.h.
#include "faep/service/planning_session.h"

#include "faep/common/stamps.h"

#include <algorithm>
#include <cmath>

#include "faep/map/map_snapshot.h"

namespace faep::service {

bool PlanningSessionConfig::IsValid(std::string* why) const {
  if (!map.IsValid(why) || !sensing.IsValid(why) || !planner.IsValid(why)) return false;
  if (!camera.IsValid(why)) {
    if (why) *why = "camera." + *why;
    return false;
  }
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (exploration_box.empty() || exploration_box.volume_m3() <= 0)
    return fail("exploration_box must have min < max on every axis");
  if (exploration_box.volume_m3() > 1e6) return fail("exploration_box volume must be <= 1e6 m3");
  if (!(retry_interval_s >= 0)) return fail("retry_interval_s must be >= 0");
  if (!(stuck_timeout_s > 0)) return fail("stuck_timeout_s must be > 0");
  if (!(compute_time_fixed_s >= 0)) return fail("compute_time_fixed_s must be >= 0");
  if (!(delivery_s >= 0)) return fail("delivery_s must be >= 0");
  return true;
}

PlanningSessionConfig PlanningSessionConfig::FromRun(const RunConfig& run, const RunOptions& options,
                                                     const Box3& box) {
  PlanningSessionConfig c;
  c.map = run.map;
  c.sensing = run.sensing;
  c.planner = run.planner;
  c.planner_name = options.planner;
  c.exploration_box = box;
  c.camera = run.sim.camera;
  c.retry_interval_s = run.sim.retry_interval_s;
  c.stuck_timeout_s = run.sim.stuck_timeout_s;
  c.compute_time = options.compute_time;
  c.compute_time_fixed_s = options.compute_time_fixed_s;
  return c;
}

PlanningSession::PlanningSession(const PlanningSessionConfig& config) : config_(config) {}

bool PlanningSession::init(std::string* why) {
  if (!config_.IsValid(why)) return false;
  // Deterministic compute-time modes: every planner budget stops by a count, not the wall clock
  // (optimiser: max_evaluations; ATSP: its iteration caps), so load cannot change the run.
  if (config_.compute_time != ComputeTimeMode::kMeasured) {
    config_.planner.motion.optimizer.wall_clock_limit = false;
    config_.planner.tour.atsp.time_limit_ms = 0;
  }
  map_ = std::make_unique<map::OccupancyMap>(config_.map, config_.exploration_box);
  const auto fov = sensing::FovModel::FromCamera(config_.camera, config_.sensing.max_range_m);
  planner_ = planner::makePlanner(config_.planner_name, config_.planner, fov, why);
  return planner_ != nullptr;
}

FrameUpdate PlanningSession::integrateDepth(const sensing::DepthImage& depth, const Pose& T_W_C) {
  Stopwatch sw;
  const map::IntegrationResult integ = map_->integrateDepth(depth, config_.camera, T_W_C, config_.sensing);
  return finishUpdate(integ, sw.elapsedMs());
}

void PlanningSession::prepareDepth(const sensing::DepthImage& depth, const Pose& T_W_C, map::PreparedDepth* out,
                                   int row_limit) const {
  map_->prepareDepth(depth, config_.camera, T_W_C, config_.sensing, out, row_limit);
}

FrameUpdate PlanningSession::integratePrepared(const sensing::DepthImage& depth, map::PreparedDepth* frame) {
  Stopwatch sw;
  map_->continueDepth(depth, frame);
  const map::IntegrationResult integ = map_->integratePrepared(*frame);
  return finishUpdate(integ, sw.elapsedMs());
}

FrameUpdate PlanningSession::integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W) {
  Stopwatch sw;
  const map::IntegrationResult integ = map_->integratePoints(points_W, origin_W, config_.sensing);
  return finishUpdate(integ, sw.elapsedMs());
}

FrameUpdate PlanningSession::finishUpdate(const map::IntegrationResult& integ, double integrate_ms) {
  FrameUpdate out;
  if (!integ.ok) {
    out.ok = false;
    out.message = integ.message;
    return out;
  }
  ++frames_;
  out.rays_cast = integ.rays_cast;
  esdf_dirty_.expand(integ.updated_box);
  for (const auto& [stage, ms] : planner_->onMapUpdate(*map_, integ.updated_box)) out.stage_ms[stage] = ms;
  out.stage_ms["integrate"] = integrate_ms;
  timings_.add(out.stage_ms);
  out.explored_volume_m3 = map_->exploredVolumeM3();
  out.frontier_count = planner_->frontierCount();
  return out;
}

size_t PlanningSession::copyMapRegion(const map::OccupancyMap& source, const Box3& box_W) {
  return map::copyMapRegion(source, box_W, map_.get());
}

FrameUpdate PlanningSession::absorbMapUpdate(const Box3& box_W, int frames, double copy_ms) {
  FrameUpdate out;
  frames_ += frames;
  esdf_dirty_.expand(box_W);
  for (const auto& [stage, ms] : planner_->onMapUpdate(*map_, box_W)) out.stage_ms[stage] = ms;
  out.stage_ms["map_sync"] = copy_ms;
  timings_.add(out.stage_ms);
  out.explored_volume_m3 = map_->exploredVolumeM3();
  out.frontier_count = planner_->frontierCount();
  return out;
}

planner::TrajectoryPoint PlanningSession::commandAt(double t) const {
  if (current_) return current_->sample(t);
  planner::TrajectoryPoint hold;  // no trajectory yet: the vehicle holds where odometry put it
  hold.p_W = state_.p_W;
  hold.yaw_rad = state_.yaw_rad;
  return hold;
}

bool PlanningSession::setDeliveryS(double delivery_s) {
  if (!(delivery_s >= 0 && std::isfinite(delivery_s))) return false;
  config_.delivery_s = delivery_s;
  return true;
}

bool PlanningSession::withdrawPending() {
  if (!pending_) return false;
  pending_.reset();
  ++late_plans_;
  --replans_;
  return true;
}

StepResult PlanningSession::step(double t) {
  StepResult out;
  if (terminated()) {
    out.termination = termination_;
    return out;
  }
  if (pending_ && stampReached(t, pending_activation_s_)) {
    handover_max_.add(planner::handoverDelta(commandAt(pending_activation_s_), pending_->sample(pending_activation_s_)));
    current_ = pending_;
    pending_.reset();
  }
  if (pending_ || !stampReached(t, next_retry_s_)) return out;
  if (!planner_->wantsReplan(*map_, state_, current_.get())) return out;
  Stopwatch sw;
  if (planner_->needsEsdf() && !esdf_dirty_.empty()) {
    // The ESDF is brought up to date lazily, only before planning (FUEL updates it at 20 Hz).
    map_->updateEsdf(esdf_dirty_);
    esdf_dirty_ = Box3::Empty();
  }
  const double esdf_ms = sw.elapsedMs();
  out.plan = planner_->plan(*map_, state_, current_.get());
  out.plan.stage_ms["esdf"] = esdf_ms;
  out.planned = true;
  out.plan_wall_ms = sw.elapsedMs();
  const double plan_wall_s = out.plan_wall_ms / 1000.0;
  if (out.plan.stage_ms.count("total") == 0) out.plan.stage_ms["total"] = out.plan_wall_ms;
  timings_.add(out.plan.stage_ms);
  double charged_s = 0.0;
  if (config_.compute_time == ComputeTimeMode::kMeasured) charged_s = plan_wall_s;
  if (config_.compute_time == ComputeTimeMode::kFixed) charged_s = config_.compute_time_fixed_s;
  // The trajectory can start once planned and delivered: the next start offsets cover both.
  planner_->setLastPlanningTime(charged_s + config_.delivery_s);
  const double ready_s = t + charged_s + config_.delivery_s;
  if (out.plan.status == planner::PlanStatus::kOk) {
    const planner::Trajectory& plan = *out.plan.trajectory;
    switch (planner::classifyLatePlan(commandAt(plan.startTimeS()), commandAt(ready_s), plan, ready_s)) {
      case planner::LatePlan::kOnTime: break;
      case planner::LatePlan::kShift:
        // From hover a plan may start whenever it is ready: shift it instead of jumping into it.
        out.plan.trajectory = plan.shifted(ready_s);
        break;
      case planner::LatePlan::kDrop:
        // Planning outlasted the start offset while the vehicle moves: flying the plan from when it
        // is ready would jump. Drop it (never sent); the planner's next offset covers the time.
        ++late_plans_;
        out.dropped_late = true;
        out.plan.status = planner::PlanStatus::kLate;
        out.plan.message = "dropped: ready at " + std::to_string(ready_s) + " s, after its start at " +
                           std::to_string(plan.startTimeS()) + " s";
        out.plan.trajectory.reset();
        return out;
    }
  }
  if (out.plan.status == planner::PlanStatus::kOk) {
    pending_ = out.plan.trajectory;
    pending_activation_s_ = std::max({ready_s, pending_->startTimeS(), t});
    out.activation_s = pending_activation_s_;
    ++replans_;
    last_success_s_ = t;
    return out;
  }
  if (out.plan.status == planner::PlanStatus::kNoFrontier) {
    termination_ = out.termination = "no_frontier";
    out.termination_detail = out.plan.message;
    return out;
  }
  ++plan_failures_;
  next_retry_s_ = t + std::max(config_.retry_interval_s, charged_s);
  if (t - last_success_s_ > config_.stuck_timeout_s) {
    termination_ = out.termination = "stuck";
    out.termination_detail = out.plan.message;
  }
  return out;
}

PolicySnapshot PlanningSession::policySnapshot() const {
  PolicySnapshot p;
  p.state = state_;
  p.last_success_s = last_success_s_;
  p.next_retry_s = next_retry_s_;
  p.termination = termination_;
  p.replans = replans_;
  p.plan_failures = plan_failures_;
  p.frames = frames_;
  p.late_plans = late_plans_;
  return p;
}

bool PlanningSession::restore(const PolicySnapshot& p, const std::string& map_blob, std::string* why) {
  if (!map_ || !planner_) {
    if (why) *why = "restore before init";
    return false;
  }
  if (!map::deserializeMapSnapshot(map_blob, map_.get(), why)) return false;
  state_ = p.state;
  last_success_s_ = p.last_success_s;
  next_retry_s_ = p.next_retry_s;
  termination_ = p.termination;
  replans_ = p.replans;
  plan_failures_ = p.plan_failures;
  frames_ = p.frames;
  late_plans_ = p.late_plans;
  current_.reset();
  pending_.reset();
  handover_max_ = planner::HandoverMax{};
  // The frontier structure is rebuilt from the restored map, as if the whole map had just changed.
  planner_->onMapUpdate(*map_, map_->mapBox());
  esdf_dirty_ = map_->mapBox();
  return true;
}

}  // namespace faep::service
