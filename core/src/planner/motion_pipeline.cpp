// Motion to the next viewpoint (FUEL's planExploreMotion, with FAEP's guided search and heading).
#include "faep/planner/motion_pipeline.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace faep::planner {

bool MotionConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(max_goal_distance_m >= 1.0)) os << "motion.max_goal_distance_m = " << max_goal_distance_m << " must be >= 1";
  else if (!(short_path_m >= 0)) os << "motion.short_path_m = " << short_path_m << " must be >= 0";
  else if (!(knot_span_s >= 0.02 && knot_span_s <= 1.0)) os << "motion.knot_span_s = " << knot_span_s << " must be in [0.02, 1]";
  else if (guide_step_voxels < 1 || guide_step_voxels > 5) os << "motion.guide_step_voxels = " << guide_step_voxels << " must be in [1, 5]";
  if (!os.str().empty()) {
    if (why) *why = os.str();
    return false;
  }
  std::string sub;
  if (!kino.IsValid(&sub)) {
    if (why) *why = "motion.kino: " + sub;
    return false;
  }
  if (!optimizer.IsValid(&sub)) {
    if (why) *why = "motion.optimizer: " + sub;
    return false;
  }
  return true;
}

const char* toString(MotionStatus s) {
  switch (s) {
    case MotionStatus::kOk: return "ok";
    case MotionStatus::kNoGuidePath: return "no_guide_path";
    case MotionStatus::kSearchFailed: return "search_failed";
    case MotionStatus::kOptimizerFailed: return "optimizer_failed";
    case MotionStatus::kHeadingFailed: return "heading_failed";
  }
  return "unknown";
}

motion::UniformBspline splineFromPolyline(const std::vector<Vec3>& path_W, const Vec3& v0_W, const Vec3& a0_W,
                                          double speed_mps, double knot_span_s) {
  const double length = motion::pathLength(path_W);
  const double duration = std::max(length / std::max(speed_mps, 1e-3), 1.0);
  // At least 5 samples (7 control points), spans no longer than knot_span_s.
  // At most kMaxGuideSamples (bounded in double before the cast): the fit is a dense solve.
  constexpr double kMaxGuideSamples = 2000;
  const int k = std::max(5, static_cast<int>(std::min(kMaxGuideSamples - 1, std::ceil(duration / knot_span_s))) + 1);
  const double dt = duration / (k - 1);
  std::vector<Vec3> pts;
  pts.reserve(k);
  size_t seg = 1;
  double seg_start = 0.0;
  for (int i = 0; i < k; ++i) {
    // Smooth-step arc length: starts and ends slowly, so the fit is gentle.
    const double s = static_cast<double>(i) / (k - 1);
    const double arc = length * (3 * s * s - 2 * s * s * s);
    while (seg + 1 < path_W.size() && seg_start + (path_W[seg] - path_W[seg - 1]).norm() < arc) {
      seg_start += (path_W[seg] - path_W[seg - 1]).norm();
      ++seg;
    }
    if (path_W.size() < 2) {
      pts.push_back(path_W.front());
      continue;
    }
    const double seg_len = (path_W[seg] - path_W[seg - 1]).norm();
    const double f = seg_len > 1e-12 ? std::clamp((arc - seg_start) / seg_len, 0.0, 1.0) : 1.0;
    pts.push_back(path_W[seg - 1] + f * (path_W[seg] - path_W[seg - 1]));
  }
  return motion::UniformBspline::fromPoints(pts, v0_W, Vec3::Zero(), a0_W, Vec3::Zero(), dt);
}

// Largest |yaw rate| over the spline, bounded by its derivative control points (convex hull).
static double peakRate(const motion::UniformBspline& yaw) {
  const Eigen::MatrixXd& q = yaw.controlPoints();
  double peak = 0.0;
  for (int i = 0; i + 1 < q.cols(); ++i) peak = std::max(peak, std::fabs(q(0, i + 1) - q(0, i)) / yaw.knotSpanS());
  return peak;
}

