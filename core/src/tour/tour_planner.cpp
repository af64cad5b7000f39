// Global tour over frontier clusters and local refinement.
#include "faep/tour/tour_planner.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>

#include "faep/common/parallel.h"
#include "faep/motion/astar.h"
#include "faep/tour/cost_terms.h"

namespace faep::tour {

bool TourConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (w_c < 0 || w_b < 0 || w_f < 0) os << "tour.w_c/w_b/w_f = " << w_c << "/" << w_b << "/" << w_f << " must be >= 0";
  else if (!(b_min_xy_m >= 0 && b_min_z_m >= 0)) os << "tour.b_min_xy_m/b_min_z_m must be >= 0";
  else if (!(d_thr_m >= 0)) os << "tour.d_thr_m = " << d_thr_m << " must be >= 0";
  else if (!(h_max_m > 0 && h_max_m <= 20)) os << "tour.h_max_m = " << h_max_m << " must be in (0, 20]";
  else if (!(min_candidate_dist_m >= 0)) os << "tour.min_candidate_dist_m = " << min_candidate_dist_m << " must be >= 0";
  else if (refined_num < 1 || refined_num > 20) os << "tour.refined_num = " << refined_num << " must be in [1, 20]";
  else if (!(refined_radius_m > 0)) os << "tour.refined_radius_m = " << refined_radius_m << " must be > 0";
  else if (top_view_num < 1 || top_view_num > 100) os << "tour.top_view_num = " << top_view_num << " must be in [1, 100]";
  else if (!(max_decay > 0 && max_decay <= 1)) os << "tour.max_decay = " << max_decay << " must be in (0, 1]";
  else if (pair_step_voxels < 1 || pair_step_voxels > 10) os << "tour.pair_step_voxels = " << pair_step_voxels << " must be in [1, 10]";
  else if (pair_max_expansions < 1) os << "tour.pair_max_expansions = " << pair_max_expansions << " must be >= 1";
  else if (!(pair_lambda_heu >= 1 && pair_lambda_heu <= 1e6)) os << "tour.pair_lambda_heu = " << pair_lambda_heu << " must be in [1, 1e6]";
  else if (refine_max_expansions < 0) os << "tour.refine_max_expansions = " << refine_max_expansions << " must be >= 0";
  else if (!(refine_detour_factor >= 1)) os << "tour.refine_detour_factor = " << refine_detour_factor << " must be >= 1";
  else if (!(pair_fail_penalty_m >= 0)) os << "tour.pair_fail_penalty_m = " << pair_fail_penalty_m << " must be >= 0";
  else if (search_threads < 1 || search_threads > 64) os << "tour.search_threads = " << search_threads << " must be in [1, 64]";
  if (!os.str().empty()) {
    if (why) *why = os.str();
    return false;
  }
  if (!hierarchy.IsValid(why)) return false;
  std::string atsp_why;
  if (!atsp.IsValid(&atsp_why)) {
    if (why) *why = "tour.atsp: " + atsp_why;
    return false;
  }
  return true;
}

TourPlanner::TourPlanner(const TourConfig& config, double v_max_mps, double yaw_rate_max_radps, bool faep_terms)
    : config_(config), v_max_mps_(v_max_mps), yaw_rate_max_radps_(yaw_rate_max_radps), faep_terms_(faep_terms) {}

double TourPlanner::pathLength(const map::OccupancyMap& map, const Vec3& a_W, const Vec3& b_W) const {
  if (motion::lineOfSight(map, a_W, b_W)) return (b_W - a_W).norm();
  motion::AstarConfig ac;
  ac.step_voxels = config_.pair_step_voxels;
  ac.max_expansions = config_.pair_max_expansions;
  ac.lambda_heu = config_.pair_lambda_heu;
  const motion::PathResult r = motion::searchPath(map, a_W, b_W, ac);
  if (r.status == motion::SearchStatus::kFound) return r.length_m;
  return (b_W - a_W).norm() + config_.pair_fail_penalty_m;
}

