// Yaw planning: a 1-D cubic B-spline optimised for smoothness, boundary yaws and yaw rate /
// acceleration feasibility (FAEP Eq. (10), solved as penalised linear least squares), FUEL's single-stage heading, and FAEP's two-stage
// heading through a middle yaw (Algorithm 1, Eq. (7)-(9)).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/motion/uniform_bspline.h"

namespace faep::heading {

struct HeadingConfig {
  // Yaw rate and acceleration limits (FUEL yd / ydd).
  double yaw_rate_max_radps = 1.0;
  double yaw_acc_max_radps2 = 1.571;
  // FAEP Eq. (9): T_min = tau (T1 + T2).
  double tau = 1.3;
  // Whether the two-stage T_min (Eq. (9)) is imposed on TrajectoryPlanning as its minimum time
  // (Algorithm 1, line 4, read literally), or the trajectory gets the single turn's bound and the
  // two stages are flown only when T_real >= T_min anyway (Algorithm 1, line 7's test). Imposing
  // it slowed every flight with a side glance: on office (seed 1) FAEP took 260-272 s with it,
  // 236 s without the two-stage heading at all, against FUEL's 246 s.
  bool two_stage_bounds_time = false;
  // > 0: the heading turns over early_turn_factor x its time bound (T_min, at least
  // early_turn_min_s) instead of the whole trajectory, then holds the goal yaw while the vehicle
  // flies on, so the camera faces the viewpoint's view before the vehicle gets there (0: off, the
  // paper's heading over T_real). Not used with look_ahead.
  double early_turn_factor = 0.0;
  double early_turn_min_s = 0.5;
  // The share of the heading's time bound imposed on the position trajectory as its minimum
  // duration (1: the paper's T_min; below 1 the vehicle may arrive before the turn ends and holds
  // its position while it finishes).
  double time_bound_scale = 1.0;
  // ViewpointsInLocal: viewpoints closer than d_thr to p0 and within max_bearing_deg of the bearing
  // to the next viewpoint V_n count.
  double local_radius_m = 3.0;
  double max_bearing_deg = 90.0;
  // Yaw B-spline knot span: the largest span <= knot_span_s that divides the duration, with at
  // least min_segments spans.
  double knot_span_s = 0.25;
  int min_segments = 6;
  // > 0: exactly this many spans over the duration instead (set from look_ahead_segments for
  // FUEL's heading; not a config field of its own).
  int segments = 0;
  // FAEP Eq. (10) weights: gamma1 smoothness (squared third differences of the control points),
  // gamma2 start (yaw and yaw rate), gamma3 end (yaw and zero yaw rate), gamma4 feasibility:
  // quadratic hinges (|V_i| - w)^2, (|A_i| - a)^2 on the rate / acceleration control points beyond
  // the limits shrunk by feasibility_margin (so the problem stays piecewise quadratic);
  // gamma_middle: the two-stage middle yaw at T_real R.
  double gamma_smooth = 1.0;
  double gamma_start = 200.0;
  double gamma_end = 200.0;
  double gamma_feasi = 200.0;
  double gamma_middle = 200.0;
  double feasibility_margin = 0.95;
  // The start yaw and yaw rate as hard constraints (the first and third control points follow
  // from the second) instead of the soft gamma2 term: a plan taking over from the trajectory being
  // flown must continue its heading exactly (hand-over continuity, issue #20). gamma_start is
  // used only when this is off.
  bool hard_start = true;
  // FUEL's look-ahead (planYawExplore with lookfwd; the fuel planner only, FAEP's Eq. (10) has no
  // waypoints): on the single-stage heading, soft yaw
  // waypoints every knot_span_s face the position look_ahead_s ahead on the trajectory, except in
  // the last relax_time_s, where the yaw turns to the viewpoint's. gamma_waypoint = 0.6 gamma_end,
  // FUEL's ratio of its waypoint and end weights (ld_waypt 0.3, ld_end 0.5). Waypoints are skipped
  // where the look-ahead point is closer than look_ahead_min_m horizontally (hovering, turning on
  // the spot).
  bool look_ahead = true;
  double look_ahead_s = 2.0;
  double relax_time_s = 1.0;
  double look_ahead_min_m = 0.1;
  double gamma_waypoint = 120.0;
  // With look_ahead, the yaw B-spline has exactly this many spans over the position trajectory's
  // duration and the waypoints sit at its inner knots, as in FUEL's planYawExplore (12); 0 = the
  // knot_span_s rule above, with waypoints every knot_span_s.
  int look_ahead_segments = 12;
  // Active-set iterations of the penalised least-squares solve (see planYaw).
  int max_active_set_iterations = 30;

