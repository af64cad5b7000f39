// The simulated vehicle; see vehicle.h.
#include "faep/sim/vehicle.h"

#include "faep/common/stamps.h"

#include <algorithm>
#include <cmath>

namespace faep::sim {

SimulatedVehicle::SimulatedVehicle(const GroundTruth& truth, const SimConfig& sim, const Vec3& p_W, double yaw_rad,
                                   double dt_s, RunReport* report)
    : truth_(truth), sim_(sim), dt_s_(dt_s), report_(report) {
  state_.p_W = p_W;
  state_.yaw_rad = yaw_rad;
}

void SimulatedVehicle::setPending(std::shared_ptr<const planner::Trajectory> trajectory, double activation_s) {
  while (!pending_.empty() && pending_.back().activation_s >= activation_s) pending_.pop_back();
  // Came after its activation: the vehicle flew the old trajectory up to now.
  const bool late = !first_ && state_.t_s > activation_s + kStampToleranceS;
  if (late) ++report_->late_arrivals;
  pending_.push_back({activation_s, late ? state_.t_s : activation_s, std::move(trajectory)});
}

planner::VehicleState SimulatedVehicle::stateAt(const planner::VehicleState& prev, bool first, double t,
                                                const planner::Trajectory* active) const {
  planner::TrajectoryPoint cmd;
  if (active) {
    cmd = active->sample(t);
  } else {
    cmd.p_W = prev.p_W;
    cmd.yaw_rad = prev.yaw_rad;
  }
  planner::VehicleState next = prev;
  const double dt = dt_s_;
  if (sim_.tracking_lag_s > 0 && !first) {
    const double k = 1.0 - std::exp(-dt / sim_.tracking_lag_s);
    next.p_W += k * (cmd.p_W - prev.p_W);
    next.yaw_rad = wrapAngle(prev.yaw_rad + k * wrapAngle(cmd.yaw_rad - prev.yaw_rad));
    next.v_W = (next.p_W - prev.p_W) / dt;
    next.yaw_rate_radps = wrapAngle(next.yaw_rad - prev.yaw_rad) / dt;
  } else {
    next.p_W = cmd.p_W;
    next.v_W = cmd.v_W;
    next.a_W = cmd.a_W;
    next.yaw_rad = wrapAngle(cmd.yaw_rad);
    next.yaw_rate_radps = cmd.yaw_rate_radps;
  }
  next.t_s = t;
  return next;
}

planner::VehicleState SimulatedVehicle::predict(double t) const { return predict(std::vector<double>{t}).front(); }

std::vector<planner::VehicleState> SimulatedVehicle::predict(const std::vector<double>& times) const {
  std::vector<planner::VehicleState> out;
  planner::VehicleState state = state_;
  bool first = first_;
  const planner::Trajectory* active = current_.get();
  size_t next = 0;
  for (const double t : times) {
    for (; next < pending_.size() && stampReached(t, pending_[next].activation_s); ++next)
      active = pending_[next].trajectory.get();
    state = stateAt(state, first, t, active);
    first = false;
    out.push_back(state);
  }
  return out;
}

void SimulatedVehicle::advance(double t) {
  while (!pending_.empty() && stampReached(t, pending_.front().activation_s)) {
    // The hand-over, measured between the commands where the vehicle switches (hovering: the state).
    const Pending& next = pending_.front();
    planner::TrajectoryPoint old_cmd;
    if (current_) {
      old_cmd = current_->sample(next.switch_s);
    } else {
      old_cmd.p_W = state_.p_W;
      old_cmd.yaw_rad = state_.yaw_rad;
    }
    report_->handover_max.add(planner::handoverDelta(old_cmd, next.trajectory->sample(next.switch_s)));
    current_ = next.trajectory;
    pending_.pop_front();
  }
  const Vec3 prev_p = state_.p_W;
  const double dt = dt_s_;
  state_ = stateAt(state_, first_, t, current_.get());

  RunReport& r = *report_;
  if (!first_) {
    r.flight_distance_m += (state_.p_W - prev_p).norm();
    r.max_acc_mps2 = std::max(r.max_acc_mps2, (state_.v_W - prev_v_).norm() / dt);
  }
  first_ = false;
  prev_v_ = state_.v_W;
  const double speed = state_.v_W.norm();
  r.max_speed_mps = std::max(r.max_speed_mps, speed);
  r.max_yaw_rate_radps = std::max(r.max_yaw_rate_radps, std::fabs(state_.yaw_rate_radps));
  if (speed < 0.1) {
    if (slow_since_s_ < 0) slow_since_s_ = t;
  } else {
    if (slow_since_s_ >= 0 && t - slow_since_s_ > 0.5) ++r.stops;
    slow_since_s_ = -1.0;
  }
  const bool colliding = truth_.collides(state_.p_W, sim_.vehicle_radius_m);
  if (colliding && !in_collision_) ++r.collisions;
  in_collision_ = colliding;
  r.flown.push_back({t, state_.p_W, state_.v_W, state_.yaw_rad});
}

void SimulatedVehicle::finish(double t) {
  if (slow_since_s_ >= 0 && t - slow_since_s_ > 0.5 && report_->termination != "no_frontier") ++report_->stops;
}

}  // namespace faep::sim
