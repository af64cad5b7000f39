// Yaw B-spline optimisation (FAEP Eq. (10)) and the two-stage heading (Algorithm 1, Eq. (7)-(9)).
#include "faep/heading/yaw_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <Eigen/QR>
#include <Eigen/SparseCholesky>
#include <sstream>

namespace faep::heading {

bool HeadingConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(yaw_rate_max_radps > 0)) os << "heading.yaw_rate_max_radps = " << yaw_rate_max_radps << " must be > 0";
  else if (!(yaw_acc_max_radps2 > 0)) os << "heading.yaw_acc_max_radps2 = " << yaw_acc_max_radps2 << " must be > 0";
  else if (!(tau >= 1)) os << "heading.tau = " << tau << " must be >= 1";
  else if (!(early_turn_factor == 0 || (early_turn_factor >= 1 && early_turn_factor <= 100)))
    os << "heading.early_turn_factor = " << early_turn_factor << " must be 0 (off) or in [1, 100]";
  else if (!(early_turn_min_s >= 0.1 && early_turn_min_s <= 60))
    os << "heading.early_turn_min_s = " << early_turn_min_s << " must be in [0.1, 60]";
  else if (!(time_bound_scale >= 0 && time_bound_scale <= 1))
    os << "heading.time_bound_scale = " << time_bound_scale << " must be in [0, 1]";
  else if (!(local_radius_m > 0)) os << "heading.local_radius_m = " << local_radius_m << " must be > 0";
  else if (!(max_bearing_deg > 0 && max_bearing_deg <= 180)) os << "heading.max_bearing_deg must be in (0, 180]";
  else if (!(knot_span_s > 0)) os << "heading.knot_span_s = " << knot_span_s << " must be > 0";
  else if (min_segments < 1) os << "heading.min_segments = " << min_segments << " must be >= 1";
  else if (look_ahead_segments < 0 || look_ahead_segments > 1000)
    os << "heading.look_ahead_segments = " << look_ahead_segments << " must be in [0, 1000]";
  else if (segments < 0 || segments > 1000) os << "heading segments = " << segments << " must be in [0, 1000]";
  else if (!(gamma_smooth >= 0 && gamma_start >= 0 && gamma_end >= 0 && gamma_feasi >= 0 && gamma_middle >= 0))
    os << "heading.gamma_* must be >= 0";
  else if (!(feasibility_margin > 0 && feasibility_margin <= 1)) os << "heading.feasibility_margin must be in (0, 1]";
  else if (max_active_set_iterations < 1) os << "heading.max_active_set_iterations must be >= 1";
  else if (!(look_ahead_s > 0 && relax_time_s >= 0 && look_ahead_min_m >= 0 && gamma_waypoint >= 0))
    os << "heading.look_ahead_s must be > 0 and heading.relax_time_s, look_ahead_min_m, gamma_waypoint >= 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

const char* toString(HeadingStatus s) {
  switch (s) {
    case HeadingStatus::kSuccess: return "success";
    case HeadingStatus::kInvalidInput: return "invalid_input";
    case HeadingStatus::kOptimizerError: return "optimizer_error";
  }
  return "unknown";
}

// ---- Algorithm 1 helpers ---------------------------------------------------------------------

std::vector<int> viewpointsInLocal(const Vec3& p0, const Viewpoint& next, const std::vector<Viewpoint>& vps,
                                   const LineOfSightFn& los, const HeadingConfig& cfg) {
  std::vector<int> ids;
  const Vec3 to_next = next.p_W - p0;
  const double cos_max = std::cos(cfg.max_bearing_deg * M_PI / 180.0);
  for (size_t i = 0; i < vps.size(); ++i) {
    const Vec3 d = vps[i].p_W - p0;
    if (d.norm() >= cfg.local_radius_m) continue;
    if (d.norm() > 1e-9 && to_next.norm() > 1e-9) {
      const double c = d.dot(to_next) / (d.norm() * to_next.norm());
      if (!(c > cos_max)) continue;  // angle >= max_bearing_deg
    }
    if (los && !los(p0, vps[i].p_W)) continue;
    ids.push_back(static_cast<int>(i));
  }
  return ids;
}

