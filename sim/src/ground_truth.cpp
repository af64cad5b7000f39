// GroundTruth: dense byte grid of the true world, surface voxelisation, collision and raycasts.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <mutex>

#include "faep/sim/scene.h"

namespace faep::sim {

namespace {

// Separating-axis test of a triangle against an axis-aligned box (centre c, half size h), after
// Akenine-Moeller's "Fast 3D triangle-box overlap testing": 9 edge cross axes, 3 box axes (done by
// the caller's bounding-box loop) and the triangle normal.
bool triangleOverlapsBox(const Vec3& c, double h, const Vec3& a, const Vec3& b, const Vec3& d, const Vec3& n) {
  const Vec3 v0 = a - c, v1 = b - c, v2 = d - c;
  // Triangle plane against the box.
  const double r_plane = h * (std::fabs(n.x()) + std::fabs(n.y()) + std::fabs(n.z()));
  if (std::fabs(n.dot(v0)) > r_plane) return false;
  const Vec3 e[3] = {v1 - v0, v2 - v1, v0 - v2};
  for (int i = 0; i < 3; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      // Axis = unit(axis) x e[i].
      Vec3 u = Vec3::Zero();
      u[axis] = 1.0;
      const Vec3 l = u.cross(e[i]);
      const double p0 = l.dot(v0), p1 = l.dot(v1), p2 = l.dot(v2);
      const double r = h * (std::fabs(l.x()) + std::fabs(l.y()) + std::fabs(l.z()));
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  return true;
}

}  // namespace

GroundTruth::GroundTruth(const Box3& bounds, double resolution_m) : GroundTruth(bounds, resolution_m, bounds.min_m) {}

GroundTruth::GroundTruth(const Box3& bounds, double resolution_m, const Vec3& lattice_origin_W)
    : resolution_m_(resolution_m) {
  assert(resolution_m > 0 && !bounds.empty());
  for (int a = 0; a < 3; ++a) {
    // Small tolerance so bounds already on the lattice do not gain a voxel from rounding noise.
    const double k_min = std::floor((bounds.min_m[a] - lattice_origin_W[a]) / resolution_m + 1e-9);
    const double k_max = std::ceil((bounds.max_m[a] - lattice_origin_W[a]) / resolution_m - 1e-9);
    bounds_.min_m[a] = lattice_origin_W[a] + k_min * resolution_m;
    size_[a] = std::max(1, static_cast<int>(k_max - k_min));
    bounds_.max_m[a] = bounds_.min_m[a] + size_[a] * resolution_m;
  }
  occ_.assign((voxelCount() + 63) / 64, 0);
}

Vec3i GroundTruth::worldToIndex(const Vec3& p_W) const {
  const Vec3 q = (p_W - bounds_.min_m) / resolution_m_;
  return Vec3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
               static_cast<int>(std::floor(q.z())));
}

Vec3 GroundTruth::indexToWorld(const Vec3i& idx) const {
  return bounds_.min_m + (idx.cast<double>() + Vec3::Constant(0.5)) * resolution_m_;
}

bool GroundTruth::isInside(const Vec3i& idx) const {
  return idx.x() >= 0 && idx.y() >= 0 && idx.z() >= 0 && idx.x() < size_.x() && idx.y() < size_.y() &&
         idx.z() < size_.z();
}

bool GroundTruth::occupied(const Vec3i& idx) const {
  if (!isInside(idx)) return false;
  return bit(idx.x() + static_cast<size_t>(size_.x()) * (idx.y() + static_cast<size_t>(size_.y()) * idx.z()));
}

void GroundTruth::setOccupied(const Vec3i& idx, bool occ) {
  if (!isInside(idx)) return;
  gridChanged();
  const size_t i = idx.x() + static_cast<size_t>(size_.x()) * (idx.y() + static_cast<size_t>(size_.y()) * idx.z());
  if (occ) setBit(i);
  else clearBit(i);
}

void GroundTruth::fillBox(const Box3& box_W) {
  if (occ_.empty() || box_W.empty()) return;
  gridChanged();
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    // Voxel k has its centre at min + (k + 0.5) res; keep centres inside the (closed) box.
    const double k_lo = std::ceil((box_W.min_m[a] - bounds_.min_m[a]) / resolution_m_ - 0.5 - 1e-9);
    const double k_hi = std::floor((box_W.max_m[a] - bounds_.min_m[a]) / resolution_m_ - 0.5 + 1e-9);
    lo[a] = static_cast<int>(std::max(0.0, k_lo));
    hi[a] = static_cast<int>(std::min<double>(size_[a] - 1, k_hi));
    if (lo[a] > hi[a]) return;
  }
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const size_t row = static_cast<size_t>(size_.x()) * (y + static_cast<size_t>(size_.y()) * z);
      for (int x = lo.x(); x <= hi.x(); ++x) setBit(row + x);
    }
}

