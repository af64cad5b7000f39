// B-spline trajectory optimisation with NLopt L-BFGS, time scaling and the final feasibility check.
#include "faep/motion/bspline_optimizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "faep/common/timing.h"

namespace faep::motion {

bool BsplineOptimizerConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(ld_smooth >= 0 && ld_dist >= 0 && ld_feasi >= 0 && ld_start >= 0 && ld_end >= 0))
    os << "bspline_opt weights ld_* must be >= 0";
  else if (!(dist0_m > 0)) os << "bspline_opt.dist0_m = " << dist0_m << " must be > 0";
  else if (!(max_vel_mps > 0)) os << "bspline_opt.max_vel_mps = " << max_vel_mps << " must be > 0";
  else if (!(max_acc_mps2 > 0)) os << "bspline_opt.max_acc_mps2 = " << max_acc_mps2 << " must be > 0";
  else if (max_evaluations < 1) os << "bspline_opt.max_evaluations = " << max_evaluations << " must be >= 1";
  else if (!(max_time_s > 0)) os << "bspline_opt.max_time_s = " << max_time_s << " must be > 0";
  else if (!(xtol_rel >= 0)) os << "bspline_opt.xtol_rel = " << xtol_rel << " must be >= 0";
  else if (lbfgs_memory < 1 || lbfgs_memory > 1000) os << "bspline_opt.lbfgs_memory = " << lbfgs_memory << " must be in [1, 1000]";
  else if (max_rounds < 1) os << "bspline_opt.max_rounds = " << max_rounds << " must be >= 1";
  else if (!(check_dt_s > 0)) os << "bspline_opt.check_dt_s = " << check_dt_s << " must be > 0";
  else if (!(vel_tolerance >= 1 && acc_tolerance >= 1)) os << "bspline_opt tolerances must be >= 1";
  else if (!(ld_time >= 0 && w_time_lb >= 0)) os << "bspline_opt.ld_time and w_time_lb must be >= 0";
  else if (!(min_knot_span_s > 0 && max_knot_span_s > min_knot_span_s))
    os << "bspline_opt knot span bounds must satisfy 0 < min_knot_span_s (" << min_knot_span_s
       << ") < max_knot_span_s (" << max_knot_span_s << ")";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

const char* toString(OptimizerStatus s) {
  switch (s) {
    case OptimizerStatus::kSuccess: return "success";
    case OptimizerStatus::kInvalidInput: return "invalid_input";
    case OptimizerStatus::kOptimizerError: return "optimizer_error";
    case OptimizerStatus::kCollision: return "collision";
    case OptimizerStatus::kInfeasible: return "infeasible";
  }
  return "unknown";
}

namespace {

// Largest velocity / acceleration control-point norms of a cubic spline.
void derivativeBounds(const Eigen::MatrixXd& q, double dt, double* vmax, double* amax) {
  *vmax = 0;
  *amax = 0;
  for (int i = 0; i + 1 < q.cols(); ++i) *vmax = std::max(*vmax, (q.col(i + 1) - q.col(i)).norm() / dt);
  for (int i = 0; i + 2 < q.cols(); ++i)
    *amax = std::max(*amax, (q.col(i + 2) - 2 * q.col(i + 1) + q.col(i)).norm() / (dt * dt));
}

// The factor k >= 1 by which the knot span must grow for the hull of control points q to stay
// within v_lim / a_lim (velocities scale by 1 / k, accelerations by 1 / k^2) and the duration to
// reach time_lb_s.
double limitsScale(const Eigen::MatrixXd& q, double dt, double v_lim, double a_lim, double time_lb_s = 0.0) {
  double vb = 0, ab = 0;
  derivativeBounds(q, dt, &vb, &ab);
  return std::max({1.0, vb / v_lim, std::sqrt(ab / a_lim), time_lb_s / ((q.cols() - 3) * dt)});
}

struct NonFinite : std::exception {};

}  // namespace

double adjustTimeToLimits(UniformBspline* spline, double max_vel_mps, double max_acc_mps2) {
  const double k = limitsScale(spline->controlPoints(), spline->knotSpanS(), max_vel_mps, max_acc_mps2);
  spline->setKnotSpan(spline->knotSpanS() * k);
  return k;
}