double findMiddleYaw(double yaw0, const std::vector<Viewpoint>& vps, const std::vector<int>& ids) {
  double best = -1.0;
  double yaw = yaw0;
  for (int i : ids) {
    const double change = angleDistance(vps[i].yaw_rad, yaw0);
    if (change > best) {
      best = change;
      yaw = vps[i].yaw_rad;
    }
  }
  return yaw;
}

TwoMinTime calculateTwoMinTime(double x0, double xm, double xn, double rate) {
  // FAEP Eq. (7), (8); angleDistance(a, b) = min(|a - b|, 2 pi - |a - b|) for wrapped differences.
  TwoMinTime t;
  t.t1_s = angleDistance(xm, x0) / rate;
  t.t2_s = angleDistance(xn, xm) / rate;
  return t;
}

double calculateMinTime(double x0, double xn, double rate) { return angleDistance(xn, x0) / rate; }

TwoStageTime twoStageMinTime(const TwoMinTime& t, double tau) {
  TwoStageTime out;
  out.t_min_s = tau * (t.t1_s + t.t2_s);  // FAEP Eq. (9)
  const double sum = t.t1_s + t.t2_s;
  out.ratio = sum > 0 ? t.t1_s / sum : 0.0;
  out.ratio_paper = out.t_min_s > 0 ? t.t1_s / out.t_min_s : 0.0;
  return out;
}

HeadingDecision decideHeading(const Vec3& p0, double yaw0, const Viewpoint& next, const std::vector<Viewpoint>& vps,
                              const LineOfSightFn& los, const HeadingConfig& cfg) {
  HeadingDecision d;
  const std::vector<int> ids = viewpointsInLocal(p0, next, vps, los, cfg);
  d.num_local = static_cast<int>(ids.size());
  if (d.num_local > 1) {
    d.two_stage = true;
    d.yaw_middle_rad = findMiddleYaw(yaw0, vps, ids);
    d.times = calculateTwoMinTime(yaw0, d.yaw_middle_rad, next.yaw_rad, cfg.yaw_rate_max_radps);
    const TwoStageTime ts = twoStageMinTime(d.times, cfg.tau);
    d.t_min_s = ts.t_min_s;
    d.ratio = ts.ratio;
  } else {
    d.t_min_s = calculateMinTime(yaw0, next.yaw_rad, cfg.yaw_rate_max_radps);
  }
  return d;
}

// ---- Eq. (10) ---------------------------------------------------------------------------------

