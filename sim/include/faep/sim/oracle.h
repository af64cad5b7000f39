// The full-knowledge oracle: with the ground truth known in advance, a coverage tour for the same
// vehicle, camera and limits (candidate viewpoints, greedy set cover of the observable voxels,
// ATSP over the chosen ones), flown in the simulator through the FAEP motion pipeline.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "faep/map/occupancy_map.h"
#include "faep/sim/explorer.h"
#include "faep/sim/scene.h"

namespace faep::sim {

struct OracleConfig {
  // Candidate positions: a horizontal grid with this spacing over the reachable free space, at
  // heights first_z_m, first_z_m + z_step_m, ... above the box floor up to top_clearance_m below
  // its top; yaw_count yaws each, evenly spaced (m, rad).
  double position_step_m = 1.0;
  double first_z_m = 0.5;
  double z_step_m = 0.5;
  double top_clearance_m = 0.4;
  int yaw_count = 8;
  // What a viewpoint covers: the camera's rays on a rays_x x rays_y pixel grid, up to the sensing
  // range, stopping at the first ground-truth obstacle; the observable voxels are counted in cubic
  // cells of cell_m, a cell being covered when a ray passes through it.
  int rays_x = 32;
  int rays_y = 24;
  double cell_m = 0.3;
  // The set cover stops once this share of the observable voxels is covered (the planners' median
  // final coverage ratio on the scene).
  double target_coverage = 0.99;
  // Path lengths between viewpoints: straight when in sight on the full-knowledge map, otherwise
  // shortest paths over a 26-connected lattice of traversable voxels this far apart (m).
  double graph_step_m = 0.2;
  // Flying: a viewpoint is visited once the vehicle is within reach_m and reach_yaw_rad of it
  // (the next trajectory then starts from the moving vehicle: rest-to-rest legs of ~3 m took 1.7x
  // the tour's lower bound on the office with reach_m = 0.5), or within end_reach_m when the
  // trajectory to it has ended (the optimiser's soft end may stop short of its goal); one that no
  // trajectory reaches in unreachable_attempts plans in a row is skipped.
  double reach_m = 1.0;
  double end_reach_m = 1.0;
  double reach_yaw_rad = 0.5;
  int unreachable_attempts = 3;

  bool IsValid(std::string* why) const;
};

struct OracleViewpoint {
  Vec3 p_W = Vec3::Zero();
  double yaw_rad = 0.0;
};

struct OracleTour {
  std::vector<OracleViewpoint> viewpoints;  // in flying order
  int candidate_count = 0;
  double target_coverage = 0.0;
  // Share of the observable voxels (by cell) the chosen viewpoints cover, per the set cover.
  double cover_estimate = 0.0;
  // The ATSP cost of the tour: sum over its legs of max(path / v_max, yaw change / yaw rate) (s).
  double lower_bound_s = 0.0;
  double plan_wall_s = 0.0;
  // The full-knowledge map (every voxel known, ESDF up to date) the tour is flown on.
  std::shared_ptr<const map::OccupancyMap> truth_map;
};

// Plans the tour; false with a message when the configuration is invalid or no candidate exists.
bool planOracleTour(const Scene& scene, const RunConfig& config, const OracleConfig& oracle, OracleTour* tour,
                    std::string* why);

// Makes the tour a planner the simulator can fly (makePlanner knows it by name() while this
// object lives): FAEP's motion pipeline (guided search, B-spline optimisation, Eq. (10) heading,
// Eq. (15) start) on the full-knowledge map, one viewpoint after the other.
class ScopedOraclePlanner {
 public:
  ScopedOraclePlanner(std::shared_ptr<const OracleTour> tour, const OracleConfig& oracle);
  ~ScopedOraclePlanner();
  ScopedOraclePlanner(const ScopedOraclePlanner&) = delete;
  ScopedOraclePlanner& operator=(const ScopedOraclePlanner&) = delete;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

}  // namespace faep::sim
