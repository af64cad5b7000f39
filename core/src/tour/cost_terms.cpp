// ATSP cost terms (FUEL and FAEP equations).
#include "faep/tour/cost_terms.h"

#include <algorithm>
#include <cmath>

namespace faep::tour {

// FUEL Eq. (3)
double timeLowerBound(double path_length_m, double yaw_from_rad, double yaw_to_rad, double v_max_mps,
                      double yaw_rate_max_radps) {
  return std::max(path_length_m / v_max_mps, angleDistance(yaw_from_rad, yaw_to_rad) / yaw_rate_max_radps);
}

// FUEL Eq. (4)
double motionConsistency(const Vec3& p0_W, const Vec3& v0_W, const Vec3& pk_W) {
  const Vec3 d = pk_W - p0_W;
  if (v0_W.norm() < 1e-3 || d.norm() < 1e-9) return 0.0;
  const double c = std::clamp(d.dot(v0_W) / (d.norm() * v0_W.norm()), -1.0, 1.0);
  return std::acos(c);
}

// FUEL's ViewNode::computeCost
double consistencyInsideMax(double path_length_m, double yaw_from_rad, double yaw_to_rad, double v_max_mps,
                            double yaw_rate_max_radps, double w_c, double c_c_rad) {
  return std::max(path_length_m / v_max_mps + w_c * c_c_rad,
                  angleDistance(yaw_from_rad, yaw_to_rad) / yaw_rate_max_radps);
}

// FAEP Eq. (1)
double edgeDistance(const Vec3& mean_W, const Box3& box, const Vec3& b_min_m) {
  double d = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    if (box.max_m[axis] - box.min_m[axis] < b_min_m[axis]) continue;
    const double da = std::min(mean_W[axis] - box.min_m[axis], box.max_m[axis] - mean_W[axis]);
    d = std::min(d, std::max(0.0, da));
  }
  return std::isfinite(d) ? d : 0.0;
}

// FAEP §III-A, "Bottom Ray"
double bottomRayDepth(const map::OccupancyMap& map, const Vec3& viewpoint_W, const Vec3& mean_W, double h_max_m,
                      bool pass_start_free) {
  Vec3 dir = mean_W - viewpoint_W;
  if (dir.norm() < 1e-9) return h_max_m;
  dir.normalize();
  const double step = map.resolution();
  const Vec3i start = map.worldToIndex(mean_W);
  bool in_start_free = pass_start_free;  // still on the frontier's own free cells
  for (double h = step; h <= h_max_m + 1e-9; h += step) {
    const Vec3 p = mean_W + h * dir;
    if (!map.isInBox(p)) return std::min(h, h_max_m);
    const Vec3i idx = map.worldToIndex(p);
    if (idx == start) continue;
    const map::Occupancy occ = map.occupancy(idx);
    if (occ == map::Occupancy::kUnknown) {
      in_start_free = false;
      continue;
    }
    if (occ == map::Occupancy::kFree && in_start_free) continue;
    return h;
  }
  return h_max_m;
}

// FAEP Eq. (2)
double firstRowCost(double t_lb_s, double c_c_rad, double d_kmin_m, double h_k_m, double h_max_m, double w_c,
                    double w_b, double w_f) {
  return t_lb_s + w_c * c_c_rad + w_b * d_kmin_m - w_f * (h_max_m - h_k_m);
}

// Public FAEP code, getFullCostMatrix (notes §5)
double publicCodeEdgeTerm(const Vec3& mean_W, const Box3& box, double d_m) {
  const Vec3 centre = 0.5 * (box.min_m + box.max_m);
  const double dx = std::min(mean_W.x() - box.min_m.x(), box.max_m.x() - mean_W.x());
  const double dy = std::min(mean_W.y() - box.min_m.y(), box.max_m.y() - mean_W.y());
  double e = std::max(0.0, std::min(dx, dy));
  if (d_m < 3.0) {
    if (dx < 4.0 && dy < 4.0) e -= 20.0;
    else if (dx < 4.0) e -= 3.0 * std::abs(mean_W.y() - centre.y());
    else if (dy < 4.0) e -= 3.0 * std::abs(mean_W.x() - centre.x());
  } else if (d_m < 8.0) {
    if (e > 5.0) e *= 1.3;
  } else if (e > 0.0) {
    e *= 1.5;
  }
  return e;
}

// Public FAEP code, getFullCostMatrix (notes §5)
double publicCodeSmallAreaBonus(const map::OccupancyMap& map, const Vec3& viewpoint_W, const Vec3& mean_W) {
  Vec3 dir = mean_W - viewpoint_W;
  if (dir.norm() < 1e-9) return 0.0;
  dir.normalize();
  double pre_info = 5.0, pre_para = 5.0;
  for (int i = 1; i <= 29; ++i) {
    const Vec3 p = mean_W + 0.1 * i * dir;
    const map::Occupancy occ = map.isInBox(p) ? map.occupancy(map.worldToIndex(p)) : map::Occupancy::kOccupied;
    if (occ == map::Occupancy::kOccupied) {  // an obstacle or the box boundary
      if (i > 5) pre_info = 0.1 * i;
      if (i < 15) pre_para = 15.0;
      break;
    }
    if (i > 5 && occ == map::Occupancy::kFree) {
      if (i > 15) pre_info = 3.5;
      break;
    }
  }
  return (5.0 - pre_info) * pre_para;
}

}  // namespace faep::tour