namespace {

// A linear functional of the control points: value = sum w_j q_{first + j}.
struct Probe {
  int first = 0;
  double w[4] = {0, 0, 0, 0};
};

// Cubic uniform basis at t (value, or first derivative with deriv = true).
Probe basisAt(double t, double dt, int nseg, bool deriv) {
  Probe p;
  int k = static_cast<int>(std::floor(t / dt));
  k = std::clamp(k, 0, nseg - 1);
  const double u = std::clamp(t / dt - k, 0.0, 1.0);
  p.first = k;
  if (!deriv) {
    p.w[0] = (1 - u) * (1 - u) * (1 - u) / 6;
    p.w[1] = (3 * u * u * u - 6 * u * u + 4) / 6;
    p.w[2] = (-3 * u * u * u + 3 * u * u + 3 * u + 1) / 6;
    p.w[3] = u * u * u / 6;
  } else {
    p.w[0] = -(1 - u) * (1 - u) / 2 / dt;
    p.w[1] = (3 * u * u - 4 * u) / 2 / dt;
    p.w[2] = (-3 * u * u + 2 * u + 1) / 2 / dt;
    p.w[3] = u * u / 2 / dt;
  }
  return p;
}

// Hard start (HeadingConfig::hard_start): yaw(0) = (q0 + 4 q1 + q2) / 6 = y0 and
// yaw'(0) = (q2 - q0) / (2 dt) = r0 give q0 = 3 y0 - 2 q1 - dt r0, q2 = 3 y0 - 2 q1 + dt r0, so the
// free variables are z = (q1, q3, ..., q_{N-1}). eliminateStart rewrites A q = b as A' z = b'.
void eliminateStart(double y0, double r0, double dt, Eigen::MatrixXd* A, Eigen::VectorXd* b) {
  const int N = static_cast<int>(A->cols());
  const Eigen::VectorXd a0 = A->col(0), a1 = A->col(1), a2 = A->col(2);
  *b -= a0 * (3 * y0 - dt * r0) + a2 * (3 * y0 + dt * r0);
  Eigen::MatrixXd R(A->rows(), N - 2);
  R.col(0) = a1 - 2 * a0 - 2 * a2;
  R.rightCols(N - 3) = A->rightCols(N - 3);
  *A = std::move(R);
}

// The full control points from z (see eliminateStart).
Eigen::VectorXd startControlPoints(double y0, double r0, double dt, const Eigen::VectorXd& z) {
  const int N = static_cast<int>(z.size()) + 2;
  Eigen::VectorXd q(N);
  q(1) = z(0);
  q(0) = 3 * y0 - 2 * z(0) - dt * r0;
  q(2) = 3 * y0 - 2 * z(0) + dt * r0;
  q.tail(N - 3) = z.tail(N - 3);
  return q;
}

struct Target {
  Probe probe;
  double value;
  double weight;
};

// Solves Eq. (10) over duration T; with has_middle, also passes yaw_m at t_m; `waypoints` (already
// unwrapped) are soft targets of weight gamma_waypoint.
YawPlan solveYaw(double yaw0, double rate0, double yaw_n, double T, bool has_middle, double yaw_m, double t_m,
                 const HeadingConfig& cfg, const std::vector<YawWaypoint>& waypoints = {}) {
  YawPlan plan;
  std::string why;
  if (!cfg.IsValid(&why)) {
    plan.message = why;
    return plan;
  }
  if (!(T > 0) || !std::isfinite(T)) {
    plan.message = "yaw duration must be > 0";
    return plan;
  }
  // At most kMaxYawSegments (in double before the cast): the dense solve is O(N^2) memory, and a
  // long, slow flight must not turn into a matrix of gigabytes; past it the knots are longer.
  constexpr double kMaxYawSegments = 400;
  const int nseg = cfg.segments > 0
                       ? cfg.segments
                       : std::max(cfg.min_segments,
                                  static_cast<int>(std::min(kMaxYawSegments, std::ceil(T / cfg.knot_span_s - 1e-9))));
  const double dt = T / nseg;
  const int N = nseg + 3;
  std::vector<Target> targets;
  if (!cfg.hard_start) {
    targets.push_back({basisAt(0, dt, nseg, false), yaw0, cfg.gamma_start});
    targets.push_back({basisAt(0, dt, nseg, true), rate0, cfg.gamma_start});
  }
  targets.push_back({basisAt(T, dt, nseg, false), yaw_n, cfg.gamma_end});
  targets.push_back({basisAt(T, dt, nseg, true), 0.0, cfg.gamma_end});
  if (has_middle) targets.push_back({basisAt(t_m, dt, nseg, false), yaw_m, cfg.gamma_middle});
  for (const YawWaypoint& w : waypoints)
    if (w.t_s > 0 && w.t_s < T) targets.push_back({basisAt(w.t_s, dt, nseg, false), w.yaw_rad, cfg.gamma_waypoint});

  // Eq. (10) with quadratic hinge penalties gamma4 (|V_i| - w)^2 for |V_i| > w (and likewise for
  // the acceleration control points) is a piecewise-quadratic least-squares problem: solve it by
  // active-set iterations -- linear least squares with the currently violated derivative control
  // points pulled to the (margin-shrunk) limit, recompute the violations, repeat until the set
  // stops changing. Deterministic, no line searches.
  const double w_lim = cfg.feasibility_margin * cfg.yaw_rate_max_radps;
  const double a_lim = cfg.feasibility_margin * cfg.yaw_acc_max_radps2;
  const int n_rate = N - 1, n_acc = N - 2;
  std::vector<int> rate_sign(n_rate, 0), acc_sign(n_acc, 0);  // active set: -1 / +1, 0 inactive
  Eigen::VectorXd q = Eigen::VectorXd::Zero(N);
  int iterations = 0;
  for (; iterations < cfg.max_active_set_iterations; ++iterations) {
    int active = 0;
    for (int v : rate_sign) active += v != 0;
    for (int v : acc_sign) active += v != 0;
    const int rows = (N - 3) + static_cast<int>(targets.size()) + active;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, N);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
    int r = 0;
    const double ws = std::sqrt(cfg.gamma_smooth);
    for (int i = 0; i + 3 < N; ++i, ++r) {  // gamma1 f_s: third differences
      A(r, i) = -ws;
      A(r, i + 1) = 3 * ws;
      A(r, i + 2) = -3 * ws;
      A(r, i + 3) = ws;
    }
    for (const Target& t : targets) {  // gamma2, gamma3, middle yaw
      const double w = std::sqrt(t.weight);
      for (int k = 0; k < 4; ++k) A(r, t.probe.first + k) = w * t.probe.w[k];
      b(r++) = w * t.value;
    }
    const double wf = std::sqrt(cfg.gamma_feasi);
    for (int i = 0; i < n_rate; ++i) {  // gamma4 f_rate
      if (!rate_sign[i]) continue;
      A(r, i) = -wf / dt;
      A(r, i + 1) = wf / dt;
      b(r++) = wf * rate_sign[i] * w_lim;
    }
    for (int i = 0; i < n_acc; ++i) {  // gamma4 f_acc
      if (!acc_sign[i]) continue;
      A(r, i) = wf / (dt * dt);
      A(r, i + 1) = -2 * wf / (dt * dt);
      A(r, i + 2) = wf / (dt * dt);
      b(r++) = wf * acc_sign[i] * a_lim;
    }
    if (cfg.hard_start) eliminateStart(yaw0, rate0, dt, &A, &b);
    if (waypoints.empty()) {
      q = A.colPivHouseholderQr().solve(b);
    } else {
      // With FUEL's look-ahead waypoints the active set takes more iterations, and a long plan has
      // ~150 control points: a dense QR per iteration cost up to 0.4 s per plan. Every row touches
      // at most 4 neighbouring control points, so the normal equations are banded: sparse LDLT.
      std::vector<Eigen::Triplet<double>> trip;
      trip.reserve(static_cast<size_t>(rows) * 16);
      Eigen::VectorXd atb = Eigen::VectorXd::Zero(A.cols());
      std::vector<int> nz;
      for (int i = 0; i < rows; ++i) {
        nz.clear();
        for (int j = 0; j < A.cols(); ++j)
          if (A(i, j) != 0.0) nz.push_back(j);
        for (int j : nz) {
          atb(j) += A(i, j) * b(i);
          for (int k : nz) trip.emplace_back(j, k, A(i, j) * A(i, k));
        }
      }
      const int nv = static_cast<int>(A.cols());
      Eigen::SparseMatrix<double> ata(nv, nv);
      ata.setFromTriplets(trip.begin(), trip.end());
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(ata);
      q = ldlt.info() == Eigen::Success ? Eigen::VectorXd(ldlt.solve(atb)) : A.colPivHouseholderQr().solve(b);
    }
    if (cfg.hard_start) q = startControlPoints(yaw0, rate0, dt, q);
    if (!q.allFinite()) {
      plan.status = HeadingStatus::kOptimizerError;
      plan.message = "yaw least squares produced non-finite control points";
      return plan;
    }
    bool changed = false;
    // A constraint stays active while the unpenalised direction would still violate it: keep the
    // sign while the value sits at (or beyond) the limit, drop it once well inside.
    for (int i = 0; i < n_rate; ++i) {
      const double V = (q(i + 1) - q(i)) / dt;
      int s = rate_sign[i];
      if (std::fabs(V) > w_lim) s = V > 0 ? 1 : -1;
      else if (s != 0 && std::fabs(V) < w_lim * 0.98) s = 0;
      changed |= s != rate_sign[i];
      rate_sign[i] = s;
    }
    for (int i = 0; i < n_acc; ++i) {
      const double Ac = (q(i + 2) - 2 * q(i + 1) + q(i)) / (dt * dt);
      int s = acc_sign[i];
      if (std::fabs(Ac) > a_lim) s = Ac > 0 ? 1 : -1;
      else if (s != 0 && std::fabs(Ac) < a_lim * 0.98) s = 0;
      changed |= s != acc_sign[i];
      acc_sign[i] = s;
    }
    if (!changed) break;
  }
  const std::string note = "ok (" + std::to_string(iterations + 1) + " active-set iterations)";
  Eigen::MatrixXd cp(1, N);
  cp.row(0) = q.transpose();
  plan.yaw = motion::UniformBspline(cp, 3, dt);
  plan.status = HeadingStatus::kSuccess;
  plan.message = note;
  plan.yaw_end_rad = yaw_n;
  plan.iterations = iterations + 1;
  return plan;
}

}  // namespace

