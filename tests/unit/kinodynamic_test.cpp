// Kinodynamic A*, the analytic shot (FAEP Eq. (11)-(13)) and guided search (Eq. (14)).
#include "faep/motion/kinodynamic_astar.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analytic_env.h"

using faep::Vec3;
using faep::testing::BoxWorld;
using namespace faep::motion;

TEST(KinoShot, MeetsBoundaryStatesAndCostIsAccelerationEnergy) {
  const Vec3 p0(0, 0, 1), v0(1, 0, 0), pn(2, 1, 1.5), vn(0, 0.5, 0);
  const double T = 2.5;
  const AnalyticShot s = analyticShot(p0, v0, pn, vn, T);
  EXPECT_LT((s.segment.position(T) - pn).norm(), 1e-9);
  EXPECT_LT((s.segment.velocity(T) - vn).norm(), 1e-9);
  EXPECT_LT((s.segment.position(0) - p0).norm(), 1e-12);
  EXPECT_LT((s.segment.velocity(0) - v0).norm(), 1e-12);
  // J*(T) of Eq. (13) = integral of |a(t)|^2 = integral of |alpha t + beta|^2 (Simpson's rule is
  // exact for this quadratic integrand).
  const int n = 100;
  double integral = 0;
  for (int k = 0; k <= n; ++k) {
    const double t = T * k / n;
    const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    integral += w * s.segment.acceleration(t).squaredNorm();
  }
  integral *= T / n / 3;
  EXPECT_NEAR(s.cost, integral, 1e-9);
  EXPECT_NEAR(analyticShotCost(p0, v0, pn, vn, T), s.cost, 1e-9);
}

TEST(KinoShot, HandCaseRestToRestOneMetre) {
  // 1 m rest-to-rest in T = 1 s: alpha = -12, beta = 6, a(t) = 6 - 12 t, J* = 36 - 72 + 48 = 12.
  const AnalyticShot s = analyticShot(Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 0), Vec3::Zero(), 1.0);
  EXPECT_NEAR(s.alpha.x(), -12.0, 1e-12);
  EXPECT_NEAR(s.beta.x(), 6.0, 1e-12);
  EXPECT_NEAR(s.cost, 12.0, 1e-12);
  // With w_time = 10: d/dT (12/T^3 + 10 T) = 0  ->  T^4 = 3.6  ->  T = 1.37743.
  const double T = optimalShotDuration(Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 0), Vec3::Zero(), 10.0, 0.0);
  EXPECT_NEAR(T, std::pow(3.6, 0.25), 1e-9);
  // A lower bound above the optimum is returned as is.
  EXPECT_NEAR(optimalShotDuration(Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 0), Vec3::Zero(), 10.0, 2.0), 2.0, 1e-12);
}

TEST(KinoShot, OptimalDurationIsALocalMinimumWithVelocities) {
  const Vec3 p0(0, 0, 0), v0(1.5, -0.5, 0), pn(3, 2, 0.5), vn(0, 1, 0);
  const double w = 10.0;
  const double T = optimalShotDuration(p0, v0, pn, vn, w, 0.1);
  auto J = [&](double t) { return analyticShotCost(p0, v0, pn, vn, t) + w * t; };
  EXPECT_LT(J(T), J(T * 1.01));
  EXPECT_LT(J(T), J(T * 0.99));
}

TEST(KinoGuide, ProjectionAndHeuristicByHand) {
  // Guide (0,0,0) -> (4,0,0) -> (4,3,0); node at (2,1,0) moving +y.
  const std::vector<Vec3> guide = {Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(4, 3, 0)};
  const GuideProjection pr = projectOnGuide(guide, Vec3(2, 1, 0));
  EXPECT_NEAR(pr.distance_m, 1.0, 1e-12);   // d_g
  EXPECT_NEAR(pr.remaining_m, 5.0, 1e-12);  // d_e = 2 + 3
  EXPECT_EQ(pr.segment, 0);
  KinoConfig cfg;
  // h_c = 30 * 5 + 80 * 1 + 80 * pi/2 = 355.664
  EXPECT_NEAR(guidedHeuristic(guide, Vec3(2, 1, 0), Vec3(0, 1, 0), cfg), 150 + 80 + 40 * M_PI, 1e-9);
  // Slow nodes have no heading term.
  EXPECT_NEAR(guidedHeuristic(guide, Vec3(2, 1, 0), Vec3(0, 0.05, 0), cfg), 230.0, 1e-9);
}

