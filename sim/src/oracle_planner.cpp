// The oracle's tour as a planner the simulator flies: FAEP's motion pipeline on the
// full-knowledge map, one viewpoint after the other.
#include <atomic>
#include <cmath>

#include "faep/motion/environment.h"
#include "faep/planner/motion_pipeline.h"
#include "faep/planner/tour_exploration_planner.h"
#include "faep/sim/oracle.h"

namespace faep::sim {
namespace {

class OraclePlanner final : public planner::ExplorationPlanner {
 public:
  OraclePlanner(std::shared_ptr<const OracleTour> tour, const OracleConfig& oracle, const planner::PlannerConfig& config,
                const sensing::FovModel& fov)
      : tour_(std::move(tour)),
        oracle_(oracle),
        // FAEP's effective motion, heading and replanning settings (limits applied, Eq. (10) yaw).
        config_(planner::TourExplorationPlanner(planner::TourExplorationPlanner::Method::kFaep, config, fov).config()),
        finder_(config.frontier, fov),
        env_(*tour_->truth_map),
        attempts_(tour_->viewpoints.size(), 0) {}

  std::string name() const override { return "oracle"; }
  StageTimes onMapUpdate(const map::OccupancyMap&, const Box3&) override { return {}; }

  bool wantsReplan(const map::OccupancyMap&, const planner::VehicleState& state,
                   const planner::Trajectory* current) override {
    const double remaining = current ? current->endTimeS() - state.t_s : 0.0;
    if (current == nullptr || advance(state, remaining)) return true;
    // A goal cut short of the viewpoint (motion.max_goal_distance_m): go on before the end. A
    // trajectory that ended without reaching its viewpoint: plan again.
    if (!ends_at_viewpoint_ && remaining < config_.replan.faep_end_threshold_s) return true;
    return remaining < -0.5;
  }

  planner::PlanResult plan(const map::OccupancyMap&, const planner::VehicleState& state,
                           const planner::Trajectory* current) override {
    planner::PlanResult result;
    Stopwatch sw;
    if (current != nullptr) advance(state, current->endTimeS() - state.t_s);
    result.frontier_count = frontierCount();
    if (next_ >= tour_->viewpoints.size()) {
      result.status = planner::PlanStatus::kNoFrontier;
      result.message = "oracle tour flown";
      return result;
    }
    const OracleViewpoint& vp = tour_->viewpoints[next_];
    planner::MotionRequest req = planner::startRequest(
        state, current, planner::adaptiveStartOffset(last_planning_time_s_, config_.replan.rho, config_.replan.t_min_s));
    req.goal_W = vp.p_W;
    req.goal_yaw_rad = vp.yaw_rad;
    const planner::MotionOutcome m =
        planner::planMotion(*tour_->truth_map, env_, req, config_.motion, config_.astar, config_.heading);
    for (const auto& [k, v] : m.stage_ms) result.stage_ms[k] = v;
    result.stage_ms["total"] = sw.elapsedMs();
    if (m.status != planner::MotionStatus::kOk) {
      result.status = planner::PlanStatus::kFailed;
      result.message = m.message;
      if (++attempts_[next_] >= oracle_.unreachable_attempts) ++next_;  // skip an unreachable viewpoint
      return result;
    }
    attempts_[next_] = 0;
    planned_for_ = next_;
    ends_at_viewpoint_ = (m.trajectory->sample(m.trajectory->endTimeS()).p_W - vp.p_W).norm() < oracle_.end_reach_m;
    result.trajectory = m.trajectory;
    result.status = planner::PlanStatus::kOk;
    return result;
  }

  void setLastPlanningTime(double seconds) override { last_planning_time_s_ = seconds; }
  int frontierCount() const override { return static_cast<int>(tour_->viewpoints.size() - next_); }
  const frontier::FrontierFinder& frontiers() const override { return finder_; }

 private:
  // Marks the next viewpoint visited when the trajectory being flown goes to it, less than the
  // end threshold (1 s) of it remains and the vehicle is within reach_m and reach_yaw_rad (within
  // end_reach_m once it has ended); true when that happened.
  bool advance(const planner::VehicleState& state, double remaining_s) {
    if (planned_for_ != next_ || remaining_s >= config_.replan.faep_end_threshold_s) return false;
    if (next_ >= tour_->viewpoints.size()) return false;
    const double reach = remaining_s < 0 && ends_at_viewpoint_ ? oracle_.end_reach_m : oracle_.reach_m;
    const OracleViewpoint& vp = tour_->viewpoints[next_];
    if ((state.p_W - vp.p_W).norm() >= reach || angleDistance(state.yaw_rad, vp.yaw_rad) >= oracle_.reach_yaw_rad)
      return false;
    ++next_;  // the one after needs a trajectory of its own
    return true;
  }

  std::shared_ptr<const OracleTour> tour_;
  OracleConfig oracle_;
  planner::PlannerConfig config_;
  frontier::FrontierFinder finder_;  // empty: the oracle has no frontiers
  motion::MapEnv env_;
  std::vector<int> attempts_;
  size_t next_ = 0;
  size_t planned_for_ = static_cast<size_t>(-1);  // the viewpoint the last trajectory goes to
  bool ends_at_viewpoint_ = false;
  double last_planning_time_s_ = 0.0;
};

std::atomic<int> g_oracle_counter{0};

}  // namespace

ScopedOraclePlanner::ScopedOraclePlanner(std::shared_ptr<const OracleTour> tour, const OracleConfig& oracle)
    : name_("oracle#" + std::to_string(++g_oracle_counter)) {
  planner::registerPlannerFactory(
      name_, [tour, oracle](const planner::PlannerConfig& config, const sensing::FovModel& fov) {
        return std::unique_ptr<planner::ExplorationPlanner>(new OraclePlanner(tour, oracle, config, fov));
      });
}

ScopedOraclePlanner::~ScopedOraclePlanner() { planner::unregisterPlannerFactory(name_); }

}  // namespace faep::sim
