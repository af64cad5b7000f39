// Incremental frontier detection and clustering (FUEL's FIS), viewpoint sampling and coverage.
#include "faep/frontier/frontier_finder.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "faep/common/timing.h"
#include "faep/common/voxel_ray.h"

namespace faep::frontier {

using map::Occupancy;
using map::OccupancyMap;

bool FrontierConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (cluster_min_voxels < 0) os << "frontier.cluster_min_voxels = " << cluster_min_voxels << " must be >= 0";
  else if (!(cluster_size_xy_m > 0)) os << "frontier.cluster_size_xy_m = " << cluster_size_xy_m << " must be > 0";
  else if (ignore_below_m < 0) os << "frontier.ignore_below_m = " << ignore_below_m << " must be >= 0";
  else if (search_margin_xy_m < 0 || search_margin_z_m < 0) os << "frontier.search_margin_xy_m/search_margin_z_m must be >= 0";
  else if (!(downsample_leaf_m > 0)) os << "frontier.downsample_leaf_m = " << downsample_leaf_m << " must be > 0";
  else if (!(candidate_rmin_m > 0) || candidate_rmax_m < candidate_rmin_m)
    os << "frontier.candidate_rmin_m = " << candidate_rmin_m << ", candidate_rmax_m = " << candidate_rmax_m
       << " must satisfy 0 < rmin <= rmax";
  else if (candidate_rnum < 0 || candidate_rnum > 20) os << "frontier.candidate_rnum = " << candidate_rnum << " must be in [0, 20]";
  else if (!(candidate_dphi_deg >= 1 && candidate_dphi_deg <= 180)) os << "frontier.candidate_dphi_deg = " << candidate_dphi_deg << " must be in [1, 180]";
  else if (min_candidate_clearance_m < 0) os << "frontier.min_candidate_clearance_m = " << min_candidate_clearance_m << " must be >= 0";
  else if (min_visib_num < 0) os << "frontier.min_visib_num = " << min_visib_num << " must be >= 0";
  else if (fallback_min_visib_num < 0 || fallback_min_visib_num > min_visib_num)
    os << "frontier.fallback_min_visib_num = " << fallback_min_visib_num << " must be in [0, min_visib_num = " << min_visib_num << "]";
  else if (!(weak_min_unknown_m3 >= 0)) os << "frontier.weak_min_unknown_m3 = " << weak_min_unknown_m3 << " must be >= 0";
  else if (!(min_view_finish_fraction > 0 && min_view_finish_fraction <= 1))
    os << "frontier.min_view_finish_fraction = " << min_view_finish_fraction << " must be in (0, 1]";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

FrontierFinder::FrontierFinder(const FrontierConfig& config, const sensing::FovModel& fov) : config_(config), fov_(fov) {}

void FrontierFinder::ensureFlags(const OccupancyMap& map) {
  // The map's layout: sparse flags pages only where clusters were grown (the city's box is 144 M voxels).
  const size_t n = static_cast<size_t>(map.sizeVoxels().prod());
  const bool sparse = map.config().layout == map::MapLayout::kSparse;
  if (flag_.size() != n || flag_.sparse() != sparse) flag_.reset(n, sparse ? kSparseFlagPageBits : 0);
}

static const Vec3i kNeighbours6[6] = {Vec3i(1, 0, 0),  Vec3i(-1, 0, 0), Vec3i(0, 1, 0),
                                      Vec3i(0, -1, 0), Vec3i(0, 0, 1),  Vec3i(0, 0, -1)};

bool FrontierFinder::isFrontierCell(const OccupancyMap& map, const Vec3i& idx) const {
  if (!map.isInBox(idx) || map.occupancy(idx) != Occupancy::kFree) return false;
  if (map.indexToWorld(idx).z() < map.explorationBox().min_m.z() + config_.ignore_below_m) return false;
  for (const Vec3i& d : kNeighbours6) {
    const Vec3i nb = idx + d;
    if (map.isInBox(nb) && map.occupancy(nb) == Occupancy::kUnknown) return true;
  }
  return false;
}

bool FrontierFinder::changed(const OccupancyMap& map, const Frontier& f) const {
  for (const Vec3i& c : f.cells)
    if (!isFrontierCell(map, c)) return true;
  return false;
}

void FrontierFinder::clearFlags(const OccupancyMap& map, const Frontier& f) {
  for (const Vec3i& c : f.cells) flag_.clear(map.linearIndex(c));
}

static bool overlaps(const Box3& a, const Box3& b) {
  return !a.empty() && !b.empty() && (a.min_m.array() <= b.max_m.array()).all() &&
         (b.min_m.array() <= a.max_m.array()).all();
}

void FrontierFinder::computeInfo(const OccupancyMap& map, Frontier* f) const {
  f->mean_W.setZero();
  f->box_W = Box3::Empty();
  for (const Vec3i& c : f->cells) {
    const Vec3 p = map.indexToWorld(c);
    f->mean_W += p;
    f->box_W.expand(p);
  }
  if (!f->cells.empty()) f->mean_W /= static_cast<double>(f->cells.size());
  // Voxel-grid down-sampling: centroid per leaf, leaves in a deterministic (sorted) order.
  std::map<std::array<int, 3>, std::pair<Vec3, int>> leaves;
  const double inv = 1.0 / config_.downsample_leaf_m;
  for (const Vec3i& c : f->cells) {
    const Vec3 p = map.indexToWorld(c);
    const std::array<int, 3> key{static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                                 static_cast<int>(std::floor(p.z() * inv))};
    auto& e = leaves[key];
    if (e.second == 0) e.first.setZero();
    e.first += p;
    e.second += 1;
  }
  f->filtered_W.clear();
  f->filtered_W.reserve(leaves.size());
  for (const auto& [key, e] : leaves) f->filtered_W.push_back(e.first / e.second);
}

void FrontierFinder::splitRecursive(const OccupancyMap& map, Frontier f, std::vector<Frontier>* out) const {
  bool too_large = false;
  for (const Vec3& p : f.filtered_W) {
    if ((p - f.mean_W).head<2>().norm() > config_.cluster_size_xy_m) {
      too_large = true;
      break;
    }
  }
  if (!too_large || f.cells.size() < 2) {
    out->push_back(std::move(f));
    return;
  }
  // Principal axis of the 2-D covariance of the down-sampled cells.
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const Vec3& p : f.filtered_W) {
    const Eigen::Vector2d d = (p - f.mean_W).head<2>();
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d axis = eig.eigenvectors().col(1);  // largest eigenvalue
  Frontier a, b;
  for (const Vec3i& c : f.cells) {
    const Eigen::Vector2d d = (map.indexToWorld(c) - f.mean_W).head<2>();
    (d.dot(axis) >= 0 ? a : b).cells.push_back(c);
  }
  if (a.cells.empty() || b.cells.empty()) {
    out->push_back(std::move(f));
    return;
  }
  computeInfo(map, &a);
  computeInfo(map, &b);
  splitRecursive(map, std::move(a), out);
  splitRecursive(map, std::move(b), out);
}

FrontierUpdate FrontierFinder::update(const OccupancyMap& map, const Box3& updated_box_W) {
  ensureFlags(map);
  FrontierUpdate result;
  if (updated_box_W.empty()) return result;
  Stopwatch sw;

  // 1. Remove clusters touched by the update whose cells are no longer all frontier. Their cells
  // seed the search below as well as the box: a cluster the update cut in two can keep a part that
  // lies outside the search box and no longer touches it, and that part is still frontier.
  std::vector<Vec3i> reseed;
  auto prune = [&](std::vector<Frontier>& list) {
    std::vector<Frontier> kept;
    kept.reserve(list.size());
    for (Frontier& f : list) {
      if (overlaps(f.box_W, updated_box_W) && changed(map, f)) {
        clearFlags(map, f);
        reseed.insert(reseed.end(), f.cells.begin(), f.cells.end());
        result.removed_uids.push_back(f.uid);
      } else {
        kept.push_back(std::move(f));
      }
    }
    list.swap(kept);
  };
  prune(frontiers_);
  prune(dormant_);

  // 2. Search the grown box for unflagged frontier cells and grow clusters over 26-neighbours.
  Box3 search = updated_box_W;
  const Vec3 margin(config_.search_margin_xy_m, config_.search_margin_xy_m, config_.search_margin_z_m);
  search.min_m = (search.min_m - margin).cwiseMax(map.explorationBox().min_m);
  search.max_m = (search.max_m + margin).cwiseMin(map.explorationBox().max_m);
  // An update outside the exploration box searches nothing, but may still rule out viewpoints (3.).
  const Vec3i lo = map.worldToIndex(search.min_m);
  const Vec3i hi = search.empty() ? Vec3i(lo - Vec3i::Ones()) : map.worldToIndex(search.max_m);

  std::vector<Frontier> new_clusters;
  std::vector<size_t> visited_small;  // cells of dropped clusters, unflagged after the pass
  std::vector<Vec3i> queue;
  auto grow = [&](const Vec3i& seed) {
    if (flag_.get(map.linearIndex(seed)) || !isFrontierCell(map, seed)) return;
    Frontier f;
    queue.clear();
    queue.push_back(seed);
    flag_.set(map.linearIndex(seed));
    for (size_t head = 0; head < queue.size(); ++head) {
      const Vec3i cur = queue[head];
      f.cells.push_back(cur);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const Vec3i nb = cur + Vec3i(dx, dy, dz);
            if (!map.isInMap(nb)) continue;
            const size_t nb_lin = map.linearIndex(nb);
            if (flag_.get(nb_lin) || !isFrontierCell(map, nb)) continue;
            flag_.set(nb_lin);
            queue.push_back(nb);
          }
    }
    if (static_cast<int>(f.cells.size()) > config_.cluster_min_voxels) {
      computeInfo(map, &f);
      splitRecursive(map, std::move(f), &new_clusters);
    } else {
      for (const Vec3i& c : f.cells) visited_small.push_back(map.linearIndex(c));
    }
  };
  for (int x = lo.x(); x <= hi.x(); ++x) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const Vec3i seed(x, y, z);
        if (!map.isInMap(seed)) continue;
        ++result.cells_scanned;
        // What grow() tests first, by linear index: a voxel in a cluster or not known free seeds none.
        const size_t lin = map.linearIndex(seed);
        if (flag_.get(lin) || !map.isFreeLinear(lin)) continue;
        grow(seed);
      }
    }
  }
  for (const Vec3i& c : reseed) grow(c);
  for (size_t i : visited_small) flag_.clear(i);
  result.detect_ms = sw.elapsedMs();
  sw.restart();

  // 3. Viewpoints the map has ruled out since they were sampled. A viewpoint is sampled in known
  // free space clear of the obstacle inflation, but a cluster keeps its viewpoints for as long as
  // its own cells stay frontier, and an obstacle seen later on or next to a viewpoint makes it a
  // goal no search can reach. The planners fly to one viewpoint per cluster (the first one far
  // enough from the vehicle, not necessarily the best) and set a cluster aside as unreachable
  // after a few failed searches, so one stale viewpoint could drop a cluster that the others
  // reach; the last cluster dropped so ends the exploration as no_frontier with much of the map
  // unknown. Such a cluster is renewed: viewpoints sampled again on the current map, a new uid
  // (caches key on the uid, and the unreachable count was about the old viewpoints), dormant when
  // none is left. Only voxels inside the updated box changed, so only viewpoints within the
  // inflation radius of it need a look. (Unknown-clearance is not checked again: a known voxel
  // never becomes unknown.)
  Box3 vp_box = updated_box_W;
  const Vec3 vp_margin = Vec3::Constant((map.inflationRadiusVoxels() + 1) * map.resolution());
  vp_box.min_m -= vp_margin;
  vp_box.max_m += vp_margin;
  auto ruledOut = [&](const Viewpoint& vp) {
    if (!vp_box.contains(vp.p_W)) return false;
    const Vec3i idx = map.worldToIndex(vp.p_W);
    return map.occupancy(idx) != Occupancy::kFree || map.isInflatedOccupied(idx);
  };
  std::vector<Frontier> renewed;
  {
    std::vector<Frontier> kept;
    kept.reserve(frontiers_.size());
    for (Frontier& f : frontiers_) {
      if (std::any_of(f.viewpoints.begin(), f.viewpoints.end(), ruledOut)) renewed.push_back(std::move(f));
      else kept.push_back(std::move(f));
    }
    frontiers_.swap(kept);
  }
  for (Frontier& f : renewed) {
    result.removed_uids.push_back(f.uid);
    unreachable_.erase(f.uid);
  }
  // The renewed clusters go through the same step as the new ones (their cells stay flagged).
  new_clusters.insert(new_clusters.begin(), std::make_move_iterator(renewed.begin()),
                      std::make_move_iterator(renewed.end()));

  // 4. Viewpoints for the new (and renewed) clusters; those without any go dormant.
  const uint64_t first_new_uid = next_uid_;
  for (Frontier& f : new_clusters) {
    f.uid = next_uid_++;
    f.viewpoints = chooseViewpoints(map, f);
    f.sampled_at = map.classChanges();
    if (f.viewpoints.empty()) {
      dormant_.push_back(std::move(f));
    } else {
      result.added_uids.push_back(f.uid);
      frontiers_.push_back(std::move(f));
    }
  }

  // 5. A cluster that had no viewpoint when it was found keeps its cells while the
  // space around it gets mapped, and would never come back. Where the update reached its
  // candidates' ring (and the lines of sight from there), sample again. Clusters set aside by
  // deactivate() (the dormant ones that have viewpoints) stay.
  // Sampling reads the map only inside the ring (candidates, their clearance, lines of sight to the
  // cells) plus the unknown region next to the cells, which only shrinks; so a cluster none of whose
  // ring voxels changed class (or inflation: the ring grown by the inflation radius) since it was
  // last sampled would get none again and is skipped.
  const double reach = config_.candidate_rmax_m + config_.min_candidate_clearance_m;
  const double change_margin = (map.inflationRadiusVoxels() + 2) * map.resolution();
  std::vector<Frontier> still_dormant;
  still_dormant.reserve(dormant_.size());
  for (Frontier& f : dormant_) {
    Box3 ring = f.box_W;
    ring.min_m.array() -= reach;
    ring.max_m.array() += reach;
    Box3 near = ring;
    near.min_m.array() -= change_margin;
    near.max_m.array() += change_margin;
    if (f.uid >= first_new_uid || !f.viewpoints.empty() || !overlaps(ring, updated_box_W) ||
        !map.changedSince(near, f.sampled_at)) {
      still_dormant.push_back(std::move(f));
      continue;
    }
    f.sampled_at = map.classChanges();
    ++result.dormant_sampled;
    std::vector<Viewpoint> vps = chooseViewpoints(map, f);
    if (vps.empty()) {
      still_dormant.push_back(std::move(f));
      continue;
    }
    // Back as a new cluster: caches keyed on the uid must not keep its old (empty) viewpoints.
    result.removed_uids.push_back(f.uid);
    f.uid = next_uid_++;
    f.viewpoints = std::move(vps);
    result.added_uids.push_back(f.uid);
    frontiers_.push_back(std::move(f));
  }
  dormant_.swap(still_dormant);
  result.viewpoints_ms = sw.elapsedMs();
  return result;
}

