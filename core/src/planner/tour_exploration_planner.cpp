// FUEL / FAEP planners over the shared frontier, tour and motion stages.
#include "faep/planner/tour_exploration_planner.h"

#include <cmath>

#include "faep/planner/classic_planner.h"

namespace faep::planner {

TourExplorationPlanner::TourExplorationPlanner(Method method, const PlannerConfig& config,
                                               const sensing::FovModel& fov)
    : method_(method),
      config_(config),
      finder_(config.frontier, fov),
      tour_(config.tour, config.limits.max_vel_mps, config.limits.yaw_rate_max_radps, method == Method::kFaep) {}

StageTimes TourExplorationPlanner::onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) {
  const frontier::FrontierUpdate u = finder_.update(map, updated_box_W);
  StageTimes t{{"frontier", u.detect_ms}, {"viewpoints", u.viewpoints_ms}};
  t["cost_matrix_update"] = tour_.updateCosts(map, finder_);
  return t;
}

static bool remainderSafe(const map::OccupancyMap& map, const Trajectory& traj, double t_s) {
  for (double t = t_s; t < traj.endTimeS(); t += 0.05)
    if (!motion::isTraversable(map, map.worldToIndex(traj.sample(t).p_W))) return false;
  return true;
}

bool TourExplorationPlanner::wantsReplan(const map::OccupancyMap& map, const VehicleState& state,
                                         const Trajectory* current) {
  if (current == nullptr || state.t_s >= current->endTimeS()) return true;
  if (!remainderSafe(map, *current, state.t_s)) return true;
  if (!finishing_segment_ && finder_.isCovered(map, target_uid_)) return true;
  return false;
}

PlanResult TourExplorationPlanner::plan(const map::OccupancyMap& map, const VehicleState& state,
                                        const Trajectory* current) {
  PlanResult result;
  Stopwatch sw_total;
  result.frontier_count = frontierCount();
  // Target covered mid-flight: finish the segment being flown (it ends at rest), then replan.
  const auto* piecewise = dynamic_cast<const PiecewiseTrajectory*>(current);
  if (piecewise != nullptr && state.t_s < current->endTimeS() && !finishing_segment_ &&
      remainderSafe(map, *current, state.t_s)) {
    auto cut = std::make_shared<PiecewiseTrajectory>(piecewise->startTimeS());
    double t = piecewise->startTimeS();
    for (const auto& seg : piecewise->segments()) {
      cut->addSegment(seg);
      t += seg.duration_s;
      if (t >= state.t_s) break;
    }
    finishing_segment_ = true;
    result.status = PlanStatus::kOk;
    result.trajectory = cut;
    return result;
  }
  finishing_segment_ = false;
  if (finder_.frontiers().empty()) {
    result.status = PlanStatus::kNoFrontier;
    result.message = "no frontier with a viewpoint left";
    return result;
  }
  const tour::TourDecision d = tour_.plan(map, finder_, {state.p_W, state.v_W, state.yaw_rad});
  for (const auto& [k, v] : d.stage_ms) result.stage_ms[k] = v;
  if (!d.ok) {
    result.status = PlanStatus::kFailed;
    result.message = d.message;
    return result;
  }
  Stopwatch sw;
  motion::PathResult path = motion::searchPath(map, state.p_W, d.next.p_W, config_.astar);
  if (path.status != motion::SearchStatus::kFound) {
    result.status = PlanStatus::kNoPath;
    result.message = std::string("no path to the next viewpoint: ") + motion::toString(path.status);
    result.stage_ms["trajectory"] = sw.elapsedMs();
    return result;
  }
  std::vector<Vec3> pruned = motion::prunePath(map, path.path_W);
  double final_yaw = d.next.yaw_rad;
  if (motion::pathLength(pruned) > config_.max_segment_length_m) {
    std::vector<Vec3> cut{pruned.front()};
    double left = config_.max_segment_length_m;
    for (size_t i = 1; i < pruned.size(); ++i) {
      const double len = (pruned[i] - pruned[i - 1]).norm();
      if (len >= left) {
        cut.push_back(pruned[i - 1] + (pruned[i] - pruned[i - 1]) * (left / len));
        const Vec3 dir = pruned[i] - pruned[i - 1];
        final_yaw = std::atan2(dir.y(), dir.x());
        break;
      }
      cut.push_back(pruned[i]);
      left -= len;
    }
    pruned.swap(cut);
  }
  result.trajectory = timeParametrisePolyline(pruned, state.yaw_rad, final_yaw, state.t_s, config_.limits);
  result.stage_ms["trajectory"] = sw.elapsedMs();
  result.stage_ms["total"] = sw_total.elapsedMs();
  target_uid_ = d.target_uid;
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace faep::planner
