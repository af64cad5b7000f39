// Uniform B-splines of any degree and dimension (position: degree 3, dim 3; yaw: degree 3, dim 1),
// the cubic interpolation fit used to turn sampled paths into control points, and the trajectory
// type that carries a position spline and a yaw spline.
#pragma once

#include <algorithm>

#include <Eigen/Core>
#include <vector>

#include "faep/common/types.h"
#include "faep/planner/trajectory.h"

namespace faep::motion {

// Control points Q_0..Q_{N-1} (columns of a dim x N matrix), degree p, knot span dt. The knots are
// u_i = (i - p) dt, i = 0..N+p, so the curve is defined on [0, (N - p) dt].
class UniformBspline {
 public:
  UniformBspline() = default;
  // Requires N > degree >= 0 and knot_span_s > 0.
  UniformBspline(const Eigen::MatrixXd& control_points, int degree, double knot_span_s);

  bool empty() const { return control_points_.cols() == 0; }
  int degree() const { return degree_; }
  int dim() const { return static_cast<int>(control_points_.rows()); }
  int numControlPoints() const { return static_cast<int>(control_points_.cols()); }
  double knotSpanS() const { return knot_span_s_; }
  // (N - p) dt.
  double durationS() const;
  const Eigen::MatrixXd& controlPoints() const { return control_points_; }
  void setControlPoints(const Eigen::MatrixXd& control_points) { control_points_ = control_points; }
  // Uniform time scaling: keeps the control points, so velocities scale by 1/k, accelerations 1/k^2.
  void setKnotSpan(double knot_span_s) { knot_span_s_ = knot_span_s; }

  // Value at t (clamped to [0, durationS()]), de Boor's algorithm.
  Eigen::VectorXd evaluate(double t_s) const;
  // The derivative spline: degree p - 1, control points (Q_{i+1} - Q_i) / dt, same knot span and
  // the same domain. A degree-0 spline's derivative is a zero spline of degree 0.
  UniformBspline derivative() const;

  // Cubic B-spline through K >= 2 points sampled every dt (point k at time k dt), with the start and
  // end velocity and acceleration (each a dim-vector): the N = K + 2 control points solve, in the
  // least-squares sense, the K + 4 rows
  //   (Q_k + 4 Q_{k+1} + Q_{k+2}) / 6      = point_k        k = 0..K-1
  //   (Q_{k+2} - Q_k) / (2 dt)              = v0 (k = 0), v1 (k = K-1)
  //   (Q_k - 2 Q_{k+1} + Q_{k+2}) / dt^2    = a0 (k = 0), a1 (k = K-1).
  // Consistent data (e.g. samples of a cubic polynomial) are met exactly; otherwise the residual is
  // shared. points is dim x K.
  static UniformBspline fromPoints(const Eigen::MatrixXd& points, const Eigen::VectorXd& v0,
                                   const Eigen::VectorXd& v1, const Eigen::VectorXd& a0,
                                   const Eigen::VectorXd& a1, double knot_span_s);
  static UniformBspline fromPoints(const std::vector<Vec3>& points, const Vec3& v0, const Vec3& v1, const Vec3& a0,
                                   const Vec3& a1, double knot_span_s);

  // The first three control points of a cubic B-spline whose value, velocity and acceleration at
  // t = 0 are p0, v0, a0 (the unique solution of the three rows above at k = 0):
  //   Q1 = p0 - dt^2 a0 / 6,  Q0 = p0 - dt v0 + dt^2 a0 / 3,  Q2 = p0 + dt v0 + dt^2 a0 / 3.
  static Eigen::MatrixXd cubicStartControlPoints(const Eigen::VectorXd& p0, const Eigen::VectorXd& v0,
                                                 const Eigen::VectorXd& a0, double knot_span_s);

 private:
  Eigen::MatrixXd control_points_;
  int degree_ = 3;
  double knot_span_s_ = 1.0;
};

// The largest norm of the second derivative (acceleration) of a cubic B-spline over its domain:
// exact, as that derivative is piecewise linear with its extremes at the knots (a sampled check
// on a grid that straddles the knots misses peaks).
double maxAccelerationNorm(const UniformBspline& cubic);

// Position (dim 3) and yaw (dim 1, unwrapped; may be empty = yaw 0) B-splines from startTimeS().
// durationS() is the position spline's; the yaw spline is sampled clamped to its own duration.
// Past the end the final position is held with zero velocity and acceleration.
class BsplineTrajectory final : public planner::Trajectory {
 public:
  BsplineTrajectory() = default;
  BsplineTrajectory(const UniformBspline& position, const UniformBspline& yaw, double start_time_s);

  double startTimeS() const override { return start_time_s_; }
  // The longer of the two splines: a yaw spline that outlasts the position one finishes its turn
  // with the vehicle holding its final position.
  double durationS() const override {
    return std::max(position_.empty() ? 0.0 : position_.durationS(), yaw_.empty() ? 0.0 : yaw_.durationS());
  }
  planner::TrajectoryPoint sample(double t_s) const override;
  std::shared_ptr<const planner::Trajectory> shifted(double new_start_s) const override;

  const UniformBspline& position() const { return position_; }
  const UniformBspline& yaw() const { return yaw_; }

 private:
  UniformBspline position_, velocity_, acceleration_;
  UniformBspline yaw_, yaw_rate_;
  double start_time_s_ = 0.0;
};

}  // namespace faep::motion