std::vector<Viewpoint> FrontierFinder::chooseViewpoints(const OccupancyMap& map, const Frontier& f) const {
  std::vector<Viewpoint> weak;
  std::vector<Viewpoint> vps = sampleViewpoints(map, f, &weak);
  if (vps.empty() && !weak.empty() && bordersUnknownVolume(map, f)) vps.swap(weak);
  return vps;
}

bool FrontierFinder::bordersUnknownVolume(const OccupancyMap& map, const Frontier& f) const {
  const double voxel_m3 = std::pow(map.resolution(), 3);
  const size_t need = static_cast<size_t>(std::ceil(config_.weak_min_unknown_m3 / voxel_m3));
  if (need == 0) return true;
  const double floor_z = map.explorationBox().min_m.z() + config_.ignore_below_m;
  auto open = [&](const Vec3i& idx) {
    return map.isInBox(idx) && map.occupancy(idx) == Occupancy::kUnknown && map.indexToWorld(idx).z() >= floor_z;
  };
  // Breadth-first over 6-connected unknown voxels from the cluster's unknown neighbours, stopped as
  // soon as the region is large enough.
  std::set<size_t> seen;
  std::vector<Vec3i> queue;
  for (const Vec3i& c : f.cells)
    for (const Vec3i& d : kNeighbours6) {
      const Vec3i nb = c + d;
      if (open(nb) && seen.insert(map.linearIndex(nb)).second) queue.push_back(nb);
    }
  for (size_t head = 0; head < queue.size() && seen.size() < need; ++head)
    for (const Vec3i& d : kNeighbours6) {
      const Vec3i nb = queue[head] + d;
      if (open(nb) && seen.insert(map.linearIndex(nb)).second) queue.push_back(nb);
    }
  return seen.size() >= need;
}

