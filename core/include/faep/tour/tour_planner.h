// Global exploration planning: the ATSP over frontier clusters (FUEL's flight-level costs, with
// FAEP's frontier-level terms in the first row; above a cluster count the hierarchical tour), an
// incremental pairwise-cost cache, and FUEL's local refinement over the next few clusters' viewpoints.
#pragma once

#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "faep/common/timing.h"
#include "faep/frontier/frontier_finder.h"
#include "faep/map/occupancy_map.h"
#include "faep/tour/atsp.h"
#include "faep/tour/hierarchical_tour.h"

namespace faep::tour {

struct TourConfig {
  // FAEP Eq. (2) weights: motion consistency w_c, edge priority w_b, small-area priority w_f.
  double w_c = 1.5;
  double w_b = 0.3;
  double w_f = 0.3;
  // Switches of FAEP's frontier-level terms (only the faep planner uses them).
  bool edge_priority = true;
  bool small_area_priority = true;
  // Row 0 with the public FAEP code's rules (publicCodeEdgeTerm, publicCodeSmallAreaBonus) in
  // place of Eq. (1)-(2)'s terms; a variant for measurement, not the paper.
  bool public_code_rules = false;
  // FUEL's code form of the flight-level cost (consistencyInsideMax) in row 0 and in the local
  // refinement's first layer, instead of the papers' t_lb + w_c c_c.
  bool consistency_inside_max = false;
  // FAEP Eq. (1): an axis whose box range is below B_min is left out of d_kmin. The paper states
  // B_min = (15, 15, 10) m ("three times the sensor's maximum range on each axis"); 3 x 4.5 m =
  // 13.5 m and 3 x the camera's vertical reach (6.75 m) are the values that sentence derives.
  // On the scenes here both leave out z (2-3 m high) and keep x and y (m).
  double b_min_xy_m = 15.0;
  double b_min_z_m = 10.0;
  // Bottom ray (bottomRayDepth): the frontier's own free cells at the ray's start do not stop it
  // (off: the first free voxel does, so an oblique ray gets h_k = 0.1 m).
  bool bottom_ray_pass_start_free = true;
  // Bottom ray: only viewpoints closer than d_thr_m to the vehicle get one; rays stop at h_max_m.
  // The paper leaves both open; 3 m each matches the public FAEP code's 3 m "near" band and its
  // 2.9 m march, and keeps the bonus local: a pocket the camera cannot see into from 3 m away
  // (4.5 m range minus the viewpoint's 1.5-2.5 m standoff) is one that needs a dedicated visit.
  double d_thr_m = 3.0;
  double h_max_m = 3.0;
  // Row 0 uses per cluster the best viewpoint farther than this from the vehicle (FUEL) (m).
  double min_candidate_dist_m = 0.75;
  // Local refinement (FUEL): the first refined_num clusters of the tour, stopping past
  // refined_radius_m once two are taken; up to top_view_num viewpoints each with coverage above
  // max_decay x the best one.
  bool refine_local = true;
  int refined_num = 7;
  double refined_radius_m = 5.0;
  int top_view_num = 15;
  double max_decay = 0.8;
  // Pairwise path lengths: A* on nodes every pair_step_voxels voxels with this expansion budget and
  // heuristic weight (> 1: greedy, FUEL's pair search uses 10000 at 0.4 m with 1 ms); a failed
  // search costs the straight distance plus pair_fail_penalty_m. These lengths only rank clusters.
  int pair_step_voxels = 3;
  // 400 expansions take about 0.2 ms (FUEL bounds each search by 1 ms). A pair that needs more is
  // far apart by path, and the fallback ranks it as far; on the office 1000 expansions gave the
  // same flights on seeds 1 and 2 at 1.5x the cost_matrix time.
  int pair_max_expansions = 400;
  double pair_lambda_heu = 10.0;
  double pair_fail_penalty_m = 100.0;
  // Local refinement evaluates hundreds of edges per plan. Edges from the vehicle to the first
  // layer get a short A* (this budget; 0 = none) when not in sight; edges between viewpoints are
  // straight when in sight, else refine_detour_factor x the straight distance (FUEL bounds its
  // searches there by 1 ms each; without a bound the refinement dominated the replan).
  int refine_max_expansions = 300;
  double refine_detour_factor = 1.5;
  // Threads for the new pairs' and the first row's path searches (independent; the costs do not
  // depend on the number of threads). 1 = FUEL's single thread.
  int search_threads = 2;
  // Above hierarchy.min_clusters active clusters: the hierarchical tour (hierarchical_tour.h); only
  // its fine clusters get path searches (the first row's and the pairs'), the others straight-line
  // estimates. The office and outdoor scenes stay below the default threshold.
  HierarchyConfig hierarchy;
  // The ATSP solver. The default is deterministic (no time limit; iteration caps).
  AtspConfig atsp = [] {
    AtspConfig c;
    c.time_limit_ms = 0;
    c.max_iterations = 600;
    c.max_restarts = 2;
    return c;
  }();

