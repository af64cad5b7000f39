// FUEL and FAEP exploration planners: the frontier information structure, the global ATSP tour
// (FAEP adds its frontier-level terms) with local refinement, and motion to the next viewpoint.
#pragma once

#include "faep/planner/planner.h"
#include "faep/tour/tour_planner.h"

namespace faep::planner {

class TourExplorationPlanner final : public ExplorationPlanner {
 public:
  enum class Method { kFuel, kFaep };
  TourExplorationPlanner(Method method, const PlannerConfig& config, const sensing::FovModel& fov);

  std::string name() const override { return method_ == Method::kFaep ? "faep" : "fuel"; }
  StageTimes onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) override;
  bool wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  PlanResult plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) override;
  int frontierCount() const override { return static_cast<int>(finder_.frontiers().size()); }
  const frontier::FrontierFinder& frontiers() const override { return finder_; }
  const tour::TourPlanner& tour() const { return tour_; }

 private:
  Method method_;
  PlannerConfig config_;
  frontier::FrontierFinder finder_;
  tour::TourPlanner tour_;
  uint64_t target_uid_ = 0;
  bool finishing_segment_ = false;
};

}  // namespace faep::planner
