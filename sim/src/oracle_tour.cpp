// The oracle's tour: candidate viewpoints over the reachable free space, a greedy set cover of the
// observable voxels by what the camera sees from each (occlusions included), and the ATSP over
// the chosen viewpoints with the planners' flight-time cost (FUEL Eq. (3), yaw included).
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

#include "faep/common/parallel.h"
#include "faep/common/timing.h"
#include "faep/motion/astar.h"
#include "faep/sensing/camera.h"
#include "faep/sim/oracle.h"
#include "faep/tour/atsp.h"
#include "faep/tour/cost_terms.h"

namespace faep::sim {

bool OracleConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(position_step_m >= 0.2 && position_step_m <= 10)) os << "oracle position_step_m = " << position_step_m << " must be in [0.2, 10]";
  else if (!(z_step_m >= 0.2 && z_step_m <= 10)) os << "oracle z_step_m = " << z_step_m << " must be in [0.2, 10]";
  else if (!(first_z_m >= 0 && top_clearance_m >= 0)) os << "oracle first_z_m and top_clearance_m must be >= 0";
  else if (yaw_count < 1 || yaw_count > 72) os << "oracle yaw_count = " << yaw_count << " must be in [1, 72]";
  else if (rays_x < 2 || rays_x > 640 || rays_y < 2 || rays_y > 480)
    os << "oracle rays " << rays_x << " x " << rays_y << " must be in [2, 640] x [2, 480]";
  else if (!(cell_m >= 0.1 && cell_m <= 2)) os << "oracle cell_m = " << cell_m << " must be in [0.1, 2]";
  else if (!(target_coverage > 0 && target_coverage <= 1))
    os << "oracle coverage = " << target_coverage << " must be in (0, 1]";
  else if (!(graph_step_m >= 0.1 && graph_step_m <= 1)) os << "oracle graph_step_m = " << graph_step_m << " must be in [0.1, 1]";
  else if (!(reach_m > 0 && end_reach_m >= reach_m && reach_yaw_rad > 0))
    os << "oracle reach_m and reach_yaw_rad must be > 0, end_reach_m >= reach_m";
  else if (unreachable_attempts < 1) os << "oracle unreachable_attempts = " << unreachable_attempts << " must be >= 1";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

namespace {

// The full-knowledge map: every voxel known, occupied where the ground truth is.
std::shared_ptr<map::OccupancyMap> truthMap(const Scene& scene, const map::MapConfig& config) {
  auto m = std::make_shared<map::OccupancyMap>(config, scene.exploration_box);
  const Vec3i n = m->sizeVoxels();
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3i idx(x, y, z);
        m->setOccupancy(idx, scene.truth.occupied(m->indexToWorld(idx)) ? map::Occupancy::kOccupied : map::Occupancy::kFree);
      }
  m->updateEsdfAll();
  return m;
}

