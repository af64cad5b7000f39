// Amanatides-Woo traversal of the voxels a segment passes through, on a lattice with its origin
// at `grid_min_m` and cubic voxels of edge `resolution_m`.
#pragma once

#include <cmath>

#include "faep/common/types.h"

namespace faep {

// Calls visit(Vec3i idx) for every voxel from the one containing a_W to the one containing b_W,
// in order. Stops early (returns false) when visit returns false.
template <class Visit>
bool traverseVoxels(const Vec3& grid_min_m, double resolution_m, const Vec3& a_W, const Vec3& b_W, Visit&& visit) {
  const double inv = 1.0 / resolution_m;
  const Vec3 a = (a_W - grid_min_m) * inv;
  const Vec3 b = (b_W - grid_min_m) * inv;
  // Non-finite or absurdly far ends (beyond 1e7 voxels) are not traversed: the casts below would
  // be undefined and the walk unbounded. Reported as stopped (not clear), the safe answer.
  constexpr double kFar = 1e7;
  if (!(a.allFinite() && b.allFinite() && a.cwiseAbs().maxCoeff() < kFar && b.cwiseAbs().maxCoeff() < kFar)) return false;
  Vec3i idx(static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y())),
            static_cast<int>(std::floor(a.z())));
  const Vec3i end(static_cast<int>(std::floor(b.x())), static_cast<int>(std::floor(b.y())),
                  static_cast<int>(std::floor(b.z())));
  const Vec3 d = b - a;
  int step[3];
  double t_max[3], t_delta[3];
  for (int i = 0; i < 3; ++i) {
    if (d[i] > 0) {
      step[i] = 1;
      t_delta[i] = 1.0 / d[i];
      t_max[i] = (idx[i] + 1 - a[i]) * t_delta[i];
    } else if (d[i] < 0) {
      step[i] = -1;
      t_delta[i] = -1.0 / d[i];
      t_max[i] = (a[i] - idx[i]) * t_delta[i];
    } else {
      step[i] = 0;
      t_delta[i] = 1e30;
      t_max[i] = 1e30;
    }
  }
  // A segment crosses at most |dx|+|dy|+|dz|+1 voxels; the bound guards against round-off.
  const int max_steps = std::abs(end.x() - idx.x()) + std::abs(end.y() - idx.y()) + std::abs(end.z() - idx.z()) + 1;
  for (int n = 0; n < max_steps; ++n) {
    if (!visit(idx)) return false;
    if (idx == end) break;
    int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    idx[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
  return true;
}

}  // namespace faep
