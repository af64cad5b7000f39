// The simulated vehicle that `faep explore` (in process) and `faep sim-vehicle` (through the
// server) both fly: it switches to a pending trajectory once that is active, tracks the command
// (perfectly, or with a first-order lag) and measures the flight into a RunReport.
#pragma once

#include <deque>
#include <memory>
#include <vector>

#include "faep/planner/planner.h"
#include "faep/planner/trajectory.h"
#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::sim {

class SimulatedVehicle {
 public:
  // Starts at rest at p_W, yaw_rad; steps of dt_s; measures go to *report (which must outlive it).
  SimulatedVehicle(const GroundTruth& truth, const SimConfig& sim, const Vec3& p_W, double yaw_rad, double dt_s,
                   RunReport* report);

  // The trajectory to fly from activation_s on. Trajectories wait in activation order (live
  // servers may send the next one before this one is active); one activating no later than a
  // waiting one supersedes it. One that arrives after its activation (the vehicle already flew
  // past it) counts in report.late_arrivals and takes over at the next advance.
  void setPending(std::shared_ptr<const planner::Trajectory> trajectory, double activation_s);
  // Moves to time t: activates the pending trajectory when due (measuring the hand-over into
  // report.handover_max where the vehicle leaves the old one), tracks the command and records
  // distance, peak speed / acceleration (finite differences of velocity, so a jump between
  // trajectories shows) / yaw rate, stops (speed < 0.1 m/s for > 0.5 s), collisions, the path.
  void advance(double t);
  // At the end of the run: a stop still under way counts unless the run ended with no_frontier.
  void finish(double t);

  const planner::VehicleState& state() const { return state_; }
  // The state advance(t) would give if no trajectory were set before it (nothing recorded): the
  // simulator renders the next frame from it ahead of time.
  planner::VehicleState predict(double t) const;
  // The states of advance(t_1), advance(t_2), ... called in turn with no trajectory set between
  // them (nothing recorded).
  std::vector<planner::VehicleState> predict(const std::vector<double>& times) const;

 private:
  // The state one step after `prev` at time t, tracking `active` (nullptr: hold); `first`: prev is
  // the start state (no lag yet).
  planner::VehicleState stateAt(const planner::VehicleState& prev, bool first, double t,
                                const planner::Trajectory* active) const;

  const GroundTruth& truth_;
  SimConfig sim_;
  double dt_s_;
  RunReport* report_;
  planner::VehicleState state_;
  std::shared_ptr<const planner::Trajectory> current_;
  struct Pending {
    double activation_s;  // as the server set it
    double switch_s;      // where the vehicle leaves the old one: activation_s, or later when it came late
    std::shared_ptr<const planner::Trajectory> trajectory;
  };
  std::deque<Pending> pending_;
  bool first_ = true;
  bool in_collision_ = false;
  double slow_since_s_ = -1.0;
  Vec3 prev_v_ = Vec3::Zero();
};

}  // namespace faep::sim