std::vector<YawWaypoint> lookAheadWaypoints(const motion::UniformBspline& position, const HeadingConfig& cfg) {
  std::vector<YawWaypoint> out;
  if (position.empty()) return out;
  const double T = position.durationS();
  const double span = cfg.look_ahead_segments > 0 ? T / cfg.look_ahead_segments : cfg.knot_span_s;
  constexpr int kMaxLookAheadWaypoints = 1000;  // bounds the loop and the solve's rows
  for (int k = 1; k <= kMaxLookAheadWaypoints; ++k) {
    const double t = k * span;
    if (!(t < T - cfg.relax_time_s)) break;
    const Vec3 d = position.evaluate(std::min(T, t + cfg.look_ahead_s)) - position.evaluate(t);
    if (std::hypot(d.x(), d.y()) < cfg.look_ahead_min_m) continue;
    out.push_back({t, std::atan2(d.y(), d.x())});
  }
  return out;
}

YawPlan planYaw(double yaw0, double yaw_end, double duration_s, const HeadingConfig& cfg, double rate0,
                const std::vector<YawWaypoint>& waypoints) {
  // Unwrap: each waypoint by the shortest turn from the one before, the end from the last.
  std::vector<YawWaypoint> unwrapped = waypoints;
  double ref = yaw0;
  for (YawWaypoint& w : unwrapped) ref = w.yaw_rad = ref + wrapAngle(w.yaw_rad - ref);
  const double yaw_n = ref + wrapAngle(yaw_end - ref);  // shortest turn
  return solveYaw(yaw0, rate0, yaw_n, duration_s, false, 0.0, 0.0, cfg, unwrapped);
}

