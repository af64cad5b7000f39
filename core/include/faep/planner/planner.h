// The exploration planner interface that every method (classic, FUEL, FAEP, baselines) implements,
// and the configuration shared by them.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/common/types.h"
#include "faep/frontier/frontier_finder.h"
#include "faep/map/occupancy_map.h"
#include "faep/motion/astar.h"
#include "faep/planner/trajectory.h"
#include "faep/heading/yaw_planner.h"
#include "faep/planner/motion_pipeline.h"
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

// When to replan and from which start point (FUEL's FSM thresholds; FAEP's adaptive start).
struct ReplanConfig {
  // FUEL: replan when less than end_threshold_s of the trajectory remains, when the target cluster
  // got covered after covered_threshold_s of flight, and every periodic_s; the new trajectory
  // starts at traj(t + start_offset_s).
  double end_threshold_s = 0.5;
  double covered_threshold_s = 0.5;
  double periodic_s = 1.5;
  double start_offset_s = 0.2;
  // The "covered" trigger: the target cluster has lost min_view_finish_fraction of its cells
  // (false, as the issue specifies FUEL's policy), or any cluster the map updates since the plan
  // touched, active or dormant, has (true: FUEL's isFrontierCovered, also in the public FAEP code).
  bool covered_any = false;
  // FAEP Eq. (15): start at traj(t + t_i), t_i = max(rho t_{i-1}, t_min) with t_{i-1} the previous
  // planning time; a plan that took longer than t_i is dropped and planning starts again; replan
  // when less than faep_end_threshold_s remains.
  bool adaptive_start = true;
  double rho = 1.3;
  double t_min_s = 0.1;
  double faep_end_threshold_s = 1.0;
  // Replan when the remaining trajectory (at most this far ahead) enters the inflated obstacles.
  double safety_horizon_s = 3.0;

  bool IsValid(std::string* why) const;
};

// FAEP Eq. (15): the start-time offset of the i-th plan from the previous planning time.
double adaptiveStartOffset(double previous_planning_time_s, double rho, double t_min_s);

// The next-best-view baselines (NBVP, AEPlanner; core/planner/nbvp_planner.h). Each field names
// its source: "NBVP code" = the defaults of Bircher et al.'s published implementation, "paper" =
// the papers' text, "ours" = our choice for this re-implementation.
struct NbvpConfig {
  // The tree has at least initial_nodes nodes and grows up to cutoff_nodes while the best gain
  // stays below min_gain_m3 (NBVP code: initial_iterations 15, cutoff_iterations 200).
  int initial_nodes = 15;
  int cutoff_nodes = 200;
  // RRT extension range (NBVP code: 1 m) (m).
  double extension_range_m = 1.0;
  // Degressive coefficient lambda of gain exp(-lambda cost) (NBVP paper Eq. 1; code: 0.5) (1/m).
  double degressive_coeff = 0.5;
  // A tree (or, for AEPlanner, a global step) is exhausted when its best gain is below this
  // (NBVP code: the "zero gain" threshold below which it stops; the value is ours: 0.5 m^3 =
  // 500 voxels of 0.1 m, about a 1.6 m x 1.6 m x 0.2 m unknown layer in view; the office,
  // outdoor, complex_office and pillar runs end with coverage >= 0.997 and a last best gain of
  // 0.13 .. 0.49 m^3, while replaying an office run's gains, 0.75 would have ended NBVP in a
  // local dip at coverage 0.84) (m^3).
  double min_gain_m3 = 0.5;
  // Exploration is complete after this many consecutive exhausted planning iterations, each with
  // a new random tree (ours; NBVP's code stops at the first).
  int exhausted_iterations = 3;
  // Gain rays count at most this depth of unknown voxels (the target included) and stop at
  // occupied ones: the camera sees the first surface in unknown space (ours) (m).
  double gain_unknown_depth_m = 1.0;
  // Headings tried per node; the node's yaw is the best of them (ours; NBVP samples the yaw at
  // random with the position, AEPlanner picks the best yaw of its gain).
  int yaw_samples = 12;
  // Gain lattice step in voxels (1 = every voxel, as NBVP code; 3 = one sample per 0.3 m cube
  // at 0.1 m: ours, for runtime).
  int gain_step_voxels = 3;
  // A lattice gain within this factor of min_gain_m3 (in [min / f, min x f)) is recounted on
  // every voxel, so that lattice noise neither keeps an exhausted exploration alive (the best of
  // many noisy estimates is biased high) nor ends one early (ours; 1 = never recount).
  double exact_recount_factor = 2.0;
  // Nodes are sampled this far inside the exploration box (ours) (m).
  double sample_margin_m = 0.3;
  // AEPlanner: gains cached per cell of this size; an entry is dropped when the map changes
  // within sensor range of it (paper: cached gains, re-evaluated when stale; the size is ours) (m).
  double cache_resolution_m = 0.5;
  // Random seed of the tree sampling (faep explore and faep bench set it to the run's seed).
  int seed = 1;

