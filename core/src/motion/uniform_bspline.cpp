// Uniform B-spline evaluation (de Boor), derivatives, the cubic interpolation fit, and the
// position + yaw B-spline trajectory.
#include "faep/motion/uniform_bspline.h"

#include <Eigen/QR>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace faep::motion {

UniformBspline::UniformBspline(const Eigen::MatrixXd& control_points, int degree, double knot_span_s)
    : control_points_(control_points), degree_(degree), knot_span_s_(knot_span_s) {
  assert(degree >= 0);
  assert(control_points.cols() > degree);
  assert(knot_span_s > 0);
}

double UniformBspline::durationS() const {
  if (empty()) return 0.0;
  return (numControlPoints() - degree_) * knot_span_s_;
}

Eigen::VectorXd UniformBspline::evaluate(double t_s) const {
  const int p = degree_;
  const int n = numControlPoints();
  if (n == 0) return Eigen::VectorXd();
  const double T = durationS();
  const double t = std::clamp(t_s, 0.0, T);
  // Knot u_i = (i - p) dt. Find the span m in [p, n - 1] with u_m <= t < u_{m+1}.
  int m = p + static_cast<int>(std::floor(t / knot_span_s_));
  m = std::clamp(m, p, n - 1);
  auto knot = [&](int i) { return (i - p) * knot_span_s_; };
  std::vector<Eigen::VectorXd> d(p + 1);
  for (int j = 0; j <= p; ++j) d[j] = control_points_.col(j + m - p);
  for (int r = 1; r <= p; ++r) {
    for (int j = p; j >= r; --j) {
      const double lo = knot(j + m - p);
      const double hi = knot(j + 1 + m - r);
      const double alpha = (t - lo) / (hi - lo);
      d[j] = (1.0 - alpha) * d[j - 1] + alpha * d[j];
    }
  }
  return d[p];
}

UniformBspline UniformBspline::derivative() const {
  if (degree_ == 0) return UniformBspline(Eigen::MatrixXd::Zero(dim(), numControlPoints()), 0, knot_span_s_);
  const int n = numControlPoints();
  Eigen::MatrixXd q(dim(), n - 1);
  for (int i = 0; i + 1 < n; ++i) q.col(i) = (control_points_.col(i + 1) - control_points_.col(i)) / knot_span_s_;
  return UniformBspline(q, degree_ - 1, knot_span_s_);
}

UniformBspline UniformBspline::fromPoints(const Eigen::MatrixXd& points, const Eigen::VectorXd& v0,
                                          const Eigen::VectorXd& v1, const Eigen::VectorXd& a0,
                                          const Eigen::VectorXd& a1, double knot_span_s) {
  const int dim = static_cast<int>(points.rows());
  const int K = static_cast<int>(points.cols());
  assert(K >= 2);
  const int N = K + 2;
  const double dt = knot_span_s;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(K + 4, N);
  Eigen::MatrixXd b(K + 4, dim);
  for (int k = 0; k < K; ++k) {
    A(k, k) = 1.0 / 6.0;
    A(k, k + 1) = 4.0 / 6.0;
    A(k, k + 2) = 1.0 / 6.0;
    b.row(k) = points.col(k).transpose();
  }
  auto velRow = [&](int row, int k, const Eigen::VectorXd& v) {
    A(row, k) = -1.0 / (2.0 * dt);
    A(row, k + 2) = 1.0 / (2.0 * dt);
    b.row(row) = v.transpose();
  };
  auto accRow = [&](int row, int k, const Eigen::VectorXd& a) {
    A(row, k) = 1.0 / (dt * dt);
    A(row, k + 1) = -2.0 / (dt * dt);
    A(row, k + 2) = 1.0 / (dt * dt);
    b.row(row) = a.transpose();
  };
  velRow(K, 0, v0);
  velRow(K + 1, K - 1, v1);
  accRow(K + 2, 0, a0);
  accRow(K + 3, K - 1, a1);
  const Eigen::MatrixXd q = A.colPivHouseholderQr().solve(b);  // N x dim
  return UniformBspline(q.transpose(), 3, dt);
}

UniformBspline UniformBspline::fromPoints(const std::vector<Vec3>& points, const Vec3& v0, const Vec3& v1,
                                          const Vec3& a0, const Vec3& a1, double knot_span_s) {
  Eigen::MatrixXd pts(3, static_cast<int>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) pts.col(static_cast<int>(i)) = points[i];
  return fromPoints(pts, v0, v1, a0, a1, knot_span_s);
}

Eigen::MatrixXd UniformBspline::cubicStartControlPoints(const Eigen::VectorXd& p0, const Eigen::VectorXd& v0,
                                                        const Eigen::VectorXd& a0, double knot_span_s) {
  const double dt = knot_span_s;
  Eigen::MatrixXd q(p0.size(), 3);
  q.col(0) = p0 - dt * v0 + dt * dt * a0 / 3.0;
  q.col(1) = p0 - dt * dt * a0 / 6.0;
  q.col(2) = p0 + dt * v0 + dt * dt * a0 / 3.0;
  return q;
}

BsplineTrajectory::BsplineTrajectory(const UniformBspline& position, const UniformBspline& yaw, double start_time_s)
    : position_(position), yaw_(yaw), start_time_s_(start_time_s) {
  if (!position_.empty()) {
    velocity_ = position_.derivative();
    acceleration_ = velocity_.derivative();
  }
  if (!yaw_.empty()) yaw_rate_ = yaw_.derivative();
}

std::shared_ptr<const planner::Trajectory> BsplineTrajectory::shifted(double new_start_s) const {
  auto out = std::make_shared<BsplineTrajectory>(*this);
  out->start_time_s_ = new_start_s;
  return out;
}

planner::TrajectoryPoint BsplineTrajectory::sample(double t_s) const {
  planner::TrajectoryPoint out;
  const double t = std::max(0.0, t_s - start_time_s_);
  if (!position_.empty()) {
    const double T = position_.durationS();
    out.p_W = position_.evaluate(std::min(t, T));
    if (t < T) {
      out.v_W = velocity_.evaluate(t);
      out.a_W = acceleration_.evaluate(t);
    }
  }
  if (!yaw_.empty()) {
    const double Ty = yaw_.durationS();
    out.yaw_rad = yaw_.evaluate(std::min(t, Ty))(0);
    if (t < Ty) out.yaw_rate_radps = yaw_rate_.evaluate(t)(0);
  }
  return out;
}

double maxAccelerationNorm(const UniformBspline& cubic) {
  if (cubic.empty() || cubic.degree() < 2) return 0.0;
  const UniformBspline acc = cubic.derivative().derivative();
  const double span = cubic.knotSpanS();
  const int knots = static_cast<int>(std::min(1e6, std::floor(cubic.durationS() / span + 1e-9)));
  double best = 0.0;
  for (int k = 0; k <= knots; ++k) best = std::max(best, acc.evaluate(k * span).norm());
  return best;
}

}  // namespace faep::motion
