// Basic geometric types shared by every core module.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace faep {

using Vec3 = Eigen::Vector3d;
using Vec3i = Eigen::Vector3i;
using Pose = Eigen::Isometry3d;  // rigid transform T_A_B

// Axis-aligned box [min_m, max_m] in world coordinates (metres).
struct Box3 {
  Vec3 min_m = Vec3::Zero();
  Vec3 max_m = Vec3::Zero();

  bool contains(const Vec3& p_W) const {
    return (p_W.array() >= min_m.array()).all() && (p_W.array() <= max_m.array()).all();
  }
  Vec3 size_m() const { return max_m - min_m; }
  double volume_m3() const {
    const Vec3 s = size_m();
    return s.x() > 0 && s.y() > 0 && s.z() > 0 ? s.prod() : 0.0;
  }
  bool empty() const { return (max_m.array() < min_m.array()).any(); }
  // An empty box (min > max) that grows with expand().
  static Box3 Empty() {
    Box3 b;
    b.min_m = Vec3::Constant(1e30);
    b.max_m = Vec3::Constant(-1e30);
    return b;
  }
  void expand(const Vec3& p_W) {
    min_m = min_m.cwiseMin(p_W);
    max_m = max_m.cwiseMax(p_W);
  }
  void expand(const Box3& other) {
    if (other.empty()) return;
    expand(other.min_m);
    expand(other.max_m);
  }
};

// Wraps an angle to (-pi, pi].
double wrapAngle(double angle_rad);
// Smallest absolute difference between two angles, in [0, pi].
double angleDistance(double a_rad, double b_rad);

}  // namespace faep
