// Yaw planning: FAEP Eq. (7)-(10), Algorithm 1 (two-stage heading) and the single-stage fallback.
#include "faep/heading/yaw_planner.h"

#include <gtest/gtest.h>

#include <cmath>

using faep::Vec3;
using namespace faep::heading;

namespace {

struct YawStats {
  double max_rate = 0;
  double max_acc = 0;
};

YawStats yawStats(const faep::motion::UniformBspline& yaw) {
  YawStats s;
  const auto rate = yaw.derivative();
  const auto acc = rate.derivative();
  for (double t = 0; t <= yaw.durationS(); t += 0.005) {
    s.max_rate = std::max(s.max_rate, std::fabs(rate.evaluate(t)(0)));
    s.max_acc = std::max(s.max_acc, std::fabs(acc.evaluate(t)(0)));
  }
  return s;
}

}  // namespace

TEST(Heading, TwoMinTimeSymmetricCase) {
  // x0 = 0, xm = pi/2, xn = pi, rate 1 rad/s: T1 = T2 = pi/2 = 1.5708 s (Eq. (7), (8));
  // T_min = 1.3 * pi = 4.0841 s (Eq. (9)), R = T1 / (T1 + T2) = 0.5 (the paper's literal
  // T1 / T_min would be 1 / 2.6 = 0.3846; see yaw_planner.h).
  const TwoMinTime t = calculateTwoMinTime(0.0, M_PI / 2, M_PI, 1.0);
  EXPECT_NEAR(t.t1_s, 1.5708, 1e-4);
  EXPECT_NEAR(t.t2_s, 1.5708, 1e-4);
  const TwoStageTime ts = twoStageMinTime(t, 1.3);
  EXPECT_NEAR(ts.t_min_s, 4.0841, 1e-4);
  EXPECT_NEAR(ts.ratio, 0.5, 1e-12);
  EXPECT_NEAR(ts.ratio_paper, 0.5 / 1.3, 1e-12);
}

TEST(Heading, TwoMinTimeAsymmetricCase) {
  // x0 = 0, xm = pi/3, xn = -pi/2: T1 = pi/3 = 1.0472 s, T2 = |-pi/2 - pi/3| = 5 pi/6 = 2.6180 s;
  // T_min = 1.3 * 7 pi / 6 = 4.7647 s; R = (pi/3) / (7 pi/6) = 2/7 = 0.28571.
  const TwoMinTime t = calculateTwoMinTime(0.0, M_PI / 3, -M_PI / 2, 1.0);
  EXPECT_NEAR(t.t1_s, 1.0472, 1e-4);
  EXPECT_NEAR(t.t2_s, 2.6180, 1e-4);
  const TwoStageTime ts = twoStageMinTime(t, 1.3);
  EXPECT_NEAR(ts.t_min_s, 4.7647, 1e-4);
  EXPECT_NEAR(ts.ratio, 2.0 / 7.0, 1e-12);
  // Halve the rate limit: every time doubles, R is unchanged.
  const TwoMinTime slow = calculateTwoMinTime(0.0, M_PI / 3, -M_PI / 2, 0.5);
  EXPECT_NEAR(slow.t1_s, 2.0944, 1e-4);
}

TEST(Heading, TwoMinTimeWrapsAround) {
  // x0 = 3.0, xm = -3.0: the short way is through pi, 2 pi - 6 = 0.28319 rad, not 6 rad.
  const TwoMinTime t = calculateTwoMinTime(3.0, -3.0, 3.0, 1.0);
  EXPECT_NEAR(t.t1_s, 2 * M_PI - 6.0, 1e-12);
  EXPECT_NEAR(t.t2_s, 2 * M_PI - 6.0, 1e-12);
  EXPECT_NEAR(calculateTwoMinTime(3.0, -3.0, 3.0, 2.0).t1_s, (2 * M_PI - 6.0) / 2, 1e-12);
  EXPECT_NEAR(calculateMinTime(3.0, -3.0, 1.0), 0.28319, 1e-5);
}

