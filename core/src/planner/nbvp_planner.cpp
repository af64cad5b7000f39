// NBVP and AEPlanner over the shared map, frontier and motion stages (implemented from the
// papers' descriptions: Bircher et al., ICRA 2016; Selin et al., RA-L 2019).
#include "faep/planner/nbvp_planner.h"

#include "faep/common/stamps.h"
#include "faep/common/time_steps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

#include "faep/common/voxel_ray.h"

namespace faep::planner {

ViewGain evaluateViewGain(const map::OccupancyMap& map, const sensing::FovModel& fov, const Vec3& p_W,
                          const GainOptions& opt, std::vector<Vec3>* counted_W) {
  ViewGain out;
  if (counted_W) counted_W->clear();
  const int step = std::max(1, opt.step_voxels);
  const double r = fov.max_range_m;
  const double tan_top = std::tan(fov.top_half_angle_rad);
  const Box3& box = map.explorationBox();
  const Vec3 lo_W = (p_W - Vec3::Constant(r)).cwiseMax(box.min_m);
  const Vec3 hi_W = (p_W + Vec3::Constant(r)).cwiseMin(box.max_m);
  if ((hi_W.array() < lo_W.array()).any()) return out;
  Vec3i lo = map.worldToIndex(lo_W), hi = map.worldToIndex(hi_W);
  // Align the lattice to the map grid so that nearby poses sample the same voxels.
  for (int i = 0; i < 3; ++i) {
    const int o = ((opt.lattice_offset[i] % step) + step) % step;
    lo[i] = ((lo[i] - o + step - 1) / step) * step + o;
  }
  std::vector<Vec3> visible;  // centres of the unknown lattice voxels with a line of sight
  const Vec3i p_idx = map.worldToIndex(p_W);
  const Vec3& grid_min = map.mapBox().min_m;
  const double res = map.resolution();
  for (int x = lo.x(); x <= hi.x(); x += step) {
    for (int y = lo.y(); y <= hi.y(); y += step) {
      for (int z = lo.z(); z <= hi.z(); z += step) {
        const Vec3i idx(x, y, z);
        if (!map.isInBox(idx) || map.occupancy(idx) != map::Occupancy::kUnknown) continue;
        const Vec3 c = map.indexToWorld(idx);
        const Vec3 d = c - p_W;
        if (d.squaredNorm() > r * r) continue;
        // Necessary for any yaw (pitch zero): inside the vertical half-angle.
        if (std::fabs(d.z()) > d.head<2>().norm() * tan_top) continue;
        // The ray from the camera to the voxel: blocked by an occupied voxel, and truncated after
        // max_unknown_voxels unknown ones (the target included): deeper unknown space is taken to
        // lie behind a surface the camera will see first.
        int unknown = 0;
        bool visible_voxel = true;
        traverseVoxels(grid_min, res, p_W, c, [&](const Vec3i& v) {
          if (v == p_idx) return true;
          const map::Occupancy o = v == idx ? map::Occupancy::kUnknown : map.occupancy(v);
          if (o == map::Occupancy::kOccupied || (o == map::Occupancy::kUnknown && ++unknown > opt.max_unknown_voxels)) {
            visible_voxel = false;
            return false;
          }
          return v != idx;
        });
        if (visible_voxel) visible.push_back(c);
      }
    }
  }
  int best = -1;
  const int yaw_samples = std::max(1, opt.yaw_samples);
  for (int k = 0; k < yaw_samples; ++k) {
    const double yaw = wrapAngle(2.0 * M_PI * k / yaw_samples);
    int count = 0;
    for (const Vec3& c : visible) count += fov.inside(p_W, yaw, c) ? 1 : 0;
    if (count > best) {
      best = count;
      out.yaw_rad = yaw;
    }
  }
  const double cell = step * res;
  out.visible_unknown = std::max(best, 0);
  out.gain_m3 = out.visible_unknown * cell * cell * cell;
  if (counted_W)
    for (const Vec3& c : visible)
      if (fov.inside(p_W, out.yaw_rad, c)) counted_W->push_back(c);
  return out;
}

namespace {

// One Dijkstra search from start_W over the 26-connected voxel grid, through the voxels A* may use
// (traversable; from a start inside the inflation also A*'s outward escape steps within
// escape_radius_m of it, motion::isEscapeStep), settling goal voxels on the way:
// the length of the shortest grid path to each goal, or infinity. `settled(goal, length)` is
// called once per goal reached; the search stops early when `stop(length)` holds for the current
// distance. Returns true when the search ran out of voxels (every unreached goal is unreachable).
template <class Settled, class Stop>
bool gridPathLengths(const map::OccupancyMap& map, const Vec3& start_W, const std::vector<Vec3>& goals_W,
                     double escape_radius_m, std::vector<double>* lengths, Settled&& settled, Stop&& stop) {
  const double inf = std::numeric_limits<double>::infinity();
  lengths->assign(goals_W.size(), inf);
  const Vec3i start = map.worldToIndex(start_W);
  if (!map.isInMap(start)) return true;
  std::unordered_map<size_t, std::vector<int>> goal_at;
  for (size_t i = 0; i < goals_W.size(); ++i) {
    const Vec3i g = map.worldToIndex(goals_W[i]);
    if (map.isInMap(g)) goal_at[map.linearIndex(g)].push_back(static_cast<int>(i));
  }
  size_t left = goals_W.size();
  const double res = map.resolution();
  const double escape2 = motion::isTraversable(map, start) ? -1.0 : std::pow(escape_radius_m / res, 2);
  auto passable = [&](const Vec3i& from, const Vec3i& v) {
    if (motion::isTraversable(map, v)) return true;
    return map.isInMap(v) && (v - start).squaredNorm() <= escape2 && motion::isEscapeStep(map, from, v);
  };
  struct Step {
    Vec3i d;
    float cost;
  };
  std::vector<Step> steps;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (dx || dy || dz) steps.push_back({Vec3i(dx, dy, dz), static_cast<float>(res * std::sqrt(dx * dx + dy * dy + dz * dz))});
  std::vector<float> dist(map.voxelCount(), std::numeric_limits<float>::infinity());
  using Entry = std::pair<float, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  dist[map.linearIndex(start)] = 0.f;
  open.push({0.f, map.linearIndex(start)});
  while (!open.empty()) {
    const auto [d, l] = open.top();
    open.pop();
    if (d > dist[l]) continue;
    if (stop(static_cast<double>(d))) return false;
    auto it = goal_at.find(l);
    if (it != goal_at.end()) {
      for (int g : it->second) {
        (*lengths)[g] = d;
        settled(g, static_cast<double>(d));
      }
      left -= it->second.size();
      goal_at.erase(it);
      if (left == 0) return false;
    }
    const Vec3i v = map.fromLinear(l);
    for (const Step& s : steps) {
      const Vec3i n = v + s.d;
      if (!passable(v, n)) continue;
      const size_t nl = map.linearIndex(n);
      const float nd = d + s.cost;
      if (nd < dist[nl]) {
        dist[nl] = nd;
        open.push({nd, nl});
      }
    }
  }
  return true;
}

}  // namespace

NbvPlanner::NbvPlanner(Method method, const PlannerConfig& config, const sensing::FovModel& fov)
    : method_(method), config_(config), fov_(fov), finder_(config.frontier, fov),
      rng_(static_cast<uint32_t>(config.nbvp.seed)), exhaustion_(config.nbvp.exhausted_iterations) {
  // The same motion constraints as FUEL: its kinodynamic search and single-stage heading.
  config_.motion.guided_search = false;
  config_.heading_two_stage = false;
  // A sampled pose is flown to with its own yaw (Bircher et al., Selin et al.): no look-ahead.
  config_.heading.look_ahead = false;
  config_.motion.kino.max_vel_mps = config_.limits.max_vel_mps;
  config_.motion.kino.max_acc_mps2 = config_.limits.max_acc_mps2;
  config_.motion.optimizer.max_vel_mps = config_.limits.max_vel_mps;
  config_.motion.optimizer.max_acc_mps2 = config_.limits.max_acc_mps2;
  config_.heading.yaw_rate_max_radps = config_.limits.yaw_rate_max_radps;
  config_.heading.yaw_acc_max_radps2 = config_.limits.yaw_acc_max_radps2;
  // NBVP flies each edge to its end and plans the next one from there (Bircher et al.), so each
  // trajectory must end at rest: FUEL's soft end left up to 0.4 m/s, killed in one control step.
  config_.motion.optimizer.end_at_rest = true;
}

int64_t NbvPlanner::cacheKey(const Vec3& p_W) const {
  const double inv = 1.0 / config_.nbvp.cache_resolution_m;
  const int64_t x = static_cast<int64_t>(std::floor(p_W.x() * inv)) + (1 << 20);
  const int64_t y = static_cast<int64_t>(std::floor(p_W.y() * inv)) + (1 << 20);
  const int64_t z = static_cast<int64_t>(std::floor(p_W.z() * inv)) + (1 << 20);
  return (x << 42) | (y << 21) | z;
}

StageTimes NbvPlanner::onMapUpdate(const map::OccupancyMap& map, const Box3& updated_box_W) {
  // NBVP has no frontiers (its decisions use its own gain only): skip the frontier stage, which
  // took about 45 % of an office run's wall time.
  if (method_ == Method::kNbvp) return {};
  const frontier::FrontierUpdate u = finder_.update(map, updated_box_W);
  StageTimes t{{"frontier", u.detect_ms}, {"viewpoints", u.viewpoints_ms}};
  if (!updated_box_W.empty()) {
    // AEPlanner: a cached gain is stale once the map changed within sensor range of its point.
    Stopwatch sw;
    Box3 grown = updated_box_W;
    grown.min_m -= Vec3::Constant(fov_.max_range_m);
    grown.max_m += Vec3::Constant(fov_.max_range_m);
    for (auto it = cache_.begin(); it != cache_.end();) it = grown.contains(it->second.p_W) ? cache_.erase(it) : std::next(it);
    t["gain_cache"] = sw.elapsedMs();
  }
  return t;
}

bool NbvPlanner::wantsReplan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) {
  if (current == nullptr) return true;
  const ReplanConfig& r = config_.replan;
  if (current->endTimeS() - state.t_s - kStampToleranceS < r.end_threshold_s) return true;
  const double horizon = std::min(current->endTimeS(), state.t_s + r.safety_horizon_s);
  return !forEachTime(state.t_s, horizon, 0.05,
                      [&](double t) { return motion::isTraversable(map, map.worldToIndex(current->sample(t).p_W)); });
}

