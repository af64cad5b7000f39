// Exact Euclidean distance transform of the occupancy grid (Felzenszwalb-Huttenlocher lower
// envelope, one 1-D pass per axis) in local boxes, and trilinear distance / gradient queries.
//
// Stored per voxel: the squared distance, in voxels^2, between its centre and the nearest obstacle
// centre, saturated at esdf_sat_ (> (esdf_max_distance_m / res)^2). Squared voxel distances are
// integers, so the passes are exact integer arithmetic; only parabola intersections use doubles.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "faep/map/occupancy_map.h"

namespace faep::map {
namespace {

// 1-D squared distance transform of f (values >= sat are "no site") into out, clamped to sat.
// Parabola intersections are kept as exact fractions zn / zd (zd > 0), so there is no division.
// v, zn, zd are scratch of n entries.
void edt1d(const int* f, int n, int sat, int* out, int* v, int64_t* zn, int64_t* zd) {
  // Lines inside unknown space (all obstacle) or open space (all saturated) are common.
  int zeros = 0, sats = 0;
  for (int q = 0; q < n; ++q) {
    zeros += f[q] == 0;
    sats += f[q] >= sat;
  }
  if (zeros == n || sats == n) {
    std::fill(out, out + n, zeros == n ? 0 : sat);
    return;
  }
  int k = -1;
  for (int q = 0; q < n; ++q) {
    const int fq = f[q];
    if (fq >= sat) continue;  // a saturated site never beats sat: skipping it is exact
    if (k < 0) {
      k = 0;
      v[0] = q;  // its left boundary is -infinity
      continue;
    }
    const int64_t hq = fq + static_cast<int64_t>(q) * q;
    int64_t num, den;
    for (;;) {
      const int p = v[k];
      num = hq - (f[p] + static_cast<int64_t>(p) * p);
      den = 2 * static_cast<int64_t>(q - p);
      // Pop parabola k while the new one already wins at its left boundary: num/den <= zn/zd.
      if (k > 0 && num * zd[k] <= zn[k] * den) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    v[k] = q;
    zn[k] = num;
    zd[k] = den;
  }
  if (k < 0) {
    std::fill(out, out + n, sat);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (j < k && zn[j + 1] < static_cast<int64_t>(q) * zd[j + 1]) ++j;
    const int dq = q - v[j];
    out[q] = std::min(dq * dq + f[v[j]], sat);
  }
}

// The first pass sees only obstacles (0) and free voxels: the squared distance to the nearest
// obstacle of the line, by one sweep each way.
void edt1dBinary(const uint8_t* obstacle, int n, int sat, int* out) {
  const int far = 1 << 20;
  int last = -far;
  for (int q = 0; q < n; ++q) {
    if (obstacle[q]) last = q;
    out[q] = q - last;
  }
  last = n - 1 + far;
  for (int q = n - 1; q >= 0; --q) {
    if (obstacle[q]) last = q;
    const int d = std::min(out[q], last - q);
    out[q] = d >= far / 2 ? sat : std::min(d * d, sat);
  }
}

}  // namespace

void OccupancyMap::updateEsdfAll() { updateEsdf(map_box_); }

void OccupancyMap::updateEsdf(const Box3& box) {
  if (box.empty()) return;
  for (int k = 0; k < 3; ++k)
    if (box.max_m[k] < map_box_.min_m[k] || box.min_m[k] > map_box_.max_m[k]) return;
  const Vec3i top = size_ - Vec3i::Ones();
  const Vec3i lo = worldToIndex(box.min_m).cwiseMax(0).cwiseMin(top);
  const Vec3i hi = worldToIndex(box.max_m).cwiseMax(0).cwiseMin(top);
  // Chunks along x bound the scratch (a whole-map update would otherwise need a full-size copy).
  const int m = static_cast<int>(std::ceil(config_.esdf_max_distance_m * inv_res_ - 1e-9));
  const size_t plane = static_cast<size_t>(std::min(hi.y() + m, top.y()) - std::max(lo.y() - m, 0) + 1) *
                       static_cast<size_t>(std::min(hi.z() + m, top.z()) - std::max(lo.z() - m, 0) + 1);
  const size_t kMaxScratch = size_t{1} << 22;
  const int chunk = std::max<int>(8, static_cast<int>(kMaxScratch / plane) - 2 * m);
  for (int x0 = lo.x(); x0 <= hi.x(); x0 += chunk) {
    updateEsdfChunk(Vec3i(x0, lo.y(), lo.z()), Vec3i(std::min(x0 + chunk - 1, hi.x()), hi.y(), hi.z()));
  }
}

void OccupancyMap::updateEsdfChunk(const Vec3i& lo, const Vec3i& hi) {
  // Obstacles up to esdf_max_distance_m outside [lo, hi] are read; only [lo, hi] is written, so the
  // result there is exact (up to saturation) whatever the neighbourhood of the box looks like.
  const int m = static_cast<int>(std::ceil(config_.esdf_max_distance_m * inv_res_ - 1e-9));
  const Vec3i glo = (lo - Vec3i::Constant(m)).cwiseMax(0);
  const Vec3i ghi = (hi + Vec3i::Constant(m)).cwiseMin(size_ - Vec3i::Ones());
  const Vec3i gs = ghi - glo + Vec3i::Ones();
  const size_t gyz = static_cast<size_t>(gs.y()) * gs.z();
  const size_t total = static_cast<size_t>(gs.x()) * gyz;
  if (esdf_tmp_.size() < total) esdf_tmp_.resize(total);
  uint16_t* tmp = esdf_tmp_.data();
  const int sat = esdf_sat_;
  const int nmax = gs.maxCoeff();
  std::vector<int> f(nmax), out(nmax), v(nmax);
  std::vector<int64_t> zn(nmax), zd(nmax);
  std::vector<uint8_t> obstacle(nmax);

  const bool unknown_is_obstacle = !config_.esdf_unknown_as_free;
  // Pass 1, along z (contiguous in both buffers): obstacles -> 0, else "no site".
  for (int x = glo.x(); x <= ghi.x(); ++x) {
    for (int y = glo.y(); y <= ghi.y(); ++y) {
      const size_t base = linearIndex(Vec3i(x, y, glo.z()));
      for (int k = 0; k < gs.z(); ++k) {
        const int16_t lv = log_odds_.get(base + k);
        obstacle[k] = lv >= occ_fx_ || (unknown_is_obstacle && lv == kUnknownLogOdds);
      }
      edt1dBinary(obstacle.data(), gs.z(), sat, out.data());
      uint16_t* t = tmp + (x - glo.x()) * gyz + static_cast<size_t>(y - glo.y()) * gs.z();
      for (int k = 0; k < gs.z(); ++k) t[k] = static_cast<uint16_t>(out[k]);
    }
  }
  // Pass 2, along y; only the z rows of the box are needed from here on.
  for (int x = 0; x < gs.x(); ++x) {
    uint16_t* slab = tmp + x * gyz;
    for (int z = lo.z() - glo.z(); z <= hi.z() - glo.z(); ++z) {
      for (int k = 0; k < gs.y(); ++k) f[k] = slab[static_cast<size_t>(k) * gs.z() + z];
      edt1d(f.data(), gs.y(), sat, out.data(), v.data(), zn.data(), zd.data());
      for (int k = 0; k < gs.y(); ++k) slab[static_cast<size_t>(k) * gs.z() + z] = static_cast<uint16_t>(out[k]);
    }
  }
  // Pass 3, along x, for the box's (y, z) only. Gather a y row block first to keep access local.
  const int nz = hi.z() - lo.z() + 1;
  std::vector<int> block(static_cast<size_t>(gs.x()) * nz);
  for (int y = lo.y(); y <= hi.y(); ++y) {
    for (int x = 0; x < gs.x(); ++x) {
      const uint16_t* t = tmp + x * gyz + static_cast<size_t>(y - glo.y()) * gs.z() + (lo.z() - glo.z());
      for (int z = 0; z < nz; ++z) block[static_cast<size_t>(z) * gs.x() + x] = t[z];
    }
    for (int z = 0; z < nz; ++z) {
      int* line = block.data() + static_cast<size_t>(z) * gs.x();
      edt1d(line, gs.x(), sat, out.data(), v.data(), zn.data(), zd.data());
      std::copy(out.begin(), out.begin() + gs.x(), line);  // the line is not read again
    }
    // Write back z-contiguous.
    for (int x = lo.x(); x <= hi.x(); ++x) {
      const size_t dst = linearIndex(Vec3i(x, y, lo.z()));
      const int* src = block.data() + (x - glo.x());
      // store(): a sparse page that reads the value already stays unallocated.
      for (int z = 0; z < nz; ++z) esdf_sq_.store(dst + z, static_cast<uint16_t>(src[static_cast<size_t>(z) * gs.x()]));
    }
  }
}

double OccupancyMap::voxelDistance(const Vec3i& idx) const {
  // Outside the map: 0, i.e. the outside counts as obstacle.
  if (!isInMap(idx)) return 0.0;
  return esdf_lut_m_[esdf_sq_.get(linearIndex(idx))];
}

double OccupancyMap::esdfCorner(int x, int y, int z) const { return voxelDistance(Vec3i(x, y, z)); }

double OccupancyMap::distance(const Vec3& p_W) const { return distance(p_W, nullptr); }

double OccupancyMap::distance(const Vec3& p_W, Vec3* gradient) const {
  if (gradient) gradient->setZero();
  if (!isInMap(p_W)) return 0.0;
  // Trilinear interpolation between the 8 surrounding voxel centres.
  const Vec3 q = (p_W - map_box_.min_m) * inv_res_ - Vec3::Constant(0.5);
  const int ix = static_cast<int>(std::floor(q.x())), iy = static_cast<int>(std::floor(q.y())),
            iz = static_cast<int>(std::floor(q.z()));
  const double fx = q.x() - ix, fy = q.y() - iy, fz = q.z() - iz;
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = esdfCorner(ix + a, iy + b, iz + d);
  const double c00 = c[0][0][0] * (1 - fx) + c[1][0][0] * fx;
  const double c01 = c[0][0][1] * (1 - fx) + c[1][0][1] * fx;
  const double c10 = c[0][1][0] * (1 - fx) + c[1][1][0] * fx;
  const double c11 = c[0][1][1] * (1 - fx) + c[1][1][1] * fx;
  const double c0 = c00 * (1 - fy) + c10 * fy;
  const double c1 = c01 * (1 - fy) + c11 * fy;
  if (gradient) {
    const double gz = (c1 - c0);
    const double gy = (c10 - c00) * (1 - fz) + (c11 - c01) * fz;
    const double gx = ((c[1][0][0] - c[0][0][0]) * (1 - fy) + (c[1][1][0] - c[0][1][0]) * fy) * (1 - fz) +
                      ((c[1][0][1] - c[0][0][1]) * (1 - fy) + (c[1][1][1] - c[0][1][1]) * fy) * fz;
    *gradient = Vec3(gx, gy, gz) * inv_res_;
  }
  return c0 * (1 - fz) + c1 * fz;
}

}  // namespace faep::map
