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

// FUEL's code (ViewNode::computeCost, notes §3.4) puts the consistency term inside the max:
// max(path_length / v_max + w_c c_c, yaw_change / yaw_rate_max); the papers add it to t_lb.
double consistencyInsideMax(double path_length_m, double yaw_from_rad, double yaw_to_rad, double v_max_mps,
                            double yaw_rate_max_radps, double w_c, double c_c_rad);

// FAEP Eq. (1): d_kmin = min(d_kx, d_ky, d_kz), the distance from the cluster mean to the nearest
// face of the exploration box per axis, leaving out every axis whose box range is below b_min_m on
// that axis. Returns 0 when every axis is left out (the term then has no effect).
double edgeDistance(const Vec3& mean_W, const Box3& box, const Vec3& b_min_m);

// FAEP's bottom ray (§III-A): march from the cluster mean p_ka along (p_ka - p_k) at map
// resolution; stop at the first known voxel (occupied or free), at the exploration box boundary,
// or at h_max_m. Returns h_k = |p_kc - p_ka|, the distance from the mean to that bottom point.
// pass_start_free: the free voxels the ray meets before its first unknown one (the frontier's own
// free cells, which an oblique ray runs along) do not stop it; only occupied voxels and the box do
// until it has crossed unknown space. Off, the literal reading: an oblique ray stops after one
// step with h_k = resolution, the full small-area bonus.
double bottomRayDepth(const map::OccupancyMap& map, const Vec3& viewpoint_W, const Vec3& mean_W, double h_max_m,
                      bool pass_start_free = true);

// FAEP Eq. (2), row 0 of the matrix: M(0, k) = t_lb + w_c c_c + w_b d_kmin - w_f (h_max - h_k).
double firstRowCost(double t_lb_s, double c_c_rad, double d_kmin_m, double h_k_m, double h_max_m, double w_c,
                    double w_b, double w_f);

// The public FAEP code's first-row rules (Zyhlibrary/FAEP getFullCostMatrix, notes §5), which
// replace Eq. (1)-(2)'s terms there; not in the paper. d_m is the distance from the vehicle to the
// cluster's viewpoint. Box edge term e: the cluster mean's smallest xy distance to the box's
// faces; within 3 m of the vehicle, a mean < 4 m from both an x and a y face (a corner) gets
// e - 20, one < 4 m from a single face gets e - 3 x its offset from the box centre along the
// other axis; farther, a positive e > 5 is scaled by 1.3 (3-8 m) and any positive e by 1.5 past
// 8 m. The row adds 0.5 e.
double publicCodeEdgeTerm(const Vec3& mean_W, const Box3& box, double d_m);

// The public FAEP code's "small area" bonus for a cluster within 3 m: march from the mean away
// from the viewpoint in 0.1 m steps (up to 29). Step i meeting an occupied voxel or the box
// boundary with i > 5: pre_info = 0.1 i, and pre_para = 15 when i < 15; meeting a free voxel
// with i > 15: pre_info = 3.5 (free voxels within the first 5 steps are the frontier's own and
// are passed). Defaults pre_info = pre_para = 5. Returns the row's reduction (5 - pre_info) x
// pre_para (0 when nothing is met).
double publicCodeSmallAreaBonus(const map::OccupancyMap& map, const Vec3& viewpoint_W, const Vec3& mean_W);

}  // namespace faep::tour