GainOptions NbvPlanner::gainOptions(const map::OccupancyMap& map) const {
  GainOptions o;
  o.yaw_samples = config_.nbvp.yaw_samples;
  o.step_voxels = config_.nbvp.gain_step_voxels;
  o.max_unknown_voxels = std::max(1, static_cast<int>(std::lround(config_.nbvp.gain_unknown_depth_m / map.resolution())));
  o.lattice_offset = lattice_offset_;
  return o;
}

ViewGain NbvPlanner::gainAt(const map::OccupancyMap& map, const Vec3& p_W) {
  if (method_ == Method::kAeplanner) {
    auto it = cache_.find(cacheKey(p_W));
    if (it != cache_.end() && (it->second.p_W - p_W).norm() <= config_.nbvp.cache_resolution_m) return it->second.gain;
  }
  ++gain_evaluations_;
  GainOptions o = gainOptions(map);
  ViewGain g = evaluateViewGain(map, fov_, p_W, o);
  // Near the threshold the lattice estimate is recounted on every voxel: the maximum of many noisy
  // estimates is biased high (it kept exhausted runs alive) and a low one could end a run early.
  const double min_gain = config_.nbvp.min_gain_m3, f = config_.nbvp.exact_recount_factor;
  if (o.step_voxels > 1 && g.gain_m3 >= min_gain / f && g.gain_m3 < min_gain * f) {
    o.step_voxels = 1;
    o.lattice_offset = Vec3i::Zero();
    g = evaluateViewGain(map, fov_, p_W, o);
    ++exact_recounts_;
  }
  if (method_ == Method::kAeplanner) cache_[cacheKey(p_W)] = {p_W, g};
  return g;
}