TEST(KinoGuide, InflectionPointsCountTurnsAboveTenDegrees) {
  // Turns at the interior vertices: 90 deg, ~5.7 deg (atan 0.1), 45 deg.
  const std::vector<Vec3> guide = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(1.1, 2, 0), Vec3(2.1, 3, 0)};
  EXPECT_EQ(countInflectionPoints(guide, 10.0 * M_PI / 180.0), 2);
  EXPECT_EQ(countInflectionPoints({Vec3(0, 0, 0), Vec3(5, 0, 0)}, 0.17), 0);
}

TEST(KinoConfigTest, RejectsBadValues) {
  KinoConfig c;
  std::string why;
  EXPECT_TRUE(c.IsValid(&why));
  c.max_tau_s = 0;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("max_tau_s"), std::string::npos);
}

class KinoSearch : public ::testing::Test {
 protected:
  // Primitives are collision-checked every tau / check_num = 0.08 s (up to 0.18 m apart at
  // 2.25 m/s), so between checks a path may graze the inflation: samples every 0.01 s must keep
  // clear of the obstacles by the inflation less 2 cm (a real map's inflation absorbs this).
  static void expectFreeAndFeasible(const BoxWorld& env, const KinoResult& r, const KinoConfig& cfg) {
    for (const KinoState& s : r.sample(0.01)) {
      EXPECT_TRUE(env.bounds.contains(s.p_W)) << "t = " << s.t_s << " p = " << s.p_W.transpose();
      EXPECT_GT(env.distance(s.p_W, nullptr), env.inflation_m - 0.02) << "t = " << s.t_s << " p = " << s.p_W.transpose();
      EXPECT_LE(s.v_W.norm(), cfg.max_vel_mps + cfg.vel_margin_mps + 1e-9) << "t = " << s.t_s;
    }
  }
};

TEST_F(KinoSearch, FindsAPathAroundTheWall) {
  const BoxWorld env = faep::testing::wallRoom();
  KinoConfig cfg;
  cfg.horizon_m = 50;
  KinodynamicAstar astar(cfg);
  const Vec3 start(1, 1, 1), goal(5, 1, 1);
  const KinoResult r = astar.search(env, start, Vec3::Zero(), Vec3::Zero(), goal, Vec3::Zero());
  ASSERT_EQ(r.status, KinoStatus::kReachEnd) << r.message << " expansions " << r.expansions;
  expectFreeAndFeasible(env, r, cfg);
  const KinoState end = r.stateAt(r.durationS());
  EXPECT_LT((end.p_W - goal).norm(), 1e-9);
  EXPECT_LT(end.v_W.norm(), 1e-9);
  // It had to pass the wall end at y = 4 (+ inflation): some sample is above y = 4.2.
  double max_y = 0;
  for (const KinoState& s : r.sample(0.05)) max_y = std::max(max_y, s.p_W.y());
  EXPECT_GT(max_y, 4.2);
  // Samples for B-spline fitting: equally spaced, <= the requested step, ends exact.
  double dt = 0;
  const auto pts = r.samplePositions(0.3, &dt);
  EXPECT_LE(dt, 0.3 + 1e-12);
  EXPECT_NEAR(dt * (pts.size() - 1), r.durationS(), 1e-9);
  EXPECT_LT((pts.front() - start).norm(), 1e-12);
  EXPECT_LT((pts.back() - goal).norm(), 1e-9);
}

TEST_F(KinoSearch, StartsWithTheStartAccelerationWhenItCan) {
  const BoxWorld env = faep::testing::wallRoom();
  KinoConfig cfg;
  cfg.horizon_m = 50;
  const KinoResult r = KinodynamicAstar(cfg).search(env, Vec3(1, 1, 1), Vec3(0.5, 0, 0), Vec3(0, 1, 0), Vec3(1, 5, 1),
                                                    Vec3::Zero());
  ASSERT_EQ(r.status, KinoStatus::kReachEnd) << r.message << " expansions " << r.expansions;
  EXPECT_LT((r.segments.front().a0 - Vec3(0, 1, 0)).norm(), 1e-12);
  expectFreeAndFeasible(env, r, cfg);
}