// Traversable map voxels every `step` voxels inside the exploration box, 26-connected, with
// Dijkstra distances from any node.
class Lattice {
 public:
  Lattice(const map::OccupancyMap& map, int step) : map_(map), step_(step) {
    const Box3& box = map.explorationBox();
    lo_ = map.worldToIndex(box.min_m + Vec3::Constant(1e-6));
    const Vec3i hi = map.worldToIndex(box.max_m - Vec3::Constant(1e-6));
    for (int a = 0; a < 3; ++a) n_[a] = (hi[a] - lo_[a]) / step_ + 1;
    node_.assign(static_cast<size_t>(n_.prod()), -1);
    for (int z = 0; z < n_.z(); ++z)
      for (int y = 0; y < n_.y(); ++y)
        for (int x = 0; x < n_.x(); ++x)
          if (motion::isTraversable(map, voxel(Vec3i(x, y, z)))) {
            node_[cell(Vec3i(x, y, z))] = static_cast<int>(coords_.size());
            coords_.push_back(Vec3i(x, y, z));
          }
  }
  size_t size() const { return coords_.size(); }
  Vec3 position(int node) const { return map_.indexToWorld(voxel(coords_[node])); }
  // The node nearest to p_W within two lattice steps, or -1.
  int nearest(const Vec3& p_W) const {
    const Vec3 f = (p_W - map_.indexToWorld(lo_)) / (map_.resolution() * step_);
    const Vec3i c(static_cast<int>(std::lround(f.x())), static_cast<int>(std::lround(f.y())),
                  static_cast<int>(std::lround(f.z())));
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const Vec3i q = c + Vec3i(dx, dy, dz);
          if (!inside(q) || node_[cell(q)] < 0) continue;
          const double d = (position(node_[cell(q)]) - p_W).norm();
          if (d < best_d) {
            best_d = d;
            best = node_[cell(q)];
          }
        }
    return best;
  }
  // Shortest path lengths (m) from `source` to every node; infinity where unreachable.
  std::vector<float> distancesFrom(int source) const {
    std::vector<float> dist(coords_.size(), std::numeric_limits<float>::infinity());
    using Item = std::pair<float, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    dist[source] = 0.0f;
    open.push({0.0f, source});
    const double h = map_.resolution() * step_;
    while (!open.empty()) {
      const auto [d, u] = open.top();
      open.pop();
      if (d > dist[u]) continue;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const Vec3i q = coords_[u] + Vec3i(dx, dy, dz);
            if (!inside(q)) continue;
            const int v = node_[cell(q)];
            if (v < 0) continue;
            const float nd = d + static_cast<float>(h * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz)));
            if (nd < dist[v]) {
              dist[v] = nd;
              open.push({nd, v});
            }
          }
    }
    return dist;
  }

 private:
  bool inside(const Vec3i& c) const { return (c.array() >= 0).all() && (c.array() < n_.array()).all(); }
  size_t cell(const Vec3i& c) const { return (static_cast<size_t>(c.z()) * n_.y() + c.y()) * n_.x() + c.x(); }
  Vec3i voxel(const Vec3i& c) const { return lo_ + step_ * c; }

  const map::OccupancyMap& map_;
  int step_;
  Vec3i lo_ = Vec3i::Zero();
  Vec3i n_ = Vec3i::Zero();
  std::vector<int> node_;
  std::vector<Vec3i> coords_;
};

// Cubic cells over the exploration box, weighted by the observable voxels they hold.
struct CoverCells {
  Vec3 origin = Vec3::Zero();
  double size_m = 0.3;
  Vec3i n = Vec3i::Zero();
  std::vector<int> weight;
  long total = 0;

  int index(const Vec3& p_W) const {
    const Vec3 f = (p_W - origin) / size_m;
    const Vec3i c(static_cast<int>(std::floor(f.x())), static_cast<int>(std::floor(f.y())),
                  static_cast<int>(std::floor(f.z())));
    if ((c.array() < 0).any() || (c.array() >= n.array()).any()) return -1;
    return (c.z() * n.y() + c.y()) * n.x() + c.x();
  }
};

CoverCells coverCells(const Scene& scene, double cell_m) {
  CoverCells cells;
  cells.origin = scene.exploration_box.min_m;
  cells.size_m = cell_m;
  const Vec3 extent = scene.exploration_box.max_m - scene.exploration_box.min_m;
  for (int a = 0; a < 3; ++a) cells.n[a] = std::max(1, static_cast<int>(std::ceil(extent[a] / cell_m - 1e-9)));
  cells.weight.assign(static_cast<size_t>(cells.n.prod()), 0);
  for (const Vec3& p : observableVoxels(scene)) {
    ++cells.total;
    const int c = cells.index(p);
    if (c >= 0) ++cells.weight[c];
  }
  return cells;
}

