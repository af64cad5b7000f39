// The hierarchical tour (hierarchical_tour.h): fine set selection, coarse regions, the joined order
// against the full ATSP on random instances.
#include "faep/tour/hierarchical_tour.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

using faep::Vec3;
using namespace faep::tour;

namespace {

constexpr double kV = 2.0;  // m/s

struct Instance {
  Vec3 p0 = Vec3::Zero();
  std::vector<Vec3> p_W;
  std::vector<double> row0;
};

// n viewpoints uniform in a side x side square at 1 m height; straight-line costs (a metric instance).
Instance randomInstance(int n, double side, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  Instance in;
  in.p0 = Vec3(u(rng), u(rng), 1.0);
  for (int i = 0; i < n; ++i) {
    in.p_W.emplace_back(u(rng), u(rng), 1.0);
    in.row0.push_back((in.p_W.back() - in.p0).norm() / kV);
  }
  return in;
}

// FUEL Eq. (5)-(6) over the given clusters: row 0 from the vehicle, column 0 zero.
Eigen::MatrixXd matrixOf(const Instance& in, const std::vector<int>& idx) {
  const int n = static_cast<int>(idx.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int a = 0; a < n; ++a) {
    m(0, a + 1) = in.row0[idx[a]];
    for (int b = 0; b < n; ++b)
      if (a != b) m(a + 1, b + 1) = (in.p_W[idx[a]] - in.p_W[idx[b]]).norm() / kV;
  }
  return m;
}

std::vector<int> allOf(const Instance& in) {
  std::vector<int> idx(in.p_W.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  return idx;
}

AtspConfig deterministicAtsp() {
  AtspConfig c;
  c.time_limit_ms = 0;
  c.max_iterations = 600;
  c.max_restarts = 2;
  return c;
}

}  // namespace

TEST(HierarchicalTour, SelectFineKeepsTheSmallestEstimatesInIndexOrder) {
  EXPECT_EQ(selectFine({5, 1, 4, 1, 3}, 3), (std::vector<int>{1, 3, 4}));
  EXPECT_EQ(selectFine({5, 1, 4, 1, 3}, 1), (std::vector<int>{1}));  // a tie goes to the lower index
  EXPECT_EQ(selectFine({5, 1, 4}, 10), (std::vector<int>{0, 1, 2}));
}

TEST(HierarchicalTour, CoarseRegionsGroupByCellAndStartNearTheVehicle) {
  // Three 10 m cells along x; the vehicle's estimates make the far cell (x in [20, 30)) cheapest.
  const std::vector<Vec3> p{{1, 1, 1}, {2, 3, 1}, {11, 1, 1}, {12, 2, 1}, {21, 1, 1}, {25, 5, 1}};
  const std::vector<double> row0{9, 9, 5, 5, 1, 2};
  std::string why;
  const auto regions = coarseRegions(p, row0, {0, 1, 2, 3, 4, 5}, 10.0, kV, deterministicAtsp(), &why);
  ASSERT_EQ(regions.size(), 3u) << why;
  EXPECT_EQ(regions[0], (std::vector<int>{4, 5}));  // cheapest from the vehicle
  EXPECT_EQ(regions[1], (std::vector<int>{2, 3}));  // then the neighbouring cell
  EXPECT_EQ(regions[2], (std::vector<int>{0, 1}));
}

// Neighbouring regions: the least member distance; others: the gap of the members' boxes, which
// never exceeds that distance.
TEST(HierarchicalTour, RegionGapIsExactForNeighboursAndALowerBoundOtherwise) {
  const std::vector<Vec3> p{{0, 0, 1}, {3, 4, 1}, {6, 8, 1}, {9, 0, 1}, {12, 4, 2}};
  EXPECT_DOUBLE_EQ(regionGap(p, {0, 1}, {2}, true), 5.0);          // (3,4) to (6,8)
  EXPECT_DOUBLE_EQ(regionGap(p, {0, 1}, {3, 4}, true), std::sqrt(52.0));  // (3,4) to (9,0)
  // Boxes [0,3]x[0,4]x1 and [9,12]x[0,4]x[1,2]: gap 6 in x only.
  EXPECT_DOUBLE_EQ(regionGap(p, {0, 1}, {3, 4}, false), 6.0);
  EXPECT_DOUBLE_EQ(regionGap(p, {0, 2}, {1}, false), 0.0);  // (3,4) inside the other's box
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 30.0);
  std::vector<Vec3> q;
  for (int i = 0; i < 60; ++i) q.emplace_back(u(rng), u(rng), u(rng) / 3);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<int> a, b;
    for (int i = 0; i < 60; ++i) ((rng() % 3 == 0) ? a : b).push_back(i);
    if (a.empty() || b.empty()) continue;
    EXPECT_LE(regionGap(q, a, b, false), regionGap(q, a, b, true) + 1e-12);
  }
}