double BsplineOptimizer::cost(const CollisionEnv& env, const Eigen::MatrixXd& q, double dt,
                              const BoundaryState& start, const Vec3& end_p, const Vec3& end_v,
                              Eigen::MatrixXd* grad, double time_lb_s, double* grad_dt) const {
  const BsplineOptimizerConfig& c = config_;
  const int N = static_cast<int>(q.cols());
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3, N);
  double f_s = 0, f_d = 0, f_f = 0, f_0 = 0, f_e = 0, f_t = 0;
  // Derivatives by dt at fixed control points, per term.
  double d_f = 0, d_0 = 0, d_e = 0, d_t = 0;
  Eigen::MatrixXd g_s = Eigen::MatrixXd::Zero(3, N), g_d = g_s, g_f = g_s, g_0 = g_s, g_e = g_s;

  // Smoothness: squared third differences (the jerk control points times dt^3).
  for (int i = 0; i + 3 < N; ++i) {
    const Vec3 j = q.col(i + 3) - 3 * q.col(i + 2) + 3 * q.col(i + 1) - q.col(i);
    f_s += j.squaredNorm();
    g_s.col(i + 3) += 2 * j;
    g_s.col(i + 2) -= 6 * j;
    g_s.col(i + 1) += 6 * j;
    g_s.col(i) -= 2 * j;
  }
  // Clearance: (d - dist0)^2 for control points closer than dist0 (the curve stays in their hull).
  for (int i = 0; i < N; ++i) {
    Vec3 dg;
    const double d = env.distance(q.col(i), &dg);
    if (!std::isfinite(d) || !dg.allFinite()) throw NonFinite();
    if (d < c.dist0_m) {
      f_d += (d - c.dist0_m) * (d - c.dist0_m);
      g_d.col(i) += 2 * (d - c.dist0_m) * dg;
    }
  }
  // Feasibility: (|V|^2 - vmax^2)^2 and (|A|^2 - amax^2)^2 where positive, on the derivative
  // control points (convex hull: |v(t)| <= max |V_i|).
  const double vm2 = c.max_vel_mps * c.max_vel_mps;
  const double am2 = c.max_acc_mps2 * c.max_acc_mps2;
  for (int i = 0; i + 1 < N; ++i) {
    const Vec3 V = (q.col(i + 1) - q.col(i)) / dt;
    const double s = V.squaredNorm() - vm2;
    if (s > 0) {
      f_f += s * s;
      const Vec3 dV = 4 * s * V / dt;
      g_f.col(i + 1) += dV;
      g_f.col(i) -= dV;
      d_f -= 4 * s * V.squaredNorm() / dt;  // |V|^2 ~ 1 / dt^2
    }
  }
  for (int i = 0; i + 2 < N; ++i) {
    const Vec3 A = (q.col(i + 2) - 2 * q.col(i + 1) + q.col(i)) / (dt * dt);
    const double s = A.squaredNorm() - am2;
    if (s > 0) {
      f_f += s * s;
      const Vec3 dA = 4 * s * A / (dt * dt);
      g_f.col(i + 2) += dA;
      g_f.col(i + 1) -= 2 * dA;
      g_f.col(i) += dA;
      d_f -= 8 * s * A.squaredNorm() / dt;  // |A|^2 ~ 1 / dt^4
    }
  }
  // Soft start: p(0), v(0), a(0) of the first three control points.
  if (!c.hard_start) {
    const Vec3 ep = (q.col(0) + 4 * q.col(1) + q.col(2)) / 6 - start.p_W;
    const Vec3 ev = (q.col(2) - q.col(0)) / (2 * dt) - start.v_W;
    const Vec3 ea = (q.col(0) - 2 * q.col(1) + q.col(2)) / (dt * dt) - start.a_W;
    f_0 = ep.squaredNorm() + ev.squaredNorm() + ea.squaredNorm();
    g_0.col(0) += 2 * ep / 6 - 2 * ev / (2 * dt) + 2 * ea / (dt * dt);
    g_0.col(1) += 2 * ep * 4 / 6 - 4 * ea / (dt * dt);
    g_0.col(2) += 2 * ep / 6 + 2 * ev / (2 * dt) + 2 * ea / (dt * dt);
    // v(0) ~ 1 / dt, a(0) ~ 1 / dt^2.
    d_0 = -2 * ev.dot(ev + start.v_W) / dt - 4 * ea.dot(ea + start.a_W) / dt;
  }
  // Soft end: p(T), v(T).
  if (!c.hard_end) {
    const Vec3 ep = (q.col(N - 3) + 4 * q.col(N - 2) + q.col(N - 1)) / 6 - end_p;
    const Vec3 ev = (q.col(N - 1) - q.col(N - 3)) / (2 * dt) - end_v;
    f_e = ep.squaredNorm() + ev.squaredNorm();
    g_e.col(N - 3) += 2 * ep / 6 - 2 * ev / (2 * dt);
    g_e.col(N - 2) += 2 * ep * 4 / 6;
    g_e.col(N - 1) += 2 * ep / 6 + 2 * ev / (2 * dt);
    d_e = -2 * ev.dot(ev + end_v) / dt;
  }
  // Minimum time: ld_time T, and w_time_lb (T - T_lb)^2 below the lower bound (weights included).
  if (c.min_time) {
    const double T = (N - 3) * dt;
    f_t = c.ld_time * T;
    d_t = c.ld_time * (N - 3);
    if (T < time_lb_s) {
      f_t += c.w_time_lb * (T - time_lb_s) * (T - time_lb_s);
      d_t += 2 * c.w_time_lb * (T - time_lb_s) * (N - 3);
    }
  }
  if (grad) *grad = c.ld_smooth * g_s + c.ld_dist * g_d + c.ld_feasi * g_f + c.ld_start * g_0 + c.ld_end * g_e;
  if (grad_dt) *grad_dt = c.ld_feasi * d_f + c.ld_start * d_0 + c.ld_end * d_e + d_t;
  return c.ld_smooth * f_s + c.ld_dist * f_d + c.ld_feasi * f_f + c.ld_start * f_0 + c.ld_end * f_e + f_t;
}