// The weighted cells the camera's rays pass through from (p, yaw), up to the first obstacle.
std::vector<int> visibleCells(const Scene& scene, const CoverCells& cells, const sensing::PinholeCamera& camera,
                              double range_m, int rays_x, int rays_y, const Vec3& p_W, double yaw_rad,
                              std::vector<int>* stamp, int id) {
  std::vector<int> out;
  const Pose T_W_C = sensing::cameraPoseFromBody(p_W, yaw_rad);
  const Vec3 origin = T_W_C.translation();
  const double step = 0.5 * scene.truth.resolution();
  auto mark = [&](const Vec3& q) {
    const int c = cells.index(q);
    if (c < 0 || cells.weight[c] == 0 || (*stamp)[c] == id) return;
    (*stamp)[c] = id;
    out.push_back(c);
  };
  for (int j = 0; j < rays_y; ++j)
    for (int i = 0; i < rays_x; ++i) {
      const double u = (i + 0.5) * camera.width_px / rays_x, v = (j + 0.5) * camera.height_px / rays_y;
      const Vec3 dir = (T_W_C.linear() * camera.rayAtUnitDepth(u, v)).normalized();
      const double hit = scene.truth.raycast(origin, dir, range_m);
      const double len = hit >= 0 ? hit : range_m;
      for (double s = 0.0; s <= len; s += step) mark(origin + s * dir);
      if (hit >= 0) mark(origin + (hit + step) * dir);  // the obstacle voxel the ray ends in
    }
  return out;
}

struct Candidate {
  int node = -1;
  double yaw_rad = 0.0;
  std::vector<int> cells;
};

// Lazy greedy weighted set cover until `need` weight is covered or nothing adds more. Returns the
// chosen candidates in the order picked and the covered weight.
std::vector<int> greedyCover(const std::vector<Candidate>& cands, const CoverCells& cells, double need, long* covered) {
  std::vector<char> done(cells.weight.size(), 0);
  auto gain = [&](int k) {
    long g = 0;
    for (int c : cands[k].cells) g += done[c] ? 0 : cells.weight[c];
    return g;
  };
  using Item = std::pair<long, int>;  // gain, -index (ties: the lower index first)
  std::priority_queue<Item> heap;
  for (int k = 0; k < static_cast<int>(cands.size()); ++k) heap.push({gain(k), -k});
  std::vector<int> chosen;
  *covered = 0;
  while (!heap.empty() && *covered < need) {
    const auto [stale, neg_k] = heap.top();
    heap.pop();
    const int k = -neg_k;
    const long g = gain(k);
    if (g <= 0) {
      if (stale <= 0) break;  // the heap's gains are upper bounds: nothing adds more
      continue;               // this one adds nothing now; others may
    }
    if (!heap.empty() && g < heap.top().first) {
      heap.push({g, neg_k});
      continue;
    }
    chosen.push_back(k);
    for (int c : cands[k].cells) done[c] = 1;
    *covered += g;
  }
  return chosen;
}

}  // namespace

