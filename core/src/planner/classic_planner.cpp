// The classic nearest-frontier planner (the "Classic frontier" baseline of FUEL's benchmark).
#include "faep/planner/classic_planner.h"

#include "faep/common/stamps.h"
#include "faep/common/time_steps.h"
#include "faep/planner/braking.h"

#include <algorithm>
#include <cmath>

namespace faep::planner {

std::shared_ptr<PiecewiseTrajectory> timeParametrisePolyline(const std::vector<Vec3>& path_W, double start_yaw_rad,
                                                             double final_yaw_rad, double start_time_s,
                                                             const Limits& limits) {
  auto traj = std::make_shared<PiecewiseTrajectory>(start_time_s);
  double yaw = start_yaw_rad;
  // Rest-to-rest cubic: peak rate 1.5 d / T, peak acceleration 6 d / T^2 (turns). Straight
  // segments start and end with zero acceleration (addSmoothStraight): peak speed 2 d / T, peak
  // acceleration 8 d / T^2.
  auto cubicTime = [](double d, double vmax, double amax) { return std::max(1.5 * d / vmax, std::sqrt(6.0 * d / amax)); };
  auto smoothTime = [](double d, double vmax, double amax) { return std::max(2.0 * d / vmax, std::sqrt(8.0 * d / amax)); };
  auto turnTo = [&](const Vec3& p, double target_yaw) {
    const double delta = wrapAngle(target_yaw - yaw);
    if (std::fabs(delta) < 1e-3) return;
    traj->addTurn(p, yaw, yaw + delta, cubicTime(std::fabs(delta), limits.yaw_rate_max_radps, limits.yaw_acc_max_radps2));
    yaw += delta;
  };
  for (size_t i = 1; i < path_W.size(); ++i) {
    const Vec3 d = path_W[i] - path_W[i - 1];
    const double len = d.norm();
    if (len < 1e-6) continue;
    // Turn towards the travel direction while flying the segment: position and yaw both follow a
    // rest-to-rest cubic over the slower of the two durations. (Turning in place first would add
    // the turn time to every segment; the path lies in known free space either way.)
    double delta = 0.0;
    if (d.head<2>().norm() > 0.05) delta = wrapAngle(std::atan2(d.y(), d.x()) - yaw);
    if (std::fabs(delta) <= 1e-3) delta = 0.0;
    const double T = std::max(smoothTime(len, limits.max_vel_mps, limits.max_acc_mps2),
                              cubicTime(std::fabs(delta), limits.yaw_rate_max_radps, limits.yaw_acc_max_radps2));
    traj->addSmoothStraight(path_W[i - 1], path_W[i], yaw, delta, T);
    yaw += delta;
  }
  const Vec3 end = path_W.empty() ? Vec3::Zero() : path_W.back();
  turnTo(end, final_yaw_rad);
  if (traj->segments().empty()) traj->addTurn(end, yaw, yaw, 0.1);  // a short hold
  return traj;
}

ClassicPlanner::ClassicPlanner(const PlannerConfig& config, const sensing::FovModel& fov)
    : config_(config), finder_(config.frontier, fov) {}

StageTimes ClassicPlanner::onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) {
  Stopwatch sw;
  finder_.update(map, updated_box_W);
  return {{"frontier", sw.elapsedMs()}};
}

// Whether the rest of the trajectory (sampled every 0.05 s, and its end) stays in traversable
// space, after leaving the inflation outwards where it starts inside it (the A* start escape).
static bool remainderSafe(const map::OccupancyMap& map, const Trajectory& traj, double t_s, double escape_radius_m) {
  motion::EscapeCheck check(map, escape_radius_m);
  return forEachTime(t_s, traj.endTimeS(), 0.05, [&](double t) { return check.next(traj.sample(t).p_W); }) &&
         check.next(traj.sample(std::max(t_s, traj.endTimeS())).p_W);
}

// Commanded still: no speed, acceleration or yaw rate (1e-3).
static bool isAtRest(const TrajectoryPoint& x) {
  return x.v_W.norm() <= 1e-3 && x.a_W.norm() <= 1e-3 && std::fabs(x.yaw_rate_radps) <= 1e-3;
}

double ClassicPlanner::startOffsetS() const {
  return adaptiveStartOffset(last_planning_time_s_, config_.replan.rho, config_.replan.t_min_s);  // FAEP Eq. (15)
}

bool ClassicPlanner::wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) {
  if (current == nullptr || stampReached(state.t_s, current->endTimeS())) return true;
  if (!remainderSafe(map, *current, state.t_s, config_.astar.start_escape_radius_m)) return true;
  if (!target_reached_only_ && finder_.isCovered(map, target_uid_)) return true;
  return false;
}

