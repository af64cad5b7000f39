// One vehicle's planning side: its occupancy map, its planner and the replanning policy, driven by
// depth frames / point clouds and odometry with stamps. The server wraps one per session; the
// simulated vehicle (`faep sim-vehicle`) and `faep explore` drive it with the same call order:
//   setState(state at t) -> integrateDepth(frame at t) -> step(t)
// which is the order of Explorer::run (sim/src/explorer.cpp), so both produce the same plans.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/planner/handover.h"
#include "faep/planner/planner.h"
#include "faep/sensing/camera.h"
#include "faep/service/run_config.h"

namespace faep::service {

struct PlanningSessionConfig {
  map::MapConfig map;
  map::IntegrationConfig sensing;
  planner::PlannerConfig planner;
  // Planner name (planner::plannerNames()).
  std::string planner_name = "classic";
  Box3 exploration_box;
  // Intrinsics of the depth frames this session receives.
  sensing::PinholeCamera camera;
  // Camera in the body frame (used by the FOV model's conventions; frames arrive as T_W_C).
  Pose T_B_C = sensing::defaultBodyToCamera();
  // After a failed plan, wait this long before asking again (s).
  double retry_interval_s = 0.5;
  // Terminate as `stuck` when no plan succeeded for this long while frontiers remain (s).
  double stuck_timeout_s = 20.0;
  // Planning latency charged before a new trajectory may start (lockstep); see ComputeTimeMode.
  ComputeTimeMode compute_time = ComputeTimeMode::kZero;
  double compute_time_fixed_s = 0.0;
  // Live: the time a trajectory needs to reach the vehicle, charged after the planning time
  // (activation >= ready + delivery_s; the planners' start offsets grow with it). Lockstep: 0.
  double delivery_s = 0.0;

  bool IsValid(std::string* why) const;
  // From a run configuration (map, sensing, planner, sim.camera/retry/stuck) and run options.
  static PlanningSessionConfig FromRun(const RunConfig& run, const RunOptions& options, const Box3& box);
};

// What integrating one frame did.
struct FrameUpdate {
  bool ok = true;
  std::string message;  // why the frame was rejected when !ok
  StageTimes stage_ms;  // integrate and the frontier stages (the ESDF is updated before planning)
  // After the update (before any planning): the measures a progress sample needs.
  double explored_volume_m3 = 0.0;
  int frontier_count = 0;
  int rays_cast = 0;
};

// What one policy step did.
struct StepResult {
  bool planned = false;      // plan() was called
  planner::PlanResult plan;  // valid when planned
  // When the trajectory may start flying (>= its start time; later when compute time is charged).
  double activation_s = 0.0;
  double plan_wall_ms = 0.0;
  // The plan succeeded but was ready after its start while the vehicle moved: dropped, never to
  // be sent (plan.status is then kLate, plan.trajectory null).
  bool dropped_late = false;
  // Set when the session ended: "no_frontier" or "stuck" (then termination_detail says why).
  std::string termination;
  std::string termination_detail;
};

// What a snapshot keeps of the replanning policy besides the map (crash-safe server sessions).
// Trajectories are not kept: after a restore the planner has no current trajectory and plans anew
// from the vehicle state (planner::startRequest carries a moving state forward to the start).
struct PolicySnapshot {
  planner::VehicleState state;
  double last_success_s = 0.0, next_retry_s = 0.0;
  std::string termination;
  int replans = 0, plan_failures = 0, frames = 0, late_plans = 0;
};

class PlanningSession {
 public:
  explicit PlanningSession(const PlanningSessionConfig& config);
  // False with a message when the configuration or planner name is invalid.
  bool init(std::string* why);

  // Odometry: the vehicle state at state.t_s.
  void setState(const planner::VehicleState& state) { state_ = state; }
  const planner::VehicleState& state() const { return state_; }

  // Fuses a depth frame taken from T_W_C, then updates the frontiers.
  FrameUpdate integrateDepth(const sensing::DepthImage& depth, const Pose& T_W_C);
  // integrateDepth in two halves (map::PreparedDepth): prepareDepth reads only this session's
  // configuration and map geometry, so another thread may call it while this one integrates; it
  // prepares the first row_limit rows of sampled pixels (all when negative). integratePrepared
  // prepares the rest of `depth` (the same image), then fuses the frame.
  void prepareDepth(const sensing::DepthImage& depth, const Pose& T_W_C, map::PreparedDepth* out,
                    int row_limit = -1) const;
  FrameUpdate integratePrepared(const sensing::DepthImage& depth, map::PreparedDepth* frame);
  // Fuses a point cloud measured from origin_W, then the same updates.
  FrameUpdate integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W);

