// The procedural scene builder shared by the built-in scenes (scene_procedural.cpp, scene_city.cpp):
// boxes, carved openings, cylinders, ellipsoids, the scene frame and footprint placement by seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "scene_internal.h"

namespace faep::sim::internal {

inline constexpr double kWall = 0.2;   // wall thickness (m)
inline constexpr double kSlab = 0.2;   // floor / ceiling slab thickness (m)

// Axis-aligned rectangle in xy.
struct Rect {
  double x0, y0, x1, y1;
  Rect grown(double m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
  bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  bool inside(const Rect& o) const { return x0 >= o.x0 && y0 >= o.y0 && x1 <= o.x1 && y1 <= o.y1; }
};

// Values snapped to 0.1 m so that wall faces lie on the 0.1 m lattice of the (integer) box minima.
inline double snap(double v) { return std::round(v * 10.0) / 10.0; }

class Builder {
 public:
  Builder(Scene* scene, uint64_t seed) : s_(scene), rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int uniformInt(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin(double p) { return uniform(0.0, 1.0) < p; }

  void box(double x0, double y0, double z0, double x1, double y1, double z1) {
    Box3 b;
    b.min_m = Vec3(std::min(x0, x1), std::min(y0, y1), std::min(z0, z1));
    b.max_m = Vec3(std::max(x0, x1), std::max(y0, y1), std::max(z0, z1));
    s_->truth.fillBox(b);
  }
  void prism(const Rect& r, double z0, double z1) { box(r.x0, r.y0, z0, r.x1, r.y1, z1); }
  // Clears voxels whose centres lie in the box (door openings).
  void carve(double x0, double y0, double z0, double x1, double y1, double z1) {
    GroundTruth& t = s_->truth;
    const Vec3i lo = t.worldToIndex(Vec3(std::min(x0, x1), std::min(y0, y1), std::min(z0, z1)));
    const Vec3i hi = t.worldToIndex(Vec3(std::max(x0, x1), std::max(y0, y1), std::max(z0, z1)));
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const Vec3i i(x, y, z);
          const Vec3 c = t.indexToWorld(i);
          if (c.x() > std::min(x0, x1) && c.x() < std::max(x0, x1) && c.y() > std::min(y0, y1) &&
              c.y() < std::max(y0, y1) && c.z() > std::min(z0, z1) && c.z() < std::max(z0, z1))
            t.setOccupied(i, false);
        }
  }
  // Voxels with centres within r of the vertical axis through (x, y), z in [z0, z1]; at least the
  // voxel column holding the axis.
  void cylinder(double x, double y, double r, double z0, double z1) {
    GroundTruth& t = s_->truth;
    const Vec3i lo = t.worldToIndex(Vec3(x - r, y - r, z0)), hi = t.worldToIndex(Vec3(x + r, y + r, z1));
    const Vec3i axis = t.worldToIndex(Vec3(x, y, z0));
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Vec3 c = t.indexToWorld(Vec3i(i, j, k));
          if (c.z() < z0 || c.z() > z1) continue;
          if (std::hypot(c.x() - x, c.y() - y) <= r || (i == axis.x() && j == axis.y())) t.setOccupied(Vec3i(i, j, k));
        }
  }
  void ellipsoid(const Vec3& c, double rxy, double rz) {
    GroundTruth& t = s_->truth;
    const Vec3 r(rxy, rxy, rz);
    const Vec3i lo = t.worldToIndex(c - r), hi = t.worldToIndex(c + r);
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Vec3 d = (t.indexToWorld(Vec3i(i, j, k)) - c).cwiseQuotient(r);
          if (d.squaredNorm() <= 1.0) t.setOccupied(Vec3i(i, j, k));
        }
  }

  // A tree at (x, y): trunk of radius trunk_r up to the canopy centre, a canopy of two ellipsoid
  // blobs (radius in [rc_lo, rc_hi], 0.6 of it in z) whose bottom is base_z plus up to jitter_z.
  void tree(double x, double y, double trunk_r, double rc_lo, double rc_hi, double base_z, double jitter_z) {
    const double rc = uniform(rc_lo, rc_hi), rz = 0.6 * rc;
    const double cz = base_z + rz + uniform(0.0, jitter_z);
    cylinder(x, y, trunk_r, 0.0, cz);
    const double ang = uniform(0, M_PI), off = uniform(0.2, 0.4);
    ellipsoid(Vec3(x + off * std::cos(ang), y + off * std::sin(ang), cz), rc, rz);
    ellipsoid(Vec3(x - off * std::cos(ang), y - off * std::sin(ang), cz + 0.1), 0.8 * rc, rz);
  }

  // Grid, floor slab under the whole grid, optional ceiling and outer walls around the box.
  void frame(const Box3& ebox, const SceneOptions& o, bool indoor) {
    s_->exploration_box = ebox;
    Box3 bounds = ebox;
    bounds.min_m -= Vec3::Constant(o.margin_m);
    bounds.max_m += Vec3::Constant(o.margin_m);
    s_->truth = GroundTruth(bounds, o.resolution_m, ebox.min_m);
    const Box3& g = s_->truth.bounds();
    box(g.min_m.x(), g.min_m.y(), -kSlab, g.max_m.x(), g.max_m.y(), 0.0);
    if (!indoor) return;
    const Vec3 lo = ebox.min_m - Vec3(kWall, kWall, kSlab), hi = ebox.max_m + Vec3(kWall, kWall, kSlab);
    box(lo.x(), lo.y(), ebox.max_m.z(), hi.x(), hi.y(), hi.z());              // ceiling
    box(lo.x(), lo.y(), lo.z(), ebox.min_m.x(), hi.y(), hi.z());              // west
    box(ebox.max_m.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());              // east
    box(lo.x(), lo.y(), lo.z(), hi.x(), ebox.min_m.y(), hi.z());              // south
    box(lo.x(), ebox.max_m.y(), lo.z(), hi.x(), hi.y(), hi.z());              // north
  }

  // Rejection sampling: a footprint is accepted when, grown by `spacing`, it meets no other
  // footprint and no keep-out zone, and lies inside `area`.
  bool place(const Rect& r, double spacing, const Rect& area) {
    if (!r.inside(area)) return false;
    const Rect g = r.grown(spacing - 1e-9);
    for (const Rect& o : taken_)
      if (g.overlaps(o)) return false;
    for (const Rect& k : keep_out_)
      if (r.overlaps(k)) return false;
    taken_.push_back(r);
    return true;
  }
  void keepOut(const Rect& r) { keep_out_.push_back(r); }
  void clearPlacements() {
    taken_.clear();
    keep_out_.clear();
  }

 private:
  Scene* s_;
  std::mt19937_64 rng_;
  std::vector<Rect> taken_, keep_out_;
};

inline Box3 makeBox(double x0, double y0, double z0, double x1, double y1, double z1) {
  Box3 b;
  b.min_m = Vec3(x0, y0, z0);
  b.max_m = Vec3(x1, y1, z1);
  return b;
}

}  // namespace faep::sim::internal
