// Kinodynamic hybrid A* over (position, velocity) with piecewise-constant acceleration primitives
// (FUEL's path search, re-derived), the Pontryagin "analytic shot" to the goal (FAEP Eq. (11)-(13)),
// and FAEP's guided search (Eq. (14)) that follows a pruned geometric path.
#pragma once

#include <string>
#include <vector>

#include "faep/common/types.h"
#include "faep/motion/environment.h"

namespace faep::motion {

// A cubic piece p(t) = p0 + v0 t + a0 t^2 / 2 + jerk t^3 / 6, t in [0, duration_s]. Search
// primitives have jerk = 0 (constant input a0); the analytic shot has a0 = beta, jerk = alpha.
struct MotionSegment {
  Vec3 p0 = Vec3::Zero();
  Vec3 v0 = Vec3::Zero();
  Vec3 a0 = Vec3::Zero();
  Vec3 jerk = Vec3::Zero();
  double duration_s = 0.0;

  Vec3 position(double t) const { return p0 + v0 * t + a0 * (t * t / 2) + jerk * (t * t * t / 6); }
  Vec3 velocity(double t) const { return v0 + a0 * t + jerk * (t * t / 2); }
  Vec3 acceleration(double t) const { return a0 + jerk * t; }
};

// ---- FAEP Eq. (11)-(13): the minimum-acceleration-energy double-integrator path -----------------
// Per axis p*(t) = alpha t^3 / 6 + beta t^2 / 2 + v0 t + p0 (the paper's Eq. (11) omits the t of
// v0 t), with [alpha; beta] = 1/T^3 [[-12, 6T], [6T, -2T^2]] [pn - p0 - v0 T; vn - v0]  (Eq. (12))
// and cost J*(T) = sum (alpha^2 T^3 / 3 + alpha beta T^2 + beta^2 T)  (Eq. (13), the paper's extra T
// in the middle term is a typo). J*(T) = integral of |a(t)|^2 over [0, T] (a is the control input of
// the double integrator; it is not the jerk integral).
struct AnalyticShot {
  Vec3 alpha = Vec3::Zero();
  Vec3 beta = Vec3::Zero();
  double duration_s = 0.0;
  double cost = 0.0;  // J*(T), without the time term
  MotionSegment segment;
};
AnalyticShot analyticShot(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double duration_s);
// J*(T) in closed form: 12|dp|^2/T^3 - 12 dp.(v0+vn)/T^2 + 4(|v0|^2 + v0.vn + |vn|^2)/T with
// dp = pn - p0 (the same value as Eq. (13), expanded in T).
double analyticShotCost(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double duration_s);
// argmin over T >= min_duration_s of J*(T) + w_time T. d/dT = 0 is the quartic
//   w_time T^4 - 4(|v0|^2 + v0.vn + |vn|^2) T^2 + 24 dp.(v0+vn) T - 36 |dp|^2 = 0,
// solved through the eigenvalues of its companion matrix; candidates are the real roots >= the
// bound and the bound itself. Returns the bound when everything is zero (nothing to do).
double optimalShotDuration(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double w_time,
                           double min_duration_s);

struct KinoConfig {
  // Input set: a in {-a, -a/2, 0, a/2, a}^3 with a = max_acc_mps2 (per-axis bound), held for
  // max_tau_s. The first expansion holds the start acceleration for k/20 init_max_tau_s, k = 1..20.
  double max_tau_s = 0.8;
  double init_max_tau_s = 1.0;
  // Speed limit for search states (norm): max_vel_mps + vel_margin_mps.
  double max_vel_mps = 2.0;
  double vel_margin_mps = 0.25;
  double max_acc_mps2 = 2.0;
  // Edge cost (|a|^2 + w_time) tau; w_time is also rho in the time-regularised shot cost.
  double w_time = 10.0;
  // Stop with kReachHorizon once a node is this far from the start (m).
  double horizon_m = 5.0;
  // Weight of the cost-to-go heuristic (unguided search).
  double lambda_heu = 10.0;
  // Closed-set cell edge for node positions (m).
  double resolution_m = 0.025;
  // Collision samples per primitive (every tau / check_num).
  int check_num = 10;
  // Node budget (FUEL's allocate_num).
  int max_nodes = 100000;
  // The analytic shot to the goal is tried from every expanded node this close to it (m).
  double shot_radius_m = 1.0;
  // Sampling step for checking the shot and the direct solution (s).
  double shot_check_dt_s = 0.02;
  // Shot durations tried: T* (1 + 0.25 k), k = 0 .. shot_duration_tries - 1, T* = argmin J*(T) + w_time T.
  int shot_duration_tries = 5;

