// B-spline optimisation: clearance from a wall, boundary states, gradients, time scaling,
// failures reported as statuses, and the search -> fit -> optimise -> yaw pipeline.
#include "faep/motion/bspline_optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "analytic_env.h"
#include "faep/heading/yaw_planner.h"
#include "faep/motion/kinodynamic_astar.h"

using faep::Vec3;
using faep::testing::BoxWorld;
using namespace faep::motion;

namespace {

// A wall x in [2.9, 3.1], y in [-2, 2] in a 10 x 10 x 3 m room.
BoxWorld wallWorld() {
  return BoxWorld(BoxWorld::box(Vec3(-5, -5, 0), Vec3(5, 5, 3)), {BoxWorld::box(Vec3(2.9, -2, -1), Vec3(3.1, 2, 4))});
}

// The deterministic setting (max_evaluations alone ends each round, as under `--compute-time zero`):
// the results below must not depend on how fast or loaded the host is (a sanitizer build is slower).
BsplineOptimizerConfig deterministic() {
  BsplineOptimizerConfig c;
  c.wall_clock_limit = false;
  return c;
}

// Straight motion at 1 m/s along +y from (x, -3, 1) to (x, 3, 1): 6 s, points every 0.3 s.
UniformBspline straightAlongY(double x) {
  std::vector<Vec3> pts;
  for (int k = 0; k <= 20; ++k) pts.push_back(Vec3(x, -3 + 0.3 * k, 1));
  const Vec3 v(0, 1, 0);
  return UniformBspline::fromPoints(pts, v, v, Vec3::Zero(), Vec3::Zero(), 0.3);
}

double minDistance(const CollisionEnv& env, const UniformBspline& s) {
  double d = 1e9;
  for (double t = 0; t <= s.durationS(); t += 0.01) d = std::min(d, env.distance(s.evaluate(t), nullptr));
  return d;
}

// Throws from distance(): exceptions of the environment must come back as a status.
class ThrowingEnv : public CollisionEnv {
 public:
  bool isFree(const Vec3&) const override { return true; }
  double distance(const Vec3&, Vec3*) const override { throw std::runtime_error("esdf not ready"); }
};

// Returns NaN distances after the first few calls (a corrupt ESDF).
class NanEnv : public CollisionEnv {
 public:
  bool isFree(const Vec3&) const override { return true; }
  double distance(const Vec3&, Vec3* g) const override {
    if (g) g->setZero();
    return ++calls_ > 40 ? std::nan("") : 0.1;
  }
  mutable int calls_ = 0;
};

}  // namespace