  bool IsValid(std::string* why) const;
};

// Everything a planner needs to know (map config aside).
struct PlannerConfig {
  Limits limits;
  frontier::FrontierConfig frontier;
  motion::AstarConfig astar;
  tour::TourConfig tour;
  MotionConfig motion;
  heading::HeadingConfig heading;
  // FAEP's two-stage heading (Algorithm 1); off = FUEL's single stage.
  bool heading_two_stage = true;
  // ViewpointsInLocal counts only viewpoints of "small area" clusters: those whose bottom ray
  // (FAEP Eq. (2)'s h_k) ends before tour.h_max_m, i.e. pockets a glance can clear. The paper
  // counts every nearby viewpoint; the public FAEP code keeps the small-area ones. Counting all of
  // them made the two-stage turn (and its T_min, which slows the flight) fire on almost every plan.
  bool heading_small_area_only = true;
  ReplanConfig replan;
  NbvpConfig nbvp;
  // A target whose path is longer than this is approached in pieces: the trajectory ends
  // after this distance and the planner replans from there (m).
  double max_segment_length_m = 8.0;
  // A cluster that no path (FUEL, FAEP: no feasible trajectory) reaches in this many plans in a
  // row is set aside (dormant) until its cells change (classic, FUEL, FAEP); otherwise one
  // walled-off frontier ends a run as "stuck".
  int unreachable_attempts = 3;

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

// kLate: the plan succeeded but was ready after its start time while the vehicle moved; the
// replanning policy dropped it (sim::PlanningSession::step), it is never flown or sent.
enum class PlanStatus { kOk, kNoFrontier, kNoPath, kFailed, kLate };
const char* toString(PlanStatus s);

// What the last successful tour plan decided, for viewers: the global tour (the best viewpoint of
// each cluster in visiting order), the refined local viewpoints and the chosen next viewpoint.
struct PlanView {
  uint64_t plan_id = 0;  // counts the plans that filled this view
  std::vector<Vec3> tour_W;
  std::vector<frontier::Viewpoint> refined;
  frontier::Viewpoint next;
  uint64_t target_uid = 0;
};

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

  // Whether the planner queries the ESDF (then the caller brings it up to date before plan()).
  virtual bool needsEsdf() const { return false; }
  // The caller reports the planning time charged for the last plan() call (measured, zero or
  // fixed as the run decides): FAEP's adaptive start (Eq. (15)) uses it, and every planner starts
  // its next plan at least rho times that far ahead, so that a late plan is not late again.
  virtual void setLastPlanningTime(double seconds) {}
  virtual int frontierCount() const = 0;
  virtual const frontier::FrontierFinder& frontiers() const = 0;
  // The last tour decision (planners without a tour: null).
  virtual const PlanView* lastPlanView() const { return nullptr; }
};

// Planner names known to makePlanner().
std::vector<std::string> plannerNames();
// A planner made by a factory registered under a name, which makePlanner() then knows (the
// oracle registers its precomputed tour so the simulator flies it like any planner). Thread-safe;
// registering a name again replaces its factory.
using PlannerFactory = std::function<std::unique_ptr<ExplorationPlanner>(const PlannerConfig&, const sensing::FovModel&)>;
void registerPlannerFactory(const std::string& name, PlannerFactory factory);
void unregisterPlannerFactory(const std::string& name);
// The start of a plan: ahead of the vehicle by offset_s on the trajectory being flown, or, from
// rest or past its end, the held state, delayed by the same offset (planning time then delays
// the start instead of making the plan late). With no trajectory known while the vehicle moves
// (a session restored mid-flight, a vehicle handed over in flight) the measured state is carried
// forward by offset_s (extrapolateState). Fills start_time_s, p, v, a, yaw and yaw rate.
MotionRequest startRequest(const VehicleState& state, const Trajectory* current, double offset_s);
// The state dt_s after `state` at constant acceleration and yaw rate (position, velocity, yaw).
TrajectoryPoint extrapolateState(const VehicleState& state, double dt_s);
// Creates a planner by name; null with a message listing the names when unknown.
std::unique_ptr<ExplorationPlanner> makePlanner(const std::string& name, const PlannerConfig& config,
                                                const sensing::FovModel& fov, std::string* why);

}  // namespace faep::planner