bool NbvPlanner::addNode(const map::OccupancyMap& map, std::vector<RrtNode>* tree, int parent, const Vec3& p_W) {
  const RrtNode& par = (*tree)[parent];
  if (!motion::isTraversable(map, map.worldToIndex(p_W))) return false;
  // Edges stay in traversable space; from the root (the vehicle may sit inside the inflation of an
  // obstacle seen late) an edge may first leave the inflation outwards, as A*'s start escape.
  motion::EscapeCheck escape(map, parent == 0 ? config_.astar.start_escape_radius_m : 0.0);
  bool started = false;
  const bool clear = traverseVoxels(map.mapBox().min_m, map.resolution(), par.p_W, p_W, [&](const Vec3i& v) {
    const Vec3 c = started ? map.indexToWorld(v) : par.p_W;
    started = true;
    return escape.next(c);
  });
  if (!clear) return false;
  RrtNode n;
  n.p_W = p_W;
  n.parent = parent;
  const ViewGain g = gainAt(map, p_W);
  n.gain_m3 = g.gain_m3;
  n.yaw_rad = g.yaw_rad;
  n.cost_m = par.cost_m + (p_W - par.p_W).norm();
  n.score = par.score + n.gain_m3 * std::exp(-config_.nbvp.degressive_coeff * n.cost_m);  // NBVP's branch gain
  tree->push_back(n);
  return true;
}

