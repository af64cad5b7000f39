// The ATSP cost matrix of the tour planner (FUEL Eq. (5)-(6), FAEP Eq. (2)) on a hand-made map.
#include "faep/tour/tour_planner.h"

#include <gtest/gtest.h>

#include <set>

#include "faep/tour/cost_terms.h"

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::frontier::FrontierConfig;
using faep::frontier::FrontierFinder;
using faep::map::Occupancy;
using faep::map::OccupancyMap;
using namespace faep::tour;

namespace {

class TourPlannerTest : public ::testing::Test {
 protected:
  TourPlannerTest() {
    faep::map::MapConfig mc;
    mc.margin_m = 0.5;
    Box3 box;
    box.min_m = Vec3(0, 0, 0);
    box.max_m = Vec3(16, 8, 2);
    map_ = std::make_unique<OccupancyMap>(mc, box);
    // Known free for x < 4; unknown beyond: a frontier plane at x = 3.95 split into clusters.
    const Vec3i n = map_->sizeVoxels();
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z) {
          const Vec3i idx(x, y, z);
          if (map_->isInBox(idx) && map_->indexToWorld(idx).x() < 4.0) map_->setOccupancy(idx, Occupancy::kFree);
        }
    finder_ = std::make_unique<FrontierFinder>(FrontierConfig{}, faep::sensing::FovModel{});
    finder_->update(*map_, map_->explorationBox());
  }
  // A wall at x = 2.3 m from y = 0 to 6 m (a gap above), the finder updated.
  void addWall() {
    const Vec3i n = map_->sizeVoxels();
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z) {
          const Vec3i idx(x, y, z);
          const Vec3 p = map_->indexToWorld(idx);
          if (map_->isInBox(idx) && p.x() > 2.2 && p.x() < 2.4 && p.y() < 6.0) map_->setOccupancy(idx, Occupancy::kOccupied);
        }
    finder_->update(*map_, map_->explorationBox());
  }
  std::unique_ptr<OccupancyMap> map_;
  std::unique_ptr<FrontierFinder> finder_;
};

TEST_F(TourPlannerTest, MatrixHasFreeReturnAndSymmetricBlock) {
  ASSERT_GE(finder_->frontiers().size(), 2u);
  TourPlanner tour(TourConfig{}, 2.0, 1.0, /*faep_terms=*/false);
  tour.updateCosts(*map_, *finder_);
  std::vector<const faep::frontier::Frontier*> clusters;
  for (const auto& f : finder_->frontiers()) clusters.push_back(&f);
  const TourState state{Vec3(1, 4, 1), Vec3::Zero(), 0.0};
  const Eigen::MatrixXd m = tour.costMatrix(*map_, clusters, state);
  const int n = static_cast<int>(clusters.size());
  ASSERT_EQ(m.rows(), n + 1);
  for (int k = 0; k <= n; ++k) EXPECT_EQ(m(k, 0), 0.0);  // FUEL Eq. (6)
  for (int i = 1; i <= n; ++i)
    for (int j = 1; j <= n; ++j) EXPECT_DOUBLE_EQ(m(i, j), m(j, i));  // FUEL Eq. (5)
  // Between two viewpoints in open known space: t_lb = max(straight / 2 m/s, yaw change / 1 rad/s).
  const auto& a = clusters[0]->viewpoints.front();
  const auto& b = clusters[1]->viewpoints.front();
  EXPECT_NEAR(m(1, 2), timeLowerBound((a.p_W - b.p_W).norm(), a.yaw_rad, b.yaw_rad, 2.0, 1.0), 1e-9);
  EXPECT_EQ(tour.cachedPairs(), static_cast<size_t>(n * (n - 1) / 2));
}

