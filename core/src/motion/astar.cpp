// Geometric A* and path pruning.
#include "faep/motion/astar.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <limits>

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
  return map.isInMap(idx) && map.isFreeUninflatedLinear(map.linearIndex(idx));
}

bool isEscapeStep(const OccupancyMap& map, const Vec3i& from, const Vec3i& to) {
  if (isTraversable(map, to)) return true;
  return map.occupancy(to) == Occupancy::kFree && map.inflationCount(to) < map.inflationCount(from);
}

bool EscapeCheck::next(const Vec3& p_W) {
  if (!ok_) return false;
  const Vec3i idx = map_.worldToIndex(p_W);
  if (first_) first_W_ = p_W;
  if (isTraversable(map_, idx)) {
    out_ = true;
  } else {
    const int count = map_.inflationCount(idx);
    ok_ = !out_ && map_.occupancy(idx) == Occupancy::kFree && (p_W - first_W_).norm() <= radius_m_ &&
          (first_ || count <= depth_);
    depth_ = count;
  }
  first_ = false;
  return ok_;
}

bool escapesThenTraversable(const OccupancyMap& map, const std::vector<Vec3>& positions_W, double escape_radius_m) {
  EscapeCheck check(map, escape_radius_m);
  for (const Vec3& p : positions_W)
    if (!check.next(p)) return false;
  return true;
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
  bool before(const OpenEntry& o) const { return f < o.f || (f == o.f && key < o.key); }
};

// The open list: a 4-ary min-heap on (f, key). (f, key) orders entries totally (two entries with
// the same key and f are the same entry), so any exact priority queue pops the same sequence; the
// 4-ary layout halves the depth of std::priority_queue's binary heap, where the searches spent
// most of their time.
class OpenList {
 public:
  void clear() { h_.clear(); }
  bool empty() const { return h_.empty(); }
  const OpenEntry& top() const { return h_.front(); }
  void push(const OpenEntry& e) {
    size_t i = h_.size();
    h_.push_back(e);
    while (i > 0) {
      const size_t parent = (i - 1) / 4;
      if (!e.before(h_[parent])) break;
      h_[i] = h_[parent];
      i = parent;
    }
    h_[i] = e;
  }
  void pop() {
    const OpenEntry last = h_.back();
    h_.pop_back();
    const size_t n = h_.size();
    if (n == 0) return;
    size_t i = 0;
    for (;;) {
      const size_t first = 4 * i + 1;
      if (first >= n) break;
      size_t best = first;
      const size_t end = std::min(first + 4, n);
      for (size_t c = first + 1; c < end; ++c)
        if (h_[c].before(h_[best])) best = c;
      if (!h_[best].before(last)) break;
      h_[i] = h_[best];
      i = best;
    }
    h_[i] = last;
  }

 private:
  std::vector<OpenEntry> h_;
};

// The search's node table: open addressing (linear probing) on the voxel key, emptied in O(1) by
// a generation stamp, kept per thread so searches reuse its memory. std::unordered_map spent
// about a third of each expansion in allocation and prime-modulo hashing.
class NodeTable {
 public:
  struct Node {
    int64_t key;
    double g;
    int64_t parent;
    uint32_t stamp;
    bool closed;
  };
  void reset() {
    if (slots_.empty()) resize(1 << 10);
    if (++stamp_ == 0) {  // the stamp wrapped: clear for real
      for (Node& n : slots_) n.stamp = 0;
      stamp_ = 1;
    }
    size_ = 0;
  }
  // The node with this key, or nullptr.
  Node* find(int64_t key) {
    for (size_t i = slot(key);; i = (i + 1) & mask_) {
      Node& n = slots_[i];
      if (n.stamp != stamp_) return nullptr;
      if (n.key == key) return &n;
    }
  }
  // The node with this key, inserted (g = +inf, open) when absent. Pointers stay valid until the
  // next insertion.
  Node& findOrInsert(int64_t key) {
    if (2 * (size_ + 1) > slots_.size()) resize(2 * slots_.size());
    for (size_t i = slot(key);; i = (i + 1) & mask_) {
      Node& n = slots_[i];
      if (n.stamp != stamp_) {
        n = {key, std::numeric_limits<double>::infinity(), -1, stamp_, false};
        ++size_;
        return n;
      }
      if (n.key == key) return n;
    }
  }