const Frontier* FrontierFinder::find(uint64_t uid) const {
  for (const Frontier& f : frontiers_)
    if (f.uid == uid) return &f;
  for (const Frontier& f : dormant_)
    if (f.uid == uid) return &f;
  return nullptr;
}

bool FrontierFinder::deactivate(uint64_t uid) {
  for (auto it = frontiers_.begin(); it != frontiers_.end(); ++it) {
    if (it->uid != uid) continue;
    dormant_.push_back(std::move(*it));
    frontiers_.erase(it);
    return true;
  }
  return false;
}

bool FrontierFinder::noteUnreachable(uint64_t uid, int max_failures) {
  if (++unreachable_[uid] < max_failures) return false;
  unreachable_.erase(uid);
  return deactivate(uid);
}

int FrontierFinder::deactivateReached(const Vec3& p_W, double yaw_rad, double min_dist_m, double yaw_tol_rad) {
  std::vector<uint64_t> reached;
  for (const Frontier& f : frontiers_) {
    bool all_near = true;
    for (const Viewpoint& vp : f.viewpoints) all_near = all_near && (vp.p_W - p_W).norm() <= min_dist_m;
    if (all_near && angleDistance(f.viewpoints.front().yaw_rad, yaw_rad) <= yaw_tol_rad) reached.push_back(f.uid);
  }
  for (uint64_t uid : reached) deactivate(uid);
  return static_cast<int>(reached.size());
}