YawPlan planTwoStageHeading(const HeadingDecision& d, double yaw0, double yaw_n, double t_real, const HeadingConfig& cfg,
                            double rate0, const std::vector<YawWaypoint>& waypoints) {
  if (!d.two_stage || t_real < d.t_min_s) {
    YawPlan p = planYaw(yaw0, yaw_n, t_real, cfg, rate0, waypoints);
    if (p.ok() && d.two_stage) p.message += " (single stage: T_real < T_min)";
    return p;
  }
  // Shortest turns: x0 -> xm, then xm -> xn.
  const double ym = yaw0 + wrapAngle(d.yaw_middle_rad - yaw0);
  const double yn = ym + wrapAngle(yaw_n - ym);
  const double t_m = t_real * d.ratio;  // Y1 over T_real R, Y2 over T_real (1 - R)
  YawPlan p = solveYaw(yaw0, rate0, yn, t_real, true, ym, t_m, cfg);
  p.two_stage = true;
  p.yaw_middle_rad = ym;
  p.t_middle_s = t_m;
  return p;
}

motion::UniformBspline stretchYaw(const motion::UniformBspline& yaw, double factor, const HeadingConfig& cfg,
                                  double yaw0, double rate0) {
  Eigen::MatrixXd cp = yaw.controlPoints();
  const double dt = yaw.knotSpanS() * factor;
  if (cfg.hard_start && cp.cols() >= 4) {
    cp(0, 0) = 3 * yaw0 - 2 * cp(0, 1) - dt * rate0;
    cp(0, 2) = 3 * yaw0 - 2 * cp(0, 1) + dt * rate0;
  }
  return motion::UniformBspline(cp, yaw.degree(), dt);
}

}  // namespace faep::heading