PlanResult ClassicPlanner::plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) {
  PlanResult result;
  Stopwatch sw;
  result.frontier_count = frontierCount();

  // Mid-flight (target covered, or the rest of the path blocked): finish the segment being flown
  // (it ends at rest) when it is clear, then replan; when it is not, brake (an emergency stop
  // within the acceleration limit, from the state the vehicle will have when the stop starts).
  // Commanded at rest (e.g. holding after a stop) there is nothing to brake: a hold where the
  // path is blocked would repeat forever, so plan a new path from here instead.
  const auto* piecewise = dynamic_cast<const PiecewiseTrajectory*>(current);
  if (piecewise != nullptr && !stampReached(state.t_s, current->endTimeS()) &&
      !(isAtRest(current->sample(state.t_s)) && !remainderSafe(map, *current, state.t_s, config_.astar.start_escape_radius_m))) {
    auto cut = std::make_shared<PiecewiseTrajectory>(piecewise->startTimeS());
    double t = piecewise->startTimeS();
    for (const auto& seg : piecewise->segments()) {
      cut->addSegment(seg);
      t += seg.duration_s;
      // Cut where the vehicle is at rest: the end of a straight (its three pieces) or of a turn.
      const double T = seg.duration_s;
      const Eigen::Vector4d dtp(0, 1, 2 * T, 3 * T * T), ddtp(0, 0, 2, 6 * T);
      const bool at_rest = (seg.pos_coeffs * dtp).norm() < 1e-9 && (seg.pos_coeffs * ddtp).norm() < 1e-9;
      if (t >= state.t_s && at_rest) break;
    }
    target_reached_only_ = true;
    result.status = PlanStatus::kOk;
    if (remainderSafe(map, *cut, state.t_s, config_.astar.start_escape_radius_m)) {
      result.trajectory = cut;
    } else {
      const double t_start = std::min(state.t_s + startOffsetS(), current->endTimeS());
      result.trajectory = brakingTrajectory(current->sample(t_start), t_start, config_.limits);
    }
    result.stage_ms["total"] = sw.elapsedMs();
    return result;
  }
  // No trajectory known while the vehicle moves (a session restored mid-flight): stop it first,
  // from the measured state carried forward to the plan's start (new paths start at rest).
  if (current == nullptr && !isAtRest(extrapolateState(state, 0.0))) {
    const double offset = startOffsetS();
    result.status = PlanStatus::kOk;
    result.trajectory = brakingTrajectory(extrapolateState(state, offset), state.t_s + offset, config_.limits);
    result.stage_ms["total"] = sw.elapsedMs();
    return result;
  }
  target_reached_only_ = false;
  finder_.deactivateReached(state.p_W, state.yaw_rad, 0.75, 20.0 * M_PI / 180.0);

  if (finder_.frontiers().empty()) {
    result.status = PlanStatus::kNoFrontier;
    result.message = "no frontier with a viewpoint left";
    return result;
  }
  // Candidates: per cluster its best viewpoint farther than 0.75 m (else its best), nearest first.
  struct Candidate {
    double dist;
    const frontier::Frontier* f;
    const frontier::Viewpoint* vp;
  };
  std::vector<Candidate> candidates;
  for (const auto& f : finder_.frontiers()) {
    const frontier::Viewpoint* vp = &f.viewpoints.front();
    for (const auto& v : f.viewpoints) {
      if ((v.p_W - state.p_W).norm() > 0.75) {
        vp = &v;
        break;
      }
    }
    candidates.push_back({(vp->p_W - state.p_W).norm(), &f, vp});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.dist < b.dist || (a.dist == b.dist && a.f->uid < b.f->uid);
  });
  // A* to the nearest few (by straight-line distance); keep the shortest path. If none of them
  // can be reached, widen to the rest.
  constexpr size_t kBatch = 6;
  const Candidate* best = nullptr;
  motion::PathResult best_path;
  for (size_t start = 0; start < candidates.size() && best == nullptr; start += kBatch) {
    for (size_t i = start; i < std::min(candidates.size(), start + kBatch); ++i) {
      const Candidate& c = candidates[i];
      if (best != nullptr && c.dist >= best_path.length_m) continue;
      motion::PathResult path = motion::searchPath(map, state.p_W, c.vp->p_W, config_.astar);
      if (path.status != motion::SearchStatus::kFound) continue;
      if (best == nullptr || path.length_m < best_path.length_m) {
        best = &c;
        best_path = std::move(path);
      }
    }
  }
  result.stage_ms["tour"] = sw.elapsedMs();
  if (best == nullptr) {
    result.status = PlanStatus::kNoPath;
    result.message = "no path to any of " + std::to_string(candidates.size()) + " frontier viewpoints";
    std::vector<uint64_t> uids;  // copied first: setting a cluster aside moves it out of frontiers()
    for (const Candidate& c : candidates) uids.push_back(c.f->uid);
    int set_aside = 0;
    for (uint64_t uid : uids) set_aside += finder_.noteUnreachable(uid, config_.unreachable_attempts) ? 1 : 0;
    if (set_aside > 0) result.message += "; " + std::to_string(set_aside) + " set aside as unreachable";
    result.stage_ms["total"] = sw.elapsedMs();
    return result;
  }
  finder_.noteReachable(best->f->uid);
  Stopwatch sw_traj;
  std::vector<Vec3> pruned = motion::prunePath(map, best_path.path_W);
  double final_yaw = best->vp->yaw_rad;
  // Long paths are flown in pieces so that the plan follows the map as it grows.
  if (motion::pathLength(pruned) > config_.max_segment_length_m) {
    Vec3 d = Vec3::Zero();
    pruned = motion::truncatePath(pruned, config_.max_segment_length_m, &d);
    final_yaw = std::atan2(d.y(), d.x());
  }
  result.trajectory = timeParametrisePolyline(pruned, state.yaw_rad, final_yaw, state.t_s, config_.limits);
  target_uid_ = best->f->uid;
  result.stage_ms["trajectory"] = sw_traj.elapsedMs();
  result.stage_ms["total"] = sw.elapsedMs();
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace faep::planner
