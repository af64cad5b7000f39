// The oracle's tour as a planner the simulator flies: FAEP's motion pipeline on the
// full-knowledge map, one viewpoint after the other.
#include <atomic>
#include <cmath>
#include <limits>

#include "faep/motion/astar.h"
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
    if (current == nullptr && !motion::isTraversable(*tour_->truth_map, tour_->truth_map->worldToIndex(state.p_W))) {
      // The start lies within the inflation of an obstacle the planners' sensed map has not seen
      // yet, so every trajectory from it "collides": fly straight out first (the planners' A*
      // escapes the same way).
      if (auto escape = escapeTrajectory(state)) {
        result.trajectory = escape;
        result.status = planner::PlanStatus::kOk;
        ends_at_viewpoint_ = false;
        return result;
      }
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
  // A rest-to-rest straight from the state to the nearest traversable voxel within 1 m, holding
  // yaw, within the acceleration limit; null when there is none.
  std::shared_ptr<planner::PiecewiseTrajectory> escapeTrajectory(const planner::VehicleState& state) const {
    const map::OccupancyMap& truth = *tour_->truth_map;
    const int r = static_cast<int>(std::ceil(1.0 / truth.resolution()));
    const Vec3i c = truth.worldToIndex(state.p_W);
    double best = std::numeric_limits<double>::infinity();
    Vec3 exit = state.p_W;
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy)
        for (int dz = -r; dz <= r; ++dz) {
          const Vec3i idx = c + Vec3i(dx, dy, dz);
          const Vec3 p = truth.indexToWorld(idx);
          const double d = (p - state.p_W).norm();
          if (d < best && motion::isTraversable(truth, idx)) {
            best = d;
            exit = p;
          }
        }
    if (!std::isfinite(best)) return nullptr;
    // addSmoothStraight's peak acceleration is 8 d / T^2: at most half the limit.
    const double duration = std::max(1.0, std::sqrt(16.0 * best / config_.limits.max_acc_mps2));
    auto t = std::make_shared<planner::PiecewiseTrajectory>(state.t_s);
    t->addSmoothStraight(state.p_W, exit, state.yaw_rad, 0.0, duration);
    return t;
  }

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
