// Hand-overs between trajectories: how far the new trajectory is from the old one at the instant
// the vehicle switches (activation), and the running maxima a report carries (`handover_max`).
#pragma once

#include "faep/planner/trajectory.h"

namespace faep::planner {

// The bounds a flyable hand-over stays within (issue #20): position, velocity, acceleration,
// yaw (wrapped difference) and yaw rate.
struct HandoverBounds {
  double dp_m = 0.01;
  double dv_mps = 0.05;
  double da_mps2 = 0.5;
  double dyaw_rad = 0.02;
  double dyaw_rate_radps = 0.05;
};

// |old - next| per quantity at one instant; yaw as the wrapped angle between the two headings.
struct HandoverDelta {
  double dp_m = 0.0;
  double dv_mps = 0.0;
  double da_mps2 = 0.0;
  double dyaw_rad = 0.0;
  double dyaw_rate_radps = 0.0;
  bool within(const HandoverBounds& b) const;
};
HandoverDelta handoverDelta(const TrajectoryPoint& old_point, const TrajectoryPoint& next_point);
// Both trajectories sampled at t_s (the activation stamp).
HandoverDelta handoverDelta(const Trajectory& old_traj, const Trajectory& next_traj, double t_s);

// The largest delta per quantity over a run's hand-overs, and how many there were.
struct HandoverMax {
  HandoverDelta max;
  int count = 0;
  void add(const HandoverDelta& d);
  void merge(const HandoverMax& other);  // maxima of both, counts summed
  bool within(const HandoverBounds& b) const { return max.within(b); }
};

// What the replanning policy does with a plan that is ready at ready_s (its planning time charged).
enum class LatePlan {
  kOnTime,  // ready by its start time (or it continues the flown command exactly at ready_s)
  kShift,   // late, but it starts at rest where the vehicle holds still: it starts at ready_s instead
  kDrop,    // late while the vehicle moves: flying it from ready_s would jump; plan again
};
const char* toString(LatePlan p);
// flown_at_start / flown_at_ready: what the vehicle is commanded at the plan's start time and at
// ready_s (the trajectory being flown, or its hold state); a shift needs both at rest (v, a, yaw
// rate within 1e-3), in the same place and heading (1e-3 m / rad), equal to the plan's start.
LatePlan classifyLatePlan(const TrajectoryPoint& flown_at_start, const TrajectoryPoint& flown_at_ready,
                          const Trajectory& plan, double ready_s);

}  // namespace faep::planner
