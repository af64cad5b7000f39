// Test double for motion planning: a world of axis-aligned boxes with exact Euclidean distances.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "faep/common/types.h"
#include "faep/motion/environment.h"

namespace faep::testing {

// Free space = inside `bounds`, farther than `inflation_m` from every obstacle box. distance() is the
// exact distance to the nearest obstacle box (negative inside: minus the depth), saturated at
// max_distance_m like an ESDF; the walls of `bounds` are not obstacles for distance().
class BoxWorld : public motion::CollisionEnv {
 public:
  Box3 bounds;
  std::vector<Box3> obstacles;
  double inflation_m = 0.2;
  double max_distance_m = 2.0;

  BoxWorld(const Box3& b, std::vector<Box3> obs) : bounds(b), obstacles(std::move(obs)) {}

  static Box3 box(const Vec3& lo, const Vec3& hi) {
    Box3 b;
    b.min_m = lo;
    b.max_m = hi;
    return b;
  }

  bool isFree(const Vec3& p) const override { return bounds.contains(p) && distance(p, nullptr) > inflation_m; }

  double distance(const Vec3& p, Vec3* grad) const override {
    double best = max_distance_m;
    Vec3 best_grad = Vec3::Zero();
    for (const Box3& b : obstacles) {
      Vec3 g;
      const double d = boxDistance(b, p, &g);
      if (d < best) {
        best = d;
        best_grad = g;
      }
    }
    if (grad) *grad = best_grad;
    return best;
  }

  static double boxDistance(const Box3& b, const Vec3& p, Vec3* grad) {
    const Vec3 q = p.cwiseMax(b.min_m).cwiseMin(b.max_m);  // nearest point of the box
    const Vec3 diff = p - q;
    const double d = diff.norm();
    if (d > 0) {
      *grad = diff / d;
      return d;
    }
    // Inside: distance to the nearest face, negative.
    double depth = std::numeric_limits<double>::infinity();
    Vec3 g = Vec3::Zero();
    for (int i = 0; i < 3; ++i) {
      if (p[i] - b.min_m[i] < depth) {
        depth = p[i] - b.min_m[i];
        g = -Vec3::Unit(i);
      }
      if (b.max_m[i] - p[i] < depth) {
        depth = b.max_m[i] - p[i];
        g = Vec3::Unit(i);
      }
    }
    *grad = g;
    return -depth;
  }
};

// A 6 x 6 x 2 m room with a wall x in [2.9, 3.1], y in [0, 4] (full height); go around at y > 4.
inline BoxWorld wallRoom() {
  return BoxWorld(BoxWorld::box(Vec3(0, 0, 0), Vec3(6, 6, 2)),
                  {BoxWorld::box(Vec3(2.9, 0, -1), Vec3(3.1, 4.0, 3))});
}

// An L-shaped corridor, 1.5 m wide: along x from (0, 0) to (6, 1.5), then up y from (4.5, 0) to
// (6, 6). Everything else in the 6 x 6 x 2 m room is one obstacle block x < 4.5, y > 1.5.
inline BoxWorld lCorridor() {
  return BoxWorld(BoxWorld::box(Vec3(0, 0, 0), Vec3(6, 6, 2)),
                  {BoxWorld::box(Vec3(-1, 1.5, -1), Vec3(4.5, 7, 3))});
}

}  // namespace faep::testing