TEST(Heading, ViewpointsInLocalAndMiddleYaw) {
  // p0 at the origin, V_n = (2, 0, 0). Candidates:
  //   0 A (1, 1, 0)    45 deg, 1.41 m, visible        -> counts
  //   1 B (-1, 0.5, 0) behind (153 deg)                -> no
  //   2 C (4, 0, 0)    4 m > d_thr = 3 m               -> no
  //   3 D (0, 2, 0)    exactly 90 deg (not < 90)       -> no
  //   4 E (1.5, -1, 0) line of sight blocked (y < 0)   -> no
  //   5 V_n itself     0 deg, 2 m                      -> counts
  const Viewpoint next{Vec3(2, 0, 0), 0.0};
  const std::vector<Viewpoint> vps = {{Vec3(1, 1, 0), 2.0},  {Vec3(-1, 0.5, 0), 3.0}, {Vec3(4, 0, 0), -3.0},
                                      {Vec3(0, 2, 0), 1.5},  {Vec3(1.5, -1, 0), -2.5}, next};
  const LineOfSightFn los = [](const Vec3&, const Vec3& b) { return b.y() >= 0; };
  const HeadingConfig cfg;
  const std::vector<int> ids = viewpointsInLocal(Vec3::Zero(), next, vps, los, cfg);
  ASSERT_EQ(ids, (std::vector<int>{0, 5}));
  EXPECT_NEAR(findMiddleYaw(0.0, vps, ids), 2.0, 1e-12);
  // Algorithm 1 lines 1-5: N_v = 2 > 1 -> two stages through xm = 2.0:
  // T1 = T2 = 2.0 s, T_min = 1.3 * 4 = 5.2 s, R = 0.5.
  const HeadingDecision d = decideHeading(Vec3::Zero(), 0.0, next, vps, los, cfg);
  EXPECT_EQ(d.num_local, 2);
  EXPECT_TRUE(d.two_stage);
  EXPECT_NEAR(d.t_min_s, 5.2, 1e-12);
  EXPECT_NEAR(d.ratio, 0.5, 1e-12);
  // Only V_n in range: single stage, T_min = |0 - 0| / rate = 0.
  const HeadingDecision single = decideHeading(Vec3::Zero(), 0.0, next, {next}, los, cfg);
  EXPECT_FALSE(single.two_stage);
  EXPECT_EQ(single.num_local, 1);
}

