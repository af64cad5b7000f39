// Planner configuration checks and the planner factory.
#include "faep/planner/planner.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <sstream>

#include "faep/planner/classic_planner.h"
#include "faep/planner/nbvp_planner.h"
#include "faep/planner/tour_exploration_planner.h"

namespace faep::planner {

bool Limits::IsValid(std::string* why) const {
  std::ostringstream os;
  // Lower bounds of 0.01: below, flights take so long that trajectories lose any meaning.
  if (!(max_vel_mps >= 0.01 && max_vel_mps <= 20)) os << "limits.max_vel_mps = " << max_vel_mps << " must be in [0.01, 20]";
  else if (!(max_acc_mps2 >= 0.01 && max_acc_mps2 <= 50))
    os << "limits.max_acc_mps2 = " << max_acc_mps2 << " must be in [0.01, 50]";
  else if (!(yaw_rate_max_radps >= 0.01 && yaw_rate_max_radps <= 10))
    os << "limits.yaw_rate_max_radps = " << yaw_rate_max_radps << " must be in [0.01, 10]";
  else if (!(yaw_acc_max_radps2 >= 0.01 && yaw_acc_max_radps2 <= 50))
    os << "limits.yaw_acc_max_radps2 = " << yaw_acc_max_radps2 << " must be in [0.01, 50]";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool PlannerConfig::IsValid(std::string* why) const {
  if (!limits.IsValid(why) || !frontier.IsValid(why) || !astar.IsValid(why) || !tour.IsValid(why) ||
      !motion.IsValid(why) || !replan.IsValid(why) || !nbvp.IsValid(why)) return false;
  std::string sub;
  if (!heading.IsValid(&sub)) {
    if (why) *why = "heading: " + sub;
    return false;
  }
  if (!(max_segment_length_m >= 1.0)) {
    if (why) {
      std::ostringstream os;
      os << "planner.max_segment_length_m = " << max_segment_length_m << " must be >= 1";
      *why = os.str();
    }
    return false;
  }
  if (unreachable_attempts < 1) {
    if (why) *why = "planner.unreachable_attempts = " + std::to_string(unreachable_attempts) + " must be >= 1";
    return false;
  }
  return true;
}

bool NbvpConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(initial_nodes >= 2 && cutoff_nodes >= initial_nodes && cutoff_nodes <= 100000))
    os << "nbvp.initial_nodes = " << initial_nodes << " / nbvp.cutoff_nodes = " << cutoff_nodes
       << " must satisfy 2 <= initial_nodes <= cutoff_nodes <= 100000";
  else if (!(extension_range_m > 0.1 && extension_range_m <= 10)) os << "nbvp.extension_range_m = " << extension_range_m << " must be in (0.1, 10]";
  else if (!(degressive_coeff >= 0 && degressive_coeff <= 10)) os << "nbvp.degressive_coeff = " << degressive_coeff << " must be in [0, 10]";
  else if (!(min_gain_m3 >= 0)) os << "nbvp.min_gain_m3 = " << min_gain_m3 << " must be >= 0";
  else if (!(exhausted_iterations >= 1 && exhausted_iterations <= 1000))
    os << "nbvp.exhausted_iterations = " << exhausted_iterations << " must be in [1, 1000]";
  else if (!(gain_unknown_depth_m > 0 && gain_unknown_depth_m <= 100))
    os << "nbvp.gain_unknown_depth_m = " << gain_unknown_depth_m << " must be in (0, 100]";
  else if (!(yaw_samples >= 1 && yaw_samples <= 360)) os << "nbvp.yaw_samples = " << yaw_samples << " must be in [1, 360]";
  else if (!(exact_recount_factor >= 1 && exact_recount_factor <= 100))
    os << "nbvp.exact_recount_factor = " << exact_recount_factor << " must be in [1, 100]";
  else if (!(gain_step_voxels >= 1 && gain_step_voxels <= 10)) os << "nbvp.gain_step_voxels = " << gain_step_voxels << " must be in [1, 10]";
  else if (!(sample_margin_m >= 0)) os << "nbvp.sample_margin_m = " << sample_margin_m << " must be >= 0";
  else if (!(cache_resolution_m > 0)) os << "nbvp.cache_resolution_m = " << cache_resolution_m << " must be > 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool ReplanConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(end_threshold_s >= 0 && covered_threshold_s >= 0 && periodic_s > 0 && start_offset_s >= 0))
    os << "replan.end_threshold_s/covered_threshold_s/start_offset_s must be >= 0 and replan.periodic_s > 0";
  else if (!(rho >= 1.0 && rho <= 5.0)) os << "replan.rho = " << rho << " must be in [1, 5]";
  else if (!(t_min_s > 0 && t_min_s <= 2.0)) os << "replan.t_min_s = " << t_min_s << " must be in (0, 2]";
  else if (!(faep_end_threshold_s >= 0)) os << "replan.faep_end_threshold_s = " << faep_end_threshold_s << " must be >= 0";
  else if (!(safety_horizon_s > 0)) os << "replan.safety_horizon_s = " << safety_horizon_s << " must be > 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

// FAEP Eq. (15)
double adaptiveStartOffset(double previous_planning_time_s, double rho, double t_min_s) {
  return std::max(rho * previous_planning_time_s, t_min_s);
}

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kNoFrontier: return "no_frontier";
    case PlanStatus::kNoPath: return "no_path";
    case PlanStatus::kFailed: return "failed";
    case PlanStatus::kLate: return "late";
  }
  return "unknown";
}

