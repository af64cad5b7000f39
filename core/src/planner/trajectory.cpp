// Piecewise cubic trajectories (position and yaw).
#include "faep/planner/trajectory.h"

#include <algorithm>
#include <cmath>

namespace faep::planner {

void PiecewiseTrajectory::addSegment(const Segment& segment) {
  segments_.push_back(segment);
  total_s_ += segment.duration_s;
}

// Rest-to-rest cubic from x0 to x1 over T: x(t) = x0 + (x1 - x0)(3 s^2 - 2 s^3), s = t / T.
static Eigen::Vector4d restToRestCubic(double x0, double x1, double T) {
  const double d = x1 - x0;
  return Eigen::Vector4d(x0, 0.0, 3.0 * d / (T * T), -2.0 * d / (T * T * T));
}

void PiecewiseTrajectory::addTurn(const Vec3& p_W, double yaw0_rad, double yaw1_rad, double duration_s) {
  Segment s;
  s.duration_s = duration_s;
  s.pos_coeffs.col(0) = p_W;
  s.yaw_coeffs = duration_s > 0 ? restToRestCubic(yaw0_rad, yaw1_rad, duration_s) : Eigen::Vector4d(yaw1_rad, 0, 0, 0);
  addSegment(s);
}

void PiecewiseTrajectory::addStraight(const Vec3& a_W, const Vec3& b_W, double yaw_rad, double duration_s) {
  Segment s;
  s.duration_s = duration_s;
  for (int i = 0; i < 3; ++i)
    s.pos_coeffs.row(i) = duration_s > 0 ? restToRestCubic(a_W[i], b_W[i], duration_s).transpose()
                                         : Eigen::RowVector4d(b_W[i], 0, 0, 0);
  s.yaw_coeffs = Eigen::Vector4d(yaw_rad, 0, 0, 0);
  addSegment(s);
}

Eigen::Vector4d shiftCubic(const Eigen::Vector4d& c, double s) {
  return Eigen::Vector4d(c(0) + c(1) * s + c(2) * s * s + c(3) * s * s * s, c(1) + 2 * c(2) * s + 3 * c(3) * s * s,
                         c(2) + 3 * c(3) * s, c(3));
}

void PiecewiseTrajectory::addSmoothStraight(const Vec3& a_W, const Vec3& b_W, double yaw0, double dyaw, double T) {
  if (!(T > 0)) {
    addStraight(a_W, b_W, yaw0 + dyaw, 0.0);
    return;
  }
  const double d = (b_W - a_W).norm();
  const Vec3 u = d > 0 ? Vec3((b_W - a_W) / d) : Vec3::Zero();
  const double A = 8.0 * d / (T * T), j = 4.0 * A / T;
  const Eigen::Vector4d yaw = restToRestCubic(yaw0, yaw0 + dyaw, T);
  const double starts[3] = {0.0, T / 4, 3 * T / 4}, durations[3] = {T / 4, T / 2, T / 4}, jerks[3] = {j, -j, j};
  Eigen::Vector4d s(0, 0, 0, 0);  // the scalar profile along u, as a cubic of the current piece
  for (int k = 0; k < 3; ++k) {
    if (k > 0) s = shiftCubic(s, durations[k - 1]);
    s(3) = jerks[k] / 6.0;
    Segment seg;
    seg.duration_s = durations[k];
    for (int i = 0; i < 3; ++i) seg.pos_coeffs.row(i) = (u[i] * s).transpose();
    seg.pos_coeffs(0, 0) += a_W[0];
    seg.pos_coeffs(1, 0) += a_W[1];
    seg.pos_coeffs(2, 0) += a_W[2];
    seg.yaw_coeffs = shiftCubic(yaw, starts[k]);
    addSegment(seg);
  }
}

TrajectoryPoint PiecewiseTrajectory::sample(double t_s) const {
  TrajectoryPoint out;
  if (segments_.empty()) return out;
  double t = std::max(0.0, t_s - start_time_s_);
  bool past_end = t >= total_s_;
  size_t i = 0;
  if (past_end) {
    i = segments_.size() - 1;
    t = segments_[i].duration_s;
  } else {
    while (i + 1 < segments_.size() && t > segments_[i].duration_s) {
      t -= segments_[i].duration_s;
      ++i;
    }
  }
  const Segment& s = segments_[i];
  const Eigen::Vector4d tp(1, t, t * t, t * t * t);
  const Eigen::Vector4d dtp(0, 1, 2 * t, 3 * t * t);
  const Eigen::Vector4d ddtp(0, 0, 2, 6 * t);
  out.p_W = s.pos_coeffs * tp;
  out.yaw_rad = s.yaw_coeffs.dot(tp);
  if (!past_end) {
    out.v_W = s.pos_coeffs * dtp;
    out.a_W = s.pos_coeffs * ddtp;
    out.yaw_rate_radps = s.yaw_coeffs.dot(dtp);
  }
  return out;
}

std::shared_ptr<const Trajectory> PiecewiseTrajectory::shifted(double new_start_s) const {
  auto out = std::make_shared<PiecewiseTrajectory>(*this);
  out->start_time_s_ = new_start_s;
  return out;
}

bool Trajectory::startsAtRest(double tol) const {
  const TrajectoryPoint s = sample(startTimeS());
  return s.v_W.norm() <= tol && s.a_W.norm() <= tol && std::fabs(s.yaw_rate_radps) <= tol;
}

}  // namespace faep::planner
