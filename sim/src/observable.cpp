// The observable set behind coverage_ratio: the space a vehicle of a given clearance can reach from
// the start (a flood in configuration space), the voxels its body sweeps there, and their surfaces.
#include <algorithm>
#include <cassert>
#include <cmath>

#include "faep/sim/scene.h"

namespace faep::sim {
namespace {

// Per-voxel state over the work region: the low 6 bits hold the squared voxel distance to the
// nearest occupied centre (capped), kReached marks flooded centres, kSwept the dilated set.
constexpr uint8_t kDistMask = 0x3F;
constexpr uint8_t kSwept = 0x40;
constexpr uint8_t kReached = 0x80;
constexpr int kMaxNeed = kDistMask;  // squared distances at or above this read as clear

// One separable pass over a grid of nx * ny * nz bytes (x fastest) along `axis`:
// out[p] = combine over |d| <= reach of (in[p + d e_axis], d), starting from in[p] (d = 0), where
// `in` is the grid before the pass. Rows along x are contiguous, so the y and z passes work on
// whole rows (a copy of the plane, or a ring of the last reach original planes, keeps `in`).
template <typename Combine>
void separablePass(std::vector<uint8_t>& grid, const Vec3i& n, int axis, int reach, Combine combine) {
  const size_t nx = n.x(), ny = n.y(), nz = n.z(), plane = nx * ny;
  if (reach <= 0) return;
  if (axis == 0) {
    std::vector<uint8_t> line(nx);
    for (size_t r = 0; r < ny * nz; ++r) {
      uint8_t* row = grid.data() + r * nx;
      std::copy(row, row + nx, line.begin());
      for (size_t q = 0; q < nx; ++q) {
        uint8_t acc = line[q];
        for (int d = 1; d <= reach; ++d) {
          if (q >= static_cast<size_t>(d)) acc = combine(acc, line[q - d], d);
          if (q + d < nx) acc = combine(acc, line[q + d], d);
        }
        row[q] = acc;
      }
    }
    return;
  }
  if (axis == 1) {
    std::vector<uint8_t> copy(plane);
    for (size_t z = 0; z < nz; ++z) {
      uint8_t* pl = grid.data() + z * plane;
      std::copy(pl, pl + plane, copy.begin());
      for (size_t y = 0; y < ny; ++y)
        for (int d = 1; d <= reach; ++d)
          for (const long yy : {static_cast<long>(y) - d, static_cast<long>(y) + d}) {
            if (yy < 0 || yy >= static_cast<long>(ny)) continue;
            const uint8_t* src = copy.data() + yy * nx;
            uint8_t* dst = pl + y * nx;
            for (size_t x = 0; x < nx; ++x) dst[x] = combine(dst[x], src[x], d);
          }
    }
    return;
  }
  // z: ring[z % (reach + 1)] holds the original of plane z once plane z has been written.
  std::vector<uint8_t> ring(plane * (reach + 1));
  for (size_t z = 0; z < nz; ++z) {
    uint8_t* pl = grid.data() + z * plane;
    uint8_t* orig = ring.data() + (z % (reach + 1)) * plane;
    std::copy(pl, pl + plane, orig);
    for (int d = 1; d <= reach; ++d) {
      if (z >= static_cast<size_t>(d)) {
        const uint8_t* src = ring.data() + ((z - d) % (reach + 1)) * plane;
        for (size_t k = 0; k < plane; ++k) pl[k] = combine(pl[k], src[k], d);
      }
      if (z + d < nz) {
        const uint8_t* src = grid.data() + (z + d) * plane;  // not yet written: the original
        for (size_t k = 0; k < plane; ++k) pl[k] = combine(pl[k], src[k], d);
      }
    }
  }
}

}  // namespace

bool ObservableSet::contains(const Vec3i& idx) const {
  if ((idx.array() < 0).any() || (idx.array() >= size.array()).any()) return false;
  const size_t i = idx.x() + static_cast<size_t>(size.x()) * (idx.y() + static_cast<size_t>(size.y()) * idx.z());
  return (bits[i >> 6] >> (i & 63)) & 1;
}

ObservableSet observableSet(const Scene& scene, double clearance_m) {
  const GroundTruth& t = scene.truth;
  ObservableSet out;
  out.size = t.sizeVoxels();
  const Vec3i size = out.size;
  out.bits.assign((static_cast<size_t>(size.prod()) + 63) / 64, 0);
  if (size.prod() == 0) return out;
  const double res = t.resolution();
  // Index range of voxels whose centres lie in the exploration box.
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double o = t.bounds().min_m[a];
    lo[a] = std::max(0, static_cast<int>(std::ceil((scene.exploration_box.min_m[a] - o) / res - 0.5 - 1e-9)));
    hi[a] = std::min(size[a] - 1, static_cast<int>(std::floor((scene.exploration_box.max_m[a] - o) / res - 0.5 + 1e-9)));
    if (lo[a] > hi[a]) return out;
  }
  // A centre is clear when no occupied centre is closer than the clearance (GroundTruth::collides).
  const double r_vox = std::max(0.0, clearance_m) / res;
  const int need = std::min(kMaxNeed, static_cast<int>(std::ceil(r_vox * r_vox - 1e-9)));
  const int reach = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(need))));  // |d| with d^2 < need
  const int sweep = static_cast<int>(std::ceil(r_vox - 1e-9));  // half width of the swept cube
  // Work region: the box grown by the distance reach (obstacles outside the box count).
  const Vec3i wlo = (lo - Vec3i::Constant(reach)).cwiseMax(0);
  const Vec3i whi = (hi + Vec3i::Constant(reach)).cwiseMin(size - Vec3i::Ones());
  const Vec3i ws = whi - wlo + Vec3i::Ones();
  const size_t wsx = ws.x(), wsxy = wsx * ws.y(), wn = wsxy * ws.z();
  assert(wn < (size_t{1} << 32));
  auto wlin = [&](int x, int y, int z) { return (x - wlo.x()) + wsx * (y - wlo.y()) + wsxy * (z - wlo.z()); };
  auto inBox = [&](const Vec3i& i) { return (i.array() >= lo.array()).all() && (i.array() <= hi.array()).all(); };

  // Capped squared distance to the nearest occupied centre: 0 occupied, `need` clear.
  std::vector<uint8_t> cell(wn);
  for (int z = wlo.z(); z <= whi.z(); ++z)
    for (int y = wlo.y(); y <= whi.y(); ++y)
      for (int x = wlo.x(); x <= whi.x(); ++x) cell[wlin(x, y, z)] = t.occupied(Vec3i(x, y, z)) ? 0 : need;
  // Capped squared distance: min over d of (value d voxels away) + d^2, one axis at a time.
  const auto minPlus = [need](uint8_t acc, uint8_t v, int d) {
    return static_cast<uint8_t>(std::min<int>(acc, std::min(need, v + d * d)));
  };
  for (int axis = 0; axis < 3; ++axis) separablePass(cell, ws, axis, need > 0 ? reach : 0, minPlus);
  auto clear = [&](size_t w) { return (cell[w] & kDistMask) >= need; };
  auto occupiedW = [&](const Vec3i& i) { return t.occupied(i); };

  // Flood (6-connected, breadth first) through clear centres inside the box from the start voxel,
  // which always counts as reached (the vehicle is there). A start closer to an obstacle than the
  // clearance escapes as the planners' A* does: through free centres each farther from the
  // obstacles than the one before, until clear.
  const Vec3i start = t.worldToIndex(scene.start_position_W);
  if (!inBox(start) || occupiedW(start)) return out;
  static const int kNbr[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<Vec3i> layer{start}, next;
  cell[wlin(start.x(), start.y(), start.z())] |= kReached;
  while (!layer.empty()) {
    next.clear();
    for (const Vec3i& c : layer) {
      const uint8_t here = cell[wlin(c.x(), c.y(), c.z())] & kDistMask;
      for (const auto& d : kNbr) {
        const Vec3i nb = c + Vec3i(d[0], d[1], d[2]);
        if (!inBox(nb)) continue;
        uint8_t& m = cell[wlin(nb.x(), nb.y(), nb.z())];
        if ((m & kReached) || occupiedW(nb)) continue;
        const bool escape = here < need && (m & kDistMask) > here;
        if (!clear(wlin(nb.x(), nb.y(), nb.z())) && !escape) continue;
        m |= kReached;
        next.push_back(nb);
      }
    }
    layer.swap(next);
  }

  // The swept set: reached centres dilated by a cube of half width `sweep` (covers the corners a
  // ball would miss), one axis at a time.
  for (size_t w = 0; w < wn; ++w)
    if (cell[w] & kReached) cell[w] |= kSwept;
  // The swept bit of the grid before each pass is OR-ed in from up to `sweep` voxels away; the
  // other bits stay (taken from the voxel itself).
  const auto orSwept = [](uint8_t acc, uint8_t v, int) { return static_cast<uint8_t>(acc | (v & kSwept)); };
  for (int axis = 0; axis < 3; ++axis) separablePass(cell, ws, axis, sweep, orSwept);

  // Observable: swept free voxels in the box, and occupied box voxels 6-adjacent to one of them.
  const double vox_m3 = res * res * res;
  size_t unreached_free = 0;
  auto setBit = [&](const Vec3i& i) {
    const size_t g = i.x() + static_cast<size_t>(size.x()) * (i.y() + static_cast<size_t>(size.y()) * i.z());
    uint64_t& word = out.bits[g >> 6];
    const uint64_t bit = uint64_t{1} << (g & 63);
    if (!(word & bit)) {
      word |= bit;
      ++out.count;
    }
  };
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Vec3i i(x, y, z);
        if (occupiedW(i)) continue;
        if (!(cell[wlin(x, y, z)] & kSwept)) {
          ++unreached_free;
          continue;
        }
        setBit(i);
        for (const auto& d : kNbr) {
          const Vec3i nb = i + Vec3i(d[0], d[1], d[2]);
          if (inBox(nb) && occupiedW(nb)) setBit(nb);
        }
      }
  out.unreachable_volume_m3 = static_cast<double>(unreached_free) * vox_m3;
  return out;
}

std::vector<Vec3> observableVoxels(const Scene& scene, double clearance_m) {
  return observableCentres(scene.truth, observableSet(scene, clearance_m));
}

std::vector<Vec3> observableCentres(const GroundTruth& truth, const ObservableSet& set) {
  std::vector<Vec3> out;
  out.reserve(set.count);
  const Vec3i& n = set.size;
  for (size_t w = 0; w < set.bits.size(); ++w)
    for (uint64_t word = set.bits[w]; word; word &= word - 1) {
      const size_t g = (w << 6) + static_cast<size_t>(__builtin_ctzll(word));
      const int x = static_cast<int>(g % n.x()), y = static_cast<int>((g / n.x()) % n.y()),
                z = static_cast<int>(g / (static_cast<size_t>(n.x()) * n.y()));
      out.push_back(truth.indexToWorld(Vec3i(x, y, z)));
    }
  return out;
}

}  // namespace faep::sim