double TourPlanner::localPathLength(const map::OccupancyMap& map, const Vec3& a_W, const Vec3& b_W) const {
  if (motion::lineOfSight(map, a_W, b_W)) return (b_W - a_W).norm();
  if (config_.refine_max_expansions == 0) return config_.refine_detour_factor * (b_W - a_W).norm();
  motion::AstarConfig ac;
  ac.step_voxels = config_.pair_step_voxels;
  ac.max_expansions = config_.refine_max_expansions;
  const motion::PathResult r = motion::searchPath(map, a_W, b_W, ac);
  if (r.status == motion::SearchStatus::kFound) return r.length_m;
  return config_.refine_detour_factor * (b_W - a_W).norm();
}

double TourPlanner::viewpointCost(const map::OccupancyMap& map, const Vec3& p1, double yaw1, const Vec3& v1,
                                  const Vec3& p2, double yaw2, bool local) const {
  const double len = local ? localPathLength(map, p1, p2) : pathLength(map, p1, p2);
  return flightCost(len, yaw1, yaw2, motionConsistency(p1, v1, p2));
}

double TourPlanner::flightCost(double length_m, double yaw_from_rad, double yaw_to_rad, double c_c_rad) const {
  if (config_.consistency_inside_max)
    return consistencyInsideMax(length_m, yaw_from_rad, yaw_to_rad, v_max_mps_, yaw_rate_max_radps_, config_.w_c, c_c_rad);
  return timeLowerBound(length_m, yaw_from_rad, yaw_to_rad, v_max_mps_, yaw_rate_max_radps_) + config_.w_c * c_c_rad;
}

double TourPlanner::updateCosts(const map::OccupancyMap& map, const frontier::FrontierFinder& finder) {
  Stopwatch sw;
  forgetRemoved(finder);
  std::vector<const frontier::Frontier*> all;
  for (const auto& f : finder.frontiers()) all.push_back(&f);
  searchMissingPairs(map, all);
  return sw.elapsedMs();
}

// Erases the pairs of the clusters gone since the last call, through the uid index (a full pass
// over the cache at every plan cost milliseconds with the city's thousands of clusters).
void TourPlanner::forgetRemoved(const frontier::FrontierFinder& finder) {
  std::vector<uint64_t> live;
  live.reserve(finder.frontiers().size());
  for (const auto& f : finder.frontiers()) live.push_back(f.uid);
  std::sort(live.begin(), live.end());
  std::vector<uint64_t> gone;
  std::set_difference(live_uids_.begin(), live_uids_.end(), live.begin(), live.end(), std::back_inserter(gone));
  live_uids_.swap(live);
  for (const uint64_t u : gone) {
    const auto it = partners_.find(u);
    if (it == partners_.end()) continue;
    for (const uint64_t v : it->second) pair_cost_.erase({std::min(u, v), std::max(u, v)});
    partners_.erase(it);
  }
}

void TourPlanner::storePair(uint64_t a, uint64_t b, double cost) {
  if (pair_cost_.emplace(std::make_pair(a, b), cost).second) {
    partners_[a].push_back(b);
    partners_[b].push_back(a);
  }
}

void TourPlanner::searchMissingPairs(const map::OccupancyMap& map,
                                     const std::vector<const frontier::Frontier*>& fs) {
  std::vector<std::pair<size_t, size_t>> missing;  // new pairs (i, j), uid_i < uid_j
  for (size_t i = 0; i < fs.size(); ++i)
    for (size_t j = 0; j < fs.size(); ++j)
      if (fs[i]->uid < fs[j]->uid && !pair_cost_.count({fs[i]->uid, fs[j]->uid})) missing.emplace_back(i, j);
  std::vector<double> costs(missing.size());
  parallelFor(missing.size(), config_.search_threads,
              [&](size_t k) { costs[k] = pairCost(map, *fs[missing[k].first], *fs[missing[k].second]); });
  for (size_t k = 0; k < missing.size(); ++k) storePair(fs[missing[k].first]->uid, fs[missing[k].second]->uid, costs[k]);
}

