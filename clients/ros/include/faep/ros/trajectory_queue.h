// The bridge's trajectories in flight: sampling a `trajectory` notification at a time, the queue of
// trajectories waiting for their `activation_stamp` (live servers send the next one before the
// current one is due) and the hand-over jumps measured where the setpoint stream switches.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <nlohmann/json.hpp>

namespace faep::rosbridge {

using json = nlohmann::json;

// The trajectory's state at t (linear between samples; clamped to the ends, and past the end the
// hold of PROTOCOL.md: the last position and yaw at rest).
struct Setpoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  double yaw = 0.0, yaw_rate = 0.0;
};
Setpoint sampleTrajectory(const json& traj, double t);

// |old - next| per quantity (yaw: the wrapped angle between the two headings), as #20's bounds
// name them; and the running maxima with their count.
struct HandoverJump {
  double dp_m = 0.0, dv_mps = 0.0, da_mps2 = 0.0, dyaw_rad = 0.0, dyaw_rate_radps = 0.0;
};
HandoverJump handoverJump(const Setpoint& old_sp, const Setpoint& next_sp);
// Both trajectories sampled at t (the incoming one's activation stamp).
HandoverJump handoverJump(const json& old_traj, const json& next_traj, double t);
struct HandoverStats {
  HandoverJump max;
  int count = 0;       // switches from one trajectory to the next (the first trajectory is none)
  int late = 0;        // arrived after their activation stamp: switched on arrival instead
  int superseded = 0;  // waiting ones dropped because a newer one activates no later
  void add(const HandoverJump& j);
};

// Trajectories in activation order; advance(t) switches to each one whose activation_stamp t
// has reached (within faep's stamp tolerance), measuring each hand-over, as the simulated vehicle
// (sim/src/vehicle.cpp) does.
class TrajectoryQueue {
 public:
  // A `trajectory` notification's params arriving at time now. A waiting trajectory that would
  // activate no earlier than this one is superseded (dropped); one that arrives after its
  // activation (while another is flown) counts as late and takes over at now.
  void push(json traj, double now);
  // Moves to time t: takes over every waiting trajectory due by t, in order; returns the one to
  // fly at t (nullptr before the first activation).
  const json* advance(double t);
  const json* current() const { return current_.is_null() ? nullptr : &current_; }
  // The newest trajectory: the last waiting one, else the current one (nullptr: none yet).
  const json* newest() const;
  size_t waiting() const { return pending_.size(); }
  const HandoverStats& stats() const { return stats_; }

 private:
  struct Pending {
    double activation_s;  // the notification's activation_stamp (start_stamp when absent)
    double switch_s;      // where the stream leaves the old one: activation_s, or the arrival when late
    json traj;
  };
  std::deque<Pending> pending_;
  json current_ = nullptr;
  HandoverStats stats_;
};

}  // namespace faep::rosbridge