TEST(Optimizer, PushesAPathAwayFromANearbyWall) {
  // The path runs 0.3 m from the wall face (x = 2.6): free (inflation 0.2) but within dist0 = 0.7.
  const BoxWorld env = wallWorld();
  const UniformBspline init = straightAlongY(2.6);
  const double before = minDistance(env, init);
  EXPECT_NEAR(before, 0.3, 1e-9);
  BoundaryState start;
  start.p_W = Vec3(2.6, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const BsplineOptimizer opt(deterministic());
  const OptimizerResult r = opt.optimize(env, init, start, Vec3(2.6, 3, 1), Vec3(0, 1, 0));
  ASSERT_EQ(r.status, OptimizerStatus::kSuccess) << r.message;
  EXPECT_LT(r.cost_final, r.cost_initial);
  const double after = minDistance(env, r.spline);
  EXPECT_GT(after, before + 0.1) << r.message;
  EXPECT_GT(after, env.inflation_m);
  EXPECT_NEAR(r.min_distance_m, after, 0.05);
  EXPECT_LE(r.max_speed_mps, 1.05 * 2.0);
  EXPECT_LE(r.max_acc_mps2, 1.1 * 2.0);
  // Hard start: p, v, a at t = 0 exactly as given.
  EXPECT_LT((r.spline.evaluate(0) - start.p_W).norm(), 1e-9);
  EXPECT_LT((r.spline.derivative().evaluate(0) - start.v_W).norm(), 1e-9);
  EXPECT_LT(r.spline.derivative().derivative().evaluate(0).norm(), 1e-9);
  // Soft end with ld_end = 0.5: the end stays near the goal.
  EXPECT_LT(r.end_error_m, 0.3) << "end error " << r.end_error_m;
  RecordProperty("min_distance_after_m", std::to_string(after));
  RecordProperty("end_error_m", std::to_string(r.end_error_m));
  RecordProperty("evaluations", r.evaluations);
}

TEST(Optimizer, HardEndKeepsTheEndState) {
  const BoxWorld env = wallWorld();
  BsplineOptimizerConfig cfg = deterministic();
  cfg.hard_end = true;
  BoundaryState start;
  start.p_W = Vec3(2.6, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const OptimizerResult r = BsplineOptimizer(cfg).optimize(env, straightAlongY(2.6), start, Vec3(2.6, 3, 1), Vec3(0, 1, 0));
  ASSERT_EQ(r.status, OptimizerStatus::kSuccess) << r.message;
  EXPECT_LT(r.end_error_m, 1e-9);
  EXPECT_GT(minDistance(env, r.spline), 0.4);
}

// A path that arrives at 1 m/s: the soft end term alone (FUEL) leaves a residual end velocity;
// end_at_rest ties the last three control points, so v(T) = a(T) = 0 exactly.
TEST(Optimizer, EndAtRestEndsWithZeroVelocityAndAcceleration) {
  const BoxWorld env = wallWorld();
  BoundaryState start;
  start.p_W = Vec3(0, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const Vec3 goal(0, 3, 1);
  BsplineOptimizerConfig soft = deterministic();
  soft.end_at_rest = false;
  soft.min_time = false;
  const OptimizerResult r0 = BsplineOptimizer(soft).optimize(env, straightAlongY(0), start, goal, Vec3::Zero());
  ASSERT_EQ(r0.status, OptimizerStatus::kSuccess) << r0.message;
  const double v_soft = r0.spline.derivative().evaluate(r0.spline.durationS()).norm();
  EXPECT_GT(v_soft, 0.01) << "the soft end term is expected to leave some end velocity";

  BsplineOptimizerConfig rest = deterministic();
  rest.end_at_rest = true;
  rest.min_time = false;  // the time term trades end accuracy for time (see MinimumTime below)
  const OptimizerResult r = BsplineOptimizer(rest).optimize(env, straightAlongY(0), start, goal, Vec3::Zero());
  ASSERT_EQ(r.status, OptimizerStatus::kSuccess) << r.message;
  const double T = r.spline.durationS();
  EXPECT_LT(r.spline.derivative().evaluate(T).norm(), 1e-9);
  EXPECT_LT(r.spline.derivative().derivative().evaluate(T).norm(), 1e-9);
  EXPECT_LT(r.end_error_m, 0.3);
  EXPECT_LE(r.max_acc_mps2, 1.1 * 2.0);
  RecordProperty("soft_end_speed_mps", std::to_string(v_soft));
}

TEST(Optimizer, GradientMatchesFiniteDifferences) {
  // Soft start and end so that every term is active; a path near the wall and too fast (4 m/s).
  const BoxWorld env = wallWorld();
  BsplineOptimizerConfig cfg = deterministic();
  cfg.hard_start = false;
  const BsplineOptimizer opt(cfg);
  Eigen::MatrixXd q = straightAlongY(2.5).controlPoints();
  for (int i = 0; i < q.cols(); ++i) q(0, i) += 0.05 * std::sin(i);  // break symmetry
  const double dt = 0.15;
  BoundaryState start;
  start.p_W = Vec3(2.4, -3.1, 1.1);
  start.v_W = Vec3(0, 0.5, 0);
  start.a_W = Vec3(0.3, 0, 0);
  const Vec3 ep(2.7, 3.2, 0.9), ev(0, 0, 0);
  Eigen::MatrixXd g;
  opt.cost(env, q, dt, start, ep, ev, &g);
  const double h = 1e-6;
  for (int i = 0; i < q.cols(); ++i)
    for (int k = 0; k < 3; ++k) {
      Eigen::MatrixXd qp = q, qm = q;
      qp(k, i) += h;
      qm(k, i) -= h;
      const double fd = (opt.cost(env, qp, dt, start, ep, ev, nullptr) - opt.cost(env, qm, dt, start, ep, ev, nullptr)) / (2 * h);
      EXPECT_NEAR(g(k, i), fd, 1e-4 * std::max(1.0, std::fabs(fd))) << "point " << i << " axis " << k;
    }
}

TEST(Optimizer, AdjustTimeToLimitsByHand) {
  // Q_i = 2 i, dt = 0.5: |V| = 4 m/s, twice the limit -> k = 2, dt = 1 s, |V| = 2 m/s.
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(3, 8);
  for (int i = 0; i < 8; ++i) q(0, i) = 2.0 * i;
  UniformBspline s(q, 3, 0.5);
  EXPECT_NEAR(adjustTimeToLimits(&s, 2.0, 2.0), 2.0, 1e-12);
  EXPECT_NEAR(s.knotSpanS(), 1.0, 1e-12);
  EXPECT_NEAR(s.derivative().evaluate(1.0).norm(), 2.0, 1e-12);
  // Q_i = i^2, dt = 1: |A| = 2 m/s^2, |V| <= 13 m/s at the end; limits v 20, a 0.5 -> a ratio 4,
  // k = sqrt(4) = 2, so A becomes 2 / 4 = 0.5 m/s^2.
  for (int i = 0; i < 8; ++i) q(0, i) = i * i;
  UniformBspline s2(q, 3, 1.0);
  EXPECT_NEAR(adjustTimeToLimits(&s2, 20.0, 0.5), 2.0, 1e-12);
  EXPECT_NEAR(s2.derivative().derivative().evaluate(3.0).norm(), 0.5, 1e-12);
  // Already feasible: unchanged.
  EXPECT_NEAR(adjustTimeToLimits(&s2, 20.0, 0.5), 1.0, 1e-12);
}

TEST(Optimizer, SlowsDownToTheLimitsAndTheTimeLowerBound) {
  // 6 m in 1.5 s (4 m/s) far from the wall: the optimiser must slow down to ~2 m/s.
  const BoxWorld env = wallWorld();
  std::vector<Vec3> pts;
  for (int k = 0; k <= 10; ++k) pts.push_back(Vec3(-3, -3 + 0.6 * k, 1));
  const Vec3 v(0, 4, 0);
  const UniformBspline fast = UniformBspline::fromPoints(pts, v, v, Vec3::Zero(), Vec3::Zero(), 0.15);
  BoundaryState start;
  start.p_W = pts.front();
  start.v_W = Vec3(0, 1, 0);  // the vehicle actually moves at 1 m/s
  const BsplineOptimizer opt(deterministic());
  const OptimizerResult r = opt.optimize(env, fast, start, pts.back(), Vec3::Zero());
  ASSERT_EQ(r.status, OptimizerStatus::kSuccess) << r.message;
  EXPECT_GT(r.time_scale, 1.0);
  EXPECT_LE(r.max_speed_mps, 2.1);
  EXPECT_LT((r.spline.derivative().evaluate(0) - start.v_W).norm(), 1e-9);
  // Time lower bound (FAEP's T_min from the heading): 8 s.
  const OptimizerResult r2 = opt.optimize(env, fast, start, pts.back(), Vec3::Zero(), 8.0);
  ASSERT_EQ(r2.status, OptimizerStatus::kSuccess) << r2.message;
  EXPECT_GE(r2.spline.durationS(), 8.0 - 1e-9);
}

TEST(Optimizer, FailuresAreStatusesNotExceptions) {
  const UniformBspline init = straightAlongY(0.0);
  BoundaryState start;
  start.p_W = Vec3(0, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const BsplineOptimizer opt(deterministic());
  OptimizerResult r;
  EXPECT_NO_THROW(r = opt.optimize(ThrowingEnv(), init, start, Vec3(0, 3, 1), Vec3::Zero()));
  EXPECT_EQ(r.status, OptimizerStatus::kOptimizerError);
  EXPECT_NE(r.message.find("esdf not ready"), std::string::npos) << r.message;
  NanEnv nan_env;
  EXPECT_NO_THROW(r = opt.optimize(nan_env, init, start, Vec3(0, 3, 1), Vec3::Zero()));
  EXPECT_EQ(r.status, OptimizerStatus::kOptimizerError);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  // Too few control points.
  EXPECT_EQ(opt.optimize(wallWorld(), UniformBspline(Eigen::MatrixXd::Zero(3, 5), 3, 0.3), start, Vec3::Zero(),
                         Vec3::Zero())
                .status,
            OptimizerStatus::kInvalidInput);
}

TEST(Optimizer, StartInsideAnObstacleIsACollision) {
  // Hard start inside the wall: no optimisation can move it; the final check says so.
  const BoxWorld env = wallWorld();
  std::vector<Vec3> pts;
  for (int k = 0; k <= 10; ++k) pts.push_back(Vec3(3.0 - 0.3 * k, 0, 1));
  const UniformBspline init = UniformBspline::fromPoints(pts, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.5);
  BoundaryState start;
  start.p_W = Vec3(3.0, 0, 1);
  const OptimizerResult r = BsplineOptimizer(deterministic()).optimize(env, init, start, pts.back(), Vec3::Zero());
  EXPECT_EQ(r.status, OptimizerStatus::kCollision) << r.message;
  EXPECT_NE(r.message.find("collision at t = 0"), std::string::npos) << r.message;
}

TEST(Optimizer, PipelineKinodynamicPathToOptimisedTrajectory) {
  // Kinodynamic search around the wall of the 6 m room, B-spline fit of its samples, optimisation,
  // yaw, and the trajectory a vehicle would fly.
  const BoxWorld env = faep::testing::wallRoom();
  KinoConfig kcfg;
  kcfg.horizon_m = 50;
  const Vec3 start_p(1, 1, 1), goal(5, 1, 1);
  const KinoResult path = KinodynamicAstar(kcfg).search(env, start_p, Vec3::Zero(), Vec3::Zero(), goal, Vec3::Zero());
  ASSERT_EQ(path.status, KinoStatus::kReachEnd) << path.message;
  double dt = 0;
  const std::vector<Vec3> pts = path.samplePositions(0.3, &dt);
  const KinoState s0 = path.stateAt(0), s1 = path.stateAt(path.durationS());
  const UniformBspline init = UniformBspline::fromPoints(pts, s0.v_W, s1.v_W, s0.a_W, s1.a_W, dt);
  BoundaryState start;
  start.p_W = start_p;
  const OptimizerResult r = BsplineOptimizer(deterministic()).optimize(env, init, start, goal, Vec3::Zero());
  ASSERT_EQ(r.status, OptimizerStatus::kSuccess) << r.message;
  EXPECT_LT(r.end_error_m, 0.3);
  const faep::heading::YawPlan yaw = faep::heading::planYaw(0.0, M_PI / 2, r.spline.durationS(), faep::heading::HeadingConfig{});
  ASSERT_TRUE(yaw.ok()) << yaw.message;
  const BsplineTrajectory traj(r.spline, yaw.yaw, 5.0);
  for (double t = 5.0; t <= traj.endTimeS(); t += 0.01) {
    const auto tp = traj.sample(t);
    EXPECT_GT(env.distance(tp.p_W, nullptr), env.inflation_m - 0.02) << "t = " << t;
    EXPECT_LE(tp.v_W.norm(), 1.05 * 2.0);
    EXPECT_LE(std::fabs(tp.yaw_rate_radps), 1.05 * 1.0);
  }
  EXPECT_NEAR(traj.sample(traj.endTimeS()).yaw_rad, M_PI / 2, 0.02);
  EXPECT_LT(traj.sample(5.0).v_W.norm(), 1e-9);
}

// The time terms and their derivative by the knot span: 23 control points at dt = 0.3 s last
// T = (N - 3) dt = 20 x 0.3 = 6 s, so ld_time T = 6 and, with T_lb = 7 s, w_time_lb (T - T_lb)^2 =
// 10 x 1 = 10 more; by hand d/d dt = 1 x 20 + 2 x 10 x (-1) x 20 = -380. The whole cost's
// dt-derivative matches finite differences.
TEST(Optimizer, MinimumTimeTermsByHandAndByFiniteDifferences) {
  const BoxWorld env = wallWorld();
  BoundaryState start;
  start.p_W = Vec3(0, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const UniformBspline init = straightAlongY(2.6);  // 23 control points, dt 0.3
  const Eigen::MatrixXd q = init.controlPoints();
  ASSERT_EQ(q.cols(), 23);
  BsplineOptimizerConfig with = deterministic(), without = deterministic();
  with.hard_start = without.hard_start = false;
  without.min_time = false;
  const BsplineOptimizer a(with), b(without);
  const Vec3 end_p(2.6, 3, 1), end_v(0, 1, 0);
  double g_with = 0, g_without = 0;
  const double f_with = a.cost(env, q, 0.3, start, end_p, end_v, nullptr, 7.0, &g_with);
  const double f_without = b.cost(env, q, 0.3, start, end_p, end_v, nullptr, 7.0, &g_without);
  EXPECT_NEAR(f_with - f_without, 6.0 + 10.0, 1e-9);
  EXPECT_NEAR(g_with - g_without, 20.0 - 400.0, 1e-9);
  // Too fast (feasibility active) and with soft start and end: every dt-dependent term counts.
  Eigen::MatrixXd fast = q;
  for (int i = 0; i < fast.cols(); ++i) fast(1, i) *= 1.5;
  for (const double dt : {0.12, 0.2, 0.3}) {
    double g = 0;
    a.cost(env, fast, dt, start, end_p, end_v, nullptr, 6.0, &g);
    const double h = 1e-6;
    const double fd = (a.cost(env, fast, dt + h, start, end_p, end_v, nullptr, 6.0) -
                       a.cost(env, fast, dt - h, start, end_p, end_v, nullptr, 6.0)) / (2 * h);
    EXPECT_NEAR(g, fd, 1e-4 * std::max(1.0, std::fabs(fd))) << "dt " << dt;
  }
}

// A 6 m straight run started at 1 m/s, initial allocation 6 s (1 m/s): with the minimum-time term
// the optimiser shortens it towards the limits (2 m/s, 2 m/s^2: at least 6 / 2 = 3 s), stays within
// them on the hull, and a time lower bound of 5 s holds.
TEST(Optimizer, MinimumTimeIsFasterWithinTheLimits) {
  const BoxWorld env = wallWorld();
  BoundaryState start;
  start.p_W = Vec3(0, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  const Vec3 goal(0, 3, 1);
  BsplineOptimizerConfig fixed = deterministic();
  fixed.min_time = false;
  const OptimizerResult slow = BsplineOptimizer(fixed).optimize(env, straightAlongY(0), start, goal, Vec3::Zero());
  const OptimizerResult fast = BsplineOptimizer(deterministic()).optimize(env, straightAlongY(0), start, goal, Vec3::Zero());
  ASSERT_TRUE(slow.ok()) << slow.message;
  ASSERT_TRUE(fast.ok()) << fast.message;
  EXPECT_NEAR(slow.spline.durationS(), 6.0, 1e-9);
  EXPECT_LT(fast.spline.durationS(), 0.75 * slow.spline.durationS());
  EXPECT_GT(fast.spline.durationS(), 3.0);
  EXPECT_LE(fast.max_speed_mps, 2.0 * 1.001);
  EXPECT_LE(fast.max_acc_mps2, 2.0 * 1.001);
  EXPECT_LT((fast.spline.derivative().evaluate(0) - start.v_W).norm(), 1e-9);  // the start velocity is kept
  const OptimizerResult bounded =
      BsplineOptimizer(deterministic()).optimize(env, straightAlongY(0), start, goal, Vec3::Zero(), 5.0);
  ASSERT_TRUE(bounded.ok()) << bounded.message;
  EXPECT_GE(bounded.spline.durationS(), 5.0 - 1e-9);
}

TEST(Optimizer, WithoutTheWallClockLimitTheResultDoesNotDependOnMaxTime) {
  // The deterministic setting (wall_clock_limit off): max_evaluations alone stops each round, so a
  // limit of 1e-9 s (always hit with the clock on) and one of 1e6 s give the same spline.
  const BoxWorld env = wallWorld();
  BoundaryState start;
  start.p_W = Vec3(2.6, -3, 1);
  start.v_W = Vec3(0, 1, 0);
  auto run = [&](bool wall_clock, double max_time_s) {
    BsplineOptimizerConfig cfg;
    cfg.wall_clock_limit = wall_clock;
    cfg.max_time_s = max_time_s;
    return BsplineOptimizer(cfg).optimize(env, straightAlongY(2.6), start, Vec3(2.6, 3, 1), Vec3(0, 1, 0));
  };
  const OptimizerResult tiny = run(false, 1e-9), huge = run(false, 1e6);
  ASSERT_EQ(tiny.status, OptimizerStatus::kSuccess) << tiny.message;
  EXPECT_EQ(tiny.evaluations, huge.evaluations);
  EXPECT_EQ(tiny.spline.controlPoints(), huge.spline.controlPoints());
  EXPECT_EQ(tiny.spline.knotSpanS(), huge.spline.knotSpanS());
  EXPECT_EQ(tiny.time_limit_overruns, 0);
  // With the clock on, 1e-9 s stops NLopt after its first evaluation: fewer evaluations.
  const OptimizerResult clocked = run(true, 1e-9);
  EXPECT_LT(clocked.evaluations, huge.evaluations);
  EXPECT_GT(clocked.time_limit_overruns, 0);
}