// Whether the cluster has lost at least min_view_finish_fraction of its cells.
static bool lostFraction(const FrontierFinder& finder, const OccupancyMap& map, const Frontier& f, double fraction) {
  int lost = 0;
  const int need = static_cast<int>(std::ceil(fraction * f.cells.size()));
  for (const Vec3i& c : f.cells) {
    if (!finder.isFrontierCell(map, c) && ++lost >= need) return true;
  }
  return false;
}

bool FrontierFinder::isCovered(const OccupancyMap& map, uint64_t uid) const {
  const Frontier* f = find(uid);
  if (f == nullptr) return true;  // removed: its cells changed
  return lostFraction(*this, map, *f, config_.min_view_finish_fraction);
}

bool FrontierFinder::isAnyCovered(const OccupancyMap& map, const Box3& updated_box_W) const {
  if (updated_box_W.empty()) return false;
  // A cell changes with its 6-neighbours: grow the updated box by one voxel.
  Box3 grown = updated_box_W;
  grown.min_m.array() -= map.resolution();
  grown.max_m.array() += map.resolution();
  for (const std::vector<Frontier>* list : {&frontiers_, &dormant_})
    for (const Frontier& f : *list)
      if (overlaps(f.box_W, grown) && lostFraction(*this, map, f, config_.min_view_finish_fraction)) return true;
  return false;
}