void GroundTruth::fillTriangle(const Vec3& a_W, const Vec3& b_W, const Vec3& c_W) {
  if (occ_.empty()) return;
  gridChanged();
  const Vec3 tri_min = a_W.cwiseMin(b_W).cwiseMin(c_W);
  const Vec3 tri_max = a_W.cwiseMax(b_W).cwiseMax(c_W);
  if (!tri_min.allFinite() || !tri_max.allFinite()) return;
  // Voxels whose closed extent touches the triangle's bounding box (box-axis tests of the SAT).
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double q_lo = (tri_min[a] - bounds_.min_m[a]) / resolution_m_;
    const double q_hi = (tri_max[a] - bounds_.min_m[a]) / resolution_m_;
    // A vertex exactly on a face touches both neighbours: conservative.
    lo[a] = static_cast<int>(std::max(0.0, std::ceil(q_lo - 1.0 - 1e-9)));
    hi[a] = static_cast<int>(std::min<double>(size_[a] - 1, std::floor(q_hi + 1e-9)));
    if (lo[a] > hi[a]) return;
  }
  const Vec3 n = (b_W - a_W).cross(c_W - a_W);
  // Slightly enlarged half size so triangles exactly on a voxel face mark both sides.
  const double h = 0.5 * resolution_m_ * (1.0 + 1e-9);
  const size_t sx = size_.x(), sxy = sx * size_.y();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const size_t cell = x + sx * y + sxy * z;
        if (bit(cell)) continue;
        if (triangleOverlapsBox(indexToWorld(Vec3i(x, y, z)), h, a_W, b_W, c_W, n)) setBit(cell);
      }
}

bool GroundTruth::collides(const Vec3& p_W, double radius_m) const {
  if (occ_.empty()) return false;
  const Vec3i lo = worldToIndex(p_W - Vec3::Constant(radius_m)).cwiseMax(Vec3i::Zero());
  const Vec3i hi = worldToIndex(p_W + Vec3::Constant(radius_m)).cwiseMin(size_ - Vec3i::Ones());
  const double r2 = radius_m * radius_m;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Vec3i idx(x, y, z);
        if (occupied(idx) && (indexToWorld(idx) - p_W).squaredNorm() < r2) return true;
      }
  return false;
}

size_t GroundTruth::occupiedCount() const {
  size_t count = 0;
  for (const uint64_t w : occ_) count += static_cast<size_t>(__builtin_popcountll(w));
  return count;
}

std::vector<uint8_t> GroundTruth::occupancyBytes() const {
  std::vector<uint8_t> bytes(voxelCount());
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = bit(i) ? 1 : 0;
  return bytes;
}

Box3 GroundTruth::occupiedBounds() const {
  Vec3i lo = size_, hi = Vec3i::Constant(-1);
  for (int z = 0; z < size_.z(); ++z)
    for (int y = 0; y < size_.y(); ++y)
      for (int x = 0; x < size_.x(); ++x)
        if (bit(x + static_cast<size_t>(size_.x()) * (y + static_cast<size_t>(size_.y()) * z))) {
          lo = lo.cwiseMin(Vec3i(x, y, z));
          hi = hi.cwiseMax(Vec3i(x, y, z));
        }
  if (hi.x() < 0) return Box3::Empty();
  Box3 b;
  b.min_m = bounds_.min_m + lo.cast<double>() * resolution_m_;
  b.max_m = bounds_.min_m + (hi + Vec3i::Ones()).cast<double>() * resolution_m_;
  return b;
}

void GroundTruth::buildSkipField() const { skipField(); }

const std::vector<uint8_t>& GroundTruth::skipField() const {
  SkipField& f = *skip_;
  std::call_once(f.once, [&] { computeSkipField(&f.distance); });
  return f.distance;
}

void GroundTruth::computeSkipField(std::vector<uint8_t>* out) const {
  // Multi-source BFS over 26-neighbours from every occupied voxel gives the Chebyshev (L-inf)
  // distance in voxels, a lower bound of the Euclidean one, capped at 255.
  const size_t n = voxelCount();
  std::vector<uint8_t>& skip = *out;
  skip.assign(n, 255);
  std::vector<uint32_t> frontier, next;
  for (size_t i = 0; i < n; ++i)
    if (bit(i)) {
      skip[i] = 0;
      frontier.push_back(static_cast<uint32_t>(i));
    }
  const long sx = 1, sy = size_[0], sz = static_cast<long>(size_[0]) * size_[1];
  for (int dist = 1; dist < 255 && !frontier.empty(); ++dist) {
    next.clear();
    for (uint32_t i : frontier) {
      const int x = static_cast<int>(i % size_[0]);
      const int y = static_cast<int>((i / size_[0]) % size_[1]);
      const int z = static_cast<int>(i / sz);
      for (int dz = -1; dz <= 1; ++dz) {
        if (z + dz < 0 || z + dz >= size_[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          if (y + dy < 0 || y + dy >= size_[1]) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            if (x + dx < 0 || x + dx >= size_[0]) continue;
            const size_t j = i + dx * sx + dy * sy + dz * sz;
            if (skip[j] > dist) {
              skip[j] = static_cast<uint8_t>(dist);
              next.push_back(static_cast<uint32_t>(j));
            }
          }
        }
      }
    }
    frontier.swap(next);
  }
}

