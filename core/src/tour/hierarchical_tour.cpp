// The hierarchical tour: fine set selection, coarse regions and their ATSP, the joined order.
#include "faep/tour/hierarchical_tour.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "faep/common/timing.h"

namespace faep::tour {

bool HierarchyConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (min_clusters < 0) os << "tour.hierarchy.min_clusters = " << min_clusters << " must be >= 0 (0 = never)";
  else if (fine_clusters < 2 || fine_clusters > 200)
    os << "tour.hierarchy.fine_clusters = " << fine_clusters << " must be in [2, 200]";
  else if (!(region_m > 0 && region_m <= 1000)) os << "tour.hierarchy.region_m = " << region_m << " must be in (0, 1000]";
  else if (coarse_kicks < 0 || coarse_kicks > 100000)
    os << "tour.hierarchy.coarse_kicks = " << coarse_kicks << " must be in [0, 100000] (0 = the tour's ATSP settings)";
  else if (fine_kicks < 0 || fine_kicks > 100000)
    os << "tour.hierarchy.fine_kicks = " << fine_kicks << " must be in [0, 100000] (0 = the tour's ATSP settings)";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

std::vector<int> selectFine(const std::vector<double>& row0_estimate, int k) {
  std::vector<int> idx(row0_estimate.size());
  std::iota(idx.begin(), idx.end(), 0);
  const size_t keep = std::min(idx.size(), static_cast<size_t>(std::max(0, k)));
  std::partial_sort(idx.begin(), idx.begin() + keep, idx.end(), [&](int a, int b) {
    return row0_estimate[a] < row0_estimate[b] || (row0_estimate[a] == row0_estimate[b] && a < b);
  });
  idx.resize(keep);
  std::sort(idx.begin(), idx.end());
  return idx;
}

namespace {

void memberBox(const std::vector<Vec3>& p_W, const std::vector<int>& m, Vec3* lo, Vec3* hi) {
  *lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (int i : m) {
    *lo = lo->cwiseMin(p_W[i]);
    *hi = hi->cwiseMax(p_W[i]);
  }
}

double boxGap(const Vec3& alo, const Vec3& ahi, const Vec3& blo, const Vec3& bhi) {
  return (blo - ahi).cwiseMax(alo - bhi).cwiseMax(Vec3::Zero()).norm();
}

// The tour's ATSP settings with `kicks` kicks in one run (kicks 0: unchanged).
AtspConfig withKicks(const AtspConfig& atsp, int kicks) {
  AtspConfig c = atsp;
  if (kicks > 0) {
    c.max_iterations = kicks;
    c.max_restarts = 1;
  }
  return c;
}

}  // namespace

double regionGap(const std::vector<Vec3>& p_W, const std::vector<int>& a, const std::vector<int>& b, bool neighbours) {
  if (neighbours) {
    double d2 = std::numeric_limits<double>::infinity();
    for (int i : a)
      for (int j : b) d2 = std::min(d2, (p_W[i] - p_W[j]).squaredNorm());
    return std::sqrt(d2);
  }
  Vec3 alo, ahi, blo, bhi;
  memberBox(p_W, a, &alo, &ahi);
  memberBox(p_W, b, &blo, &bhi);
  return boxGap(alo, ahi, blo, bhi);
}

std::vector<std::vector<int>> coarseRegions(const std::vector<Vec3>& p_W, const std::vector<double>& row0_estimate,
                                            const std::vector<int>& rest, double region_m, double v_max_mps,
                                            const AtspConfig& atsp, std::string* why) {
  // Regions keyed by their xy cell (a std::map: a deterministic order).
  std::map<std::pair<long, long>, std::vector<int>> cells;
  for (int i : rest)
    cells[{static_cast<long>(std::floor(p_W[i].x() / region_m)), static_cast<long>(std::floor(p_W[i].y() / region_m))}]
        .push_back(i);
  std::vector<std::vector<int>> regions;
  std::vector<std::pair<long, long>> keys;
  for (auto& [key, members] : cells) {
    keys.push_back(key);
    regions.push_back(std::move(members));
  }
  const int r = static_cast<int>(regions.size());
  if (r <= 1) return regions;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(r + 1, r + 1);
  std::vector<Vec3> lo(r), hi(r);  // the members' boxes, once per region
  for (int a = 0; a < r; ++a) memberBox(p_W, regions[a], &lo[a], &hi[a]);
  for (int a = 0; a < r; ++a) {
    double best = std::numeric_limits<double>::infinity();
    for (int i : regions[a]) best = std::min(best, row0_estimate[i]);
    m(0, a + 1) = best;
    for (int b = a + 1; b < r; ++b) {
      const bool neighbours =
          std::abs(keys[a].first - keys[b].first) <= 1 && std::abs(keys[a].second - keys[b].second) <= 1;
      const double gap = neighbours ? regionGap(p_W, regions[a], regions[b], true) : boxGap(lo[a], hi[a], lo[b], hi[b]);
      m(a + 1, b + 1) = m(b + 1, a + 1) = gap / v_max_mps;
    }
  }
  const AtspResult res = solveAtsp(m, AtspMode::kOpenPathFromFirst, atsp);
  if (!res.ok) {
    if (why) *why = "coarse ATSP failed: " + res.message;
    return {};
  }
  std::vector<std::vector<int>> ordered;
  for (size_t k = 1; k < res.tour.size(); ++k) ordered.push_back(std::move(regions[res.tour[k] - 1]));
  return ordered;
}

HierarchicalTour solveHierarchicalTour(const std::vector<Vec3>& p_W, const std::vector<double>& row0_estimate,
                                       double v_max_mps, const HierarchyConfig& config, const AtspConfig& atsp,
                                       const std::function<Eigen::MatrixXd(const std::vector<int>&)>& fine_matrix) {
  HierarchicalTour out;
  const int n = static_cast<int>(p_W.size());
  const std::vector<int> fine = selectFine(row0_estimate, config.fine_clusters);
  std::vector<char> in_fine(n, 0);
  for (int i : fine) in_fine[i] = 1;
  std::vector<int> rest;
  for (int i = 0; i < n; ++i)
    if (!in_fine[i]) rest.push_back(i);

  Stopwatch sw;
  std::string why;
  const std::vector<std::vector<int>> regions = coarseRegions(
      p_W, row0_estimate, rest, config.region_m, v_max_mps, withKicks(atsp, config.coarse_kicks), &why);
  if (!rest.empty() && regions.empty()) {
    out.message = why;
    return out;
  }
  out.coarse_ms = sw.elapsedMs();
  out.regions = static_cast<int>(regions.size());

  Eigen::MatrixXd m = fine_matrix(fine);
  sw.restart();
  // The fine part: FUEL's open path over the fine clusters, as below the threshold.
  const AtspResult res = solveAtsp(m, AtspMode::kOpenPathFromFirst, withKicks(atsp, config.fine_kicks));
  out.fine_ms = sw.elapsedMs();
  if (!res.ok) {
    out.message = "fine ATSP failed: " + res.message;
    return out;
  }
  for (size_t k = 1; k < res.tour.size(); ++k) out.order.push_back(fine[res.tour[k] - 1]);
  out.fine = static_cast<int>(out.order.size());
  // Each region's members nearest-neighbour first, from where the tour is.
  sw.restart();
  Vec3 at = out.order.empty() ? Vec3::Zero() : p_W[out.order.back()];
  for (std::vector<int> members : regions) {
    while (!members.empty()) {
      size_t best = 0;
      for (size_t k = 1; k < members.size(); ++k)
        if ((p_W[members[k]] - at).squaredNorm() < (p_W[members[best]] - at).squaredNorm()) best = k;
      out.order.push_back(members[best]);
      at = p_W[members[best]];
      members.erase(members.begin() + static_cast<long>(best));
    }
  }
  out.coarse_ms += sw.elapsedMs();
  out.ok = true;
  return out;
}

}  // namespace faep::tour