double TourPlanner::pairCost(const map::OccupancyMap& map, const frontier::Frontier& a,
                             const frontier::Frontier& b) const {
  const auto& va = a.viewpoints.front();
  const auto& vb = b.viewpoints.front();
  return timeLowerBound(pathLength(map, va.p_W, vb.p_W), va.yaw_rad, vb.yaw_rad, v_max_mps_, yaw_rate_max_radps_);
}

const frontier::Viewpoint& TourPlanner::topViewpoint(const frontier::Frontier& f, const Vec3& p0) const {
  for (const auto& vp : f.viewpoints)
    if ((vp.p_W - p0).norm() > config_.min_candidate_dist_m) return vp;
  return f.viewpoints.front();
}

double TourPlanner::firstRowEntry(const map::OccupancyMap& map, const frontier::Frontier& f,
                                  const TourState& state) const {
  return firstRow(map, f, state, false);
}

double TourPlanner::firstRowEstimate(const map::OccupancyMap& map, const frontier::Frontier& f,
                                     const TourState& state) const {
  return firstRow(map, f, state, true);
}

double TourPlanner::firstRow(const map::OccupancyMap& map, const frontier::Frontier& f, const TourState& state,
                             bool straight) const {
  const frontier::Viewpoint& vp = topViewpoint(f, state.p_W);
  const double length = straight ? (vp.p_W - state.p_W).norm() : pathLength(map, state.p_W, vp.p_W);
  // t_lb + w_c c_c (or FUEL's code form): the flight-level part of the row.
  const double flight = flightCost(length, state.yaw_rad, vp.yaw_rad, motionConsistency(state.p_W, state.v_W, vp.p_W));
  if (faep_terms_ && config_.public_code_rules) {
    const double d = (vp.p_W - state.p_W).norm();
    double c = flight + 0.5 * publicCodeEdgeTerm(f.mean_W, map.explorationBox(), d);
    if (d < 3.0) c -= publicCodeSmallAreaBonus(map, vp.p_W, f.mean_W);
    return c;
  }
  double d_kmin = 0.0, h_k = config_.h_max_m;
  if (faep_terms_ && config_.edge_priority)
    d_kmin = edgeDistance(f.mean_W, map.explorationBox(), Vec3(config_.b_min_xy_m, config_.b_min_xy_m, config_.b_min_z_m));
  if (faep_terms_ && config_.small_area_priority && (vp.p_W - state.p_W).norm() < config_.d_thr_m)
    h_k = bottomRayDepth(map, vp.p_W, f.mean_W, config_.h_max_m, config_.bottom_ray_pass_start_free);
  // FAEP Eq. (2), its t_lb + w_c c_c given as `flight` (c_c = 0 here); with both FAEP terms off
  // this is FUEL's row.
  return firstRowCost(flight, 0.0, d_kmin, h_k, config_.h_max_m, config_.w_c, config_.w_b, config_.w_f);
}

Eigen::MatrixXd TourPlanner::costMatrix(const map::OccupancyMap& map,
                                        const std::vector<const frontier::Frontier*>& clusters,
                                        const TourState& state) const {
  const int n = static_cast<int>(clusters.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);  // FUEL Eq. (6): M(k, 0) = 0
  parallelFor(static_cast<size_t>(n), config_.search_threads,
              [&](size_t k) { m(0, k + 1) = firstRowEntry(map, *clusters[k], state); });
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const uint64_t a = std::min(clusters[i]->uid, clusters[j]->uid), b = std::max(clusters[i]->uid, clusters[j]->uid);
      auto it = pair_cost_.find({a, b});
      const double c = it != pair_cost_.end() ? it->second : pairCost(map, *clusters[i], *clusters[j]);
      m(i + 1, j + 1) = m(j + 1, i + 1) = c;  // FUEL Eq. (5)
    }
  }
  return m;
}

