// The tour above a cluster count (the hierarchical idea of TARE's and FALCON's planners): an exact-cost
// ATSP over the clusters nearest by the first row's estimate, a coarse ATSP over xy grid regions
// of the others, appended region by region after the fine part's open path.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/tour/atsp.h"

namespace faep::tour {

struct HierarchyConfig {
  // The hierarchical tour replaces the full ATSP when more than this many clusters are active;
  // 0 = never (the full ATSP at every size).
  int min_clusters = 70;
  // Clusters in the fine ATSP (exact path costs): the ones with the smallest first-row estimates.
  int fine_clusters = 24;
  // Side of the coarse tour's square xy regions (m).
  double region_m = 10.0;
  // Kicks of the coarse ATSP's iterated local search, in one run (0 = the tour's own ATSP
  // settings). The coarse order decides nothing the vehicle does (the next viewpoint and the
  // refinement come from the fine part, solved on its own): it is the drawn tour. On 144 regions
  // 10 kicks take about 0.5 ms, 100 about 3 ms, 600 in 2 runs 27 ms (bench BM_HierarchicalTourCity).
  int coarse_kicks = 10;
  // Kicks of the fine ATSP, in one run (0 = the tour's own ATSP settings, as below the threshold:
  // 600 kicks in 2 runs). Its 25 nodes need far fewer: 200 kicks take about a third of the time.
  int fine_kicks = 200;

  bool IsValid(std::string* why) const;
};

struct HierarchicalTour {
  bool ok = false;
  std::string message;
  std::vector<int> order;  // every cluster once (indices into the input), fine part first
  int fine = 0;            // clusters in the fine part
  int regions = 0;         // regions of the coarse part
  double coarse_ms = 0.0;  // regions and the coarse ATSP
  double fine_ms = 0.0;    // the fine ATSP (the matrix callback not included)
};

// Indices of the k smallest estimates (ties: the lower index), returned in increasing index order so
// that with k >= n the fine matrix is the full one, row for row.
std::vector<int> selectFine(const std::vector<double>& row0_estimate, int k);

// The straight distance between two regions' member sets (indices into p_W): the least distance
// between members when the regions' cells are neighbours, else the gap between the members'
// bounding boxes (a lower bound of it, in O(|a| + |b|): regions far apart rank by their boxes).
double regionGap(const std::vector<Vec3>& p_W, const std::vector<int>& a, const std::vector<int>& b, bool neighbours);

// The coarse part: the clusters `rest` (indices into p_W) grouped by xy cell of side region_m,
// regions ordered by an open ATSP from the vehicle (to a region: the least of its members'
// row-0 estimates; between regions: regionGap / v_max, neighbours = cells within one step in x
// and y), members
// of a region chained nearest-neighbour first. Returns the regions in order, each its members
// (unordered: the chain depends on where the fine part ends).
std::vector<std::vector<int>> coarseRegions(const std::vector<Vec3>& p_W, const std::vector<double>& row0_estimate,
                                            const std::vector<int>& rest, double region_m, double v_max_mps,
                                            const AtspConfig& atsp, std::string* why);

// The whole tour. p_W: each cluster's tour viewpoint; row0_estimate: a cheap first-row cost per
// cluster; fine_matrix(fine) returns FUEL Eq. (5)-(6)'s (|fine|+1)^2 matrix over those clusters
// (node 0 the vehicle, column 0 zero): the fine part is its open path (FUEL's, ending anywhere);
// the coarse regions follow, each chained nearest first from where the tour is.
HierarchicalTour solveHierarchicalTour(const std::vector<Vec3>& p_W, const std::vector<double>& row0_estimate,
                                       double v_max_mps, const HierarchyConfig& config, const AtspConfig& atsp,
                                       const std::function<Eigen::MatrixXd(const std::vector<int>&)>& fine_matrix);

}  // namespace faep::tour
