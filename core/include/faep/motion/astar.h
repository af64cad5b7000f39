// Geometric A* on the inflated occupancy map (26-connected) and line-of-sight path pruning.
#pragma once

#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/map/occupancy_map.h"

namespace faep::motion {

struct AstarConfig {
  // Node spacing as a multiple of the map resolution (1 = every voxel).
  int step_voxels = 1;
  // Weight of the Euclidean heuristic (1 = admissible).
  double lambda_heu = 1.0;
  // Bounds on the search (expansions; 0 = unbounded).
  int max_expansions = 400000;
  // Near the start the vehicle may be inside the inflation of an obstacle seen late: from such a
  // start, nodes within this radius of it may be inflated if each step leads outwards
  // (isEscapeStep). A start outside the inflation has no escape (m).
  double start_escape_radius_m = 0.35;

  bool IsValid(std::string* why) const;
};

enum class SearchStatus { kFound, kNoPath, kBudgetExceeded, kGoalBlocked };
const char* toString(SearchStatus s);

struct PathResult {
  SearchStatus status = SearchStatus::kNoPath;
  std::vector<Vec3> path_W;  // start ... goal (exact start and goal positions at the ends)
  double length_m = 0.0;
  int expansions = 0;
};

// A voxel the vehicle may occupy: known free and not within the obstacle inflation.
bool isTraversable(const map::OccupancyMap& map, const Vec3i& idx);
// The start-escape rule: a step from voxel `from` to its neighbour `to` that leaves the inflation
// outwards: `to` is traversable, or known free with strictly fewer obstacles covering it
// (OccupancyMap::inflationCount) than `from`. A path of such steps never runs along a wall
// inside its inflation (which the vehicle radius may not clear) and never goes back in.
bool isEscapeStep(const map::OccupancyMap& map, const Vec3i& from, const Vec3i& to);
// Whether positions sampled along a trajectory, from the first on, stay flyable under the same
// rule: a leading part inside the inflation is fine while it is known free, within
// escape_radius_m of the first position and never deeper in (inflationCount non-increasing, as
// consecutive samples may share a voxel); from the first traversable sample on, every sample is
// traversable. EscapeCheck takes the samples one at a time (false from the first bad one on).
class EscapeCheck {
 public:
  EscapeCheck(const map::OccupancyMap& map, double escape_radius_m) : map_(map), radius_m_(escape_radius_m) {}
  bool next(const Vec3& p_W);

 private:
  const map::OccupancyMap& map_;
  double radius_m_;
  bool first_ = true, out_ = false, ok_ = true;
  Vec3 first_W_ = Vec3::Zero();
  int depth_ = 0;
};
bool escapesThenTraversable(const map::OccupancyMap& map, const std::vector<Vec3>& positions_W, double escape_radius_m);
// Whether the straight segment a->b passes only through traversable voxels.
bool lineOfSight(const map::OccupancyMap& map, const Vec3& a_W, const Vec3& b_W);

PathResult searchPath(const map::OccupancyMap& map, const Vec3& start_W, const Vec3& goal_W, const AstarConfig& config);

// Keeps the fewest waypoints such that consecutive ones see each other (greedy, from the start).
std::vector<Vec3> prunePath(const map::OccupancyMap& map, const std::vector<Vec3>& path_W);
double pathLength(const std::vector<Vec3>& path_W);
// The polyline cut at `length_m` along it (unchanged when shorter). When cut, *cut_direction_W
// (if given) receives the direction of the segment the cut falls on.
std::vector<Vec3> truncatePath(const std::vector<Vec3>& path_W, double length_m, Vec3* cut_direction_W = nullptr);

}  // namespace faep::motion