  bool IsValid(std::string* why) const;
};

// Current motion state as the tour sees it (V_0 and v_0 of the paper).
struct TourState {
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  double yaw_rad = 0.0;
};

struct TourDecision {
  bool ok = false;
  std::string message;
  uint64_t target_uid = 0;
  frontier::Viewpoint next;               // the viewpoint to fly to
  std::vector<uint64_t> order;            // the global tour (cluster uids)
  std::vector<frontier::Viewpoint> refined;  // refined viewpoints along the local part of the tour
  StageTimes stage_ms;                    // cost_matrix, tour, refine
};

class TourPlanner {
 public:
  TourPlanner(const TourConfig& config, double v_max_mps, double yaw_rate_max_radps, bool faep_terms);

  // Keeps the pairwise cost cache in step with the finder: forgets removed clusters, searches the
  // pairs that involve new ones. Returns the time spent (ms). plan() calls it first (as FUEL updates
  // its cost matrix when it plans), so clusters that come and go between plans cost nothing; a
  // hierarchical plan searches only the missing pairs among its fine clusters.
  double updateCosts(const map::OccupancyMap& map, const frontier::FrontierFinder& finder);
  TourDecision plan(const map::OccupancyMap& map, const frontier::FrontierFinder& finder, const TourState& state);

  // Cost between two viewpoints with the given velocity at the first (FUEL's computeCost):
  // t_lb + w_c c_c (the consistency term only when v is non-zero).
  double viewpointCost(const map::OccupancyMap& map, const Vec3& p1, double yaw1, const Vec3& v1, const Vec3& p2,
                       double yaw2, bool local = false) const;
  // Path length between two points: straight when in sight, else A*, else straight + penalty.
  double pathLength(const map::OccupancyMap& map, const Vec3& a_W, const Vec3& b_W) const;
  // The same with the refinement's small budget.
  double localPathLength(const map::OccupancyMap& map, const Vec3& a_W, const Vec3& b_W) const;
  // The full (N+1)^2 matrix for the given clusters, FUEL Eq. (5)-(6) with FAEP Eq. (2) in row 0.
  Eigen::MatrixXd costMatrix(const map::OccupancyMap& map, const std::vector<const frontier::Frontier*>& clusters,
                             const TourState& state) const;
  // Row 0 entry for one cluster (FAEP Eq. (2) when the FAEP terms are on, else FUEL's).
  double firstRowEntry(const map::OccupancyMap& map, const frontier::Frontier& f, const TourState& state) const;
  // The same with the straight distance for the path length: never above firstRowEntry (a path is
  // never shorter than the straight line, and the cost grows with the length); no search.
  double firstRowEstimate(const map::OccupancyMap& map, const frontier::Frontier& f, const TourState& state) const;

  const TourConfig& config() const { return config_; }
  size_t cachedPairs() const { return pair_cost_.size(); }

 private:
  double firstRow(const map::OccupancyMap& map, const frontier::Frontier& f, const TourState& state,
                  bool straight) const;
  void forgetRemoved(const frontier::FrontierFinder& finder);
  // Searches the pairs among `clusters` not in the cache yet.
  void searchMissingPairs(const map::OccupancyMap& map, const std::vector<const frontier::Frontier*>& clusters);
  // The order of `clusters` by the hierarchical tour; fills d's stage times; false (d.message) on failure.
  bool hierarchicalOrder(const map::OccupancyMap& map, const frontier::FrontierFinder& finder,
                         const std::vector<const frontier::Frontier*>& clusters, const TourState& state,
                         TourDecision* d, std::vector<const frontier::Frontier*>* ordered);
  const frontier::Viewpoint& topViewpoint(const frontier::Frontier& f, const Vec3& p0) const;
  // The flight-level cost of a move with consistency angle c_c: the papers' t_lb + w_c c_c, or
  // FUEL's code form with consistency_inside_max.
  double flightCost(double length_m, double yaw_from_rad, double yaw_to_rad, double c_c_rad) const;
  // FUEL Eq. (5): M(k1, k2) = M(k2, k1) = t_lb between the clusters' top viewpoints.
  double pairCost(const map::OccupancyMap& map, const frontier::Frontier& a, const frontier::Frontier& b) const;
  std::vector<frontier::Viewpoint> refineLocal(const map::OccupancyMap& map,
                                               const std::vector<const frontier::Frontier*>& ordered,
                                               const TourState& state) const;

  TourConfig config_;
  double v_max_mps_;
  double yaw_rate_max_radps_;
  bool faep_terms_;
  struct PairHash {
    size_t operator()(const std::pair<uint64_t, uint64_t>& k) const {
      return std::hash<uint64_t>()(k.first * 0x9E3779B97F4A7C15ull ^ k.second);
    }
  };
  // Caches a pair's cost and indexes it under both uids (forgetRemoved erases by uid).
  void storePair(uint64_t a, uint64_t b, double cost);
  std::unordered_map<std::pair<uint64_t, uint64_t>, double, PairHash> pair_cost_;  // (uid_a, uid_b), a < b -> t_lb
  std::unordered_map<uint64_t, std::vector<uint64_t>> partners_;  // uid -> uids it has (had) a cached pair with
  std::vector<uint64_t> live_uids_;  // sorted: the clusters at the last forgetRemoved
};

}  // namespace faep::tour
