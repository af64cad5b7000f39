// FUEL / FAEP planners over the shared frontier, tour, motion and heading stages.
#include "faep/planner/tour_exploration_planner.h"

#include "faep/common/time_steps.h"

#include "faep/common/stamps.h"
#include "faep/tour/cost_terms.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

namespace faep::planner {

static PlannerConfig effectiveConfig(TourExplorationPlanner::Method method, PlannerConfig c) {
  const bool faep = method == TourExplorationPlanner::Method::kFaep;
  if (!faep) {
    c.tour.edge_priority = false;
    c.tour.small_area_priority = false;
    c.motion.guided_search = false;
    c.motion.far_goal_search = false;  // FUEL's planExploreMotion: a far goal's cut path goes to the optimiser
    // FUEL's ViewNode::computeCost: max(length / v_max + w_c c_c, yaw change / yaw rate), the form
    // the paper's FUEL runs used (its open-source code); FAEP keeps Eq. (2)'s t_lb + w_c c_c.
    c.tour.consistency_inside_max = true;
    c.heading_two_stage = false;
    c.replan.adaptive_start = false;
  } else {
    // FAEP's HeadingPlanning is Eq. (10) alone (smoothness, start, end, feasibility), in both its
    // stages and its single-stage fallback: no look-ahead waypoints.
    c.heading.look_ahead = false;
  }
  c.motion.kino.max_vel_mps = c.limits.max_vel_mps;
  c.motion.kino.max_acc_mps2 = c.limits.max_acc_mps2;
  c.motion.optimizer.max_vel_mps = c.limits.max_vel_mps;
  c.motion.optimizer.max_acc_mps2 = c.limits.max_acc_mps2;
  c.heading.yaw_rate_max_radps = c.limits.yaw_rate_max_radps;
  c.heading.yaw_acc_max_radps2 = c.limits.yaw_acc_max_radps2;
  return c;
}

TourExplorationPlanner::TourExplorationPlanner(Method method, const PlannerConfig& config,
                                               const sensing::FovModel& fov)
    : method_(method),
      config_(effectiveConfig(method, config)),
      adaptive_start_(config_.replan.adaptive_start),
      finder_(config_.frontier, fov),
      tour_(config_.tour, config_.limits.max_vel_mps, config_.limits.yaw_rate_max_radps, method == Method::kFaep) {}

StageTimes TourExplorationPlanner::onMapUpdate(const map::OccupancyMap& /*map*/, const Box3& updated_box_W) {
  pending_box_W_.expand(updated_box_W);
  return {};
}

void TourExplorationPlanner::refreshFrontiers(const map::OccupancyMap& map, StageTimes* stage_ms) {
  if (pending_box_W_.empty()) {
    (*stage_ms)["frontier"] = 0.0;
    (*stage_ms)["viewpoints"] = 0.0;
    return;
  }
  const frontier::FrontierUpdate u = finder_.update(map, pending_box_W_);
  pending_box_W_ = Box3::Empty();
  (*stage_ms)["frontier"] = u.detect_ms;
  (*stage_ms)["viewpoints"] = u.viewpoints_ms;
}

double TourExplorationPlanner::startOffsetS() const {
  if (adaptive_start_)
    return adaptiveStartOffset(last_planning_time_s_, config_.replan.rho, config_.replan.t_min_s);  // FAEP Eq. (15)
  // FUEL's fixed offset, grown (like Eq. (15)) when planning takes longer: a plan that is ready
  // after its start time cannot be flown without a jump (the policy drops it).
  return std::max(config_.replan.start_offset_s, config_.replan.rho * last_planning_time_s_);
}

bool TourExplorationPlanner::wantsReplan(const map::OccupancyMap& map, const VehicleState& state,
                                         const Trajectory* current) {
  if (current == nullptr) return true;
  const ReplanConfig& r = config_.replan;
  // Thresholds met within a stamp's rounding count as met (faep/common/stamps.h).
  const double flown = state.t_s - current->startTimeS() + kStampToleranceS;
  const double remaining = current->endTimeS() - state.t_s - kStampToleranceS;
  const double end_threshold = adaptive_start_ ? r.faep_end_threshold_s : r.end_threshold_s;
  if (remaining < end_threshold) return true;
  if (flown > r.covered_threshold_s &&
      (r.covered_any ? finder_.isAnyCovered(map, pending_box_W_) : finder_.isCovered(map, target_uid_)))
    return true;
  if (flown > r.periodic_s) return true;
  // Safety: the part about to be flown must stay clear of the (grown) map's inflated obstacles.
  const double horizon = std::min(current->endTimeS(), state.t_s + r.safety_horizon_s);
  return !forEachTime(state.t_s, horizon, 0.05,
                      [&](double t) { return motion::isTraversable(map, map.worldToIndex(current->sample(t).p_W)); });
}

std::vector<heading::Viewpoint> TourExplorationPlanner::headingViewpoints(const map::OccupancyMap& map,
                                                                         const tour::TourDecision& d,
                                                                         const Vec3& p0_W) const {
  std::vector<heading::Viewpoint> vps{{d.next.p_W, d.next.yaw_rad}};  // V_n counts (Algorithm 1)
  std::set<uint64_t> seen{d.target_uid};
  auto add = [&](const frontier::Frontier* f, const frontier::Viewpoint& vp) {
    if (f == nullptr || !seen.insert(f->uid).second) return;  // each cluster once
    if (config_.heading_small_area_only) {
      if ((vp.p_W - p0_W).norm() >= config_.heading.local_radius_m) return;  // not local anyway
      if (tour::bottomRayDepth(map, vp.p_W, f->mean_W, config_.tour.h_max_m, config_.tour.bottom_ray_pass_start_free) >=
          config_.tour.h_max_m)  // FAEP Eq. (2) h_k: not a small area
        return;
    }
    vps.push_back({vp.p_W, vp.yaw_rad});
  };
  // Refined viewpoints first (the local part of the tour), then each other cluster's best one.
  for (size_t i = 1; i < d.refined.size() && i < d.order.size(); ++i) add(finder_.find(d.order[i]), d.refined[i]);
  for (const auto& f : finder_.frontiers())
    if (!f.viewpoints.empty()) add(&f, f.viewpoints.front());
  return vps;
}

void TourExplorationPlanner::recordPlanView(const tour::TourDecision& d) {
  plan_view_.tour_W.clear();
  // By uid through one hash (finder_.find per uid made this quadratic in the cluster count).
  std::unordered_map<uint64_t, const frontier::Frontier*> by_uid;
  by_uid.reserve(finder_.frontiers().size() + finder_.dormant().size());
  for (const std::vector<frontier::Frontier>* list : {&finder_.frontiers(), &finder_.dormant()})
    for (const frontier::Frontier& f : *list) by_uid.emplace(f.uid, &f);
  for (const uint64_t uid : d.order)
    if (const auto it = by_uid.find(uid); it != by_uid.end() && !it->second->viewpoints.empty())
      plan_view_.tour_W.push_back(it->second->viewpoints.front().p_W);
  plan_view_.refined = d.refined;
  plan_view_.next = d.next;
  plan_view_.target_uid = d.target_uid;
  ++plan_view_.plan_id;
}

PlanResult TourExplorationPlanner::plan(const map::OccupancyMap& map, const VehicleState& state,
                                        const Trajectory* current) {
  PlanResult result;
  Stopwatch sw_total;
  refreshFrontiers(map, &result.stage_ms);
  finder_.deactivateReached(state.p_W, state.yaw_rad, config_.tour.min_candidate_dist_m, 20.0 * M_PI / 180.0);
  result.frontier_count = frontierCount();
  if (finder_.frontiers().empty()) {
    result.status = PlanStatus::kNoFrontier;
    result.message = "no frontier with a viewpoint left";
    return result;
  }
  // Start point: on the current trajectory, ahead by the start offset (FUEL: 0.2 s; FAEP: Eq. (15)).
  MotionRequest req = startRequest(state, current, startOffsetS());

  const tour::TourDecision d = tour_.plan(map, finder_, {req.p_W, req.v_W, req.yaw_rad});
  for (const auto& [k, v] : d.stage_ms) result.stage_ms[k] = v;
  // The global planning of this call: the five stages summed per call, so the report's
  // p95 of "global" is the p95 of the sum (a sum of per-stage p95s would overstate it).
  double global_ms = 0.0;
  for (const char* k : {"frontier", "viewpoints", "cost_matrix", "tour", "refine"}) {
    const auto it = result.stage_ms.find(k);
    if (it != result.stage_ms.end()) global_ms += it->second;
  }
  result.stage_ms["global"] = global_ms;
  if (!d.ok) {
    result.status = PlanStatus::kFailed;
    result.message = d.message;
    return result;
  }
  recordPlanView(d);
  req.goal_W = d.next.p_W;
  req.goal_yaw_rad = d.next.yaw_rad;
  req.two_stage_heading = config_.heading_two_stage;
  if (req.two_stage_heading) req.nearby_viewpoints = headingViewpoints(map, d, req.p_W);
  last_heading_viewpoints_ = req.nearby_viewpoints;
  const motion::MapEnv env(map);
  MotionOutcome m = planMotion(map, env, req, config_.motion, config_.astar, config_.heading);
  for (const auto& [k, v] : m.stage_ms) result.stage_ms[k] = v;
  result.stage_ms["total"] = sw_total.elapsedMs();
  if (m.status != MotionStatus::kOk) {
    result.status = m.status == MotionStatus::kNoGuidePath ? PlanStatus::kNoPath : PlanStatus::kFailed;
    result.message = m.message;
    // Any failed trajectory counts: a viewpoint whose every trajectory collides (a tight spot the
    // optimiser cannot keep clear) would otherwise be picked again until the run ends as stuck.
    if (finder_.noteUnreachable(d.target_uid, config_.unreachable_attempts))
      result.message += "; cluster set aside as unreachable";
    return result;
  }
  finder_.noteReachable(d.target_uid);
  target_uid_ = d.target_uid;
  result.trajectory = m.trajectory;
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace faep::planner
