// The configuration of a run, as `faep config --dump` prints it and session.create takes it: map,
// sensing, planner and the sim section, plus the run options (planner, seed, compute-time mode).
#pragma once

#include <cstdint>
#include <string>

#include "faep/map/occupancy_map.h"
#include "faep/planner/planner.h"
#include "faep/sensing/camera.h"

namespace faep::service {

// The "sim" section. A planning session uses its camera, stuck_timeout_s, retry_interval_s and
// live_delivery_s; the
// rest configures the simulator around it (faep explore, faep sim-vehicle).
struct SimConfig {
  // The simulated depth camera (defaults: 640 x 480, 80 x 60 deg) and its frame rate.
  sensing::PinholeCamera camera;
  double camera_rate_hz = 30.0;
  // Collisions: the vehicle centre closer than this to a ground-truth obstacle (m).
  double vehicle_radius_m = 0.15;
  // 0 = perfect tracking of the commanded trajectory; > 0 = first-order lag with this time
  // constant on position and yaw (s).
  double tracking_lag_s = 0.0;
  // Terminate as `stuck` when no plan succeeded for this long while frontiers remain (s).
  double stuck_timeout_s = 20.0;
  // After a failed plan, wait this long before asking again (s).
  double retry_interval_s = 0.5;
  // Live sessions: the time a trajectory is given to reach the vehicle once planned; charged on
  // top of the planning time, so activation_stamp is this much later than the plan is ready (s).
  double live_delivery_s = 0.1;
  // Progress samples (explored volume, coverage) every this many seconds of simulated time.
  double progress_interval_s = 1.0;
  // Render the next frame on a second thread while the current one is integrated and the policy
  // runs (from the pose the vehicle will have if no new trajectory starts first; a frame depends
  // only on its pose, so the run is the same either way, only faster).
  bool render_ahead = true;

  bool IsValid(std::string* why) const;
};

// The whole configuration of a run, as `faep config --dump` prints it.
struct RunConfig {
  map::MapConfig map;
  map::IntegrationConfig sensing;
  planner::PlannerConfig planner;
  SimConfig sim;

  bool IsValid(std::string* why) const;
};

enum class ComputeTimeMode { kMeasured, kZero, kFixed };

struct RunOptions {
  std::string planner = "classic";
  uint64_t seed = 1;
  double time_limit_s = 600.0;
  ComputeTimeMode compute_time = ComputeTimeMode::kMeasured;
  double compute_time_fixed_s = 0.0;
};

const char* toString(ComputeTimeMode m);

}  // namespace faep::service