namespace {

struct ObjectiveData {
  const BsplineOptimizer* self = nullptr;
  const CollisionEnv* env = nullptr;
  Eigen::MatrixXd q;  // full control points; free columns [lo, hi) are overwritten from x
  int lo = 0, hi = 0;
  bool tie_end = false;  // end_at_rest: columns hi, hi + 1 copy column hi - 1
  double dt = 0;
  // min_time: x's last entry is the knot span; with a hard start the first three control points
  // follow it (cubicStartControlPoints).
  bool free_dt = false;
  bool hard_start = false;
  double time_lb_s = 0;
  BoundaryState start;
  Vec3 end_p, end_v;
  int evaluations = 0;
  bool non_finite = false;
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  nlopt::opt* opt = nullptr;
};

double objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<ObjectiveData*>(data);
  ++d->evaluations;
  for (int i = d->lo; i < d->hi; ++i)
    for (int k = 0; k < 3; ++k) d->q(k, i) = x[3 * (i - d->lo) + k];
  if (d->tie_end) d->q.col(d->hi) = d->q.col(d->hi + 1) = d->q.col(d->hi - 1);
  const size_t n_points = 3 * static_cast<size_t>(d->hi - d->lo);
  if (d->free_dt) {
    d->dt = x[n_points];
    if (d->hard_start)
      d->q.leftCols(3) = UniformBspline::cubicStartControlPoints(d->start.p_W, d->start.v_W, d->start.a_W, d->dt);
  }
  Eigen::MatrixXd g;
  double f = 0, g_dt = 0;
  try {
    f = d->self->cost(*d->env, d->q, d->dt, d->start, d->end_p, d->end_v, &g, d->time_lb_s,
                      d->free_dt ? &g_dt : nullptr);
  } catch (const NonFinite&) {
    f = std::numeric_limits<double>::quiet_NaN();
  }
  if (d->free_dt && d->hard_start && g.cols() == d->q.cols()) {
    // The pinned start points move with dt: q0 = p - dt v + dt^2 a / 3, q1 = p - dt^2 a / 6,
    // q2 = p + dt v + dt^2 a / 3.
    const Vec3& v = d->start.v_W;
    const Vec3& a = d->start.a_W;
    g_dt += g.col(0).dot(-v + 2 * d->dt * a / 3) + g.col(1).dot(-d->dt * a / 3) + g.col(2).dot(v + 2 * d->dt * a / 3);
  }
  if (!std::isfinite(f) || !g.allFinite() || !std::isfinite(g_dt)) {
    d->non_finite = true;
    d->opt->force_stop();
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    return 1e30;
  }
  if (f < d->best_f) {
    d->best_f = f;
    d->best_x = x;
  }
  if (d->tie_end) g.col(d->hi - 1) += g.col(d->hi) + g.col(d->hi + 1);
  if (!grad.empty()) {
    for (int i = d->lo; i < d->hi; ++i)
      for (int k = 0; k < 3; ++k) grad[3 * (i - d->lo) + k] = g(k, i);
    if (d->free_dt) grad[n_points] = g_dt;
  }
  return f;
}

}  // namespace