TEST_F(KinoSearch, StopsAtTheHorizon) {
  const BoxWorld env = faep::testing::wallRoom();
  KinoConfig cfg;
  cfg.horizon_m = 2.0;
  cfg.shot_radius_m = 0.5;
  const KinoResult r = KinodynamicAstar(cfg).search(env, Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), Vec3(5, 1, 1),
                                                    Vec3::Zero());
  ASSERT_EQ(r.status, KinoStatus::kReachHorizon) << r.message;
  EXPECT_GE((r.stateAt(r.durationS()).p_W - Vec3(1, 1, 1)).norm(), 2.0);
  expectFreeAndFeasible(env, r, cfg);
}

TEST_F(KinoSearch, ReportsBlockedGoalAndBudget) {
  const BoxWorld env = faep::testing::wallRoom();
  KinoConfig cfg;
  cfg.horizon_m = 50;
  EXPECT_EQ(KinodynamicAstar(cfg).search(env, Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), Vec3(3, 1, 1), Vec3::Zero())
                .status,
            KinoStatus::kNoPath);
  cfg.max_nodes = 50;
  EXPECT_EQ(KinodynamicAstar(cfg).search(env, Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), Vec3(5, 1, 1), Vec3::Zero())
                .status,
            KinoStatus::kBudgetExceeded);
  cfg.max_nodes = 0;
  EXPECT_EQ(KinodynamicAstar(cfg).search(env, Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), Vec3(5, 1, 1), Vec3::Zero())
                .status,
            KinoStatus::kInvalidInput);
}

TEST_F(KinoSearch, GuidedSearchFollowsAnLShapedCorridor) {
  // Guide along the corridor centre line: one 90 deg inflection point, so Eq. (14)'s rule would take
  // the direct solution, but the straight shot from (0.75, 0.75) to (5.25, 5.5) cuts through the
  // block: the planner falls back to the guided search, which must stay within 1 m of the guide.
  const BoxWorld env = faep::testing::lCorridor();
  const std::vector<Vec3> guide = {Vec3(0.75, 0.75, 1), Vec3(5.25, 0.75, 1), Vec3(5.25, 5.5, 1)};
  KinoConfig cfg;
  cfg.horizon_m = 50;
  const KinoResult r = planGuidedKinodynamic(env, guide.front(), Vec3::Zero(), Vec3::Zero(), guide.back(),
                                             Vec3::Zero(), guide, cfg);
  ASSERT_EQ(r.status, KinoStatus::kReachEnd) << r.message << " expansions " << r.expansions;
  EXPECT_FALSE(r.used_direct_solution);
  expectFreeAndFeasible(env, r, cfg);
  double max_dg = 0;
  for (const KinoState& s : r.sample(0.02)) max_dg = std::max(max_dg, projectOnGuide(guide, s.p_W).distance_m);
  EXPECT_LT(max_dg, 1.0);
  EXPECT_LT((r.stateAt(r.durationS()).p_W - guide.back()).norm(), 1e-9);
}

TEST_F(KinoSearch, GuidedPlannerUsesTheDirectSolutionOnAStraightGuide) {
  const BoxWorld env = faep::testing::lCorridor();
  const std::vector<Vec3> guide = {Vec3(0.75, 0.75, 1), Vec3(5.25, 0.75, 1)};  // 4.5 m, no inflection
  KinoConfig cfg;
  const KinoResult r =
      planGuidedKinodynamic(env, guide.front(), Vec3::Zero(), Vec3::Zero(), guide.back(), Vec3::Zero(), guide, cfg);
  ASSERT_EQ(r.status, KinoStatus::kReachEnd) << r.message << " expansions " << r.expansions;
  EXPECT_TRUE(r.used_direct_solution);
  ASSERT_EQ(r.segments.size(), 1u);
  expectFreeAndFeasible(env, r, cfg);
}