bool planOracleTour(const Scene& scene, const RunConfig& config, const OracleConfig& oc, OracleTour* tour,
                    std::string* why) {
  if (!oc.IsValid(why) || !config.IsValid(why)) return false;
  Stopwatch wall;
  *tour = OracleTour{};
  tour->target_coverage = oc.target_coverage;
  auto truth = truthMap(scene, config.map);
  const int step = std::max(1, static_cast<int>(std::lround(oc.graph_step_m / truth->resolution())));
  const Lattice lattice(*truth, step);
  const int start_node = lattice.nearest(scene.start_position_W);
  if (start_node < 0) {
    if (why) *why = "oracle: no traversable voxel near the start position";
    return false;
  }
  const std::vector<float> from_start = lattice.distancesFrom(start_node);

  // Candidate positions reachable from the start; yaw_count yaws each.
  const Box3& box = scene.exploration_box;
  std::vector<int> nodes;
  for (double z = box.min_m.z() + oc.first_z_m; z <= box.max_m.z() - oc.top_clearance_m + 1e-9; z += oc.z_step_m)
    for (double y = box.min_m.y() + 0.5 * oc.position_step_m; y < box.max_m.y(); y += oc.position_step_m)
      for (double x = box.min_m.x() + 0.5 * oc.position_step_m; x < box.max_m.x(); x += oc.position_step_m) {
        const int node = lattice.nearest(Vec3(x, y, z));
        if (node >= 0 && std::isfinite(from_start[node]) && std::find(nodes.begin(), nodes.end(), node) == nodes.end())
          nodes.push_back(node);
      }
  const CoverCells cells = coverCells(scene, oc.cell_m);
  std::vector<Candidate> cands(nodes.size() * oc.yaw_count);
  for (size_t i = 0; i < nodes.size(); ++i)
    for (int k = 0; k < oc.yaw_count; ++k) {
      cands[i * oc.yaw_count + k].node = nodes[i];
      cands[i * oc.yaw_count + k].yaw_rad = wrapAngle(2.0 * M_PI * k / oc.yaw_count);
    }
  const int threads = 2;
  parallelFor(nodes.size(), threads, [&](size_t i) {
    std::vector<int> stamp(cells.weight.size(), -1);
    for (int k = 0; k < oc.yaw_count; ++k) {
      Candidate& c = cands[i * oc.yaw_count + k];
      c.cells = visibleCells(scene, cells, config.sim.camera, config.sensing.max_range_m, oc.rays_x, oc.rays_y,
                             lattice.position(c.node), c.yaw_rad, &stamp, k);
    }
  });
  tour->candidate_count = static_cast<int>(cands.size());
  if (cands.empty()) {
    if (why) *why = "oracle: no candidate viewpoint reachable from the start";
    return false;
  }
  long covered = 0;
  const std::vector<int> chosen = greedyCover(cands, cells, oc.target_coverage * cells.total, &covered);
  tour->cover_estimate = cells.total > 0 ? static_cast<double>(covered) / cells.total : 0.0;

  // ATSP: node 0 = the start pose, then the chosen viewpoints; open path from node 0.
  const int n = static_cast<int>(chosen.size()) + 1;
  std::vector<int> graph_node(n);
  std::vector<Vec3> pos(n);
  std::vector<double> yaw(n);
  graph_node[0] = start_node;
  pos[0] = scene.start_position_W;
  yaw[0] = scene.start_yaw_rad;
  for (int i = 1; i < n; ++i) {
    graph_node[i] = cands[chosen[i - 1]].node;
    pos[i] = lattice.position(graph_node[i]);
    yaw[i] = cands[chosen[i - 1]].yaw_rad;
  }
  std::vector<std::vector<float>> dist(n);
  parallelFor(static_cast<size_t>(n), threads, [&](size_t i) { dist[i] = lattice.distancesFrom(graph_node[i]); });
  const planner::Limits& lim = config.planner.limits;
  Eigen::MatrixXd cost = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 1; j < n; ++j) {
      if (i == j) continue;
      // In sight: straight; else the lattice path (from the start pose's nearest node for i = 0).
      double len = motion::lineOfSight(*truth, pos[i], pos[j]) ? (pos[j] - pos[i]).norm() : dist[i][graph_node[j]];
      if (!std::isfinite(len)) len = 1e4;  // unreachable (not expected: every candidate is reachable)
      cost(i, j) = tour::timeLowerBound(len, yaw[i], yaw[j], lim.max_vel_mps, lim.yaw_rate_max_radps);  // FUEL Eq. (3)
    }
  tour::AtspConfig ac;
  ac.time_limit_ms = 0;  // deterministic: iteration caps only
  const tour::AtspResult r = tour::solveAtsp(cost, tour::AtspMode::kOpenPathFromFirst, ac);
  if (!r.ok) {
    if (why) *why = "oracle: ATSP failed: " + r.message;
    return false;
  }
  tour->lower_bound_s = r.cost;
  for (size_t k = 1; k < r.tour.size(); ++k) tour->viewpoints.push_back({pos[r.tour[k]], yaw[r.tour[k]]});
  tour->truth_map = truth;
  tour->plan_wall_s = wall.elapsedMs() / 1000.0;
  return true;
}

}  // namespace faep::sim