MotionOutcome planMotion(const map::OccupancyMap& map, const motion::CollisionEnv& env, const MotionRequest& req,
                         const MotionConfig& config, const motion::AstarConfig& astar,
                         const heading::HeadingConfig& heading_config) {
  MotionOutcome out;
  Stopwatch sw;
  // 1. Guide path: geometric A* and pruning, cut at the local goal distance.
  motion::PathResult path;
  if (config.guide_step_voxels > astar.step_voxels) {
    motion::AstarConfig coarse = astar;
    coarse.step_voxels = config.guide_step_voxels;
    path = motion::searchPath(map, req.p_W, req.goal_W, coarse);
  }
  if (path.status != motion::SearchStatus::kFound) path = motion::searchPath(map, req.p_W, req.goal_W, astar);
  if (path.status != motion::SearchStatus::kFound) {
    out.status = MotionStatus::kNoGuidePath;
    out.message = std::string("no geometric path to the viewpoint: ") + motion::toString(path.status);
    out.stage_ms["trajectory"] = sw.elapsedMs();
    return out;
  }
  std::vector<Vec3> guide = motion::prunePath(map, path.path_W);
  const bool far_goal = motion::pathLength(guide) > config.max_goal_distance_m;
  if (far_goal) guide = motion::truncatePath(guide, config.max_goal_distance_m);
  const Vec3 goal = guide.back();
  out.stage_ms["trajectory.guide"] = sw.elapsedMs();  // parts of "trajectory", for profiling
  Stopwatch sw_part;

  // 2. Heading time lower bound: FUEL's single turn, or FAEP's two-stage T_min (Algorithm 1, l. 1-5).
  heading::HeadingDecision decision;
  if (req.two_stage_heading) {
    const heading::Viewpoint next{req.goal_W, req.goal_yaw_rad};
    decision = heading::decideHeading(
        req.p_W, req.yaw_rad, next, req.nearby_viewpoints,
        [&map](const Vec3& a, const Vec3& b) { return motion::lineOfSight(map, a, b); }, heading_config);
  } else {
    decision.t_min_s = heading::calculateMinTime(req.yaw_rad, req.goal_yaw_rad, heading_config.yaw_rate_max_radps);
  }
  out.t_min_s = decision.t_min_s;

  // 3. Initial trajectory: kinodynamic search (guided for FAEP) or, for short paths, the guide.
  motion::UniformBspline initial;
  const double guide_len = motion::pathLength(guide);
  bool have_initial = false;
  // FAEP's guided search takes short paths too (its d_e < 3 m rule gives the direct solution).
  const bool search_short = config.guided_search && config.guided_short_paths && guide_len > 1e-3;
  if ((guide_len >= config.short_path_m || search_short) && (config.far_goal_search || !far_goal)) {
    motion::KinoResult kino;
    if (config.guided_search) {
      kino = motion::planGuidedKinodynamic(env, req.p_W, req.v_W, req.a_W, goal, Vec3::Zero(), guide, config.kino);
    } else {
      kino = motion::KinodynamicAstar(config.kino).search(env, req.p_W, req.v_W, req.a_W, goal, Vec3::Zero());
    }
    out.used_direct_solution = kino.used_direct_solution;
    if (kino.ok() && kino.durationS() > 1e-3) {
      double dt = config.knot_span_s;
      const std::vector<Vec3> pts = kino.samplePositions(std::min(config.knot_span_s, kino.durationS() / 5.0), &dt);
      const motion::KinoState end = kino.stateAt(kino.durationS());
      initial = motion::UniformBspline::fromPoints(pts, req.v_W, end.v_W, req.a_W, end.a_W, dt);
      have_initial = true;
      out.used_search = true;
    }
  }
  if (!have_initial) {
    if (guide_len < 1e-3 && decision.t_min_s < 1e-3) {
      out.status = MotionStatus::kSearchFailed;
      out.message = "already at the viewpoint";
      out.stage_ms["trajectory"] = sw.elapsedMs();
      return out;
    }
    initial = splineFromPolyline(guide, req.v_W, req.a_W, 0.6 * config.optimizer.max_vel_mps, config.knot_span_s);
  }

  out.stage_ms["trajectory.search"] = sw_part.elapsedMs();
  sw_part.restart();
  // 4. B-spline optimisation (clearance, smoothness, feasibility) with the heading's T_min.
  const double time_lb_s = heading_config.time_bound_scale *
                           (decision.two_stage && !heading_config.two_stage_bounds_time
                                ? heading::calculateMinTime(req.yaw_rad, req.goal_yaw_rad, heading_config.yaw_rate_max_radps)
                                : decision.t_min_s);
  const motion::BoundaryState start{req.p_W, req.v_W, req.a_W};
  motion::OptimizerResult opt =
      motion::BsplineOptimizer(config.optimizer).optimize(env, initial, start, goal, Vec3::Zero(), time_lb_s);
  if (opt.status == motion::OptimizerStatus::kCollision && config.optimizer.min_time) {
    // The minimum-time term straightens and speeds the path; when that cuts a corner, optimise
    // again with the initial time allocation (the clearance term then has the time it needs).
    motion::BsplineOptimizerConfig fixed_time = config.optimizer;
    fixed_time.min_time = false;
    const motion::OptimizerResult first = std::move(opt);
    opt = motion::BsplineOptimizer(fixed_time).optimize(env, initial, start, goal, Vec3::Zero(), time_lb_s);
    opt.time_limit_overruns += first.time_limit_overruns;
    opt.max_overrun_ms = std::max(opt.max_overrun_ms, first.max_overrun_ms);
  }
  out.stage_ms["trajectory.optimize"] = sw_part.elapsedMs();
  // Budget overruns: the most this call's optimiser ran past its time limit (report.json budget_overruns).
  if (opt.time_limit_overruns > 0) out.stage_ms["budget_overrun.bspline_opt"] = opt.max_overrun_ms;
  out.stage_ms["trajectory"] = sw.elapsedMs();
  if (!opt.ok()) {
    out.status = MotionStatus::kOptimizerFailed;
    out.message = std::string("trajectory optimisation: ") + motion::toString(opt.status) + ": " + opt.message;
    return out;
  }

  // 5. Heading over the real duration (Algorithm 1, l. 6-15).
  sw.restart();
  const double t_real = opt.spline.durationS();
  // FUEL's look-ahead waypoints for the single-stage heading (FAEP's two stages have none).
  const std::vector<heading::YawWaypoint> look_ahead =
      heading_config.look_ahead ? heading::lookAheadWaypoints(opt.spline, heading_config) : std::vector<heading::YawWaypoint>{};
  // FUEL's planYawExplore: a fixed number of yaw spans over the trajectory, whatever its duration.
  heading::HeadingConfig yaw_config = heading_config;
  if (heading_config.look_ahead) yaw_config.segments = heading_config.look_ahead_segments;
  // The start yaw rate is pinned (hard start) and no stretch brings a spline below it: a start over
  // the limit (a vehicle that overshot, odometry carried forward) starts at the limit instead.
  const double yaw_rate0 =
      std::clamp(req.yaw_rate_radps, -heading_config.yaw_rate_max_radps, heading_config.yaw_rate_max_radps);
  auto planHeading = [&](double duration_s) {
    return req.two_stage_heading ? heading::planTwoStageHeading(decision, req.yaw_rad, req.goal_yaw_rad, duration_s,
                                                                yaw_config, yaw_rate0, look_ahead)
                                 : heading::planYaw(req.yaw_rad, req.goal_yaw_rad, duration_s, yaw_config, yaw_rate0,
                                                    look_ahead);
  };
  // heading.early_turn_factor: turn within a multiple of the time bound, then hold the goal yaw
  // (not with FUEL's look-ahead, whose waypoints span the whole trajectory).
  const double yaw_duration =
      heading_config.early_turn_factor > 0 && !heading_config.look_ahead
          ? std::min(t_real, std::max(heading_config.early_turn_factor * decision.t_min_s, heading_config.early_turn_min_s))
          : t_real;
  // The end term is soft: a turn squeezed into little time can stop short of the goal yaw, or
  // fail. An early turn gets more time (x 1.2, up to T_real) until it ends within 0.05 rad of
  // it; the plan over T_real is taken as it is.
  heading::YawPlan yaw;
  for (double d = yaw_duration;; d = std::min(t_real, 1.2 * d)) {
    yaw = planHeading(d);
    if (d >= t_real) break;
    if (yaw.ok() && angleDistance(yaw.yaw.evaluate(yaw.yaw.durationS())(0), req.goal_yaw_rad) <= 0.05) break;
  }
  // The yaw feasibility terms are soft: when the yaw spline still exceeds the rate limit, give it
  // more time (the vehicle then holds its final position while it finishes the turn).
  for (int i = 0; i < 3 && yaw.ok(); ++i) {
    const double peak = peakRate(yaw.yaw);
    if (peak <= heading_config.yaw_rate_max_radps) break;
    yaw = planHeading(yaw.yaw.durationS() * peak / heading_config.yaw_rate_max_radps * 1.05);
  }
  // Still over after the re-plans (the soft terms pull back each time): stretch the last plan in
  // time, which divides every rate by the same factor and keeps its start and end yaw.
  // Re-pinning the start (hard start) after a stretch moves the first spans' rates: stretch again
  // until the hull is within the limit.
  // (The re-pinned first spans move towards the start rate by 1 / factor per stretch.)
  for (int i = 0; i < 30 && yaw.ok(); ++i) {
    const double peak = peakRate(yaw.yaw);
    if (peak <= heading_config.yaw_rate_max_radps) break;
    const double factor = peak / heading_config.yaw_rate_max_radps;
    yaw.yaw = heading::stretchYaw(yaw.yaw, i == 0 ? factor : std::max(factor, 1.1), heading_config, req.yaw_rad,
                                  yaw_rate0);
  }
  out.stage_ms["heading"] = sw.elapsedMs();
  if (!yaw.ok()) {
    out.status = MotionStatus::kHeadingFailed;
    out.message = std::string("heading: ") + heading::toString(yaw.status) + ": " + yaw.message;
    return out;
  }
  out.two_stage_used = yaw.two_stage;
  out.trajectory = std::make_shared<motion::BsplineTrajectory>(opt.spline, yaw.yaw, req.start_time_s);
  out.status = MotionStatus::kOk;
  return out;
}

}  // namespace faep::planner