  bool IsValid(std::string* why) const;
};

struct Viewpoint {
  Vec3 p_W = Vec3::Zero();
  double yaw_rad = 0.0;
};

// Whether two points see each other (e.g. motion::lineOfSight on the map).
using LineOfSightFn = std::function<bool(const Vec3& a_W, const Vec3& b_W)>;

// Algorithm 1, ViewpointsInLocal: the viewpoints V_k of `viewpoints` with |V_k - p0| < d_thr,
// line of sight p0 -> V_k, and angle(V_k - p0, V_n - p0) < max_bearing_deg (a viewpoint at p0 or a
// V_n at p0 passes the angle test). V_n itself counts if it is in the list. Returns their indices.
std::vector<int> viewpointsInLocal(const Vec3& p0_W, const Viewpoint& next, const std::vector<Viewpoint>& viewpoints,
                                   const LineOfSightFn& line_of_sight, const HeadingConfig& config);
// Algorithm 1, FindMiddleYaw: the yaw of viewpoints[ids] with the largest angleDistance from yaw0
// (first on ties). Requires non-empty ids.
double findMiddleYaw(double yaw0_rad, const std::vector<Viewpoint>& viewpoints, const std::vector<int>& ids);

struct TwoMinTime {
  double t1_s = 0.0;
  double t2_s = 0.0;
};
// FAEP Eq. (7)-(8): T1 = min(|xm - x0|, 2 pi - |xm - x0|) / rate, T2 likewise from xm to xn; the
// differences are taken modulo 2 pi, so inputs need not be wrapped.
TwoMinTime calculateTwoMinTime(double yaw0_rad, double yaw_m_rad, double yaw_n_rad, double yaw_rate_max_radps);
// Single-stage counterpart: the shortest turn from yaw0 to yaw_n over the rate limit.
double calculateMinTime(double yaw0_rad, double yaw_n_rad, double yaw_rate_max_radps);

struct TwoStageTime {
  double t_min_s = 0.0;
  // R = T1 / (T1 + T2): the share of T_real given to the first turn.
  double ratio = 0.0;
  // The paper's literal R = T1 / T_min = ratio / tau (kept for reference, not used).
  double ratio_paper = 0.0;
};
// FAEP Eq. (9): T_min = tau (T1 + T2). The paper writes R = T1 / T_min, but then Y1 would get
// exactly its rate-limited minimum T1 at T_real = T_min (infeasible once acceleration is limited)
// and Y2 all the slack, and R + (1 - R) splits of a symmetric turn would be 0.385 / 0.615. We use
// the proportional split R = T1 / (T1 + T2), which gives both stages the same margin tau
// (symmetric case: R = 0.5). R = 0 when T1 + T2 = 0.
TwoStageTime twoStageMinTime(const TwoMinTime& t, double tau);

// Lines 1-5 of Algorithm 1 (and 12): whether to use two stages, the middle yaw and the time lower
// bound T_min to hand to trajectory planning.
struct HeadingDecision {
  int num_local = 0;
  bool two_stage = false;
  double yaw_middle_rad = 0.0;
  TwoMinTime times;
  // T_min: two-stage Eq. (9) if two_stage, else the single-stage calculateMinTime.
  double t_min_s = 0.0;
  double ratio = 0.0;
};
HeadingDecision decideHeading(const Vec3& p0_W, double yaw0_rad, const Viewpoint& next,
                              const std::vector<Viewpoint>& viewpoints, const LineOfSightFn& line_of_sight,
                              const HeadingConfig& config);

enum class HeadingStatus { kSuccess, kInvalidInput, kOptimizerError };
const char* toString(HeadingStatus s);

struct YawPlan {
  HeadingStatus status = HeadingStatus::kInvalidInput;
  std::string message;
  // Unwrapped yaw over [0, duration]; sample it through motion::BsplineTrajectory.
  motion::UniformBspline yaw;
  bool two_stage = false;
  // Unwrapped targets actually used (shortest turns) and the middle time T_real R.
  double yaw_end_rad = 0.0;
  double yaw_middle_rad = 0.0;
  double t_middle_s = 0.0;
  int iterations = 0;  // active-set iterations
  bool ok() const { return status == HeadingStatus::kSuccess; }
};

// A soft yaw target at time t_s (weight gamma_waypoint).
struct YawWaypoint {
  double t_s = 0.0;
  double yaw_rad = 0.0;
};

// FUEL's look-ahead waypoints for a position trajectory: at t = k knot_span_s (k >= 1) while
// t < duration - relax_time_s, the bearing from p(t) to p(min(t + look_ahead_s, duration)), where
// the two are at least look_ahead_min_m apart horizontally. Yaws are wrapped to (-pi, pi].
std::vector<YawWaypoint> lookAheadWaypoints(const motion::UniformBspline& position, const HeadingConfig& config);

// FUEL-style single stage: yaw0 (with rate yaw_rate0) to the shortest-turn equivalent of yaw_end,
// at rest, over duration_s, optimising Eq. (10), plus soft waypoints (each unwrapped to the
// shortest turn from the one before; the end yaw is unwrapped from the last of them).
YawPlan planYaw(double yaw0_rad, double yaw_end_rad, double duration_s, const HeadingConfig& config,
                double yaw_rate0_radps = 0.0, const std::vector<YawWaypoint>& waypoints = {});

// Lines 7-15 of Algorithm 1: with decision.two_stage and T_real >= T_min, one spline over T_real
// that passes yaw_m at T_real R and ends at yaw_n, i.e. Y1 on [0, T_real R] followed by Y2 on
// [T_real R, T_real], C2 at the junction (one optimisation with the middle yaw as a waypoint
// instead of two separate ones, which would need equal knot spans and would stop the turn at xm);
// otherwise the single-stage planYaw(yaw0, yaw_n, T_real).
// `waypoints` are used by the single-stage fallback only.
YawPlan planTwoStageHeading(const HeadingDecision& decision, double yaw0_rad, double yaw_n_rad, double t_real_s,
                            const HeadingConfig& config, double yaw_rate0_radps = 0.0,
                            const std::vector<YawWaypoint>& waypoints = {});

// The yaw spline slowed down by `factor` (> 1: every rate divided by it, same start and end yaw).
// With config.hard_start, the first and third control points are then re-pinned so that the
// start yaw and rate stay yaw0 / yaw_rate0 exactly.
motion::UniformBspline stretchYaw(const motion::UniformBspline& yaw, double factor, const HeadingConfig& config,
                                  double yaw0_rad, double yaw_rate0_radps);

}  // namespace faep::heading