int FrontierFinder::countVisible(const OccupancyMap& map, const Vec3& p_W, double yaw_rad,
                                 const std::vector<Vec3>& cells_W) const {
  int visible = 0;
  const Vec3& origin = map.mapBox().min_m;
  for (const Vec3& c : cells_W) {
    if (!fov_.inside(p_W, yaw_rad, c)) continue;
    const Vec3i cell_idx = map.worldToIndex(c);
    const bool clear = traverseVoxels(origin, map.resolution(), c, p_W, [&](const Vec3i& idx) {
      if (idx == cell_idx) return true;
      if (!map.isInMap(idx)) return false;
      return map.occupancy(idx) != Occupancy::kUnknown && !map.isInflatedOccupied(idx);
    });
    if (clear) ++visible;
  }
  return visible;
}

std::vector<Viewpoint> FrontierFinder::sampleViewpoints(const OccupancyMap& map, const Frontier& f,
                                                        std::vector<Viewpoint>* weak_out) const {
  std::vector<Viewpoint> out, weak;
  const double res = map.resolution();
  const int clear_xy = static_cast<int>(std::ceil(config_.min_candidate_clearance_m / res));
  auto nearUnknown = [&](const Vec3i& c) {
    for (int dx = -clear_xy; dx <= clear_xy; ++dx)
      for (int dy = -clear_xy; dy <= clear_xy; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Vec3i nb = c + Vec3i(dx, dy, dz);
          if (!map.isInMap(nb) || map.occupancy(nb) == Occupancy::kUnknown) return true;
        }
    return false;
  };
  const double dphi = config_.candidate_dphi_deg * M_PI / 180.0;
  const int n_phi = std::max(1, static_cast<int>(std::round(2.0 * M_PI / dphi)));
  for (int ri = 0; ri <= config_.candidate_rnum; ++ri) {
    const double r = config_.candidate_rnum == 0
                         ? config_.candidate_rmin_m
                         : config_.candidate_rmin_m +
                               ri * (config_.candidate_rmax_m - config_.candidate_rmin_m) / config_.candidate_rnum;
    for (int pi = 0; pi < n_phi; ++pi) {
      const double phi = -M_PI + pi * dphi;
      const Vec3 p = f.mean_W + r * Vec3(std::cos(phi), std::sin(phi), 0.0);
      if (!map.isInBox(p)) continue;
      const Vec3i idx = map.worldToIndex(p);
      if (map.occupancy(idx) != Occupancy::kFree || map.isInflatedOccupied(idx) || nearUnknown(idx)) continue;
      // Yaw: circular mean of the bearings to the down-sampled cells.
      double s = 0, c = 0;
      for (const Vec3& q : f.filtered_W) {
        const double bearing = std::atan2(q.y() - p.y(), q.x() - p.x());
        s += std::sin(bearing);
        c += std::cos(bearing);
      }
      const double yaw = std::atan2(s, c);
      const int visible = countVisible(map, p, yaw, f.filtered_W);
      if (visible > config_.min_visib_num) out.push_back({p, yaw, visible});
      else if (visible > config_.fallback_min_visib_num) weak.push_back({p, yaw, visible});
    }
  }
  auto best_first = [](const Viewpoint& a, const Viewpoint& b) { return a.visible_cells > b.visible_cells; };
  std::stable_sort(out.begin(), out.end(), best_first);
  if (weak_out != nullptr) {
    std::stable_sort(weak.begin(), weak.end(), best_first);
    weak_out->swap(weak);
  }
  return out;
}

}  // namespace faep::frontier