std::vector<RrtNode> NbvPlanner::growTree(const map::OccupancyMap& map, const Vec3& root_W, double root_yaw_rad) {
  const NbvpConfig& c = config_.nbvp;
  std::vector<RrtNode> tree;
  RrtNode root;
  root.p_W = root_W;
  root.yaw_rad = root_yaw_rad;
  tree.push_back(root);
  // The rest of the previous best branch, as long as it stays connected in free space.
  int parent = 0;
  for (const Vec3& p : kept_branch_) {
    if (!addNode(map, &tree, parent, p)) break;
    parent = static_cast<int>(tree.size()) - 1;
  }
  const Box3& box = map.explorationBox();
  const Vec3 lo = box.min_m + Vec3::Constant(c.sample_margin_m);
  const Vec3 hi = (box.max_m - Vec3::Constant(c.sample_margin_m)).cwiseMax(lo);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(lo.z(), hi.z());
  auto bestGain = [&] {
    double g = 0.0;
    for (size_t i = 1; i < tree.size(); ++i) g = std::max(g, tree[i].gain_m3);
    return g;
  };
  double best_gain = bestGain();
  const int max_attempts = 20 * c.cutoff_nodes;
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    const int n = static_cast<int>(tree.size());
    if (n >= c.cutoff_nodes || (n >= c.initial_nodes && best_gain >= c.min_gain_m3)) break;
    const Vec3 q(ux(rng_), uy(rng_), uz(rng_));
    int nearest = 0;
    double best_d = 1e30;
    for (int i = 0; i < n; ++i) {
      const double d = (tree[i].p_W - q).squaredNorm();
      if (d < best_d) {
        best_d = d;
        nearest = i;
      }
    }
    Vec3 dir = q - tree[nearest].p_W;
    const double len = dir.norm();
    if (len < 1e-3) continue;
    if (len > c.extension_range_m) dir *= c.extension_range_m / len;
    if (addNode(map, &tree, nearest, tree[nearest].p_W + dir)) best_gain = std::max(best_gain, tree.back().gain_m3);
  }
  return tree;
}

