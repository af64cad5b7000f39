// Emergency stops a vehicle can fly: from any state (position, velocity, acceleration, yaw, yaw
// rate) to rest within the acceleration and yaw-acceleration limits, continuous at the start.
#pragma once

#include <memory>

#include "faep/planner/planner.h"
#include "faep/planner/trajectory.h"

namespace faep::planner {

// A braking trajectory from `start` at start_time_s, in three cubic pieces:
//  1. the acceleration ramps linearly (jerk = 10 a_max per second) from start.a_W to the braking
//     acceleration a_b = -a_max v1 / |v1|, v1 the velocity at the end of the ramp;
//  2. the deceleration fades linearly from a_b to 0 while the velocity reaches 0: duration
//     T2 = 2 |v1| / a_max, distance 2 |v1|^2 / (3 a_max) beyond the ramp;
//  3. yaw: the rate fades quadratically, yaw(t) = yaw0 + r0 (t - t^2 / Ty + t^3 / (3 Ty^2)) with
//     Ty = 2 |r0| / yaw_acc_max (yaw acceleration -2 r0 / Ty at the start).
// Position, velocity, acceleration, yaw and yaw rate equal `start` at start_time_s; it ends at
// rest (v = a = 0, yaw rate 0). A start already at rest gives a 0.1 s hold.
std::shared_ptr<PiecewiseTrajectory> brakingTrajectory(const TrajectoryPoint& start, double start_time_s,
                                                       const Limits& limits);

}  // namespace faep::planner
