// Hand-over deltas between trajectories; see handover.h.
#include "faep/planner/handover.h"

#include <algorithm>
#include <cmath>

namespace faep::planner {

bool HandoverDelta::within(const HandoverBounds& b) const {
  return dp_m <= b.dp_m && dv_mps <= b.dv_mps && da_mps2 <= b.da_mps2 && dyaw_rad <= b.dyaw_rad &&
         dyaw_rate_radps <= b.dyaw_rate_radps;
}

HandoverDelta handoverDelta(const TrajectoryPoint& a, const TrajectoryPoint& b) {
  HandoverDelta d;
  d.dp_m = (a.p_W - b.p_W).norm();
  d.dv_mps = (a.v_W - b.v_W).norm();
  d.da_mps2 = (a.a_W - b.a_W).norm();
  d.dyaw_rad = angleDistance(a.yaw_rad, b.yaw_rad);
  d.dyaw_rate_radps = std::fabs(a.yaw_rate_radps - b.yaw_rate_radps);
  return d;
}

HandoverDelta handoverDelta(const Trajectory& old_traj, const Trajectory& next_traj, double t_s) {
  return handoverDelta(old_traj.sample(t_s), next_traj.sample(t_s));
}

void HandoverMax::add(const HandoverDelta& d) {
  max.dp_m = std::max(max.dp_m, d.dp_m);
  max.dv_mps = std::max(max.dv_mps, d.dv_mps);
  max.da_mps2 = std::max(max.da_mps2, d.da_mps2);
  max.dyaw_rad = std::max(max.dyaw_rad, d.dyaw_rad);
  max.dyaw_rate_radps = std::max(max.dyaw_rate_radps, d.dyaw_rate_radps);
  ++count;
}

void HandoverMax::merge(const HandoverMax& other) {
  add(other.max);
  count += other.count - 1;
}

const char* toString(LatePlan p) {
  switch (p) {
    case LatePlan::kOnTime: return "on_time";
    case LatePlan::kShift: return "shift";
    case LatePlan::kDrop: return "drop";
  }
  return "unknown";
}

LatePlan classifyLatePlan(const TrajectoryPoint& at_start, const TrajectoryPoint& at_ready, const Trajectory& plan,
                          double ready_s) {
  if (ready_s <= plan.startTimeS() + 1e-9) return LatePlan::kOnTime;
  // A plan that continues the trajectory being flown (e.g. the same one cut short) may take over
  // whenever it is ready.
  const HandoverDelta d = handoverDelta(at_ready, plan.sample(ready_s));
  if (d.dp_m < 1e-6 && d.dv_mps < 1e-6 && d.da_mps2 < 1e-6 && d.dyaw_rad < 1e-6 && d.dyaw_rate_radps < 1e-6)
    return LatePlan::kOnTime;
  constexpr double kTol = 1e-3;
  const TrajectoryPoint first = plan.sample(plan.startTimeS());
  auto atRest = [&](const TrajectoryPoint& x) {
    return x.v_W.norm() <= kTol && x.a_W.norm() <= kTol && std::fabs(x.yaw_rate_radps) <= kTol;
  };
  auto samePlace = [&](const TrajectoryPoint& a, const TrajectoryPoint& b) {
    return (a.p_W - b.p_W).norm() <= kTol && angleDistance(a.yaw_rad, b.yaw_rad) <= kTol;
  };
  if (atRest(at_start) && atRest(at_ready) && atRest(first) && samePlace(at_start, at_ready) && samePlace(at_ready, first))
    return LatePlan::kShift;
  return LatePlan::kDrop;
}

}  // namespace faep::planner