bool NbvPlanner::globalGoal(const map::OccupancyMap& map, const Vec3& start_W, GlobalGoal* goal, std::string* why) {
  const NbvpConfig& c = config_.nbvp;
  struct Candidate {
    Vec3 p_W;
    double yaw_rad;
    double gain_m3;
    int64_t cache_key;      // cached point, or -1
    uint64_t frontier_uid;  // frontier viewpoint, or 0
  };
  std::vector<Candidate> candidates;
  for (const auto& [key, e] : cache_)
    if (e.gain.gain_m3 >= c.min_gain_m3 && (e.p_W - start_W).norm() > 0.5)
      candidates.push_back({e.p_W, e.gain.yaw_rad, e.gain.gain_m3, key, 0});
  // Frontier viewpoints count with their own (truncated) gain: a cluster whose unknown side no
  // pose can see has none and does not keep the exploration alive.
  for (const auto& f : finder_.frontiers()) {
    const auto& vp = f.viewpoints.front();
    const ViewGain g = gainAt(map, vp.p_W);
    if (g.gain_m3 >= c.min_gain_m3) candidates.push_back({vp.p_W, g.yaw_rad, g.gain_m3, -1, f.uid});
  }
  if (candidates.empty()) {
    if (why) *why = "no cached point or frontier viewpoint with gain >= " + std::to_string(c.min_gain_m3) + " m3";
    return false;
  }
  // Path lengths to all candidates from one Dijkstra search (A* per candidate costs a full search
  // of the reachable space for each unreachable one). The search stops once no unsettled
  // candidate can beat the best score: the path is never shorter than the search radius.
  double max_gain = 0.0;
  std::vector<Vec3> goals_W;
  for (const auto& k : candidates) {
    max_gain = std::max(max_gain, k.gain_m3);
    goals_W.push_back(k.p_W);
  }
  double best_score = -1.0;
  int best = -1;
  std::vector<double> lengths;
  const bool searched_all = gridPathLengths(
      map, start_W, goals_W, config_.astar.start_escape_radius_m, &lengths,
      [&](int g, double length) {
        const double score = candidates[g].gain_m3 * std::exp(-c.degressive_coeff * length);
        if (score > best_score) {
          best_score = score;
          best = g;
        }
      },
      [&](double radius) { return best >= 0 && max_gain * std::exp(-c.degressive_coeff * radius) <= best_score; });
  // Candidates the exhausted search never reached are not reachable through known free space:
  // forget the cached points; park the frontiers until their cells change (they then come back as
  // new clusters).
  if (searched_all)
    for (size_t i = 0; i < candidates.size(); ++i)
      if (!std::isfinite(lengths[i])) dropGlobalCandidate(candidates[i].cache_key, candidates[i].frontier_uid);
  if (best < 0) {
    if (why) *why = "no path to any of " + std::to_string(candidates.size()) + " global candidates (dropped)";
    return false;
  }
  const Candidate& k = candidates[best];
  *goal = {k.p_W, k.yaw_rad, k.cache_key, k.frontier_uid};
  return true;
}

void NbvPlanner::dropGlobalCandidate(int64_t cache_key, uint64_t frontier_uid) {
  if (cache_key >= 0) cache_.erase(cache_key);
  if (frontier_uid != 0) finder_.deactivate(frontier_uid);
}