  // ---- FAEP guided search (Eq. (14)) ----
  // h_c = lambda_de d_e + lambda_dg d_g + lambda_dtheta d_theta.
  double lambda_de = 30.0;
  double lambda_dg = 80.0;
  double lambda_dtheta = 80.0;
  // Use the direct Eq. (11)-(13) solution when |p_c - p_e| < direct_max_dist_m or the guide path
  // has fewer than min_inflections inflection points.
  double direct_max_dist_m = 3.0;
  int min_inflections = 2;
  // An interior guide vertex is an inflection point when the path turns there by more than this.
  double inflection_angle_deg = 10.0;
  // Below this speed the heading term d_theta is 0 (m/s).
  double heading_min_speed_mps = 0.1;

  bool IsValid(std::string* why) const;
};

enum class KinoStatus { kReachEnd, kReachHorizon, kNoPath, kBudgetExceeded, kInvalidInput };
const char* toString(KinoStatus s);

struct KinoState {
  double t_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
};

struct KinoResult {
  KinoStatus status = KinoStatus::kNoPath;
  std::string message;
  // Consecutive pieces from the start state; the last one is the analytic shot on kReachEnd.
  std::vector<MotionSegment> segments;
  int expansions = 0;
  // True when FAEP's direct Eq. (11)-(13) solution was used instead of a search.
  bool used_direct_solution = false;

  bool ok() const { return status == KinoStatus::kReachEnd || status == KinoStatus::kReachHorizon; }
  double durationS() const;
  // State at t in [0, durationS()] (clamped).
  KinoState stateAt(double t_s) const;
  // States every dt_s from 0, plus the end state.
  std::vector<KinoState> sample(double dt_s) const;
  // Positions at K + 1 equally spaced times 0, dt, ..., K dt = durationS() with dt <= desired_dt_s
  // as close as possible (for UniformBspline::fromPoints); *actual_dt_s receives dt.
  std::vector<Vec3> samplePositions(double desired_dt_s, double* actual_dt_s) const;
};

// Guide-path geometry for Eq. (14). The guide is a polyline p_0 .. p_e (at least 2 points).
struct GuideProjection {
  // d_g: distance from the query point to the nearest point of the polyline (m).
  double distance_m = 0.0;
  // d_e: the guide length still to go from that nearest point to p_e (m).
  double remaining_m = 0.0;
  // Unit direction of the guide segment holding the nearest point.
  Vec3 direction = Vec3::UnitX();
  int segment = 0;
};
GuideProjection projectOnGuide(const std::vector<Vec3>& guide_W, const Vec3& p_W);
// Interior vertices where the direction turns by more than min_turn_rad.
int countInflectionPoints(const std::vector<Vec3>& guide_W, double min_turn_rad);
// h_c of FAEP Eq. (14) for a node (p, v): lambda_de d_e + lambda_dg d_g + lambda_dtheta d_theta with
// d_g = distance from p to the nearest point of the guide, d_e = guide length remaining from that
// point to p_e, d_theta = angle between v and the guide direction there (0 if |v| < 0.1 m/s).
// Why arc length for d_e: see kinodynamic_astar.cpp.
double guidedHeuristic(const std::vector<Vec3>& guide_W, const Vec3& p_W, const Vec3& v_W, const KinoConfig& config);

class KinodynamicAstar {
 public:
  explicit KinodynamicAstar(const KinoConfig& config) : config_(config) {}
  const KinoConfig& config() const { return config_; }

  // Searches from (p, v, a) to (goal_p, goal_v). With a guide (>= 2 points) the heuristic is h_c of
  // Eq. (14), otherwise lambda_heu x the optimal time-regularised cost-to-go. First tries holding the
  // start acceleration for the first expansion; if that finds nothing, searches again without.
  KinoResult search(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v, const Vec3& start_a,
                    const Vec3& goal_p, const Vec3& goal_v, const std::vector<Vec3>* guide_W = nullptr) const;

  // Whether a segment is collision-free (sampled every step_s) and within the speed limit (norm)
  // and the per-axis acceleration limit.
  bool segmentFeasible(const CollisionEnv& env, const MotionSegment& seg, double step_s) const;
  // The analytic shot (p0, v0) -> (pn, vn) at the first feasible duration T* (1 + 0.25 k).
  bool findFeasibleShot(const CollisionEnv& env, const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn,
                        MotionSegment* seg) const;

 private:
  KinoResult searchOnce(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v, const Vec3& start_a,
                        const Vec3& goal_p, const Vec3& goal_v, const std::vector<Vec3>* guide_W,
                        bool use_start_acc) const;
  KinoConfig config_;
};

// FAEP Sec. III-C: with guide path P_g (pruned geometric A* path ending at the goal p_e), use the
// direct Eq. (11)-(13) solution when |p_c - p_e| < direct_max_dist_m or P_g has fewer than
// min_inflections inflection points, if it is collision-free and within limits; otherwise (or if it
// is not) run the guided search.
KinoResult planGuidedKinodynamic(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v,
                                 const Vec3& start_a, const Vec3& goal_p, const Vec3& goal_v,
                                 const std::vector<Vec3>& guide_W, const KinoConfig& config);

}  // namespace faep::motion
