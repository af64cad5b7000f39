// Uniform B-spline: evaluation, derivatives, the cubic interpolation fit, the trajectory wrapper.
#include "faep/motion/uniform_bspline.h"

#include <gtest/gtest.h>

#include <cmath>

using faep::Vec3;
using faep::motion::BsplineTrajectory;
using faep::motion::UniformBspline;
using faep::motion::maxAccelerationNorm;

namespace {

// A cubic polynomial per axis, p(t) = c0 + c1 t + c2 t^2 + c3 t^3, with its derivatives.
struct Cubic {
  Eigen::Matrix<double, 3, 4> c;
  Vec3 p(double t) const { return c.col(0) + c.col(1) * t + c.col(2) * t * t + c.col(3) * t * t * t; }
  Vec3 v(double t) const { return c.col(1) + 2 * c.col(2) * t + 3 * c.col(3) * t * t; }
  Vec3 a(double t) const { return 2 * c.col(2) + 6 * c.col(3) * t; }
};

Cubic testCubic() {
  Cubic q;
  q.c << 1.0, 2.0, -0.5, 0.1,  //
      -1.0, 0.0, 1.0, -0.2,    //
      0.5, 1.0, 0.0, 0.0;
  return q;
}

}  // namespace

TEST(Bspline, ControlPointsZeroOneTwoGiveLinearMotion) {
  // Q_i = i: at knot k the value is (Q_k + 4 Q_{k+1} + Q_{k+2}) / 6 = k + 1, and the curve is the
  // line p(t) = 1 + t / dt everywhere (the B-spline basis reproduces linear functions).
  const int n = 8;
  const double dt = 0.5;
  Eigen::MatrixXd q(1, n);
  for (int i = 0; i < n; ++i) q(0, i) = i;
  const UniformBspline s(q, 3, dt);
  EXPECT_NEAR(s.durationS(), (n - 3) * dt, 1e-12);  // 2.5 s
  for (double t = 0; t <= s.durationS(); t += 0.1) {
    EXPECT_NEAR(s.evaluate(t)(0), 1.0 + t / dt, 1e-12) << "t = " << t;
    EXPECT_NEAR(s.derivative().evaluate(t)(0), 1.0 / dt, 1e-12);
    EXPECT_NEAR(s.derivative().derivative().evaluate(t)(0), 0.0, 1e-12);
  }
}

TEST(Bspline, DerivativesMatchCentralFiniteDifferences) {
  // Arbitrary control points, degree 3 and 4. Central differences with h = 1e-5 have error
  // O(h^2 |f'''|) ~ 1e-10 plus rounding ~ 1e-16 / 1e-5 = 1e-11 for the first derivative; for the
  // second derivative (differences of the first derivative) rounding ~ 1e-6: tolerances 1e-6, 1e-5.
  Eigen::MatrixXd q(2, 9);
  q << 0.0, 0.3, 1.1, 0.7, 2.0, 2.4, 1.9, 3.0, 3.3,  //
      1.0, -0.5, 0.2, 0.9, 0.4, -0.3, 0.0, 0.8, 1.5;
  for (int degree : {3, 4}) {
    const UniformBspline s(q, degree, 0.4);
    const UniformBspline ds = s.derivative();
    const UniformBspline dds = ds.derivative();
    EXPECT_EQ(ds.degree(), degree - 1);
    EXPECT_EQ(ds.numControlPoints(), 8);
    EXPECT_NEAR(ds.durationS(), s.durationS(), 1e-12);
    const double h = 1e-5;
    for (double t = 0.05; t < s.durationS() - 0.05; t += 0.037) {
      const Eigen::VectorXd fd1 = (s.evaluate(t + h) - s.evaluate(t - h)) / (2 * h);
      const Eigen::VectorXd fd2 = (ds.evaluate(t + h) - ds.evaluate(t - h)) / (2 * h);
      EXPECT_LT((fd1 - ds.evaluate(t)).norm(), 1e-6) << "degree " << degree << " t " << t;
      EXPECT_LT((fd2 - dds.evaluate(t)).norm(), 1e-5) << "degree " << degree << " t " << t;
    }
  }
}

// Control points 0, 0, 1, 0, 0 (x only, dt = 1): second-difference control points 1, -2, 1, so
// the acceleration is piecewise linear through 1, -2, 1 at the knots t = 0, 1, 2 and its largest
// norm is 2 at t = 1. A 0.3 s grid (0, 0.3, 0.6, 0.9, 1.2, ...) misses that peak.
TEST(Bspline, MaxAccelerationIsTakenAtTheKnots) {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(3, 5);
  q(0, 2) = 1.0;
  const UniformBspline s(q, 3, 1.0);
  EXPECT_NEAR(s.durationS(), 2.0, 1e-12);
  EXPECT_NEAR(maxAccelerationNorm(s), 2.0, 1e-12);
  const UniformBspline acc = s.derivative().derivative();
  double sampled = 0.0;
  for (double t = 0.0; t <= 2.0; t += 0.3) sampled = std::max(sampled, acc.evaluate(t).norm());
  EXPECT_LT(sampled, 1.9);
}

