// The classic nearest-frontier baseline: fly to the frontier cluster whose best viewpoint has the
// shortest A* path, along the pruned path, stopping at corners and turning towards the travel
// direction on each segment; at the end turn to the viewpoint's yaw. Mid-flight it finishes the
// segment being flown, or brakes when that segment is blocked.
#pragma once

#include "faep/planner/planner.h"

namespace faep::planner {

class ClassicPlanner final : public ExplorationPlanner {
 public:
  ClassicPlanner(const PlannerConfig& config, const sensing::FovModel& fov);
  std::string name() const override { return "classic"; }
  StageTimes onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) override;
  bool wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  PlanResult plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  void setLastPlanningTime(double seconds) override { last_planning_time_s_ = seconds; }
  int frontierCount() const override { return static_cast<int>(finder_.frontiers().size()); }
  const frontier::FrontierFinder& frontiers() const override { return finder_; }

 private:
  // An emergency stop starts this far ahead on the trajectory being flown, so that it is ready
  // before it starts: FAEP Eq. (15) on the last planning time (t_min_s at compute time zero).
  double startOffsetS() const;

  PlannerConfig config_;
  double last_planning_time_s_ = 0.0;
  frontier::FrontierFinder finder_;
  uint64_t target_uid_ = 0;
  bool target_reached_only_ = false;  // the current trajectory was cut short: replan at its end
};

// Time-parametrises a polyline: each segment rest-to-rest, turning towards its heading on the way
// (position and yaw over the slower of the two cubic durations); finally turn to final_yaw.
// Respects the velocity, acceleration and yaw-rate limits.
std::shared_ptr<PiecewiseTrajectory> timeParametrisePolyline(const std::vector<Vec3>& path_W, double start_yaw_rad,
                                                             double final_yaw_rad, double start_time_s,
                                                             const Limits& limits);

}  // namespace faep::planner