// Clusters that vanish take their cached pairs with them, and only them: after half of the frontier
// plane moves on, the cache holds exactly the pairs among the current clusters, with the costs a
// new planner computes.
TEST_F(TourPlannerTest, RemovedClustersLeaveTheCacheExactly) {
  TourPlanner tour(TourConfig{}, 2.0, 1.0, /*faep_terms=*/false);
  tour.updateCosts(*map_, *finder_);
  const size_t n0 = finder_->frontiers().size();
  ASSERT_GE(n0, 2u);
  EXPECT_EQ(tour.cachedPairs(), n0 * (n0 - 1) / 2);
  std::set<uint64_t> before;
  for (const auto& f : finder_->frontiers()) before.insert(f.uid);
  const Vec3i n = map_->sizeVoxels();
  Box3 changed;
  changed.min_m = Vec3(3.5, 0, 0);
  changed.max_m = Vec3(8, 4, 2);
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) {
        const Vec3i idx(x, y, z);
        const Vec3 p = map_->indexToWorld(idx);
        if (map_->isInBox(idx) && p.x() < 8.0 && p.y() < 4.0) map_->setOccupancy(idx, Occupancy::kFree);
      }
  finder_->update(*map_, changed);
  const size_t n1 = finder_->frontiers().size();
  size_t kept = 0;
  for (const auto& f : finder_->frontiers()) kept += before.count(f.uid);
  ASSERT_GE(kept, 1u);       // some pairs must stay cached,
  ASSERT_LT(kept, n0);       // some clusters went,
  ASSERT_GT(n1, kept + 1);   // and new ones came, with pairs among themselves and with the kept
  tour.updateCosts(*map_, *finder_);
  EXPECT_EQ(tour.cachedPairs(), n1 * (n1 - 1) / 2);
  std::vector<const faep::frontier::Frontier*> clusters;
  for (const auto& f : finder_->frontiers()) clusters.push_back(&f);
  TourPlanner fresh(TourConfig{}, 2.0, 1.0, /*faep_terms=*/false);
  fresh.updateCosts(*map_, *finder_);
  const TourState state{Vec3(1, 4, 1), Vec3::Zero(), 0.0};
  EXPECT_TRUE(tour.costMatrix(*map_, clusters, state) == fresh.costMatrix(*map_, clusters, state));
}

TEST_F(TourPlannerTest, FaepRowZeroAddsEdgeAndBottomRayTerms) {
  TourConfig config;
  config.b_min_xy_m = 7.0;  // box 16 x 8 x 2: x and y count, z does not
  config.b_min_z_m = 6.75;
  TourPlanner fuel(config, 2.0, 1.0, false), faep(config, 2.0, 1.0, true);
  const TourState state{Vec3(2, 4, 1), Vec3::Zero(), 0.0};
  for (const auto& f : finder_->frontiers()) {
    const double d_kmin = edgeDistance(f.mean_W, map_->explorationBox(), Vec3(7.0, 7.0, 6.75));
    // Viewpoints within d_thr = 3 m of the vehicle get a bottom ray; beyond the plane everything is
    // unknown up to the box edge at x = 16, farther than h_max = 3 m: h_k = h_max, no bonus.
    const double expected = config.w_b * d_kmin;
    EXPECT_NEAR(faep.firstRowEntry(*map_, f, state) - fuel.firstRowEntry(*map_, f, state), expected, 1e-9);
  }
}

TEST_F(TourPlannerTest, PublicCodeRulesReplaceTheEquationTwoTerms) {
  TourConfig config;
  config.public_code_rules = true;
  TourPlanner fuel(config, 2.0, 1.0, false), faep(config, 2.0, 1.0, true);
  const TourState state{Vec3(2, 4, 1), Vec3::Zero(), 0.0};
  for (const auto& f : finder_->frontiers()) {
    // Unknown beyond the plane up to x = 16 and no obstacle: the march meets nothing, no bonus;
    // the row adds 0.5 x the edge term at the viewpoint's distance.
    // Row 0 uses the best viewpoint farther than min_candidate_dist from the vehicle.
    Vec3 vp = f.viewpoints.front().p_W;
    for (const auto& v : f.viewpoints)
      if ((v.p_W - state.p_W).norm() > config.min_candidate_dist_m) {
        vp = v.p_W;
        break;
      }
    const double d = (vp - state.p_W).norm();
    const double expected = 0.5 * publicCodeEdgeTerm(f.mean_W, map_->explorationBox(), d);
    EXPECT_NEAR(faep.firstRowEntry(*map_, f, state) - fuel.firstRowEntry(*map_, f, state), expected, 1e-9);
  }
}