TEST(Bspline, KnotValuesFollowTheOneFourOneRule) {
  Eigen::MatrixXd q(1, 5);
  q << 0.0, 6.0, 0.0, 6.0, 12.0;
  const UniformBspline s(q, 3, 1.0);
  EXPECT_NEAR(s.evaluate(0.0)(0), (0 + 24 + 0) / 6.0, 1e-12);   // 4
  EXPECT_NEAR(s.evaluate(1.0)(0), (6 + 0 + 6) / 6.0, 1e-12);    // 2
  EXPECT_NEAR(s.evaluate(2.0)(0), (0 + 24 + 12) / 6.0, 1e-12);  // 6
  // Velocity at knot 0 is (Q2 - Q0) / (2 dt) = 0, acceleration (Q0 - 2 Q1 + Q2) / dt^2 = -12.
  EXPECT_NEAR(s.derivative().evaluate(0.0)(0), 0.0, 1e-12);
  EXPECT_NEAR(s.derivative().derivative().evaluate(0.0)(0), -12.0, 1e-12);
  // Clamped outside the domain.
  EXPECT_NEAR(s.evaluate(-1.0)(0), 4.0, 1e-12);
  EXPECT_NEAR(s.evaluate(99.0)(0), 6.0, 1e-12);
}

TEST(Bspline, FromPointsInterpolatesACubicAndItsBoundaryStates) {
  // A cubic polynomial is a cubic B-spline, so the K + 4 rows are consistent and met exactly.
  const Cubic c = testCubic();
  const double dt = 0.25;
  const int K = 13;  // points at 0, 0.25, ..., 3.0 s
  std::vector<Vec3> pts;
  for (int k = 0; k < K; ++k) pts.push_back(c.p(k * dt));
  const double T = (K - 1) * dt;
  const UniformBspline s = UniformBspline::fromPoints(pts, c.v(0), c.v(T), c.a(0), c.a(T), dt);
  EXPECT_EQ(s.numControlPoints(), K + 2);
  EXPECT_NEAR(s.durationS(), T, 1e-12);
  for (int k = 0; k < K; ++k) EXPECT_LT((s.evaluate(k * dt) - pts[k]).norm(), 1e-9) << "k = " << k;
  for (double t = 0; t <= T; t += 0.1) EXPECT_LT((s.evaluate(t) - c.p(t)).norm(), 1e-9);
  const UniformBspline v = s.derivative();
  const UniformBspline a = v.derivative();
  EXPECT_LT((v.evaluate(0) - c.v(0)).norm(), 1e-9);
  EXPECT_LT((v.evaluate(T) - c.v(T)).norm(), 1e-9);
  EXPECT_LT((a.evaluate(0) - c.a(0)).norm(), 1e-9);
  EXPECT_LT((a.evaluate(T) - c.a(T)).norm(), 1e-9);
}

TEST(Bspline, FromPointsHoverGivesEqualControlPoints) {
  const std::vector<Vec3> pts(4, Vec3(1, 2, 3));
  const UniformBspline s = UniformBspline::fromPoints(pts, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.5);
  for (int i = 0; i < s.numControlPoints(); ++i) EXPECT_LT((s.controlPoints().col(i) - Vec3(1, 2, 3)).norm(), 1e-12);
}

TEST(Bspline, StartControlPointsReproduceTheStartState) {
  const Eigen::Vector3d p0(1, 2, 3), v0(0.5, -1, 0), a0(0.2, 0.4, -2);
  const double dt = 0.3;
  Eigen::MatrixXd q(3, 6);
  q.leftCols(3) = UniformBspline::cubicStartControlPoints(p0, v0, a0, dt);
  q.rightCols(3) << 2, 3, 4, 2, 3, 4, 2, 3, 4;
  const UniformBspline s(q, 3, dt);
  EXPECT_LT((s.evaluate(0) - p0).norm(), 1e-12);
  EXPECT_LT((s.derivative().evaluate(0) - v0).norm(), 1e-12);
  EXPECT_LT((s.derivative().derivative().evaluate(0) - a0).norm(), 1e-12);
}

TEST(Bspline, TrajectorySamplesPositionAndYawAndHoldsTheEnd) {
  const Cubic c = testCubic();
  std::vector<Vec3> pts;
  for (int k = 0; k <= 8; ++k) pts.push_back(c.p(0.25 * k));
  const UniformBspline pos = UniformBspline::fromPoints(pts, c.v(0), c.v(2), c.a(0), c.a(2), 0.25);
  Eigen::MatrixXd yq(1, 6);
  for (int i = 0; i < 6; ++i) yq(0, i) = i;  // yaw(t) = 1 + t over 3 spans of 1 s
  const UniformBspline yaw(yq, 3, 1.0);
  const BsplineTrajectory traj(pos, yaw, 10.0);
  EXPECT_NEAR(traj.durationS(), 3.0, 1e-12);  // the longer spline: the yaw's 3 s
  const auto mid = traj.sample(11.0);
  EXPECT_LT((mid.p_W - c.p(1.0)).norm(), 1e-9);
  EXPECT_LT((mid.v_W - c.v(1.0)).norm(), 1e-9);
  EXPECT_LT((mid.a_W - c.a(1.0)).norm(), 1e-9);
  EXPECT_NEAR(mid.yaw_rad, 2.0, 1e-12);
  EXPECT_NEAR(mid.yaw_rate_radps, 1.0, 1e-12);
  const auto holding = traj.sample(12.5);  // position ended at 12 s, the yaw still turns
  EXPECT_LT((holding.p_W - c.p(2.0)).norm(), 1e-9);
  EXPECT_EQ(holding.v_W.norm(), 0.0);
  EXPECT_NEAR(holding.yaw_rate_radps, 1.0, 1e-12);
  const auto after = traj.sample(100.0);
  EXPECT_LT((after.p_W - c.p(2.0)).norm(), 1e-9);
  EXPECT_EQ(after.v_W.norm(), 0.0);
  EXPECT_NEAR(after.yaw_rad, 4.0, 1e-12);
  EXPECT_EQ(after.yaw_rate_radps, 0.0);
  EXPECT_LT((traj.sample(0.0).p_W - c.p(0)).norm(), 1e-9);  // before start: clamped
}
