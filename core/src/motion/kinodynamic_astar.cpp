// Kinodynamic hybrid A*, the analytic shot (FAEP Eq. (11)-(13)) and FAEP's guided search (Eq. (14)).
#include "faep/motion/kinodynamic_astar.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace faep::motion {

// ---- analytic shot --------------------------------------------------------------------------

AnalyticShot analyticShot(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double T) {
  AnalyticShot s;
  s.duration_s = T;
  const Vec3 d = pn - p0 - v0 * T;
  const Vec3 dv = vn - v0;
  const double T3 = T * T * T;
  // FAEP Eq. (12)
  s.alpha = (-12.0 * d + 6.0 * T * dv) / T3;
  s.beta = (6.0 * T * d - 2.0 * T * T * dv) / T3;
  // FAEP Eq. (13)
  s.cost = (s.alpha.squaredNorm() * T3 / 3.0 + s.alpha.dot(s.beta) * T * T + s.beta.squaredNorm() * T);
  s.segment.p0 = p0;
  s.segment.v0 = v0;
  s.segment.a0 = s.beta;
  s.segment.jerk = s.alpha;
  s.segment.duration_s = T;
  return s;
}

double analyticShotCost(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double T) {
  const Vec3 dp = pn - p0;
  return 12.0 * dp.squaredNorm() / (T * T * T) - 12.0 * dp.dot(v0 + vn) / (T * T) +
         4.0 * (v0.squaredNorm() + v0.dot(vn) + vn.squaredNorm()) / T;
}

double optimalShotDuration(const Vec3& p0, const Vec3& v0, const Vec3& pn, const Vec3& vn, double w_time,
                           double min_duration_s) {
  const Vec3 dp = pn - p0;
  const double a = 36.0 * dp.squaredNorm();
  const double b = 24.0 * dp.dot(v0 + vn);
  const double c = 4.0 * (v0.squaredNorm() + v0.dot(vn) + vn.squaredNorm());
  const double lb = std::max(min_duration_s, 1e-3);
  if (a == 0.0 && b == 0.0 && c == 0.0) return lb;
  auto total = [&](double T) { return analyticShotCost(p0, v0, pn, vn, T) + w_time * T; };
  double best_T = lb;
  double best = total(lb);
  if (w_time > 0) {
    // Monic quartic T^4 + 0 T^3 - (c/w) T^2 + (b/w) T - a/w: companion matrix eigenvalues.
    Eigen::Matrix4d comp = Eigen::Matrix4d::Zero();
    comp(1, 0) = comp(2, 1) = comp(3, 2) = 1.0;
    comp(0, 3) = a / w_time;
    comp(1, 3) = -b / w_time;
    comp(2, 3) = c / w_time;
    comp(3, 3) = 0.0;
    const Eigen::EigenSolver<Eigen::Matrix4d> es(comp, false);
    const auto& ev = es.eigenvalues();
    for (int i = 0; i < 4; ++i) {
      const double re = ev(i).real();
      if (std::fabs(ev(i).imag()) > 1e-8 * std::max(1.0, std::fabs(re)) || !(re > lb)) continue;
      const double J = total(re);
      if (J < best) {
        best = J;
        best_T = re;
      }
    }
  } else {
    // No time weight: the cost decreases towards T -> infinity for feasible data; keep a bounded
    // search over [lb, 10 lb] on a log grid.
    for (int k = 1; k <= 40; ++k) {
      const double T = lb * std::pow(10.0, k / 40.0);
      const double J = total(T);
      if (J < best) {
        best = J;
        best_T = T;
      }
    }
  }
  return best_T;
}

// ---- config ----------------------------------------------------------------------------------