std::vector<frontier::Viewpoint> TourPlanner::refineLocal(const map::OccupancyMap& map,
                                                          const std::vector<const frontier::Frontier*>& ordered,
                                                          const TourState& state) const {
  // Layers of candidate viewpoints.
  std::vector<std::vector<frontier::Viewpoint>> layers;
  for (const frontier::Frontier* f : ordered) {
    if (static_cast<int>(layers.size()) >= config_.refined_num) break;
    if (layers.size() >= 2 && (topViewpoint(*f, state.p_W).p_W - state.p_W).norm() > config_.refined_radius_m) break;
    std::vector<frontier::Viewpoint> vps;
    const int best = f->viewpoints.front().visible_cells;
    for (const auto& vp : f->viewpoints) {
      if (static_cast<int>(vps.size()) >= config_.top_view_num) break;
      if (vp.visible_cells <= config_.max_decay * best) break;  // sorted best first
      if ((vp.p_W - state.p_W).norm() > config_.min_candidate_dist_m) vps.push_back(vp);
    }
    if (vps.empty()) vps.push_back(topViewpoint(*f, state.p_W));
    layers.push_back(std::move(vps));
  }
  // The last layer keeps only its best viewpoint (FUEL).
  layers.back().resize(1);
  // Shortest path through the layered DAG (Dijkstra on a DAG = dynamic programming by layer).
  std::vector<std::vector<double>> cost(layers.size());
  std::vector<std::vector<int>> parent(layers.size());
  for (size_t i = 0; i < layers.size(); ++i) {
    cost[i].assign(layers[i].size(), std::numeric_limits<double>::infinity());
    parent[i].assign(layers[i].size(), -1);
    for (size_t j = 0; j < layers[i].size(); ++j) {
      const auto& to = layers[i][j];
      if (i == 0) {
        cost[0][j] = viewpointCost(map, state.p_W, state.yaw_rad, state.v_W, to.p_W, to.yaw_rad, true);
        continue;
      }
      for (size_t k = 0; k < layers[i - 1].size(); ++k) {
        const auto& from = layers[i - 1][k];
        // Between viewpoints: straight when in sight, else the detour factor (no search; these
        // edges are the bulk of the refinement's cost).
        const double len = motion::lineOfSight(map, from.p_W, to.p_W)
                               ? (to.p_W - from.p_W).norm()
                               : config_.refine_detour_factor * (to.p_W - from.p_W).norm();
        const double c = cost[i - 1][k] + timeLowerBound(len, from.yaw_rad, to.yaw_rad, v_max_mps_, yaw_rate_max_radps_);
        if (c < cost[i][j]) {
          cost[i][j] = c;
          parent[i][j] = static_cast<int>(k);
        }
      }
    }
  }
  std::vector<frontier::Viewpoint> out(layers.size());
  int j = 0;
  for (int i = static_cast<int>(layers.size()) - 1; i >= 0; --i) {
    out[i] = layers[i][j];
    j = parent[i][j];
  }
  return out;
}

bool TourPlanner::hierarchicalOrder(const map::OccupancyMap& map, const frontier::FrontierFinder& finder,
                                    const std::vector<const frontier::Frontier*>& clusters, const TourState& state,
                                    TourDecision* d, std::vector<const frontier::Frontier*>* ordered) {
  Stopwatch sw;
  forgetRemoved(finder);
  // Straight-line estimates pick the fine clusters and order the coarse regions.
  std::vector<Vec3> p_W;
  std::vector<double> row0;
  for (const frontier::Frontier* f : clusters) {
    p_W.push_back(f->viewpoints.front().p_W);  // the pair costs' viewpoint (pairCost)
    row0.push_back(firstRowEstimate(map, *f, state));
  }
  double matrix_ms = 0.0, pairs_ms = 0.0;
  auto fine_matrix = [&](const std::vector<int>& fine) {
    Stopwatch sw_fine;
    std::vector<const frontier::Frontier*> subset;
    for (int i : fine) subset.push_back(clusters[i]);
    searchMissingPairs(map, subset);
    pairs_ms = sw_fine.elapsedMs();
    Eigen::MatrixXd m = costMatrix(map, subset, state);
    matrix_ms = sw_fine.elapsedMs();
    return m;
  };
  const double estimates_ms = sw.elapsedMs();
  const HierarchicalTour h = solveHierarchicalTour(p_W, row0, v_max_mps_, config_.hierarchy, config_.atsp, fine_matrix);
  d->stage_ms["cost_matrix"] = estimates_ms + matrix_ms;
  d->stage_ms["cost_matrix.pairs"] = pairs_ms;
  d->stage_ms["tour"] = h.fine_ms + h.coarse_ms;
  d->stage_ms["tour.coarse"] = h.coarse_ms;  // present only in hierarchical plans
  if (config_.atsp.time_limit_ms > 0 && h.fine_ms > config_.atsp.time_limit_ms)
    d->stage_ms["budget_overrun.atsp"] = h.fine_ms - config_.atsp.time_limit_ms;
  if (!h.ok) {
    d->message = "hierarchical tour failed: " + h.message;
    return false;
  }
  for (int i : h.order) ordered->push_back(clusters[i]);
  return true;
}

