// The exploration planner interface that every method (classic, FUEL, FAEP, baselines) implements,
// and the configuration shared by them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/common/types.h"
#include "faep/frontier/frontier_finder.h"
#include "faep/map/occupancy_map.h"
#include "faep/motion/astar.h"
#include "faep/planner/trajectory.h"
#include "faep/tour/tour_planner.h"

namespace faep::planner {

// Kinematic limits shared by all planners (the paper's benchmark values).
struct Limits {
  double max_vel_mps = 2.0;
  double max_acc_mps2 = 2.0;
  double yaw_rate_max_radps = 1.0;
  double yaw_acc_max_radps2 = 1.57;

  bool IsValid(std::string* why) const;
};

// Everything a planner needs to know (map config aside).
struct PlannerConfig {
  Limits limits;
  frontier::FrontierConfig frontier;
  motion::AstarConfig astar;
  tour::TourConfig tour;
  // A target whose path is longer than this is approached in pieces: the trajectory ends
  // after this distance and the planner replans from there (m).
  double max_segment_length_m = 8.0;

  bool IsValid(std::string* why) const;
};

struct VehicleState {
  double t_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

enum class PlanStatus { kOk, kNoFrontier, kNoPath, kFailed };
const char* toString(PlanStatus s);

struct PlanResult {
  PlanStatus status = PlanStatus::kFailed;
  std::string message;
  std::shared_ptr<const Trajectory> trajectory;  // set when status == kOk
  StageTimes stage_ms;                            // stage name -> ms of this call
  int frontier_count = 0;
};

class ExplorationPlanner {
 public:
  virtual ~ExplorationPlanner() = default;
  virtual std::string name() const = 0;

  // Consumes a map update (the frontier stage). Returns its stage timings.
  virtual StageTimes onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) = 0;
  // The replanning policy: whether to plan now, given the state, time and the trajectory being
  // flown (null when none).
  virtual bool wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) = 0;
  // Plans a new trajectory from the state. The trajectory's start time may lie ahead of state.t_s
  // (a dynamic start point); the caller keeps flying `current` until then.
  virtual PlanResult plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) = 0;

  // Whether the planner queries the ESDF (then the caller keeps it updated after each frame).
  virtual bool needsEsdf() const { return false; }
  virtual int frontierCount() const = 0;
  virtual const frontier::FrontierFinder& frontiers() const = 0;
};

// Planner names known to makePlanner().
std::vector<std::string> plannerNames();
// Creates a planner by name; null with a message listing the names when unknown.
std::unique_ptr<ExplorationPlanner> makePlanner(const std::string& name, const PlannerConfig& config,
                                                const sensing::FovModel& fov, std::string* why);

}  // namespace faep::planner
