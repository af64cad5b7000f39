// Braking trajectories (emergency stops); see braking.h.
#include "faep/planner/braking.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace faep::planner {
namespace {

// Per axis: the cubic with value p, rate v, second derivative a at 0 and third derivative j.
Eigen::Matrix<double, 3, 4> cubicFrom(const Vec3& p, const Vec3& v, const Vec3& a, const Vec3& j) {
  Eigen::Matrix<double, 3, 4> c;
  c.col(0) = p;
  c.col(1) = v;
  c.col(2) = a / 2;
  c.col(3) = j / 6;
  return c;
}

}  // namespace

std::shared_ptr<PiecewiseTrajectory> brakingTrajectory(const TrajectoryPoint& s, double start_time_s,
                                                       const Limits& limits) {
  const double amax = limits.max_acc_mps2;
  const double jerk = 10.0 * amax;
  // Piece 1: ramp the acceleration to a_b, found by fixed-point iteration on its direction.
  Vec3 a_b = Vec3::Zero();
  double T1 = 0.0;
  Vec3 v1 = s.v_W;
  if (s.v_W.norm() > 1e-6 || s.a_W.norm() > 1e-6) {
    Vec3 dir = s.v_W.norm() > 1e-6 ? Vec3(s.v_W.normalized()) : Vec3(s.a_W.normalized());
    for (int it = 0; it < 8; ++it) {
      a_b = -amax * dir;
      T1 = (a_b - s.a_W).norm() / jerk;
      v1 = s.v_W + 0.5 * (s.a_W + a_b) * T1;
      if (v1.norm() < 1e-9) break;
      dir = v1.normalized();
    }
    if (v1.norm() < 1e-6) {
      // Stopped during the ramp: ramp to zero acceleration instead.
      a_b = Vec3::Zero();
      T1 = s.a_W.norm() / jerk;
      v1 = s.v_W + 0.5 * s.a_W * T1;
    }
  }
  const Eigen::Matrix<double, 3, 4> piece1 = cubicFrom(s.p_W, s.v_W, s.a_W, T1 > 0 ? Vec3((a_b - s.a_W) / T1) : Vec3::Zero());
  Eigen::Matrix<double, 3, 4> p1_end;
  for (int i = 0; i < 3; ++i) p1_end.row(i) = shiftCubic(piece1.row(i).transpose(), T1).transpose();
  // Piece 2: the deceleration fades from a_b to 0 over T2 = 2 |v1| / |a_b|.
  const double T2 = a_b.norm() > 1e-9 ? 2.0 * v1.norm() / a_b.norm() : 0.0;
  const Eigen::Matrix<double, 3, 4> piece2 =
      cubicFrom(p1_end.col(0), p1_end.col(1), a_b, T2 > 0 ? Vec3(-a_b / T2) : Vec3::Zero());
  Eigen::Matrix<double, 3, 4> p2_end;
  for (int i = 0; i < 3; ++i) p2_end.row(i) = shiftCubic(piece2.row(i).transpose(), T2).transpose();
  const Vec3 p_rest = p2_end.col(0);
  // Yaw: the rate fades quadratically over Ty.
  const double r0 = s.yaw_rate_radps;
  const double Ty = 2.0 * std::fabs(r0) / limits.yaw_acc_max_radps2;
  const Eigen::Vector4d yaw_piece =
      Ty > 0 ? Eigen::Vector4d(s.yaw_rad, r0, -r0 / Ty, r0 / (3 * Ty * Ty)) : Eigen::Vector4d(s.yaw_rad, 0, 0, 0);
  const double yaw_rest = shiftCubic(yaw_piece, Ty)(0);

  // Segments between the union of the pieces' breakpoints.
  std::vector<double> cuts{0.0};
  for (const double b : {T1, T1 + T2, Ty})
    if (b > 1e-9) cuts.push_back(b);
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end(), [](double a, double b) { return b - a < 1e-9; }), cuts.end());
  auto traj = std::make_shared<PiecewiseTrajectory>(start_time_s);
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double ta = cuts[k];
    PiecewiseTrajectory::Segment seg;
    seg.duration_s = cuts[k + 1] - ta;
    for (int i = 0; i < 3; ++i) {
      if (ta < T1 - 1e-12) seg.pos_coeffs.row(i) = shiftCubic(piece1.row(i).transpose(), ta).transpose();
      else if (ta < T1 + T2 - 1e-12) seg.pos_coeffs.row(i) = shiftCubic(piece2.row(i).transpose(), ta - T1).transpose();
      else seg.pos_coeffs.row(i) = Eigen::RowVector4d(p_rest[i], 0, 0, 0);
    }
    seg.yaw_coeffs = ta < Ty - 1e-12 ? shiftCubic(yaw_piece, ta) : Eigen::Vector4d(yaw_rest, 0, 0, 0);
    traj->addSegment(seg);
  }
  if (traj->segments().empty()) traj->addTurn(s.p_W, s.yaw_rad, s.yaw_rad, 0.1);
  return traj;
}

}  // namespace faep::planner
