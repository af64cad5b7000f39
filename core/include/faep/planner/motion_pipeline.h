// Trajectory generation towards the next viewpoint: geometric A* and pruning (the guide path),
// kinodynamic search (FUEL) or FAEP's guided search / direct solution, B-spline optimisation, and
// the heading: FUEL's single stage or FAEP's two-stage plan (Algorithm 1).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "faep/common/timing.h"
#include "faep/heading/yaw_planner.h"
#include "faep/map/occupancy_map.h"
#include "faep/motion/astar.h"
#include "faep/motion/bspline_optimizer.h"
#include "faep/motion/environment.h"
#include "faep/motion/kinodynamic_astar.h"
#include "faep/motion/uniform_bspline.h"

namespace faep::planner {

struct MotionConfig {
  // FAEP's guided kinodynamic search (direct solution / guided heuristic); off = FUEL's search.
  bool guided_search = true;
  // The goal is cut to the point this far along the guide path; the policy replans before the
  // vehicle gets there (FUEL: 5 m) (m).
  double max_goal_distance_m = 5.0;
  // For a viewpoint farther than max_goal_distance_m along the guide path, search a kinodynamic
  // path to the cut point (true), or optimise the cut guide path itself as FUEL's planExploreMotion
  // does (false: no search for far goals; FUEL forces this off).
  bool far_goal_search = true;
  // Below this guide length the initial trajectory comes straight from the guide path, without a
  // kinodynamic search (FUEL: 1.5 m) (m).
  double short_path_m = 1.5;
  // With guided_search, guide paths shorter than short_path_m also go to the guided search, whose
  // direct Eq. (11)-(13) solution the paper uses for d_e < 3 m (off: the public FAEP code's and
  // FUEL's polyline initial guess below 1.5 m).
  bool guided_short_paths = true;
  // The guide path's A* first searches a lattice of this many voxels (FUEL's A* uses 0.2 m, i.e. 2
  // at 0.1 m; a 3-D search at full resolution expanded ~20k nodes for a 10 m path in the maze),
  // and again at astar.step_voxels when that finds no path (narrow passages).
  int guide_step_voxels = 2;
  // Knot span of the fitted position B-spline (FUEL: 0.35 m control-point distance at 2 m/s) (s).
  double knot_span_s = 0.175;
  motion::KinoConfig kino;
  motion::BsplineOptimizerConfig optimizer;

  bool IsValid(std::string* why) const;
};

struct MotionRequest {
  double start_time_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
  Vec3 goal_W = Vec3::Zero();
  double goal_yaw_rad = 0.0;
  // FAEP two-stage heading: use it, and the viewpoints ViewpointsInLocal looks at.
  bool two_stage_heading = false;
  std::vector<heading::Viewpoint> nearby_viewpoints;
};

enum class MotionStatus { kOk, kNoGuidePath, kSearchFailed, kOptimizerFailed, kHeadingFailed };
const char* toString(MotionStatus s);

struct MotionOutcome {
  MotionStatus status = MotionStatus::kSearchFailed;
  std::string message;
  std::shared_ptr<motion::BsplineTrajectory> trajectory;
  StageTimes stage_ms;  // trajectory, heading
  bool used_direct_solution = false;
  // The initial trajectory came from the kinodynamic search (or its direct solution); false: from
  // the guide path (short paths, far goals without far_goal_search, a failed search).
  bool used_search = false;
  bool two_stage_used = false;
  double t_min_s = 0.0;
};

// One call of the motion stage. env must wrap the same map (ESDF up to date).
MotionOutcome planMotion(const map::OccupancyMap& map, const motion::CollisionEnv& env, const MotionRequest& request,
                         const MotionConfig& config, const motion::AstarConfig& astar,
                         const heading::HeadingConfig& heading_config);

// Fits a B-spline with the start state (p, v, a) through a polyline travelled at constant speed
// (the initial guess when no kinodynamic path is used).
motion::UniformBspline splineFromPolyline(const std::vector<Vec3>& path_W, const Vec3& v0_W, const Vec3& a0_W,
                                          double speed_mps, double knot_span_s);

}  // namespace faep::planner
