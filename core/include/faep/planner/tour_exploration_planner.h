// FUEL and FAEP exploration planners: the frontier information structure, the global ATSP tour
// (FAEP adds its frontier-level terms) with local refinement, motion to the next viewpoint
// (kinodynamic search or FAEP's guided search, B-spline optimisation, heading) and the replanning
// policy (FUEL's thresholds or FAEP's adaptive dynamic start).
#pragma once

#include "faep/heading/yaw_planner.h"
#include "faep/planner/planner.h"
#include "faep/tour/tour_planner.h"

namespace faep::planner {

class TourExplorationPlanner final : public ExplorationPlanner {
 public:
  enum class Method { kFuel, kFaep };
  // The FAEP features follow config (tour.edge_priority, tour.small_area_priority,
  // motion.guided_search, heading_two_stage, replan.adaptive_start) for kFaep and are all off for
  // kFuel, which also gets FUEL's code where it departs from the papers (motion.far_goal_search
  // off, tour.consistency_inside_max on); kFaep never uses heading.look_ahead. limits.* override
  // the limits inside the motion and heading configs.
  TourExplorationPlanner(Method method, const PlannerConfig& config, const sensing::FovModel& fov);

  std::string name() const override { return method_ == Method::kFaep ? "faep" : "fuel"; }
  // Only records the changed box: the frontier structure is updated over the union of the boxes
  // when the planner plans (FUEL too searches frontiers when it plans), which costs one update
  // per plan instead of one per frame.
  StageTimes onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) override;
  bool wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  PlanResult plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  bool needsEsdf() const override { return true; }
  void setLastPlanningTime(double seconds) override { last_planning_time_s_ = seconds; }
  int frontierCount() const override { return static_cast<int>(finder_.frontiers().size()); }
  const frontier::FrontierFinder& frontiers() const override { return finder_; }
  const PlanView* lastPlanView() const override { return plan_view_.plan_id > 0 ? &plan_view_ : nullptr; }
  const tour::TourPlanner& tour() const { return tour_; }
  const PlannerConfig& config() const { return config_; }
  // Algorithm 1's VPs, the list ViewpointsInLocal counts in: V_n (d.next) first, then one
  // viewpoint per other cluster, each cluster once (its refined viewpoint when the local
  // refinement placed one, else its best); with heading_small_area_only, only clusters within
  // heading.local_radius_m of p0 whose bottom ray is shorter than tour.h_max_m. plan() passes
  // this list to the motion stage.
  std::vector<heading::Viewpoint> headingViewpoints(const map::OccupancyMap& map, const tour::TourDecision& d,
                                                    const Vec3& p0_W) const;
  // The list the last plan() passed to ViewpointsInLocal (empty without the two-stage heading).
  const std::vector<heading::Viewpoint>& lastHeadingViewpoints() const { return last_heading_viewpoints_; }

 private:
  double startOffsetS() const;
  void recordPlanView(const tour::TourDecision& d);
  // Brings the frontier structure up to date with the map changes since the last plan.
  void refreshFrontiers(const map::OccupancyMap& map, StageTimes* stage_ms);

  Method method_;
  PlannerConfig config_;
  bool adaptive_start_ = false;
  frontier::FrontierFinder finder_;
  tour::TourPlanner tour_;
  Box3 pending_box_W_ = Box3::Empty();  // map changes not yet seen by the frontier structure
  uint64_t target_uid_ = 0;
  double last_planning_time_s_ = 0.0;
  std::vector<heading::Viewpoint> last_heading_viewpoints_;
  PlanView plan_view_;
};

}  // namespace faep::planner