PlanResult NbvPlanner::plan(const map::OccupancyMap& map, const VehicleState& state, const Trajectory* current) {
  PlanResult result;
  Stopwatch sw_total;
  finder_.deactivateReached(state.p_W, state.yaw_rad, config_.tour.min_candidate_dist_m, 20.0 * M_PI / 180.0);
  result.frontier_count = frontierCount();
  // Start point: on the current trajectory, ahead by FUEL's start offset, or its end state when it
  // ends before that; at rest at its end point once the vehicle is past the end (it holds the end
  // point, while the B-spline's soft end condition may leave a small end velocity).
  MotionRequest req;
  req.start_time_s = state.t_s;
  req.p_W = state.p_W;
  req.v_W = state.v_W;
  req.a_W = state.a_W;
  req.yaw_rad = state.yaw_rad;
  req.yaw_rate_radps = state.yaw_rate_radps;
  if (current != nullptr) {
    // FUEL's offset, grown when planning takes longer (a late plan is dropped; see the policy).
    const double t_start =
        state.t_s + std::max(config_.replan.start_offset_s, config_.replan.rho * last_planning_time_s_);
    if (t_start < current->endTimeS()) {
      const TrajectoryPoint s = current->sample(t_start);
      req.start_time_s = t_start;
      req.p_W = s.p_W;
      req.v_W = s.v_W;
      req.a_W = s.a_W;
      req.yaw_rad = s.yaw_rad;
      req.yaw_rate_radps = s.yaw_rate_radps;
    } else {
      const TrajectoryPoint s = current->sample(current->endTimeS());
      const bool moving = state.t_s < current->endTimeS();
      req.start_time_s = std::max(state.t_s, current->endTimeS());
      req.p_W = s.p_W;
      req.v_W = moving ? s.v_W : Vec3::Zero();
      req.a_W = moving ? s.a_W : Vec3::Zero();
      req.yaw_rad = s.yaw_rad;
      req.yaw_rate_radps = moving ? s.yaw_rate_radps : 0.0;
    }
  }

  Stopwatch sw;
  std::uniform_int_distribution<int> off(0, config_.nbvp.gain_step_voxels - 1);
  lattice_offset_ = Vec3i(off(rng_), off(rng_), off(rng_));
  const std::vector<RrtNode> tree = growTree(map, req.p_W, req.yaw_rad);
  int best = -1;
  double best_gain = 0.0;
  for (size_t i = 1; i < tree.size(); ++i) {
    best_gain = std::max(best_gain, tree[i].gain_m3);
    if (best < 0 || tree[i].score > tree[best].score) best = static_cast<int>(i);
  }
  result.stage_ms["tree"] = sw.elapsedMs();

  const bool exhausted = best < 0 || best_gain < config_.nbvp.min_gain_m3;
  kept_branch_.clear();
  GlobalGoal global_goal;
  if (exhausted) {
    std::ostringstream os;
    os << name() << ": best gain " << best_gain << " m3 < " << config_.nbvp.min_gain_m3 << " m3 after " << tree.size()
       << " nodes";
    std::string why;
    bool have_goal = false;
    if (method_ == Method::kAeplanner) {
      // AEPlanner's global step: the best reachable cached point or frontier viewpoint.
      Stopwatch sw_global;
      have_goal = globalGoal(map, req.p_W, &global_goal, &why);
      result.stage_ms["global"] = sw_global.elapsedMs();
      if (have_goal) {
        req.goal_W = global_goal.p_W;
        req.goal_yaw_rad = global_goal.yaw_rad;
      } else {
        os << "; global step: " << why;
      }
    }
    if (!have_goal) {
      // NBVP has no global step. Either way: complete after exhausted_iterations such
      // iterations in a row; until then try again (a new random tree after the retry interval).
      const bool done = exhaustion_.record(true);
      result.stage_ms["total"] = sw_total.elapsedMs();
      result.status = done ? PlanStatus::kNoFrontier : PlanStatus::kFailed;
      result.message = (done ? "exploration complete: " : "") + os.str() + " (" + std::to_string(exhaustion_.streak()) +
                       " of " + std::to_string(config_.nbvp.exhausted_iterations) + " exhausted iterations in a row)";
      return result;
    }
    exhaustion_.record(false);
  } else {
    exhaustion_.record(false);
    // Fly the first edge of the best branch; keep the rest for the next tree.
    std::vector<int> branch;
    for (int i = best; i > 0; i = tree[i].parent) branch.push_back(i);
    std::reverse(branch.begin(), branch.end());
    const RrtNode& first = tree[branch.front()];
    req.goal_W = first.p_W;
    req.goal_yaw_rad = first.yaw_rad;
    for (size_t i = 1; i < branch.size(); ++i) kept_branch_.push_back(tree[branch[i]].p_W);
  }

  req.two_stage_heading = false;
  const motion::MapEnv env(map);
  MotionOutcome m = planMotion(map, env, req, config_.motion, config_.astar, config_.heading);
  for (const auto& [k, v] : m.stage_ms) result.stage_ms[k] = v;
  result.stage_ms["total"] = sw_total.elapsedMs();
  if (m.status != MotionStatus::kOk) {
    kept_branch_.clear();
    // A global goal the motion stage cannot reach is not chosen again and again.
    dropGlobalCandidate(global_goal.cache_key, global_goal.frontier_uid);
    result.status = m.status == MotionStatus::kNoGuidePath ? PlanStatus::kNoPath : PlanStatus::kFailed;
    result.message = m.message;
    return result;
  }
  result.trajectory = m.trajectory;
  result.status = PlanStatus::kOk;
  return result;
}

}  // namespace faep::planner