double GroundTruth::raycast(const Vec3& origin_W, const Vec3& dir_W, double max_range_m) const {
  if (occ_.empty() || !(max_range_m >= 0)) return -1.0;
  const double norm = dir_W.norm();
  if (!(norm > 0) || !std::isfinite(norm)) return -1.0;
  const Vec3 d = dir_W / norm;
  constexpr double kInf = std::numeric_limits<double>::infinity();

  // Clip the ray [0, max_range] to the grid bounds (slab test).
  double t_enter = 0.0, t_exit = max_range_m;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-15) {
      if (origin_W[a] < bounds_.min_m[a] || origin_W[a] >= bounds_.max_m[a]) return -1.0;
      continue;
    }
    double t0 = (bounds_.min_m[a] - origin_W[a]) / d[a];
    double t1 = (bounds_.max_m[a] - origin_W[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (t_enter > t_exit) return -1.0;

  const long stride[3] = {1, static_cast<long>(size_[0]), static_cast<long>(size_[0]) * size_[1]};
  const double max_dir = std::max({std::fabs(d.x()), std::fabs(d.y()), std::fabs(d.z())});
  const std::vector<uint8_t>& skip = skipField();  // built on the first raycast
  // Skipping costs a re-initialisation of the traversal; it pays only across wide empty space.
  constexpr int kSkipMin = 6, kSkipResume = 8;
  double t = t_enter;
  for (;;) {
    // Voxel holding the point at t; the direction breaks ties on faces.
    const Vec3 p = origin_W + t * d;
    long step_cell[3];
    int steps_left[3];  // voxels the ray may still advance on each axis before leaving the grid
    double t_max[3], t_delta[3];
    long cell_index = 0;
    for (int a = 0; a < 3; ++a) {
      const double q = (p[a] - bounds_.min_m[a]) / resolution_m_;
      int i = static_cast<int>(std::floor(q));
      if (d[a] < 0 && q == std::floor(q)) --i;  // on a face, moving down: the lower voxel
      i = std::clamp(i, 0, size_[a] - 1);
      cell_index += i * stride[a];
      if (d[a] > 1e-15) {
        step_cell[a] = stride[a];
        steps_left[a] = size_[a] - 1 - i;
        t_delta[a] = resolution_m_ / d[a];
        t_max[a] = (bounds_.min_m[a] + (i + 1) * resolution_m_ - origin_W[a]) / d[a];
      } else if (d[a] < -1e-15) {
        step_cell[a] = -stride[a];
        steps_left[a] = i;
        t_delta[a] = -resolution_m_ / d[a];
        t_max[a] = (bounds_.min_m[a] + i * resolution_m_ - origin_W[a]) / d[a];
      } else {
        step_cell[a] = 0;
        steps_left[a] = 1 << 30;
        t_delta[a] = kInf;
        t_max[a] = kInf;
      }
    }
    // Empty-space skipping: every voxel within Chebyshev distance c - 1 of this one is free, so
    // the ray may advance until one coordinate has moved c - 1 voxels.
    if (const int c = skip[cell_index]; c >= kSkipMin) {
      t += (c - 1 - 1e-6) * resolution_m_ / max_dir;
      if (t > t_exit) return -1.0;
      continue;
    }
    // Amanatides-Woo near obstacles; back to skipping once the ray is clear of them again.
    long cell = cell_index;
    double tx = t_max[0], ty = t_max[1], tz = t_max[2];
    int nx = steps_left[0], ny = steps_left[1], nz = steps_left[2];
    bool resume_skipping = false;
    for (;;) {
      if (bit(static_cast<size_t>(cell))) return t;
      if (skip[cell] >= kSkipResume) {
        resume_skipping = true;
        break;
      }
      const bool bx = tx <= ty && tx <= tz;
      const bool by = !bx && ty <= tz;
      const bool bz = !bx && !by;
      t = bx ? tx : (by ? ty : tz);
      if (t > t_exit) return -1.0;
      nx -= bx;
      ny -= by;
      nz -= bz;
      if ((nx | ny | nz) < 0) return -1.0;
      cell += (bx ? step_cell[0] : 0) + (by ? step_cell[1] : 0) + (bz ? step_cell[2] : 0);
      tx += bx ? t_delta[0] : 0.0;
      ty += by ? t_delta[1] : 0.0;
      tz += bz ? t_delta[2] : 0.0;
    }
    if (!resume_skipping) return -1.0;
  }
}

}  // namespace faep::sim