TourDecision TourPlanner::plan(const map::OccupancyMap& map, const frontier::FrontierFinder& finder,
                               const TourState& state) {
  TourDecision d;
  std::vector<const frontier::Frontier*> clusters;
  for (const auto& f : finder.frontiers()) clusters.push_back(&f);
  if (clusters.empty()) {
    d.message = "no frontier";
    return d;
  }
  Stopwatch sw;
  std::vector<const frontier::Frontier*> ordered;
  const int min_clusters = config_.hierarchy.min_clusters;
  if (min_clusters > 0 && static_cast<int>(clusters.size()) > min_clusters) {
    if (!hierarchicalOrder(map, finder, clusters, state, &d, &ordered)) return d;
  } else if (const double update_ms = updateCosts(map, finder); clusters.size() == 1) {
    ordered = clusters;
    d.stage_ms["cost_matrix"] = update_ms;
    d.stage_ms["tour"] = 0.0;
  } else {
    const Eigen::MatrixXd m = costMatrix(map, clusters, state);
    d.stage_ms["cost_matrix"] = sw.elapsedMs();
    d.stage_ms["cost_matrix.pairs"] = update_ms;  // part of cost_matrix: the new pairs' searches
    sw.restart();
    const AtspResult r = solveAtsp(m, AtspMode::kOpenPathFromFirst, config_.atsp);
    d.stage_ms["tour"] = sw.elapsedMs();
    // Budget overruns (report.json budget_overruns): how far the solver ran past its time limit.
    if (config_.atsp.time_limit_ms > 0 && r.elapsed_ms > config_.atsp.time_limit_ms)
      d.stage_ms["budget_overrun.atsp"] = r.elapsed_ms - config_.atsp.time_limit_ms;
    if (!r.ok) {
      d.message = "ATSP failed: " + r.message;
      return d;
    }
    for (size_t i = 1; i < r.tour.size(); ++i) ordered.push_back(clusters[r.tour[i] - 1]);
  }
  for (const auto* f : ordered) d.order.push_back(f->uid);
  sw.restart();
  if (ordered.size() == 1) {
    // One cluster: the cheapest of its top viewpoints (FUEL).
    const frontier::Frontier& f = *ordered.front();
    const int best = f.viewpoints.front().visible_cells;
    double best_cost = std::numeric_limits<double>::infinity();
    for (const auto& vp : f.viewpoints) {
      if (vp.visible_cells <= config_.max_decay * best && best_cost < std::numeric_limits<double>::infinity()) break;
      const double c = viewpointCost(map, state.p_W, state.yaw_rad, state.v_W, vp.p_W, vp.yaw_rad);
      if (c < best_cost) {
        best_cost = c;
        d.next = vp;
      }
    }
    d.refined = {d.next};
  } else if (config_.refine_local) {
    d.refined = refineLocal(map, ordered, state);
    d.next = d.refined.front();
  } else {
    d.next = topViewpoint(*ordered.front(), state.p_W);
    d.refined = {d.next};
  }
  d.stage_ms["refine"] = sw.elapsedMs();
  d.target_uid = ordered.front()->uid;
  d.ok = true;
  return d;
}

}  // namespace faep::tour