  // Live server sessions (live_ingest.h) fuse frames into a map of their own and hand them over
  // in batches. copyMapRegion makes this session's map equal to `source` (same configuration)
  // inside box_W; call it while nothing writes source. absorbMapUpdate then does for that box what
  // integrate* does after a frame (frontier update, ESDF dirty box, explored volume), counting
  // `frames` frames; its stage_ms has the copy time as "map_sync" instead of "integrate".
  size_t copyMapRegion(const map::OccupancyMap& source, const Box3& box_W);
  FrameUpdate absorbMapUpdate(const Box3& box_W, int frames, double copy_ms);

  // The replanning policy at time t_s: activates a pending trajectory whose time has come, then
  // plans when nothing is pending, the retry delay has passed and the planner wants to. A plan
  // ready after its start time (compute time charged) is shifted when the vehicle hovers where it
  // starts, and dropped otherwise (planner::classifyLatePlan); activation >= max(ready, start, t_s).
  StepResult step(double t_s);
  // Live: the trajectory step() just made pending will not reach the vehicle before its
  // activation (the live clock has come too near it): forget it as a late plan, never sent, so the
  // policy plans again. False when nothing is pending.
  bool withdrawPending();
  // Live: the delivery time charged from the next plan on (service::DeliveryEstimator); a finite
  // value >= 0, else unchanged (returns false).
  bool setDeliveryS(double delivery_s);

  // Snapshot and restore: the policy's timers and counters, and the map (map_snapshot.h). restore()
  // needs a freshly init()ed session of the same configuration; it loads the map, then rebuilds
  // the planner's frontier structure with a full-map update and marks the whole ESDF dirty.
  PolicySnapshot policySnapshot() const;
  bool restore(const PolicySnapshot& policy, const std::string& map_blob, std::string* why);

  bool terminated() const { return !termination_.empty(); }
  const std::string& termination() const { return termination_; }
  const map::OccupancyMap& map() const { return *map_; }
  // map::OccupancyMap::setCountedVoxels on the session's map (the simulator's coverage count).
  void setCountedVoxels(std::vector<uint64_t> bits) { map_->setCountedVoxels(std::move(bits)); }
  const planner::ExplorationPlanner& planner() const { return *planner_; }
  const PlanningSessionConfig& config() const { return config_; }
  const StageTimingLog& timings() const { return timings_; }
  // The trajectory about to be flown (pending) or being flown; null when none.
  const planner::Trajectory* trajectory() const { return pending_ ? pending_.get() : current_.get(); }
  int replans() const { return replans_; }
  int planFailures() const { return plan_failures_; }
  int latePlans() const { return late_plans_; }
  int framesIntegrated() const { return frames_; }
  // The hand-overs so far: the trajectory taking over against the one it replaced (or the hold
  // state), at its activation time.
  const planner::HandoverMax& handoverMax() const { return handover_max_; }

 private:
  FrameUpdate finishUpdate(const map::IntegrationResult& integ, double integrate_ms);
  // What the vehicle is commanded at t: the current trajectory, or the hold at the odometry.
  planner::TrajectoryPoint commandAt(double t) const;

  PlanningSessionConfig config_;
  std::unique_ptr<map::OccupancyMap> map_;
  std::unique_ptr<planner::ExplorationPlanner> planner_;
  planner::VehicleState state_;
  std::shared_ptr<const planner::Trajectory> current_, pending_;
  double pending_activation_s_ = 0.0;
  double last_success_s_ = 0.0, next_retry_s_ = 0.0;
  std::string termination_;
  StageTimingLog timings_;
  int replans_ = 0, plan_failures_ = 0, frames_ = 0, late_plans_ = 0;
  planner::HandoverMax handover_max_;
  Box3 esdf_dirty_ = Box3::Empty();  // map changes the ESDF has not seen yet
};

}  // namespace faep::service