bool KinoConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(max_tau_s > 0)) os << "kino.max_tau_s = " << max_tau_s << " must be > 0";
  else if (!(init_max_tau_s > 0)) os << "kino.init_max_tau_s = " << init_max_tau_s << " must be > 0";
  else if (!(max_vel_mps > 0)) os << "kino.max_vel_mps = " << max_vel_mps << " must be > 0";
  else if (!(vel_margin_mps >= 0)) os << "kino.vel_margin_mps = " << vel_margin_mps << " must be >= 0";
  else if (!(max_acc_mps2 > 0)) os << "kino.max_acc_mps2 = " << max_acc_mps2 << " must be > 0";
  else if (!(w_time >= 0)) os << "kino.w_time = " << w_time << " must be >= 0";
  else if (!(horizon_m > 0)) os << "kino.horizon_m = " << horizon_m << " must be > 0";
  else if (!(lambda_heu >= 0)) os << "kino.lambda_heu = " << lambda_heu << " must be >= 0";
  else if (!(resolution_m > 0)) os << "kino.resolution_m = " << resolution_m << " must be > 0";
  else if (check_num < 1) os << "kino.check_num = " << check_num << " must be >= 1";
  else if (max_nodes < 1) os << "kino.max_nodes = " << max_nodes << " must be >= 1";
  else if (!(shot_radius_m >= 0)) os << "kino.shot_radius_m = " << shot_radius_m << " must be >= 0";
  else if (!(shot_check_dt_s > 0)) os << "kino.shot_check_dt_s = " << shot_check_dt_s << " must be > 0";
  else if (shot_duration_tries < 1) os << "kino.shot_duration_tries = " << shot_duration_tries << " must be >= 1";
  else if (!(lambda_de >= 0 && lambda_dg >= 0 && lambda_dtheta >= 0))
    os << "kino.lambda_de/dg/dtheta must be >= 0";
  else if (!(direct_max_dist_m >= 0)) os << "kino.direct_max_dist_m = " << direct_max_dist_m << " must be >= 0";
  else if (min_inflections < 0) os << "kino.min_inflections = " << min_inflections << " must be >= 0";
  else if (!(inflection_angle_deg >= 0 && inflection_angle_deg < 180))
    os << "kino.inflection_angle_deg = " << inflection_angle_deg << " must be in [0, 180)";
  else if (!(heading_min_speed_mps >= 0)) os << "kino.heading_min_speed_mps must be >= 0";
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

