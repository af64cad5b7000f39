// Gradient-based refinement of a cubic position B-spline (FUEL's trajectory optimisation, re-derived):
// smoothness, ESDF clearance, velocity/acceleration feasibility and boundary states, solved with
// NLopt L-BFGS over the control points; then uniform time scaling to the limits and a final check.
#pragma once

#include <string>

#include "faep/common/types.h"
#include "faep/motion/environment.h"
#include "faep/motion/uniform_bspline.h"

namespace faep::motion {

struct BsplineOptimizerConfig {
  // Cost weights (FUEL's ld_*): total = ld_smooth f_s + ld_dist f_d + ld_feasi f_f + ld_start f_0 + ld_end f_e.
  double ld_smooth = 20.0;
  double ld_dist = 10.0;
  double ld_feasi = 2.0;
  double ld_start = 100.0;
  double ld_end = 0.5;
  // Control points closer than this to an obstacle are pushed away: f_d = sum (d - dist0)^2 (m).
  double dist0_m = 0.7;
  double max_vel_mps = 2.0;
  double max_acc_mps2 = 2.0;
  // Hard start: the first three control points are fixed to reproduce the start p, v, a exactly
  // (ld_start unused). Otherwise the start state is a soft ld_start term.
  bool hard_start = true;
  // Hard end: the last three control points stay as given (end p, v, a of the initial spline).
  // Otherwise end position and velocity are a soft ld_end term (FUEL).
  bool hard_end = false;
  // End at rest: with a soft end and a zero end velocity, the last three control points are tied
  // together (q[N-2] = q[N-1] = q[N-3], only q[N-3] is free), so the spline ends with exactly zero
  // velocity and acceleration and the end position stays soft. FUEL's soft end leaves a residual
  // end velocity, which the vehicle must kill in one control step when no next plan arrives
  // before the end: with the minimum-time term pulling the end faster, flown accelerations of
  // 5-14 m/s^2 were seen on the office. On by default.
  bool end_at_rest = true;
  // Minimum time (FUEL's min_time, ld_time): the knot span is optimised with the control points,
  // with cost ld_time T (T = (N - 3) dt, the duration) and, below the time lower bound T_lb,
  // w_time_lb (T - T_lb)^2; the feasibility terms hold T back. The span stays in
  // [min_knot_span_s, max_knot_span_s]. The span is free in the first round only (see
  // max_rounds). Off: the span of the initial spline is kept (and only scaled up to the limits).
  bool min_time = true;
  double ld_time = 1.0;
  double w_time_lb = 10.0;
  double min_knot_span_s = 0.01;
  double max_knot_span_s = 5.0;
  // NLopt budget: evaluations decide (deterministic); the time limit is only a safety net.
  // max_time_s applies only while wall_clock_limit is on: the deterministic compute-time modes
  // (`--compute-time zero` or seconds) turn it off, so max_evaluations alone stops a round and a
  // loaded host gives the same result; `measured` keeps the limit, as a real vehicle would.
  int max_evaluations = 2000;
  double max_time_s = 0.1;
  bool wall_clock_limit = true;
  double xtol_rel = 1e-5;
  // L-BFGS memory (correction pairs). NLopt's default heuristic stores up to ~2^17 / n of them, so
  // each iteration costs O(iterations x n) and a long optimisation grows quadratically; 10 is the
  // customary L-BFGS value.
  int lbfgs_memory = 10;
  // Optimise / time-scale rounds: after each optimisation, if the sampled speed or acceleration
  // exceeds the limit (or the duration is below the time lower bound), the knot span is scaled up,
  // the start control points re-pinned and the control points optimised again.
  int max_rounds = 3;
  // Final check: sampled every <= check_dt_s, free and |v| <= vel_tolerance vmax, |a| <= acc_tolerance amax.
  double check_dt_s = 0.05;
  double vel_tolerance = 1.05;
  double acc_tolerance = 1.05;

  bool IsValid(std::string* why) const;
};

enum class OptimizerStatus { kSuccess, kInvalidInput, kOptimizerError, kCollision, kInfeasible };
const char* toString(OptimizerStatus s);

struct BoundaryState {
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
};

struct OptimizerResult {
  OptimizerStatus status = OptimizerStatus::kInvalidInput;
  std::string message;
  // The optimised spline (also filled on kCollision / kInfeasible, for inspection).
  UniformBspline spline;
  int evaluations = 0;
  int rounds = 0;
  // Rounds whose NLopt call ran past max_time_s, and the most one ran past it (ms): the report's
  // budget overruns (NLopt checks its clock after each evaluation).
  int time_limit_overruns = 0;
  double max_overrun_ms = 0.0;
  double cost_initial = 0.0;
  double cost_final = 0.0;
  // Product of the knot-span scale factors applied.
  double time_scale = 1.0;
  // Over the final check samples.
  double min_distance_m = 0.0;
  double max_speed_mps = 0.0;
  double max_acc_mps2 = 0.0;
  // Distance of the final end position from the requested end (m).
  double end_error_m = 0.0;
  bool ok() const { return status == OptimizerStatus::kSuccess; }
};

// Uniform time scaling: dt <- dt k with k = max(1, v_ratio, sqrt(a_ratio)), the ratios of the largest
// velocity / acceleration control-point norms to the limits (the convex hull bounds the curve).
// Control points are kept, so velocities scale by 1/k and accelerations by 1/k^2 -- including the
// start velocity and acceleration: callers that must honour a start state re-pin it (the optimiser
// does). Returns k.
double adjustTimeToLimits(UniformBspline* spline, double max_vel_mps, double max_acc_mps2);

class BsplineOptimizer {
 public:
  explicit BsplineOptimizer(const BsplineOptimizerConfig& config) : config_(config) {}
  const BsplineOptimizerConfig& config() const { return config_; }

  // initial: cubic, dim 3, at least 7 control points (e.g. UniformBspline::fromPoints of a kinodynamic
  // path). end_p / end_v: soft targets (unless hard_end). time_lb_s: the trajectory is slowed down to
  // last at least this long (FAEP's T_min from the heading; 0 = none).
  OptimizerResult optimize(const CollisionEnv& env, const UniformBspline& initial, const BoundaryState& start,
                           const Vec3& end_p, const Vec3& end_v, double time_lb_s = 0.0) const;

  // The total cost of control points q (3 x N) at knot span dt and its gradient (3 x N, the entries
  // of fixed control points are still filled); with min_time also the time terms (lower bound
  // time_lb_s) and, in *grad_dt, the derivative by dt at fixed q. Exposed for tests.
  double cost(const CollisionEnv& env, const Eigen::MatrixXd& q, double dt, const BoundaryState& start,
              const Vec3& end_p, const Vec3& end_v, Eigen::MatrixXd* grad, double time_lb_s = 0.0,
              double* grad_dt = nullptr) const;

 private:
  BsplineOptimizerConfig config_;
};

}  // namespace faep::motion
