// Geometric A* and path pruning.
#include "faep/motion/astar.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <sstream>
#include <unordered_map>

#include "faep/common/voxel_ray.h"

namespace faep::motion {

using map::Occupancy;
using map::OccupancyMap;

bool AstarConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (step_voxels < 1 || step_voxels > 10) os << "astar.step_voxels = " << step_voxels << " must be in [1, 10]";
  else if (!(lambda_heu >= 1.0)) os << "astar.lambda_heu = " << lambda_heu << " must be >= 1";
  else if (max_expansions < 0) os << "astar.max_expansions = " << max_expansions << " must be >= 0";
  else if (start_escape_radius_m < 0) os << "astar.start_escape_radius_m = " << start_escape_radius_m << " must be >= 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

const char* toString(SearchStatus s) {
  switch (s) {
    case SearchStatus::kFound: return "found";
    case SearchStatus::kNoPath: return "no_path";
    case SearchStatus::kBudgetExceeded: return "budget_exceeded";
    case SearchStatus::kGoalBlocked: return "goal_blocked";
  }
  return "unknown";
}

bool isTraversable(const OccupancyMap& map, const Vec3i& idx) {
  return map.isInMap(idx) && map.occupancy(idx) == Occupancy::kFree && !map.isInflatedOccupied(idx);
}

bool lineOfSight(const OccupancyMap& map, const Vec3& a_W, const Vec3& b_W) {
  return traverseVoxels(map.mapBox().min_m, map.resolution(), a_W, b_W,
                        [&](const Vec3i& idx) { return isTraversable(map, idx); });
}

double pathLength(const std::vector<Vec3>& path_W) {
  double len = 0;
  for (size_t i = 1; i < path_W.size(); ++i) len += (path_W[i] - path_W[i - 1]).norm();
  return len;
}

std::vector<Vec3> truncatePath(const std::vector<Vec3>& path_W, double length_m, Vec3* cut_direction_W) {
  std::vector<Vec3> out{path_W.front()};
  double left = length_m;
  for (size_t i = 1; i < path_W.size(); ++i) {
    const Vec3 d = path_W[i] - path_W[i - 1];
    const double seg = d.norm();
    if (seg >= left) {
      out.push_back(path_W[i - 1] + d * (left / std::max(seg, 1e-12)));
      if (cut_direction_W) *cut_direction_W = d;
      return out;
    }
    out.push_back(path_W[i]);
    left -= seg;
  }
  return out;
}

namespace {
struct OpenEntry {
  double f;
  double g;
  int64_t key;
  bool operator>(const OpenEntry& o) const { return f > o.f || (f == o.f && key > o.key); }
};
}  // namespace

PathResult searchPath(const OccupancyMap& map, const Vec3& start_W, const Vec3& goal_W, const AstarConfig& config) {
  PathResult result;
  const Vec3i start = map.worldToIndex(start_W);
  const Vec3i goal = map.worldToIndex(goal_W);
  const double res = map.resolution();
  const int step = config.step_voxels;
  if (!isTraversable(map, goal)) {
    result.status = SearchStatus::kGoalBlocked;
    return result;
  }
  if (start == goal || lineOfSight(map, start_W, goal_W)) {
    result.status = SearchStatus::kFound;
    result.path_W = {start_W, goal_W};
    result.length_m = (goal_W - start_W).norm();
    return result;
  }
  const double escape2 = std::pow(config.start_escape_radius_m / res, 2);
  auto passable = [&](const Vec3i& idx) {
    if (isTraversable(map, idx)) return true;
    return map.isInMap(idx) && map.occupancy(idx) == Occupancy::kFree && (idx - start).squaredNorm() <= escape2;
  };
  const Vec3i size = map.sizeVoxels();
  auto keyOf = [&](const Vec3i& i) -> int64_t {
    return (static_cast<int64_t>(i.x()) * size.y() + i.y()) * size.z() + i.z();
  };
  auto fromKey = [&](int64_t k) {
    const int z = static_cast<int>(k % size.z());
    k /= size.z();
    const int y = static_cast<int>(k % size.y());
    return Vec3i(static_cast<int>(k / size.y()), y, z);
  };
  auto heuristic = [&](const Vec3i& i) { return config.lambda_heu * (i - goal).cast<double>().norm() * res; };

  struct NodeInfo {
    double g;
    int64_t parent;
    bool closed;
  };
  std::unordered_map<int64_t, NodeInfo> nodes;
  nodes.reserve(4096);
  std::priority_queue<OpenEntry, std::vector<OpenEntry>, std::greater<OpenEntry>> open;
  const int64_t start_key = keyOf(start);
  nodes[start_key] = {0.0, -1, false};
  open.push({heuristic(start), 0.0, start_key});
  // Within one step of the goal (or in line of sight at the end) the search connects to it.
  int64_t reached = -1;
  while (!open.empty()) {
    const OpenEntry top = open.top();
    open.pop();
    NodeInfo& info = nodes[top.key];
    if (info.closed || top.g > info.g) continue;
    info.closed = true;
    const Vec3i cur = fromKey(top.key);
    if ((cur - goal).cwiseAbs().maxCoeff() <= step &&
        (step == 1 || lineOfSight(map, map.indexToWorld(cur), map.indexToWorld(goal)))) {
      reached = top.key;
      break;
    }
    if (config.max_expansions > 0 && ++result.expansions > config.max_expansions) {
      result.status = SearchStatus::kBudgetExceeded;
      return result;
    }
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const Vec3i nb = cur + step * Vec3i(dx, dy, dz);
          if (!passable(nb)) continue;
          // On a coarse lattice the move passes the voxels cur + k (dx, dy, dz), k < step: check
          // those (a full line-of-sight test per neighbour made each expansion ~5x dearer; the
          // corner-touching voxels it adds lie inside the obstacle inflation anyway).
          bool clear = true;
          for (int k = 1; k < step && clear; ++k) clear = passable(cur + k * Vec3i(dx, dy, dz));
          if (!clear) continue;
          const double g = top.g + step * res * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          const int64_t k = keyOf(nb);
          auto it = nodes.find(k);
          if (it != nodes.end() && (it->second.closed || it->second.g <= g)) continue;
          nodes[k] = {g, top.key, false};
          open.push({g + heuristic(nb), g, k});
        }
  }
  if (reached < 0) {
    result.status = SearchStatus::kNoPath;
    return result;
  }
  std::vector<Vec3> rev;
  rev.push_back(goal_W);
  for (int64_t k = reached; k >= 0; k = nodes[k].parent) {
    if (k == start_key) break;
    rev.push_back(map.indexToWorld(fromKey(k)));
  }
  rev.push_back(start_W);
  result.path_W.assign(rev.rbegin(), rev.rend());
  result.length_m = pathLength(result.path_W);
  result.status = SearchStatus::kFound;
  return result;
}

std::vector<Vec3> prunePath(const OccupancyMap& map, const std::vector<Vec3>& path_W) {
  if (path_W.size() <= 2) return path_W;
  std::vector<Vec3> out{path_W.front()};
  size_t anchor = 0;
  while (anchor + 1 < path_W.size()) {
    // Walk forward while the next point is still in sight of the anchor (FUEL's shortenPath is
    // greedy the same way). Scanning back from the end for the farthest visible point instead
    // costs O(n^2) line-of-sight checks on long paths.
    size_t next = anchor + 1;
    while (next + 1 < path_W.size() && lineOfSight(map, path_W[anchor], path_W[next + 1])) ++next;
    out.push_back(path_W[next]);
    anchor = next;
  }
  return out;
}

}  // namespace faep::motion