 private:
  size_t slot(int64_t key) const {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> shift_) & mask_;
  }
  void resize(size_t capacity) {
    std::vector<Node> old;
    old.swap(slots_);
    const uint32_t old_stamp = stamp_;
    slots_.assign(capacity, Node{0, 0.0, -1, 0, false});
    mask_ = capacity - 1;
    shift_ = 64 - static_cast<int>(std::log2(static_cast<double>(capacity)));
    stamp_ = 1;
    size_ = 0;
    for (const Node& n : old)
      if (n.stamp == old_stamp && old_stamp != 0) {
        Node& m = findOrInsert(n.key);
        m = n;
        m.stamp = stamp_;
      }
  }
  std::vector<Node> slots_;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
  uint32_t stamp_ = 0;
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
  // From a start inside the inflation, steps within start_escape_radius_m of it may stay inside
  // while they lead outwards (isEscapeStep); from a traversable start there is no escape.
  const double escape2 = isTraversable(map, start) ? -1.0 : std::pow(config.start_escape_radius_m / res, 2);
  auto passable = [&](const Vec3i& from, const Vec3i& to) {
    if (isTraversable(map, to)) return true;
    return map.isInMap(to) && (to - start).squaredNorm() <= escape2 && isEscapeStep(map, from, to);
  };
  const Vec3i size = map.sizeVoxels();
  const int64_t stride_x = static_cast<int64_t>(size.y()) * size.z(), stride_y = size.z();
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

  // The 26 moves: direction, key offset of one voxel along it, and the move's length.
  struct Move {
    Vec3i dir;
    int64_t unit_offset;
    double length;
  };
  Move moves[26];
  int nm = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        moves[nm++] = {Vec3i(dx, dy, dz), dx * stride_x + dy * stride_y + dz,
                       step * res * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz))};
      }
  // A node whose every move and the voxels between stay inside the map and outside the escape
  // ball checks voxels by key alone (the fast path); the others use passable().
  const double escape_reach = std::sqrt(std::max(escape2, 0.0)) + std::sqrt(3.0) * step + 1.0;
  auto interior = [&](const Vec3i& c) {
    return (c.array() >= step).all() && (c.array() < size.array() - step).all() &&
           (c - start).cast<double>().squaredNorm() > escape_reach * escape_reach;
  };

  thread_local NodeTable nodes;
  thread_local OpenList open;
  nodes.reset();
  open.clear();
  const int64_t start_key = keyOf(start);
  {
    NodeTable::Node& s = nodes.findOrInsert(start_key);
    s.g = 0.0;
  }
  open.push({heuristic(start), 0.0, start_key});
  // Within one step of the goal (or in line of sight at the end) the search connects to it.
  int64_t reached = -1;
  while (!open.empty()) {
    const OpenEntry top = open.top();
    open.pop();
    NodeTable::Node* info = nodes.find(top.key);
    if (info->closed || top.g > info->g) continue;
    info->closed = true;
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
    const bool fast = interior(cur);
    for (const Move& mv : moves) {
      const int64_t k = top.key + step * mv.unit_offset;
      if (fast) {
        // On a coarse lattice the move passes the voxels cur + j (dx, dy, dz), j < step: check
        // those (a full line-of-sight test per neighbour made each expansion ~5x dearer; the
        // corner-touching voxels it adds lie inside the obstacle inflation anyway).
        bool clear = map.isFreeUninflatedLinear(static_cast<size_t>(k));
        for (int j = 1; j < step && clear; ++j)
          clear = map.isFreeUninflatedLinear(static_cast<size_t>(top.key + j * mv.unit_offset));
        if (!clear) continue;
      } else {
        bool clear = true;
        for (int j = 1; j <= step && clear; ++j) clear = passable(cur + (j - 1) * mv.dir, cur + j * mv.dir);
        if (!clear) continue;
      }
      const double g = top.g + mv.length;
      NodeTable::Node& n = nodes.findOrInsert(k);
      if (n.closed || n.g <= g) continue;
      n.g = g;
      n.parent = top.key;
      open.push({g + heuristic(cur + step * mv.dir), g, k});
    }
  }
  if (reached < 0) {
    result.status = SearchStatus::kNoPath;
    return result;
  }
  std::vector<Vec3> rev;
  rev.push_back(goal_W);
  for (int64_t k = reached; k >= 0; k = nodes.find(k)->parent) {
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