TEST_F(TourPlannerTest, PairCostAndFreeReturnByHand) {
  // FAEP Eq. (5): M(k1, k2) = M(k2, k1) = t_lb(V_k1, V_k2), no consistency term (v = 0). In the
  // known free part, (1, 4, 1) and (3, 4, 1) see each other: length 2 m at 2 m/s = 1.0 s.
  TourPlanner tour(TourConfig{}, 2.0, 1.0, /*faep_terms=*/true);
  const Vec3 a(1, 4, 1), b(3, 4, 1);
  EXPECT_NEAR(tour.viewpointCost(*map_, a, 0.0, Vec3::Zero(), b, 0.5), 1.0, 1e-9);   // yaw 0.5 s < 1.0 s
  EXPECT_NEAR(tour.viewpointCost(*map_, a, 0.0, Vec3::Zero(), b, 2.0), 2.0, 1e-9);   // yaw 2 rad at 1 rad/s
  EXPECT_NEAR(tour.viewpointCost(*map_, b, 2.0, Vec3::Zero(), a, 0.0), 2.0, 1e-9);   // symmetric
  EXPECT_NEAR(tour.viewpointCost(*map_, a, 3.0, Vec3::Zero(), b, -3.0), 1.0, 1e-9);  // 0.28 rad the short way
  // The matrix block holds exactly these costs between the clusters' top viewpoints, both ways.
  tour.updateCosts(*map_, *finder_);
  std::vector<const faep::frontier::Frontier*> clusters;
  for (const auto& f : finder_->frontiers()) clusters.push_back(&f);
  ASSERT_GE(clusters.size(), 2u);
  const Eigen::MatrixXd m = tour.costMatrix(*map_, clusters, TourState{Vec3(1, 4, 1), Vec3(1, 0, 0), 0.0});
  const auto& va = clusters[0]->viewpoints.front();
  const auto& vb = clusters[1]->viewpoints.front();
  const double ab = tour.viewpointCost(*map_, va.p_W, va.yaw_rad, Vec3::Zero(), vb.p_W, vb.yaw_rad);
  EXPECT_NEAR(m(1, 2), ab, 1e-9);  // FAEP Eq. (5)
  EXPECT_NEAR(m(2, 1), ab, 1e-9);
  // FAEP Eq. (6): M(k, 0) = 0 for every k, the current state's row included (an open tour).
  for (int k = 0; k < m.rows(); ++k) EXPECT_EQ(m(k, 0), 0.0);
}

TEST_F(TourPlannerTest, PlanPicksAReachableViewpoint) {
  TourPlanner tour(TourConfig{}, 2.0, 1.0, true);
  tour.updateCosts(*map_, *finder_);
  const TourDecision d = tour.plan(*map_, *finder_, {Vec3(1, 4, 1), Vec3::Zero(), 0.0});
  ASSERT_TRUE(d.ok) << d.message;
  EXPECT_EQ(d.order.size(), finder_->frontiers().size());
  EXPECT_EQ(d.target_uid, d.order.front());
  EXPECT_LT(d.next.p_W.x(), 4.0);  // on the known side
  EXPECT_FALSE(d.refined.empty());
}

}  // namespace

// The pair and first-row searches run on tour.search_threads threads: the matrix must not depend
// on how many. A wall with a gap makes some of them real A* searches.
TEST_F(TourPlannerTest, MatrixDoesNotDependOnTheSearchThreads) {
  addWall();
  ASSERT_GE(finder_->frontiers().size(), 2u);
  std::vector<const faep::frontier::Frontier*> clusters;
  for (const auto& f : finder_->frontiers()) clusters.push_back(&f);
  // The vehicle behind the wall. The viewpoints are in front of it (the finder renews clusters
  // whose viewpoints the wall made inflated-occupied, and from behind it no frontier cell is seen).
  const TourState state{Vec3(1.5, 2, 1), Vec3::Zero(), 0.0};
  Eigen::MatrixXd ref;
  for (int threads : {1, 2, 5}) {
    TourConfig cfg;
    cfg.search_threads = threads;
    TourPlanner tour(cfg, 2.0, 1.0, /*faep_terms=*/true);
    tour.updateCosts(*map_, *finder_);
    const Eigen::MatrixXd m = tour.costMatrix(*map_, clusters, state);
    if (threads == 1) {
      ref = m;
      // A viewpoint in front of the wall is reached around its end at y = 6: far longer than straight.
      bool detour = false;
      for (size_t k = 0; k < clusters.size(); ++k) {
        const auto& vp = clusters[k]->viewpoints.front();
        if (vp.p_W.x() > 2.4 && vp.p_W.y() < 6.0 && m(0, k + 1) > (vp.p_W - state.p_W).norm() / 2.0 + 1.0) detour = true;
      }
      EXPECT_TRUE(detour);
      continue;
    }
    ASSERT_EQ(m.rows(), ref.rows());
    EXPECT_EQ((m - ref).cwiseAbs().maxCoeff(), 0.0) << threads << " threads";
  }
}

