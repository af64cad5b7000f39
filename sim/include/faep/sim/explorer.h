// The in-process exploration run: scene -> simulated depth camera -> occupancy map -> planner ->
// simulated vehicle, in simulated time, with the measures every report carries.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/map/occupancy_map.h"
#include "faep/planner/handover.h"
#include "faep/planner/planner.h"
#include "faep/sensing/camera.h"
#include "faep/service/run_config.h"
#include "faep/sim/scene.h"

namespace faep::service {
class PlanningSession;
struct StepResult;
}  // namespace faep::service

namespace faep::sim {

// The run's configuration is the planning service's (faep/service/run_config.h); the simulator
// reads it under these names as before.
using service::ComputeTimeMode;
using service::RunConfig;
using service::RunOptions;
using service::SimConfig;
using service::toString;

struct ProgressSample {
  double t_s = 0.0;
  double explored_volume_m3 = 0.0;
  double coverage_ratio = 0.0;
  int frontiers = 0;
};

struct FlownSample {
  double t_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  double yaw_rad = 0.0;
};

struct RunReport {
  std::string scene;
  std::string planner;
  uint64_t seed = 0;
  double exploration_time_s = 0.0;
  double flight_distance_m = 0.0;
  double explored_volume_m3 = 0.0;
  double coverage_ratio = 0.0;
  std::string termination;  // no_frontier, time_limit, stuck, collision
  std::string termination_detail;
  int collisions = 0;
  int replans = 0;
  int plan_failures = 0;
  // Plans whose planning outlasted their start offset while the vehicle moved: dropped and
  // replanned (every planner; the next start offset covers the planning time). Plans from hover
  // are shifted to when they are ready instead and do not count.
  int late_plans = 0;
  // Trajectories that reached the vehicle after their activation_stamp (live: delivery too slow);
  // each took over from where the vehicle was, which handover_max then shows.
  int late_arrivals = 0;
  int stops = 0;
  std::map<std::string, StageStats> stage_ms;
  double max_speed_mps = 0.0;
  double max_acc_mps2 = 0.0;
  double max_yaw_rate_radps = 0.0;
  // The largest jumps between the trajectory flown and the one taking over, at its activation.
  planner::HandoverMax handover_max;
  double wall_time_s = 0.0;
  double realtime_factor = 0.0;
  int frames_integrated = 0;
  // Frames the simulator rendered ahead on its worker and used (sim.render_ahead).
  int frames_rendered_ahead = 0;
  size_t observable_voxels = 0;
  // Free volume inside the box the vehicle cannot reach (observableSet with clearance
  // sim.vehicle_radius_m + map.inflation_m): not counted by coverage_ratio.
  double unreachable_volume_m3 = 0.0;
  double box_volume_m3 = 0.0;
  std::vector<ProgressSample> progress;
  std::vector<FlownSample> flown;
};

// Called with each progress sample while the run goes (for a live progress line).
using ProgressCallback = std::function<void(const ProgressSample&)>;

// What a step observer sees after each simulated frame (for live viewers): the session after the
// frame and policy step, the camera pose of the frame and the last progress sample.
struct StepView {
  double t_s = 0.0;
  const service::PlanningSession& session;
  const service::StepResult& step;
  const Pose& T_W_C;
  const ProgressSample& progress;
};
using StepCallback = std::function<void(const StepView&)>;

class Explorer {
 public:
  Explorer(const Scene& scene, const RunConfig& config, const RunOptions& options);
  ~Explorer();
  // False with a message when the configuration or planner name is invalid.
  bool init(std::string* why);
  RunReport run(const ProgressCallback& on_progress = nullptr);
  // Called after every frame of run() (default: none).
  void setStepCallback(StepCallback on_step) { on_step_ = std::move(on_step); }
  const map::OccupancyMap& map() const;
  // The planning side after init() (its planner and trajectory, for the report's final view).
  const service::PlanningSession& session() const { return *session_; }

 private:
  double coverageRatio() const;

  const Scene& scene_;
  RunConfig config_;
  RunOptions options_;
  std::unique_ptr<service::PlanningSession> session_;
  StepCallback on_step_;
  // Observable voxels: how many (the map counts the known ones inside it, setCountedVoxels; a
  // voxel outside the map is never known).
  size_t observable_count_ = 0;
  double unreachable_volume_m3_ = 0.0;
};


}  // namespace faep::sim