OptimizerResult BsplineOptimizer::optimize(const CollisionEnv& env, const UniformBspline& initial,
                                           const BoundaryState& start, const Vec3& end_p, const Vec3& end_v,
                                           double time_lb_s) const {
  const BsplineOptimizerConfig& c = config_;
  OptimizerResult res;
  std::string why;
  if (!c.IsValid(&why)) {
    res.message = why;
    return res;
  }
  if (initial.degree() != 3 || initial.dim() != 3 || initial.numControlPoints() < 7) {
    res.message = "initial spline must be cubic, 3-D, with at least 7 control points";
    return res;
  }
  Eigen::MatrixXd q = initial.controlPoints();
  double dt = initial.knotSpanS();
  const int N = static_cast<int>(q.cols());
  const int lo = c.hard_start ? 3 : 0;
  const bool tie_end = !c.hard_end && c.end_at_rest && end_v.isZero(0.0);
  const int hi = c.hard_end ? N - 3 : (tie_end ? N - 2 : N);
  if (hi <= lo) {
    res.message = "no free control points";
    return res;
  }
  // Start from a guess within the limits (the feasibility penalty is quartic in the excess and an
  // initial guess far beyond the limits makes L-BFGS's line search fail).
  // With a hard start the first three control points reproduce the start state at knot span `span`.
  auto pinStart = [&](Eigen::MatrixXd* points, double span) {
    if (c.hard_start) points->leftCols(3) = UniformBspline::cubicStartControlPoints(start.p_W, start.v_W, start.a_W, span);
  };
  {
    const double k0 = limitsScale(q, dt, c.max_vel_mps, c.max_acc_mps2, time_lb_s);
    dt *= k0;
    res.time_scale = k0;
  }
  pinStart(&q, dt);
  if (tie_end) q.col(N - 2) = q.col(N - 1) = q.col(N - 3);

  try {
    res.cost_initial = cost(env, q, dt, start, end_p, end_v, nullptr, time_lb_s);
  } catch (const NonFinite&) {
    res.status = OptimizerStatus::kOptimizerError;
    res.message = "environment returned a non-finite distance";
    return res;
  } catch (const std::exception& e) {
    res.status = OptimizerStatus::kOptimizerError;
    res.message = std::string("cost evaluation failed: ") + e.what();
    return res;
  }

  std::string nlopt_note;
  // Rounds 0 .. max_rounds - 1 optimise and then scale to the limits. With a hard start the
  // scaling re-pins the start points, which moves the second acceleration control point: one more
  // round then optimises at the final span without scaling (the final check judges it).
  for (int round = 0; round <= c.max_rounds; ++round) {
    if (round == c.max_rounds && !c.hard_start) break;
    res.rounds = round + 1;
    const int n_points = 3 * (hi - lo);
    // The knot span is optimised in the first round only: later rounds keep the span the scaling
    // set (otherwise each round would trade the limits against time again).
    const bool free_dt = c.min_time && round == 0;
    const int n = n_points + (free_dt ? 1 : 0);
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(n));
    ObjectiveData data;
    data.self = this;
    data.env = &env;
    data.q = q;
    data.lo = lo;
    data.hi = hi;
    data.tie_end = tie_end;
    data.dt = dt;
    data.free_dt = free_dt;
    data.hard_start = c.hard_start;
    data.time_lb_s = time_lb_s;
    data.start = start;
    data.end_p = end_p;
    data.end_v = end_v;
    data.opt = &opt;
    opt.set_min_objective(objective, &data);
    opt.set_maxeval(c.max_evaluations);
    if (c.wall_clock_limit) opt.set_maxtime(c.max_time_s);  // else max_evaluations alone (deterministic)
    opt.set_xtol_rel(c.xtol_rel);
    opt.set_vector_storage(static_cast<unsigned>(c.lbfgs_memory));
    std::vector<double> x(n);
    for (int i = lo; i < hi; ++i)
      for (int k = 0; k < 3; ++k) x[3 * (i - lo) + k] = q(k, i);
    if (free_dt) {
      // Only the knot span is bounded.
      std::vector<double> lb(n, -HUGE_VAL), ub(n, HUGE_VAL);
      lb[n_points] = c.min_knot_span_s;
      ub[n_points] = c.max_knot_span_s;
      dt = std::clamp(dt, c.min_knot_span_s, c.max_knot_span_s);
      x[n_points] = dt;
      opt.set_lower_bounds(lb);
      opt.set_upper_bounds(ub);
    }
    double f = 0;
    const Stopwatch round_clock;
    // Runs after the NLopt call however it ends: a round past its time limit is an overrun.
    struct OverrunCheck {
      const Stopwatch& clock;
      double limit_ms;
      OptimizerResult& res;
      ~OverrunCheck() {
        const double over = clock.elapsedMs() - limit_ms;
        if (over > 0 && limit_ms > 0) ++res.time_limit_overruns, res.max_overrun_ms = std::max(res.max_overrun_ms, over);
      }
    };
    try {
      const OverrunCheck check{round_clock, c.wall_clock_limit ? 1000.0 * c.max_time_s : 0.0, res};
      const nlopt::result r = opt.optimize(x, f);
      nlopt_note = "nlopt result " + std::to_string(static_cast<int>(r));
    } catch (const nlopt::roundoff_limited&) {
      // L-BFGS stopped by rounding near the optimum: x holds the best point found; keep it.
      nlopt_note = "nlopt roundoff limited";
    } catch (const nlopt::forced_stop&) {
      res.evaluations += data.evaluations;
      res.status = OptimizerStatus::kOptimizerError;
      res.message = data.non_finite ? "environment returned a non-finite distance" : "nlopt forced stop";
      return res;
    } catch (const std::runtime_error& e) {
      // Either NLopt's generic failure (NLOPT_FAILURE, e.g. a failed line search) -- then keep the
      // best point evaluated, the final check judges it -- or an exception of the environment
      // passed through NLopt, which is an error.
      if (std::string(e.what()) == "nlopt failure" && !data.best_x.empty()) {
        x = data.best_x;
        nlopt_note = "nlopt failure, kept the best point";
      } else {
        res.evaluations += data.evaluations;
        res.status = OptimizerStatus::kOptimizerError;
        res.message = std::string("nlopt: ") + e.what();
        return res;
      }
    } catch (const std::exception& e) {
      // std::invalid_argument, std::bad_alloc, or another exception of the environment.
      res.evaluations += data.evaluations;
      res.status = OptimizerStatus::kOptimizerError;
      res.message = std::string("nlopt: ") + e.what();
      return res;
    }
    res.evaluations += data.evaluations;
    for (int i = lo; i < hi; ++i)
      for (int k = 0; k < 3; ++k) q(k, i) = x[3 * (i - lo) + k];
    if (tie_end) q.col(N - 2) = q.col(N - 1) = q.col(N - 3);
    if (free_dt) {
      res.time_scale *= x[n_points] / dt;
      dt = x[n_points];
      pinStart(&q, dt);
    }

    if (round == c.max_rounds) break;
    // Time scaling to the limits and the lower bound; with a hard start, re-pin the start control
    // points at the new knot span (scaling alone would divide the start velocity by k) and optimise
    // again.
    const double k = limitsScale(q, dt, c.max_vel_mps, c.max_acc_mps2, time_lb_s);
    if (k <= 1.0 + 1e-9) break;
    dt *= k;
    res.time_scale *= k;
    pinStart(&q, dt);
  }
  // With a hard start, re-pinning after the last scaling moves the second and third control points
  // and may leave the hull above the limits: scale and re-pin again until it is within them (the
  // pinned points' own bound tends to the start acceleration as dt grows, so this ends).
  // The first acceleration control point is the start acceleration itself, which no scaling
  // changes: the limits it is held to are at least the start's own speed and acceleration. A pass
  // is kept only while it lowers the excess (a fast start turning back does not converge; the
  // final check then judges).
  if (c.hard_start) {
    const double v_lim = std::max(c.max_vel_mps, start.v_W.norm());
    const double a_lim = std::max(c.max_acc_mps2, start.a_W.norm());
    double excess = limitsScale(q, dt, v_lim, a_lim);
    for (int pass = 0; pass < 20 && excess > 1.0 + 1e-9; ++pass) {
      const double k = std::min(excess, c.max_knot_span_s / dt);
      if (k <= 1.0 + 1e-9) break;
      Eigen::MatrixXd trial = q;
      pinStart(&trial, dt * k);
      const double trial_excess = limitsScale(trial, dt * k, v_lim, a_lim);
      if (trial_excess >= excess) break;
      q = trial;
      dt *= k;
      res.time_scale *= k;
      excess = trial_excess;
    }
  }
  res.cost_final = cost(env, q, dt, start, end_p, end_v, nullptr, time_lb_s);
  res.spline = UniformBspline(q, 3, dt);

  // Final check on samples.
  const UniformBspline vel = res.spline.derivative();
  const double T = res.spline.durationS();
  // Bounded in double before the cast: an absurd duration must not overflow or spin.
  const int steps = std::max(1, static_cast<int>(std::min(1e6, std::ceil(T / c.check_dt_s))));
  res.min_distance_m = std::numeric_limits<double>::infinity();
  std::ostringstream collision;
  for (int s = 0; s <= steps; ++s) {
    const double t = T * s / steps;
    const Vec3 p = res.spline.evaluate(t);
    res.min_distance_m = std::min(res.min_distance_m, env.distance(p, nullptr));
    res.max_speed_mps = std::max(res.max_speed_mps, vel.evaluate(t).norm());
    if (collision.str().empty() && !env.isFree(p))
      collision << "collision at t = " << t << " s, p = (" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  }
  // The acceleration's peaks are at the knots (exact there; samples would straddle them).
  res.max_acc_mps2 = maxAccelerationNorm(res.spline);
  res.end_error_m = (res.spline.evaluate(T) - end_p).norm();
  std::ostringstream os;
  if (!collision.str().empty()) {
    res.status = OptimizerStatus::kCollision;
    os << collision.str();
  } else if (res.max_speed_mps > c.vel_tolerance * c.max_vel_mps) {
    res.status = OptimizerStatus::kInfeasible;
    os << "speed " << res.max_speed_mps << " m/s exceeds " << c.vel_tolerance << " x " << c.max_vel_mps;
  } else if (res.max_acc_mps2 > c.acc_tolerance * c.max_acc_mps2) {
    res.status = OptimizerStatus::kInfeasible;
    os << "acceleration " << res.max_acc_mps2 << " m/s^2 exceeds " << c.acc_tolerance << " x " << c.max_acc_mps2;
  } else {
    res.status = OptimizerStatus::kSuccess;
    os << "ok";
  }
  os << " (" << nlopt_note << ", " << res.evaluations << " evaluations, " << res.rounds << " rounds)";
  res.message = os.str();
  return res;
}

}  // namespace faep::motion