std::vector<std::string> plannerNames() { return {"classic", "fuel", "faep", "nbvp", "aeplanner"}; }

namespace {
std::mutex& factoryMutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, PlannerFactory>& factories() {
  static std::map<std::string, PlannerFactory> f;
  return f;
}
}  // namespace

void registerPlannerFactory(const std::string& name, PlannerFactory factory) {
  std::lock_guard<std::mutex> lock(factoryMutex());
  factories()[name] = std::move(factory);
}

void unregisterPlannerFactory(const std::string& name) {
  std::lock_guard<std::mutex> lock(factoryMutex());
  factories().erase(name);
}

TrajectoryPoint extrapolateState(const VehicleState& state, double dt_s) {
  TrajectoryPoint x;
  x.p_W = state.p_W + state.v_W * dt_s + 0.5 * state.a_W * dt_s * dt_s;
  x.v_W = state.v_W + state.a_W * dt_s;
  x.a_W = state.a_W;
  x.yaw_rad = state.yaw_rad + state.yaw_rate_radps * dt_s;
  x.yaw_rate_radps = state.yaw_rate_radps;
  return x;
}

MotionRequest startRequest(const VehicleState& state, const Trajectory* current, double offset_s) {
  MotionRequest req;
  req.start_time_s = state.t_s + offset_s;
  const TrajectoryPoint x = extrapolateState(state, offset_s);
  req.p_W = x.p_W;
  req.v_W = x.v_W;
  req.a_W = x.a_W;
  req.yaw_rad = x.yaw_rad;
  req.yaw_rate_radps = x.yaw_rate_radps;
  if (current == nullptr) return req;
  const double t_start = state.t_s + offset_s;
  if (t_start < current->endTimeS()) {
    const TrajectoryPoint s = current->sample(t_start);
    req.start_time_s = t_start;
    req.p_W = s.p_W;
    req.v_W = s.v_W;
    req.a_W = s.a_W;
    req.yaw_rad = s.yaw_rad;
    req.yaw_rate_radps = s.yaw_rate_radps;
  } else {
    const TrajectoryPoint s = current->sample(current->endTimeS());
    req.start_time_s = std::max(t_start, current->endTimeS());
    req.p_W = s.p_W;
    req.v_W = Vec3::Zero();
    req.a_W = Vec3::Zero();
    req.yaw_rad = s.yaw_rad;
    req.yaw_rate_radps = 0.0;
  }
  return req;
}

std::unique_ptr<ExplorationPlanner> makePlanner(const std::string& name, const PlannerConfig& config,
                                                const sensing::FovModel& fov, std::string* why) {
  if (!config.IsValid(why)) return nullptr;
  {
    std::lock_guard<std::mutex> lock(factoryMutex());
    const auto it = factories().find(name);
    if (it != factories().end()) return it->second(config, fov);
  }
  if (name == "classic") return std::make_unique<ClassicPlanner>(config, fov);
  if (name == "fuel") return std::make_unique<TourExplorationPlanner>(TourExplorationPlanner::Method::kFuel, config, fov);
  if (name == "faep") return std::make_unique<TourExplorationPlanner>(TourExplorationPlanner::Method::kFaep, config, fov);
  if (name == "nbvp") return std::make_unique<NbvPlanner>(NbvPlanner::Method::kNbvp, config, fov);
  if (name == "aeplanner") return std::make_unique<NbvPlanner>(NbvPlanner::Method::kAeplanner, config, fov);
  if (why) {
    std::string names;
    for (const auto& n : plannerNames()) names += (names.empty() ? "" : ", ") + n;
    *why = "unknown planner '" + name + "'; known planners: " + names;
  }
  return nullptr;
}

}  // namespace faep::planner
