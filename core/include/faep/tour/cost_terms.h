// The terms of the ATSP cost matrix: FUEL's flight-level costs (t_lb, motion consistency) and
// FAEP's frontier-level costs (edge priority d_kmin, "bottom ray" small-area priority h_k).
#pragma once

#include "faep/common/types.h"
#include "faep/map/occupancy_map.h"

namespace faep::tour {

// FUEL Eq. (3) / FAEP Eq. (3): t_lb = max(path_length / v_max, yaw_change / yaw_rate_max), where
// the yaw change is the smaller way round.
double timeLowerBound(double path_length_m, double yaw_from_rad, double yaw_to_rad, double v_max_mps,
                      double yaw_rate_max_radps);

// FUEL Eq. (4) / FAEP Eq. (4): c_c = acos of the angle between (p_k - p_0) and v_0; 0 when the
// vehicle is (nearly) at rest or p_k = p_0.
double motionConsistency(const Vec3& p0_W, const Vec3& v0_W, const Vec3& pk_W);

// FAEP Eq. (1): d_kmin = min(d_kx, d_ky, d_kz), the distance from the cluster mean to the nearest
// face of the exploration box per axis, leaving out every axis whose box range is below b_min_m on
// that axis. Returns 0 when every axis is left out (the term then has no effect).
double edgeDistance(const Vec3& mean_W, const Box3& box, const Vec3& b_min_m);

// FAEP's bottom ray (§III-A): march from the cluster mean p_ka along (p_ka - p_k) at map
// resolution; stop at the first known voxel (occupied or free), at the exploration box boundary,
// or at h_max_m. Returns h_k = |p_kc - p_ka|, the distance from the mean to that bottom point.
double bottomRayDepth(const map::OccupancyMap& map, const Vec3& viewpoint_W, const Vec3& mean_W, double h_max_m);

// FAEP Eq. (2), row 0 of the matrix: M(0, k) = t_lb + w_c c_c + w_b d_kmin - w_f (h_max - h_k).
double firstRowCost(double t_lb_s, double c_c_rad, double d_kmin_m, double h_k_m, double h_max_m, double w_c,
                    double w_b, double w_f);

}  // namespace faep::tour