// The first row's straight-line estimate (the hierarchical tour's ranking) never exceeds the entry
// with the path searches; behind a wall it is strictly below for a viewpoint reached around it.
TEST_F(TourPlannerTest, FirstRowEstimateNeverExceedsTheEntry) {
  addWall();
  const TourState state{Vec3(1.5, 2, 1), Vec3(0.5, 0, 0), 0.0};
  for (bool faep_terms : {false, true}) {
    TourPlanner tour(TourConfig{}, 2.0, 1.0, faep_terms);
    bool strictly_below = false;
    for (const auto& f : finder_->frontiers()) {
      const double entry = tour.firstRowEntry(*map_, f, state), estimate = tour.firstRowEstimate(*map_, f, state);
      EXPECT_LE(estimate, entry + 1e-12);
      strictly_below = strictly_below || estimate < entry - 0.5;
    }
    EXPECT_TRUE(strictly_below);
  }
}

// The switch: at most hierarchy.min_clusters clusters the plan is the full ATSP's; above, with every
// cluster in the fine part, the same plan; with two fine clusters only their pair is searched.
TEST_F(TourPlannerTest, HierarchicalTourAboveTheThresholdOnly) {
  FrontierConfig fc;
  fc.cluster_size_xy_m = 1.0;  // the plane in more, smaller clusters
  finder_ = std::make_unique<FrontierFinder>(fc, faep::sensing::FovModel{});
  finder_->update(*map_, map_->explorationBox());
  const int n = static_cast<int>(finder_->frontiers().size());
  ASSERT_GE(n, 4);
  const TourState state{Vec3(1, 4, 1), Vec3(0.5, 0.2, 0), 0.3};
  auto planWith = [&](int min_clusters, int fine_clusters, size_t* pairs) {
    TourConfig cfg;
    cfg.hierarchy.min_clusters = min_clusters;
    cfg.hierarchy.fine_clusters = fine_clusters;
    TourPlanner tour(cfg, 2.0, 1.0, true);
    const TourDecision d = tour.plan(*map_, *finder_, state);
    if (pairs) *pairs = tour.cachedPairs();
    return d;
  };
  const TourDecision full = planWith(0, 24, nullptr);
  ASSERT_TRUE(full.ok) << full.message;
  EXPECT_FALSE(full.stage_ms.count("tour.coarse"));
  for (int min_clusters : {n, n - 1}) {
    const TourDecision d = planWith(min_clusters, n, nullptr);
    ASSERT_TRUE(d.ok) << d.message;
    EXPECT_EQ(d.stage_ms.count("tour.coarse"), min_clusters < n ? 1u : 0u);
    EXPECT_EQ(d.order, full.order) << "min_clusters " << min_clusters;
    EXPECT_EQ(d.target_uid, full.target_uid);
    EXPECT_EQ(d.next.p_W, full.next.p_W);
  }
  size_t pairs = 0;
  const TourDecision two = planWith(1, 2, &pairs);
  ASSERT_TRUE(two.ok) << two.message;
  EXPECT_EQ(two.order.size(), static_cast<size_t>(n));
  EXPECT_EQ(std::set<uint64_t>(two.order.begin(), two.order.end()).size(), static_cast<size_t>(n));
  EXPECT_EQ(pairs, 1u);  // only the fine pair; the full plan caches n (n - 1) / 2
}