TEST(HierarchicalTour, WithEveryClusterFineItIsTheFullAtsp) {
  const Instance in = randomInstance(30, 60.0, 7);
  HierarchyConfig h;
  h.fine_clusters = 40;  // >= n: no coarse part
  h.fine_kicks = 0;       // and the full ATSP's solver settings
  const HierarchicalTour t = solveHierarchicalTour(in.p_W, in.row0, kV, h, deterministicAtsp(),
                                                   [&](const std::vector<int>& fine) { return matrixOf(in, fine); });
  ASSERT_TRUE(t.ok) << t.message;
  EXPECT_EQ(t.regions, 0);
  const AtspResult full = solveAtsp(matrixOf(in, allOf(in)), AtspMode::kOpenPathFromFirst, deterministicAtsp());
  std::vector<int> expected;
  for (size_t k = 1; k < full.tour.size(); ++k) expected.push_back(full.tour[k] - 1);
  EXPECT_EQ(t.order, expected);
}

// Above the fine size, on uniform random instances (120 clusters in 100 x 100 m, the city's count
// after 120 s): each cluster once, the fine part first, and the open path's cost (on the full
// straight-line matrix) at most 1.2 x the full ATSP's (1.14 at worst on these five).
TEST(HierarchicalTour, CostWithinAFactorOfTheFullAtsp) {
  HierarchyConfig h;  // defaults: 24 fine clusters, 10 m regions
  double worst = 0.0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Instance in = randomInstance(120, 100.0, seed);
    std::vector<int> fine_asked;
    const HierarchicalTour t = solveHierarchicalTour(in.p_W, in.row0, kV, h, deterministicAtsp(),
                                                     [&](const std::vector<int>& fine) {
                                                       fine_asked = fine;
                                                       return matrixOf(in, fine);
                                                     });
    ASSERT_TRUE(t.ok) << t.message;
    ASSERT_EQ(t.order.size(), in.p_W.size());
    EXPECT_EQ(std::set<int>(t.order.begin(), t.order.end()).size(), in.p_W.size());
    EXPECT_EQ(t.fine, h.fine_clusters);
    EXPECT_EQ(fine_asked.size(), static_cast<size_t>(h.fine_clusters));  // the matrix asked only for them
    EXPECT_EQ(std::set<int>(t.order.begin(), t.order.begin() + t.fine), std::set<int>(fine_asked.begin(), fine_asked.end()));
    EXPECT_GT(t.regions, 1);
    const Eigen::MatrixXd full_m = matrixOf(in, allOf(in));
    std::vector<int> tour{0};
    for (int i : t.order) tour.push_back(i + 1);
    const double hier = atspTourCost(full_m, tour, AtspMode::kOpenPathFromFirst);
    const AtspResult full = solveAtsp(full_m, AtspMode::kOpenPathFromFirst, deterministicAtsp());
    ASSERT_TRUE(full.ok);
    worst = std::max(worst, hier / full.cost);
    EXPECT_LE(hier, 1.2 * full.cost) << "seed " << seed;
  }
  RecordProperty("worst_ratio", std::to_string(worst));
}

TEST(HierarchicalTour, ConfigErrorsNameTheField) {
  std::string why;
  HierarchyConfig h;
  EXPECT_TRUE(h.IsValid(&why));
  h.fine_clusters = 1;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.fine_clusters = 1"), std::string::npos) << why;
  h = HierarchyConfig{};
  h.min_clusters = -1;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.min_clusters = -1"), std::string::npos) << why;
  h = HierarchyConfig{};
  h.coarse_kicks = -1;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.coarse_kicks = -1 must be in [0, 100000]"), std::string::npos) << why;
  h = HierarchyConfig{};
  h.fine_kicks = 100001;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.fine_kicks = 100001 must be in [0, 100000]"), std::string::npos) << why;
  h = HierarchyConfig{};
  h.region_m = 0;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("tour.hierarchy.region_m = 0"), std::string::npos) << why;
}