const char* toString(KinoStatus s) {
  switch (s) {
    case KinoStatus::kReachEnd: return "reach_end";
    case KinoStatus::kReachHorizon: return "reach_horizon";
    case KinoStatus::kNoPath: return "no_path";
    case KinoStatus::kBudgetExceeded: return "budget_exceeded";
    case KinoStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

// ---- result sampling ---------------------------------------------------------------------------

double KinoResult::durationS() const {
  double T = 0;
  for (const auto& s : segments) T += s.duration_s;
  return T;
}

KinoState KinoResult::stateAt(double t_s) const {
  KinoState st;
  st.t_s = t_s;
  if (segments.empty()) return st;
  double t = std::max(0.0, t_s);
  size_t i = 0;
  while (i + 1 < segments.size() && t > segments[i].duration_s) {
    t -= segments[i].duration_s;
    ++i;
  }
  t = std::min(t, segments[i].duration_s);
  st.p_W = segments[i].position(t);
  st.v_W = segments[i].velocity(t);
  st.a_W = segments[i].acceleration(t);
  return st;
}

std::vector<KinoState> KinoResult::sample(double dt_s) const {
  std::vector<KinoState> out;
  const double T = durationS();
  for (double t = 0; t < T - 1e-9; t += dt_s) out.push_back(stateAt(t));
  out.push_back(stateAt(T));
  return out;
}

std::vector<Vec3> KinoResult::samplePositions(double desired_dt_s, double* actual_dt_s) const {
  const double T = durationS();
  const int K = std::max(1, static_cast<int>(std::ceil(T / desired_dt_s - 1e-9)));
  const double dt = T > 0 ? T / K : desired_dt_s;
  if (actual_dt_s) *actual_dt_s = dt;
  std::vector<Vec3> pts;
  pts.reserve(K + 1);
  for (int k = 0; k <= K; ++k) pts.push_back(stateAt(k * dt).p_W);
  return pts;
}

// ---- guide path --------------------------------------------------------------------------------

GuideProjection projectOnGuide(const std::vector<Vec3>& guide, const Vec3& p) {
  GuideProjection best;
  best.distance_m = std::numeric_limits<double>::infinity();
  if (guide.size() < 2) {
    if (!guide.empty()) best.distance_m = (p - guide.front()).norm();
    best.remaining_m = best.distance_m;
    return best;
  }
  // Suffix lengths: length of the guide from vertex i to the end.
  std::vector<double> suffix(guide.size(), 0.0);
  for (int i = static_cast<int>(guide.size()) - 2; i >= 0; --i)
    suffix[i] = suffix[i + 1] + (guide[i + 1] - guide[i]).norm();
  for (size_t i = 0; i + 1 < guide.size(); ++i) {
    const Vec3 ab = guide[i + 1] - guide[i];
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0 ? std::clamp((p - guide[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Vec3 q = guide[i] + s * ab;
    const double d = (p - q).norm();
    if (d < best.distance_m - 1e-12) {
      best.distance_m = d;
      best.segment = static_cast<int>(i);
      best.remaining_m = (1.0 - s) * std::sqrt(len2) + suffix[i + 1];
      if (len2 > 0) best.direction = ab / std::sqrt(len2);
    }
  }
  return best;
}

int countInflectionPoints(const std::vector<Vec3>& guide, double min_turn_rad) {
  int n = 0;
  for (size_t i = 1; i + 1 < guide.size(); ++i) {
    const Vec3 a = guide[i] - guide[i - 1];
    const Vec3 b = guide[i + 1] - guide[i];
    if (a.norm() < 1e-9 || b.norm() < 1e-9) continue;
    const double c = std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0);
    if (std::acos(c) > min_turn_rad) ++n;
  }
  return n;
}

// FAEP Eq. (14), with these definitions (the paper names the terms but not their formulas):
//  d_g     = Euclidean distance from the node position to the nearest point of the guide polyline;
//  d_e     = guide length remaining from that nearest point to the guide end p_e. We use the
//            remaining arc length rather than the straight |p - p_e| because on a bent guide (an
//            L-shaped corridor, a door) the straight distance pulls the search diagonally into the
//            wall that the guide bends around, which is the failure the guidance is meant to fix;
//            the arc length decreases monotonically only by progressing along the guide;
//  d_theta = angle (rad, [0, pi]) between the node velocity and the direction of the guide segment
//            holding the nearest point; 0 when |v| < heading_min_speed_mps (direction undefined).
double guidedHeuristic(const std::vector<Vec3>& guide, const Vec3& p, const Vec3& v, const KinoConfig& cfg) {
  const GuideProjection pr = projectOnGuide(guide, p);
  double d_theta = 0.0;
  const double speed = v.norm();
  if (speed >= cfg.heading_min_speed_mps)
    d_theta = std::acos(std::clamp(v.dot(pr.direction) / speed, -1.0, 1.0));
  return cfg.lambda_de * pr.remaining_m + cfg.lambda_dg * pr.distance_m + cfg.lambda_dtheta * d_theta;
}

// ---- search ------------------------------------------------------------------------------------

bool KinodynamicAstar::segmentFeasible(const CollisionEnv& env, const MotionSegment& seg, double step_s) const {
  const int n = std::max(1, static_cast<int>(std::ceil(seg.duration_s / step_s)));
  const double vmax = config_.max_vel_mps + config_.vel_margin_mps;
  const double amax = config_.max_acc_mps2 * (1.0 + 1e-9);
  for (int k = 0; k <= n; ++k) {
    const double t = seg.duration_s * k / n;
    if (seg.velocity(t).norm() > vmax) return false;
    if (seg.acceleration(t).cwiseAbs().maxCoeff() > amax) return false;
    if (!env.isFree(seg.position(t))) return false;
  }
  return true;
}

bool KinodynamicAstar::findFeasibleShot(const CollisionEnv& env, const Vec3& p0, const Vec3& v0, const Vec3& pn,
                                        const Vec3& vn, MotionSegment* seg) const {
  const double t_lb = (pn - p0).cwiseAbs().maxCoeff() / config_.max_vel_mps;
  const double T_opt = optimalShotDuration(p0, v0, pn, vn, config_.w_time, t_lb);
  // The unconstrained optimum ignores the acceleration bound (a 1 m rest-to-rest shot at the
  // optimum 1.377 s peaks at 3.2 m/s^2): slower shots have smaller accelerations, so try a few.
  for (int k = 0; k < config_.shot_duration_tries; ++k) {
    const double T = T_opt * (1.0 + 0.25 * k);
    *seg = analyticShot(p0, v0, pn, vn, T).segment;
    if (segmentFeasible(env, *seg, config_.shot_check_dt_s)) return true;
  }
  return false;
}

namespace {

struct Node {
  Vec3 p, v;
  double g = 0.0;
  int parent = -1;
  MotionSegment in;  // the primitive from the parent to this node
};

struct OpenItem {
  double f;
  int id;
  bool operator>(const OpenItem& o) const { return f > o.f || (f == o.f && id > o.id); }
};

int64_t cellKey(const Vec3& p, double res) {
  const int64_t x = static_cast<int64_t>(std::floor(p.x() / res)) & 0x1FFFFF;
  const int64_t y = static_cast<int64_t>(std::floor(p.y() / res)) & 0x1FFFFF;
  const int64_t z = static_cast<int64_t>(std::floor(p.z() / res)) & 0x1FFFFF;
  return (x << 42) | (y << 21) | z;
}

}  // namespace

KinoResult KinodynamicAstar::search(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v,
                                    const Vec3& start_a, const Vec3& goal_p, const Vec3& goal_v,
                                    const std::vector<Vec3>* guide) const {
  std::string why;
  if (!config_.IsValid(&why)) {
    KinoResult r;
    r.status = KinoStatus::kInvalidInput;
    r.message = why;
    return r;
  }
  if (!env.isFree(goal_p)) {
    KinoResult r;
    r.status = KinoStatus::kNoPath;
    r.message = "goal is not free";
    return r;
  }
  // Holding the start acceleration only makes sense when the vehicle moves (at rest every such
  // primitive stays in the start cell).
  const bool use_start_acc = start_v.norm() > 1e-9 || start_a.norm() > 1e-9;
  KinoResult r = searchOnce(env, start_p, start_v, start_a, goal_p, goal_v, guide, use_start_acc);
  if (!r.ok() && r.status != KinoStatus::kBudgetExceeded && use_start_acc) {
    const int first_expansions = r.expansions;
    r = searchOnce(env, start_p, start_v, start_a, goal_p, goal_v, guide, false);
    r.expansions += first_expansions;
  }
  return r;
}

KinoResult KinodynamicAstar::searchOnce(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v,
                                        const Vec3& start_a, const Vec3& goal_p, const Vec3& goal_v,
                                        const std::vector<Vec3>* guide, bool use_start_acc) const {
  const KinoConfig& c = config_;
  const bool guided = guide && guide->size() >= 2;
  const double vmax = c.max_vel_mps + c.vel_margin_mps;
  KinoResult result;

  auto heuristic = [&](const Vec3& p, const Vec3& v) {
    if (guided) return guidedHeuristic(*guide, p, v, c);
    const double t_lb = (goal_p - p).cwiseAbs().maxCoeff() / c.max_vel_mps;
    const double T = optimalShotDuration(p, v, goal_p, goal_v, c.w_time, t_lb);
    return c.lambda_heu * (analyticShotCost(p, v, goal_p, goal_v, T) + c.w_time * T);
  };
  auto tryShot = [&](const Vec3& p, const Vec3& v, MotionSegment* seg) {
    return findFeasibleShot(env, p, v, goal_p, goal_v, seg);
  };
  auto finish = [&](const std::vector<Node>& nodes, int id, KinoStatus status, const MotionSegment* shot) {
    std::vector<MotionSegment> segs;
    for (int k = id; k >= 0 && nodes[k].parent >= 0; k = nodes[k].parent) segs.push_back(nodes[k].in);
    std::reverse(segs.begin(), segs.end());
    if (shot) segs.push_back(*shot);
    result.segments = std::move(segs);
    result.status = status;
  };

  std::vector<Node> nodes;
  nodes.reserve(std::min(c.max_nodes, 20000));
  std::priority_queue<OpenItem, std::vector<OpenItem>, std::greater<OpenItem>> open;
  std::unordered_map<int64_t, int> open_best;  // cell -> node with the lowest g seen
  std::unordered_set<int64_t> closed;

  Node start;
  start.p = start_p;
  start.v = start_v;
  nodes.push_back(start);
  open.push({heuristic(start_p, start_v), 0});
  open_best[cellKey(start_p, c.resolution_m)] = 0;

  // Input set and durations.
  std::vector<Vec3> inputs;
  const double a = c.max_acc_mps2;
  const double levels[5] = {-a, -a / 2, 0.0, a / 2, a};
  for (double ax : levels)
    for (double ay : levels)
      for (double az : levels) inputs.emplace_back(ax, ay, az);

  bool first = true;
  while (!open.empty()) {
    const OpenItem top = open.top();
    open.pop();
    const Node cur = nodes[top.id];
    const int64_t cur_key = cellKey(cur.p, c.resolution_m);
    if (closed.count(cur_key)) continue;
    closed.insert(cur_key);
    ++result.expansions;

    if ((cur.p - goal_p).norm() <= c.shot_radius_m) {
      MotionSegment shot;
      if (tryShot(cur.p, cur.v, &shot)) {
        finish(nodes, top.id, KinoStatus::kReachEnd, &shot);
        return result;
      }
    }
    if ((cur.p - start_p).norm() >= c.horizon_m) {
      finish(nodes, top.id, KinoStatus::kReachHorizon, nullptr);
      result.message = "stopped at the search horizon";
      return result;
    }

    std::vector<std::pair<Vec3, double>> prims;  // (input, duration)
    if (first && use_start_acc) {
      for (int k = 1; k <= 20; ++k) prims.emplace_back(start_a, c.init_max_tau_s * k / 20.0);
    } else {
      for (const Vec3& u : inputs) prims.emplace_back(u, c.max_tau_s);
    }
    first = false;

    for (const auto& [u, tau] : prims) {
      MotionSegment seg;
      seg.p0 = cur.p;
      seg.v0 = cur.v;
      seg.a0 = u;
      seg.duration_s = tau;
      const Vec3 p1 = seg.position(tau);
      const Vec3 v1 = seg.velocity(tau);
      if (v1.norm() > vmax) continue;
      const int64_t key = cellKey(p1, c.resolution_m);
      if (key == cur_key || closed.count(key)) continue;
      const double g = cur.g + (u.squaredNorm() + c.w_time) * tau;
      const auto it = open_best.find(key);
      if (it != open_best.end() && nodes[it->second].g <= g) continue;
      bool free = true;
      for (int k = 1; k <= c.check_num && free; ++k) free = env.isFree(seg.position(tau * k / c.check_num));
      if (!free) continue;
      if (static_cast<int>(nodes.size()) >= c.max_nodes) {
        result.status = KinoStatus::kBudgetExceeded;
        result.message = "node budget exhausted";
        return result;
      }
      Node n;
      n.p = p1;
      n.v = v1;
      n.g = g;
      n.parent = top.id;
      n.in = seg;
      nodes.push_back(n);
      const int id = static_cast<int>(nodes.size()) - 1;
      open_best[key] = id;
      open.push({g + heuristic(p1, v1), id});
    }
  }
  result.status = KinoStatus::kNoPath;
  result.message = "open set exhausted";
  return result;
}

KinoResult planGuidedKinodynamic(const CollisionEnv& env, const Vec3& start_p, const Vec3& start_v,
                                 const Vec3& start_a, const Vec3& goal_p, const Vec3& goal_v,
                                 const std::vector<Vec3>& guide, const KinoConfig& config) {
  KinodynamicAstar astar(config);
  std::string why;
  if (!config.IsValid(&why)) {
    KinoResult r;
    r.status = KinoStatus::kInvalidInput;
    r.message = why;
    return r;
  }
  const double d_e = (goal_p - start_p).norm();
  const int inflections = countInflectionPoints(guide, config.inflection_angle_deg * M_PI / 180.0);
  if (d_e < config.direct_max_dist_m || inflections < config.min_inflections) {
    MotionSegment seg;
    if (astar.findFeasibleShot(env, start_p, start_v, goal_p, goal_v, &seg)) {
      KinoResult r;
      r.status = KinoStatus::kReachEnd;
      r.segments = {seg};
      r.used_direct_solution = true;
      r.message = "direct solution (FAEP Eq. (11)-(13))";
      return r;
    }
  }
  KinoResult r = astar.search(env, start_p, start_v, start_a, goal_p, goal_v, &guide);
  if (r.message.empty()) r.message = "guided search";
  return r;
}

}  // namespace faep::motion