TEST(Heading, TwoStagePlanPassesTheMiddleYawAndRespectsTheRate) {
  // The symmetric case at T_real = T_min = 4.0841 s: xm = pi/2 at T_real R = 2.042 s, pi at the end.
  const HeadingConfig cfg;
  HeadingDecision d;
  d.two_stage = true;
  d.num_local = 2;
  d.yaw_middle_rad = M_PI / 2;
  d.times = calculateTwoMinTime(0.0, M_PI / 2, M_PI, cfg.yaw_rate_max_radps);
  const TwoStageTime ts = twoStageMinTime(d.times, cfg.tau);
  d.t_min_s = ts.t_min_s;
  d.ratio = ts.ratio;
  const YawPlan p = planTwoStageHeading(d, 0.0, M_PI, ts.t_min_s, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  ASSERT_TRUE(p.two_stage) << p.message;
  EXPECT_NEAR(p.yaw.durationS(), 4.0841, 1e-4);
  EXPECT_NEAR(p.t_middle_s, 4.0841 / 2, 1e-4);
  EXPECT_NEAR(p.yaw.evaluate(p.t_middle_s)(0), M_PI / 2, 0.05);
  EXPECT_NEAR(p.yaw.evaluate(0)(0), 0.0, 0.02);
  EXPECT_NEAR(p.yaw.evaluate(p.yaw.durationS())(0), M_PI, 0.05);
  const YawStats s = yawStats(p.yaw);
  EXPECT_LE(s.max_rate, 1.05 * cfg.yaw_rate_max_radps);
  EXPECT_LE(s.max_acc, 1.1 * cfg.yaw_acc_max_radps2);
  RecordProperty("max_rate", std::to_string(s.max_rate));
  RecordProperty("yaw_mid", std::to_string(p.yaw.evaluate(p.t_middle_s)(0)));
  RecordProperty("yaw_end", std::to_string(p.yaw.evaluate(p.yaw.durationS())(0)));
}

TEST(Heading, AsymmetricTwoStagePlanTurnsBack) {
  // x0 = 0 -> xm = pi/3 -> xn = -pi/2. At T_real = T_min the reversal at xm is not feasible with
  // the 1.571 rad/s^2 acceleration limit (stopping and turning back costs time Eq. (9)'s 30 % margin
  // does not cover), so fly slower: T_real = 1.5 T_min = 7.147 s, t_m = R T_real = 2.042 s.
  const HeadingConfig cfg;
  HeadingDecision d;
  d.two_stage = true;
  d.yaw_middle_rad = M_PI / 3;
  d.times = calculateTwoMinTime(0.0, M_PI / 3, -M_PI / 2, cfg.yaw_rate_max_radps);
  const TwoStageTime ts = twoStageMinTime(d.times, cfg.tau);
  d.t_min_s = ts.t_min_s;
  d.ratio = ts.ratio;
  const double t_real = 1.5 * ts.t_min_s;
  const YawPlan p = planTwoStageHeading(d, 0.0, -M_PI / 2, t_real, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_NEAR(p.t_middle_s, t_real * 2.0 / 7.0, 1e-9);
  EXPECT_NEAR(p.yaw.evaluate(p.t_middle_s)(0), M_PI / 3, 0.1);
  EXPECT_NEAR(p.yaw.evaluate(t_real)(0), -M_PI / 2, 0.05);
  EXPECT_LE(yawStats(p.yaw).max_rate, 1.05 * cfg.yaw_rate_max_radps);
}

TEST(Heading, FallsBackToSingleStage) {
  const HeadingConfig cfg;
  HeadingDecision d;
  d.two_stage = true;
  d.yaw_middle_rad = M_PI / 2;
  d.t_min_s = 4.0841;
  d.ratio = 0.5;
  // T_real < T_min: single stage 0 -> pi... the shortest turn to pi is +pi (wrapAngle(pi) = pi).
  const YawPlan p = planTwoStageHeading(d, 0.0, M_PI, 3.9, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_FALSE(p.two_stage);
  EXPECT_NEAR(p.yaw.durationS(), 3.9, 1e-12);
  d.two_stage = false;
  EXPECT_FALSE(planTwoStageHeading(d, 0.0, 1.0, 5.0, cfg).two_stage);
}

TEST(Heading, SingleStageTakesTheShortTurnAcrossPi) {
  // 3.0 -> -3.0 rad: turn +0.2832 rad through pi, ending at the unwrapped 3.2832 rad.
  const HeadingConfig cfg;
  const YawPlan p = planYaw(3.0, -3.0, 1.0, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_NEAR(p.yaw_end_rad, 2 * M_PI - 3.0, 1e-12);
  EXPECT_NEAR(p.yaw.evaluate(1.0)(0), 2 * M_PI - 3.0, 0.02);
  for (double t = 0; t <= 1.0; t += 0.05) {
    EXPECT_GE(p.yaw.evaluate(t)(0), 3.0 - 0.02);
    EXPECT_LE(p.yaw.evaluate(t)(0), 2 * M_PI - 3.0 + 0.02);
  }
  // Rest-to-rest pi/2 over 3 s: within limits, ends at pi/2.
  const YawPlan q = planYaw(0.0, M_PI / 2, 3.0, cfg);
  ASSERT_TRUE(q.ok());
  EXPECT_NEAR(q.yaw.evaluate(3.0)(0), M_PI / 2, 0.02);
  EXPECT_LE(yawStats(q.yaw).max_rate, 1.05 * cfg.yaw_rate_max_radps);
}

TEST(Heading, InvalidInputIsAStatus) {
  HeadingConfig cfg;
  EXPECT_EQ(planYaw(0.0, 1.0, 0.0, cfg).status, HeadingStatus::kInvalidInput);
  cfg.yaw_rate_max_radps = -1;
  std::string why;
  EXPECT_FALSE(cfg.IsValid(&why));
  EXPECT_EQ(planYaw(0.0, 1.0, 2.0, cfg).status, HeadingStatus::kInvalidInput);
}

TEST(Heading, LookAheadWaypointsFaceThePositionAhead) {
  // Straight along +y at 1 m/s for 6 s. FUEL's 12 yaw spans of 0.5 s: waypoints at the inner knots
  // while t < 6 - 1 (relax time), i.e. t = 0.5 ... 4.5 (9 of them), each facing +y (pi / 2).
  // Without the fixed span count (look_ahead_segments 0): every knot_span_s = 0.25 s, i.e.
  // t = 0.25 ... 4.75 (19 of them).
  std::vector<Vec3> pts;
  for (int k = 0; k <= 24; ++k) pts.push_back(Vec3(1, -3 + 0.25 * k, 1));
  const Vec3 v(0, 1, 0);
  const faep::motion::UniformBspline line =
      faep::motion::UniformBspline::fromPoints(pts, v, v, Vec3::Zero(), Vec3::Zero(), 0.25);
  ASSERT_NEAR(line.durationS(), 6.0, 1e-9);
  HeadingConfig cfg;
  const std::vector<YawWaypoint> fuel = lookAheadWaypoints(line, cfg);
  ASSERT_EQ(fuel.size(), 9u);
  EXPECT_NEAR(fuel.front().t_s, 0.5, 1e-12);
  EXPECT_NEAR(fuel.back().t_s, 4.5, 1e-12);
  for (const YawWaypoint& p : fuel) EXPECT_NEAR(p.yaw_rad, M_PI / 2, 1e-6) << p.t_s;
  cfg.look_ahead_segments = 0;
  const std::vector<YawWaypoint> w = lookAheadWaypoints(line, cfg);
  ASSERT_EQ(w.size(), 19u);
  EXPECT_NEAR(w.front().t_s, 0.25, 1e-12);
  EXPECT_NEAR(w.back().t_s, 4.75, 1e-12);
  for (const YawWaypoint& p : w) EXPECT_NEAR(p.yaw_rad, M_PI / 2, 1e-6) << p.t_s;
  // Hovering: no direction, no waypoints.
  const faep::motion::UniformBspline hover = faep::motion::UniformBspline::fromPoints(
      std::vector<Vec3>(25, Vec3(1, 2, 1)), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.25);
  EXPECT_TRUE(lookAheadWaypoints(hover, cfg).empty());
}

TEST(Heading, LookAheadWaypointsTurnTheYawUntilTheRelaxTime) {
  // From yaw 0 to a viewpoint yaw 0 over 6 s, flying along +y: without waypoints the yaw stays at
  // 0; with the look-ahead it faces the flight (pi / 2) in the middle and turns back at the end.
  HeadingConfig cfg;
  std::vector<YawWaypoint> w;
  for (int k = 1; k <= 19; ++k) w.push_back({0.25 * k, M_PI / 2});
  const YawPlan plain = planYaw(0.0, 0.0, 6.0, cfg);
  const YawPlan ahead = planYaw(0.0, 0.0, 6.0, cfg, 0.0, w);
  ASSERT_TRUE(plain.ok()) << plain.message;
  ASSERT_TRUE(ahead.ok()) << ahead.message;
  EXPECT_NEAR(plain.yaw.evaluate(3.0)(0), 0.0, 1e-6);
  EXPECT_NEAR(ahead.yaw.evaluate(3.0)(0), M_PI / 2, 0.1);
  EXPECT_LT(ahead.yaw.evaluate(6.0)(0), ahead.yaw.evaluate(4.75)(0) - 0.3);
  // Waypoints are unwrapped along the way: the same targets given as pi / 2 - 2 pi plan the same turn.
  for (YawWaypoint& p : w) p.yaw_rad -= 2 * M_PI;
  const YawPlan wrapped = planYaw(0.0, 0.0, 6.0, cfg, 0.0, w);
  ASSERT_TRUE(wrapped.ok());
  EXPECT_NEAR(wrapped.yaw.evaluate(3.0)(0), ahead.yaw.evaluate(3.0)(0), 1e-9);
}

TEST(Heading, LongLookAheadPlanMatchesTheDenseSolve) {
  // With waypoints the problem is solved through its banded normal equations (sparse LDLT). With
  // their weight at 0 it is the waypoint-free problem, solved by dense QR: the two plans agree.
  // With the weight on, 100 waypoints at 0.3 rad over 25 s hold the yaw there mid-way, and the
  // last 5 s (relax) turn it towards the end yaw of 1 rad.
  HeadingConfig cfg;
  std::vector<YawWaypoint> w;
  for (int k = 1; k <= 100; ++k) w.push_back({0.25 * k, 0.3});
  HeadingConfig zero = cfg;
  zero.gamma_waypoint = 0.0;
  const YawPlan dense = planYaw(0.0, 1.0, 30.0, cfg);
  const YawPlan banded = planYaw(0.0, 1.0, 30.0, zero, 0.0, w);
  ASSERT_TRUE(dense.ok() && banded.ok());
  for (double t = 0; t <= 30.0; t += 0.5) EXPECT_NEAR(banded.yaw.evaluate(t)(0), dense.yaw.evaluate(t)(0), 1e-6) << t;
  const YawPlan pulled = planYaw(0.0, 1.0, 30.0, cfg, 0.0, w);
  ASSERT_TRUE(pulled.ok());
  EXPECT_NEAR(pulled.yaw.evaluate(15.0)(0), 0.3, 0.02);
  EXPECT_GT(pulled.yaw.evaluate(30.0)(0), 0.8);
}

TEST(Heading, EquationTenByHand) {
  // FAEP Eq. (10) without active feasibility terms: 0 -> 1 rad over 4 s (mean rate 0.25 rad/s,
  // far below 1 rad/s), at rest at both ends. Start and end carry the same weight, so the
  // solution is point-symmetric about (T/2, 0.5): yaw(2 s) = 0.5, yaw(t) + yaw(4 - t) = 1; the
  // soft ends hold within 1e-2 rad of 0 and 1 with zero rates. (The paper's soft start: our default
  // hard start, HeadingConfig::hard_start, pins yaw(0) and its rate exactly; checked below.)
  HeadingConfig cfg;
  cfg.hard_start = false;
  const YawPlan p = planYaw(0.0, 1.0, 4.0, cfg);
  ASSERT_TRUE(p.ok()) << p.message;
  const auto rate = p.yaw.derivative();
  EXPECT_NEAR(p.yaw.evaluate(2.0)(0), 0.5, 1e-9);
  EXPECT_NEAR(p.yaw.evaluate(1.0)(0) + p.yaw.evaluate(3.0)(0), 1.0, 1e-9);
  EXPECT_NEAR(p.yaw.evaluate(0.0)(0), 0.0, 1e-2);
  EXPECT_NEAR(p.yaw.evaluate(4.0)(0), 1.0, 1e-2);
  EXPECT_NEAR(rate.evaluate(0.0)(0), 0.0, 1e-2);
  EXPECT_NEAR(rate.evaluate(4.0)(0), 0.0, 1e-2);
  // The hard start holds the start exactly (yaw 0, rate 0) where the soft one came within 1e-2.
  HeadingConfig hard;
  const YawPlan h = planYaw(0.0, 1.0, 4.0, hard);
  ASSERT_TRUE(h.ok()) << h.message;
  EXPECT_NEAR(h.yaw.evaluate(0.0)(0), 0.0, 1e-12);
  EXPECT_NEAR(h.yaw.derivative().evaluate(0.0)(0), 0.0, 1e-12);
  // The same yaw at both ends: every term is zero at q = const, the unique minimum.
  const YawPlan flat = planYaw(0.7, 0.7, 2.0, cfg);
  ASSERT_TRUE(flat.ok());
  for (int i = 0; i < flat.yaw.controlPoints().cols(); ++i) EXPECT_NEAR(flat.yaw.controlPoints()(0, i), 0.7, 1e-9);
  // The gamma4 term: pi rad in 2 s needs 1.57 rad/s on average, above the 1 rad/s limit. The
  // rate control points are pulled to the limit shrunk by the margin (0.95 rad/s) where they
  // would exceed it; the hinge is soft, so they may end a little above, well under the mean.
  const YawPlan fast = planYaw(0.0, M_PI - 1e-3, 2.0, cfg);
  ASSERT_TRUE(fast.ok());
  const Eigen::MatrixXd& q = fast.yaw.controlPoints();
  double peak = 0.0;
  for (int i = 0; i + 1 < q.cols(); ++i) peak = std::max(peak, std::fabs(q(0, i + 1) - q(0, i)) / fast.yaw.knotSpanS());
  EXPECT_LT(peak, 1.4);
  const HeadingConfig no_feasi = [] {
    HeadingConfig c;
    c.gamma_feasi = 0.0;
    return c;
  }();
  const YawPlan free_fast = planYaw(0.0, M_PI - 1e-3, 2.0, no_feasi);
  ASSERT_TRUE(free_fast.ok());
  const Eigen::MatrixXd& q2 = free_fast.yaw.controlPoints();
  double peak2 = 0.0;
  for (int i = 0; i + 1 < q2.cols(); ++i) peak2 = std::max(peak2, std::fabs(q2(0, i + 1) - q2(0, i)) / free_fast.yaw.knotSpanS());
  EXPECT_GT(peak2, peak + 0.1);  // without gamma4 the peak rate is higher
}
