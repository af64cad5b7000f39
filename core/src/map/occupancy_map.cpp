// Occupancy grid: config checks, layouts, construction, raycast fusion (Amanatides-Woo voxel
// traversal, one log-odds update per voxel and frame), obstacle inflation and the explored counter.
#include "faep/map/occupancy_map.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <sstream>

namespace faep::map {
namespace {

constexpr double kInf = 1e300;
// A hit end point is pushed this fraction of the ray further, so a surface lying exactly on a voxel
// face is attributed to the voxel behind the face (the one the ray enters), not the one before it.
constexpr double kHitPush = 1e-8;
// No ray is longer than the validated max range (<= 100 m), so an end or origin this many voxels
// from the grid cannot touch it; beyond it (or non-finite) a ray is refused before any arithmetic
// that could overflow or any cast to an index.
constexpr double kFarVoxels = 1e12;

bool nearGrid(const double* v) {
  return std::fabs(v[0]) < kFarVoxels && std::fabs(v[1]) < kFarVoxels && std::fabs(v[2]) < kFarVoxels;
}

double logit(double p) { return std::log(p / (1.0 - p)); }

// Floor to int without undefined behaviour for NaN or huge values (both end up outside any grid).
int floorToInt(double v) {
  if (!(v > -1e9)) return -1000000000;
  if (v > 1e9) return 1000000000;
  return static_cast<int>(std::floor(v));
}

}  // namespace

const char* toString(MapLayout layout) { return layout == MapLayout::kSparse ? "sparse" : "dense"; }

bool parseMapLayout(const std::string& name, MapLayout* layout) {
  if (name == "dense") *layout = MapLayout::kDense;
  else if (name == "sparse") *layout = MapLayout::kSparse;
  else return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Config checks. NaN fails every range test because each test is written as "inside".

bool MapConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(resolution_m > 0 && resolution_m <= 1)) {
    os << "map.resolution_m = " << resolution_m << " must be in (0, 1]";
  } else if (!(margin_m >= 0 && margin_m <= 100)) {
    os << "map.margin_m = " << margin_m << " must be in [0, 100]";
  } else if (!(p_hit > 0.5 && p_hit <= 0.999)) {
    os << "map.p_hit = " << p_hit << " must be in (0.5, 0.999]";
  } else if (!(p_miss >= 0.001 && p_miss < 0.5)) {
    os << "map.p_miss = " << p_miss << " must be in [0.001, 0.5)";
  } else if (!(p_min >= 0.001 && p_min < 0.5)) {
    os << "map.p_min = " << p_min << " must be in [0.001, 0.5)";
  } else if (!(p_max > 0.5 && p_max <= 0.999)) {
    os << "map.p_max = " << p_max << " must be in (0.5, 0.999]";
  } else if (!(p_occ > p_min && p_occ <= p_max)) {
    os << "map.p_occ = " << p_occ << " must be in (map.p_min, map.p_max] = (" << p_min << ", " << p_max << "]";
  } else if (!(inflation_m >= 0 && inflation_m <= 20 * resolution_m)) {
    // The per-voxel inflation count is 16 bits: the ball must hold fewer than 65536 voxels.
    os << "map.inflation_m = " << inflation_m << " must be in [0, " << 20 * resolution_m
       << "] (at most 20 voxels)";
  } else if (!(esdf_max_distance_m > 0 && esdf_max_distance_m <= 250 * resolution_m)) {
    // The ESDF stores squared voxel distances in 16 bits.
    os << "map.esdf_max_distance_m = " << esdf_max_distance_m << " must be in (0, " << 250 * resolution_m
       << "] (at most 250 voxels)";
  }
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

bool IntegrationConfig::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(max_range_m > 0 && max_range_m <= 100)) {
    os << "sensing.max_range_m = " << max_range_m << " must be in (0, 100]";
  } else if (!(min_range_m >= 0 && min_range_m < max_range_m)) {
    os << "sensing.min_range_m = " << min_range_m << " must be in [0, sensing.max_range_m) = [0, " << max_range_m
       << ")";
  } else if (!(pixel_skip >= 1 && pixel_skip <= 64)) {
    os << "sensing.pixel_skip = " << pixel_skip << " must be in [1, 64]";
  }
  if (os.str().empty()) return true;
  if (why) *why = os.str();
  return false;
}

// ---------------------------------------------------------------------------------------------
// Construction and indexing.

OccupancyMap::OccupancyMap(const MapConfig& config, const Box3& exploration_box)
    : config_(config), exploration_box_(exploration_box) {
  assert(config_.IsValid(nullptr));
  const double res = config_.resolution_m;
  inv_res_ = 1.0 / res;
  // Faces on the lattice box.min + k * res: the min corner moves out by whole voxels.
  const int margin_vox = std::max(0, static_cast<int>(std::ceil(config_.margin_m * inv_res_ - 1e-6)));
  map_box_.min_m = exploration_box_.min_m - Vec3::Constant(margin_vox * res);
  for (int a = 0; a < 3; ++a) {
    const double extent = exploration_box_.max_m[a] + config_.margin_m - map_box_.min_m[a];
    size_[a] = std::max(1, static_cast<int>(std::ceil(extent * inv_res_ - 1e-6)));
  }
  map_box_.max_m = map_box_.min_m + size_.cast<double>() * res;
  stride_x_ = static_cast<size_t>(size_.y()) * size_.z();
  const size_t n = static_cast<size_t>(size_.x()) * stride_x_;
  assert(n < (size_t{1} << 32));  // touched_ holds 32-bit indices

  voxel_count_ = n;
  const int page_bits = config_.layout == MapLayout::kSparse ? kSparsePageBits : 0;
  log_odds_.reset(n, page_bits, kUnknownLogOdds);
  inflation_count_.reset(n, page_bits, 0);
  inflation_overflow_.clear();
  frame_marks_.reset(n, page_bits, 0);
  for (int k = 0; k < 3; ++k) change_cells_[k] = (size_[k] + (1 << kChangeCellBits) - 1) >> kChangeCellBits;
  change_stamp_.assign(static_cast<size_t>(change_cells_.prod()), 0);

  hit_fx_ = static_cast<int>(std::lround(logit(config_.p_hit) * kLogOddsScale));
  miss_fx_ = static_cast<int>(std::lround(logit(config_.p_miss) * kLogOddsScale));
  min_fx_ = static_cast<int>(std::lround(logit(config_.p_min) * kLogOddsScale));
  max_fx_ = static_cast<int>(std::lround(logit(config_.p_max) * kLogOddsScale));
  occ_fx_ = static_cast<int>(std::ceil(logit(config_.p_occ) * kLogOddsScale - 1e-9));

  // Exploration-box voxels: those whose centre lies inside the box (closed).
  for (int a = 0; a < 3; ++a) {
    box_lo_[a] = size_[a];
    box_hi_[a] = -1;
    for (int i = 0; i < size_[a]; ++i) {
      const double c = map_box_.min_m[a] + (i + 0.5) * res;
      if (c >= exploration_box_.min_m[a] && c <= exploration_box_.max_m[a]) {
        box_lo_[a] = std::min(box_lo_[a], i);
        box_hi_[a] = std::max(box_hi_[a], i);
      }
    }
  }

  // Inflation: a ball of radius ceil(inflation_m / res) voxels (centre-to-centre distance).
  inflation_radius_vox_ = std::max(0, static_cast<int>(std::ceil(config_.inflation_m * inv_res_ - 1e-6)));
  const int r = inflation_radius_vox_;
  for (int dx = -r; dx <= r; ++dx)
    for (int dy = -r; dy <= r; ++dy)
      for (int dz = -r; dz <= r; ++dz)
        if (dx * dx + dy * dy + dz * dz <= r * r) ball_.emplace_back(dx, dy, dz);

  // ESDF: squared voxel distances; any value > (max / res)^2 reads as saturated.
  const double dmax_vox = config_.esdf_max_distance_m * inv_res_;
  esdf_sat_ = static_cast<uint16_t>(std::min(65535.0, std::floor(dmax_vox * dmax_vox + 1e-9) + 1));
  esdf_lut_m_.resize(esdf_sat_ + 1);
  for (int i = 0; i <= esdf_sat_; ++i)
    esdf_lut_m_[i] = static_cast<float>(std::min(std::sqrt(static_cast<double>(i)) * res, config_.esdf_max_distance_m));
  // Before the first update everything is unknown: an obstacle unless unknown counts as free.
  esdf_sq_.reset(n, page_bits, config_.esdf_unknown_as_free ? esdf_sat_ : 0);

  touched_.resize(1 << 16);
}

Vec3i OccupancyMap::worldToIndex(const Vec3& p_W) const {
  return Vec3i(floorToInt((p_W.x() - map_box_.min_m.x()) * inv_res_),
               floorToInt((p_W.y() - map_box_.min_m.y()) * inv_res_),
               floorToInt((p_W.z() - map_box_.min_m.z()) * inv_res_));
}

Vec3 OccupancyMap::indexToWorld(const Vec3i& idx) const {
  return map_box_.min_m + (idx.cast<double>() + Vec3::Constant(0.5)) * config_.resolution_m;
}

bool OccupancyMap::isInMap(const Vec3& p_W) const { return isInMap(worldToIndex(p_W)); }

bool OccupancyMap::isInBox(const Vec3& p_W) const { return exploration_box_.contains(p_W); }

Vec3i OccupancyMap::fromLinear(size_t linear) const {
  const int x = static_cast<int>(linear / stride_x_);
  const size_t rest = linear - static_cast<size_t>(x) * stride_x_;
  const int y = static_cast<int>(rest / size_.z());
  const int z = static_cast<int>(rest - static_cast<size_t>(y) * size_.z());
  return Vec3i(x, y, z);
}

// ---------------------------------------------------------------------------------------------
// Queries and direct edits.

float OccupancyMap::logOdds(const Vec3i& idx) const {
  if (!isInMap(idx)) return std::numeric_limits<float>::quiet_NaN();
  const int16_t v = log_odds_.get(linearIndex(idx));
  if (v == kUnknownLogOdds) return std::numeric_limits<float>::quiet_NaN();  // unknown: no value
  return static_cast<float>(v / kLogOddsScale);
}

void OccupancyMap::setOccupancy(const Vec3i& idx, Occupancy occ) {
  if (!isInMap(idx)) return;
  const int16_t v = occ == Occupancy::kUnknown ? kUnknownLogOdds
                    : occ == Occupancy::kFree  ? static_cast<int16_t>(min_fx_)
                                               : static_cast<int16_t>(max_fx_);
  setLogOddsFixed(linearIndex(idx), idx, v);
}

void OccupancyMap::setLogOddsFixed(size_t linear, const Vec3i& idx, int16_t value) {
  const int16_t old = log_odds_.get(linear);
  log_odds_.store(linear, value);
  const bool was_known = old != kUnknownLogOdds;
  const bool now_known = value != kUnknownLogOdds;
  if (was_known != now_known) {
    known_total_ += now_known ? 1 : -1;
    if (isInBox(idx)) known_in_box_ += now_known ? 1 : -1;
    if (!counted_.empty() && ((counted_[linear >> 6] >> (linear & 63)) & 1)) counted_known_ += now_known ? 1 : -1;
  }
  // kUnknownLogOdds is below any threshold, so unknown never counts as occupied.
  const bool was_occ = old >= occ_fx_;
  const bool now_occ = value >= occ_fx_;
  if (was_known != now_known || was_occ != now_occ) {
    const int b = kChangeCellBits;
    change_stamp_[(static_cast<size_t>(idx.x() >> b) * change_cells_.y() + (idx.y() >> b)) * change_cells_.z() +
                  (idx.z() >> b)] = ++class_changes_;
  }
  if (was_occ != now_occ) addInflation(idx, now_occ ? 1 : -1);
}

void OccupancyMap::addInflation(const Vec3i& idx, int delta) {
  const int r = inflation_radius_vox_;
  const bool interior = (idx.array() >= r).all() && (idx.array() < (size_.array() - r)).all();
  for (const Vec3i& o : ball_) {
    const Vec3i q = idx + o;
    if (!interior && !isInMap(q)) continue;
    const size_t linear = linearIndex(q);
    uint8_t& c = inflation_count_.at(linear);
    if (delta > 0) {
      if (c < kInflationOverflow - 1) {
        ++c;
      } else if (c == kInflationOverflow - 1) {
        c = kInflationOverflow;
        inflation_overflow_[linear] = kInflationOverflow;
      } else {
        ++inflation_overflow_[linear];
      }
    } else if (c < kInflationOverflow) {
      --c;
    } else {
      const auto it = inflation_overflow_.find(linear);
      if (--it->second < kInflationOverflow) {
        c = static_cast<uint8_t>(it->second);
        inflation_overflow_.erase(it);
      }
    }
  }
}

void OccupancyMap::setCountedVoxels(std::vector<uint64_t> bits) {
  counted_ = std::move(bits);
  counted_.resize(counted_.empty() ? 0 : (voxel_count_ + 63) / 64);
  counted_known_ = 0;
  for (size_t w = 0; w < counted_.size(); ++w)
    for (uint64_t word = counted_[w]; word; word &= word - 1)
      counted_known_ += isKnownLinear((w << 6) + static_cast<size_t>(__builtin_ctzll(word))) ? 1 : 0;
}

bool OccupancyMap::changedSince(const Box3& box_W, uint64_t count) const {
  if (box_W.empty() || count >= class_changes_) return false;
  Vec3i lo = worldToIndex(box_W.min_m), hi = worldToIndex(box_W.max_m);
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::max(lo[k], 0) >> kChangeCellBits;
    hi[k] = std::min(hi[k], size_[k] - 1);
    if (hi[k] < 0 || lo[k] > (hi[k] >> kChangeCellBits)) return false;
    hi[k] >>= kChangeCellBits;
  }
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const uint64_t* row = &change_stamp_[(static_cast<size_t>(x) * change_cells_.y() + y) * change_cells_.z()];
      for (int z = lo.z(); z <= hi.z(); ++z)
        if (row[z] > count) return true;
    }
  return false;
}

double OccupancyMap::exploredVolumeM3() const {
  const double r = config_.resolution_m;
  return static_cast<double>(known_in_box_) * r * r * r;
}

double OccupancyMap::bytesPerVoxel() const {
  if (voxel_count_ == 0) return 0.0;
  return static_cast<double>(mapBytes()) / static_cast<double>(voxel_count_);
}

size_t OccupancyMap::mapBytes() const {
  // An overflow count: its key and value, and about two pointers of hash-table bookkeeping.
  const size_t overflow_bytes = inflation_overflow_.size() * (sizeof(size_t) + sizeof(uint32_t) + 2 * sizeof(void*));
  return log_odds_.bytes() + inflation_count_.bytes() + esdf_sq_.bytes() + frame_marks_.bytes() +
         change_stamp_.size() * sizeof(uint64_t) + overflow_bytes;
}

// ---------------------------------------------------------------------------------------------
// Raycasting.

OccupancyMap::Trace OccupancyMap::traceRay(const double* s_vox, const double* e_vox, bool hit,
                                           bool skip_repeated_end) {
  const int sz[3] = {size_.x(), size_.y(), size_.z()};
  if (!nearGrid(s_vox) || !nearGrid(e_vox)) return Trace::kMissedGrid;  // also NaN and inf
  double a[3] = {s_vox[0], s_vox[1], s_vox[2]};
  double b[3] = {e_vox[0], e_vox[1], e_vox[2]};
  const bool inside = a[0] >= 0 && a[1] >= 0 && a[2] >= 0 && a[0] < sz[0] && a[1] < sz[1] && a[2] < sz[2] &&
                      b[0] >= 0 && b[1] >= 0 && b[2] >= 0 && b[0] < sz[0] && b[1] < sz[1] && b[2] < sz[2];
  if (!inside) {
    // Liang-Barsky clip of a->b to [0, size]^3. A clipped end is not the measured surface: free.
    double t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < 3; ++k) {
      const double d = b[k] - a[k];
      if (std::fabs(d) < 1e-12) {
        if (!(a[k] >= 0 && a[k] <= sz[k])) return Trace::kMissedGrid;
        continue;
      }
      double ta = (0.0 - a[k]) / d, tb = (sz[k] - a[k]) / d;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return Trace::kMissedGrid;
    if (t1 < 1.0) hit = false;
    double na[3], nb[3];
    for (int k = 0; k < 3; ++k) {
      const double d = b[k] - a[k];
      na[k] = std::clamp(a[k] + t0 * d, 0.0, static_cast<double>(sz[k]));
      nb[k] = std::clamp(a[k] + t1 * d, 0.0, static_cast<double>(sz[k]));
    }
    for (int k = 0; k < 3; ++k) {
      a[k] = na[k];
      b[k] = nb[k];
      upd_min_[k] = std::min(upd_min_[k], a[k]);
      upd_max_[k] = std::max(upd_max_[k], a[k]);
    }
  }
  for (int k = 0; k < 3; ++k) {
    upd_min_[k] = std::min(upd_min_[k], b[k]);
    upd_max_[k] = std::max(upd_max_[k], b[k]);
  }

  // Amanatides-Woo in voxel units. Each axis gets exactly |end - start| steps, so the walk ends in
  // the end voxel whatever the rounding, and never leaves the grid.
  int c[3], n[3], e[3];
  int64_t step[3];
  double tmax[3], tdelta[3];
  const int64_t stride[3] = {static_cast<int64_t>(stride_x_), sz[2], 1};
  int64_t idx = 0, end_idx = 0;
  for (int k = 0; k < 3; ++k) {
    c[k] = std::min(static_cast<int>(a[k]), sz[k] - 1);  // a >= 0: truncation is floor
    e[k] = std::min(static_cast<int>(b[k]), sz[k] - 1);
    idx += c[k] * stride[k];
    end_idx += e[k] * stride[k];
  }
  VoxelPages<uint8_t>& marks = frame_marks_;
  if (skip_repeated_end && (marks.get(end_idx) & kMarkRayEnd)) {
    if (hit) marks.at(end_idx) |= kMarkHit;  // already in touched_
    return Trace::kRepeatedEnd;
  }
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    n[k] = std::abs(e[k] - c[k]);
    if (n[k] == 0 || d == 0.0) {
      n[k] = 0;
      step[k] = 0;
      tmax[k] = kInf;
      tdelta[k] = 0.0;
    } else if (d > 0) {
      step[k] = stride[k];
      tdelta[k] = 1.0 / d;
      tmax[k] = (c[k] + 1 - a[k]) * tdelta[k];
    } else {
      step[k] = -stride[k];
      tdelta[k] = -1.0 / d;
      tmax[k] = (a[k] - c[k]) * tdelta[k];
    }
  }

  int nx = n[0], ny = n[1], nz = n[2];
  // Room for every voxel of this ray, so marking needs no branch.
  const size_t need = touched_count_ + static_cast<size_t>(nx + ny + nz) + 1;
  if (touched_.size() < need) touched_.resize(std::max(need, 2 * touched_.size()));
  uint32_t* touched = touched_.data();
  size_t count = touched_count_;
  auto mark = [&](int64_t i) {
    uint8_t& m = marks.at(i);
    touched[count] = static_cast<uint32_t>(i);
    count += m == 0;
    m |= kMarkMiss;
  };
  mark(idx);
  double tx = tmax[0], ty = tmax[1], tz = tmax[2];
  for (int left = nx + ny + nz; left > 0; --left) {
    if (tx <= ty && tx <= tz) {
      idx += step[0];
      tx = --nx == 0 ? kInf : tx + tdelta[0];
    } else if (ty <= tz) {
      idx += step[1];
      ty = --ny == 0 ? kInf : ty + tdelta[1];
    } else {
      idx += step[2];
      tz = --nz == 0 ? kInf : tz + tdelta[2];
    }
    mark(idx);
  }
  touched_count_ = count;
  // Any non-zero mark means "observed this frame"; a hit takes precedence over misses.
  marks.at(idx) |= hit ? (kMarkRayEnd | kMarkHit) : kMarkRayEnd;
  return Trace::kCast;
}

void OccupancyMap::applyMarks() {
  for (size_t i = 0; i < touched_count_; ++i) {
    const uint32_t lin = touched_[i];
    uint8_t& mark = frame_marks_.at(lin);
    const uint8_t m = mark;
    mark = 0;
    const int16_t old = log_odds_.get(lin);
    // First observation starts from the prior p = 0.5 (log-odds 0).
    const int base = old == kUnknownLogOdds ? 0 : old;
    const int v = std::clamp(base + ((m & kMarkHit) ? hit_fx_ : miss_fx_), min_fx_, max_fx_);
    if (v == old) continue;
    if (old == kUnknownLogOdds || (old >= occ_fx_) != (v >= occ_fx_)) {
      setLogOddsFixed(lin, fromLinear(lin), static_cast<int16_t>(v));
    } else {
      log_odds_.set(lin, static_cast<int16_t>(v));
    }
  }
  touched_count_ = 0;
  frame_marks_.recycle();  // all zero again: the marks hold only the next frame's pages
}

IntegrationResult OccupancyMap::finishIntegration(IntegrationResult result) {
  applyMarks();
  const double res = config_.resolution_m;
  for (int k = 0; k < 3; ++k) {
    result.updated_box.min_m[k] = map_box_.min_m[k] + upd_min_[k] * res;
    result.updated_box.max_m[k] = map_box_.min_m[k] + upd_max_[k] * res;
  }
  return result;
}

IntegrationResult OccupancyMap::integrateDepth(const sensing::DepthImage& depth,
                                               const sensing::PinholeCamera& camera, const Pose& T_W_C,
                                               const IntegrationConfig& config) {
  prepareDepth(depth, camera, T_W_C, config, &prepared_);
  return integratePrepared(prepared_);
}

namespace {

// The inputs of one pass of prepareDepth over rows of pixels, by value (kept in registers: nothing
// the pass stores to can alias them).
struct PrepareInput {
  const uint8_t* data;
  bool is16;
  int width_px;
  int step;
  const double* column_x;
  size_t ncols;
  const double* row_y;
  double s[3];                 // sensor origin (voxel units)
  double R[3][3];              // camera rotation x 1 / resolution
  double size[3];              // grid size (voxels)
  int64_t stride_x, stride_y;  // linear index steps
  double min_r, max_r;
  bool free_no_return;
  bool dedupe;
  int64_t c0[3], cn[3];        // cube of the dedupe bits (voxels)
};

// Rows [row_begin, row_end) into `frame` (rays, extra hits, dropped box, counters, dedupe state).
// False when an end fell inside the grid but outside the cube (then frame is half-updated).
bool preparePass(const PrepareInput in, size_t row_begin, size_t row_end, PreparedDepth* frame) {
  PreparedDepth::Ray* const rays = frame->rays.data();
  size_t n_rays = frame->ray_count;
  uint64_t* const bits = frame->seen_bits.data();
  std::vector<uint32_t>& extra_hits = frame->extra_hit_voxels;
  const double s0 = in.s[0], s1 = in.s[1], s2 = in.s[2];
  const double r00 = in.R[0][0], r10 = in.R[1][0], r20 = in.R[2][0];
  const double sx = in.size[0], sy = in.size[1], sz = in.size[2];
  const int64_t c0x = in.c0[0], c0y = in.c0[1], c0z = in.c0[2];
  const int64_t cnx = in.cn[0], cny = in.cn[1], cnz = in.cn[2];
  const double min_r = in.min_r, max_r = in.max_r;
  int no_return = 0, out_of_range = 0;
  double lo0 = frame->dropped_lo[0], lo1 = frame->dropped_lo[1], lo2 = frame->dropped_lo[2];
  double hi0 = frame->dropped_hi[0], hi1 = frame->dropped_hi[1], hi2 = frame->dropped_hi[2];
  int64_t last_local = frame->last_end;
  bool last_hit = frame->last_end_hit;  // the hit bit of last_local
  // Per row: first the ray ends (a simple loop), then the dedupe over them.
  struct End {
    double e[3];
    bool hit;
  };
  thread_local std::vector<End> row_ends;
  row_ends.resize(in.ncols);
  End* ends = row_ends.data();
  for (size_t row = row_begin; row < row_end; ++row) {
    const double ry = in.row_y[row];
    // Direction of the row's rays at unit depth (voxel units), minus the column term.
    const double b0 = in.R[0][1] * ry + in.R[0][2], b1 = in.R[1][1] * ry + in.R[1][2],
                 b2 = in.R[2][1] * ry + in.R[2][2];
    const size_t row_offset = row * in.step * static_cast<size_t>(in.width_px);
    size_t n_ends = 0;
    for (size_t col = 0; col < in.ncols; ++col) {
      const size_t off = row_offset + col * in.step;
      double d;
      if (in.is16) {
        uint16_t mm;
        std::memcpy(&mm, in.data + 2 * off, 2);
        d = mm * 0.001;
      } else {
        float f;
        std::memcpy(&f, in.data + 4 * off, 4);
        d = (std::isfinite(f) && f > 0.0f) ? f : 0.0;
      }
      const double rx = in.column_x[col];
      double len;  // multiple of the unit-depth ray
      bool hit = true;
      if (d <= 0.0) {
        ++no_return;
        if (!in.free_no_return) continue;
        hit = false;
        len = max_r / std::sqrt(rx * rx + ry * ry + 1.0);  // free ray of Euclidean length max_range
      } else if (d < min_r) {
        ++out_of_range;
        continue;
      } else if (d > max_r) {
        ++out_of_range;
        if (!in.free_no_return) continue;
        hit = false;
        len = max_r / std::sqrt(rx * rx + ry * ry + 1.0);
      } else {
        len = d * (1.0 + kHitPush);
      }
      End& end = ends[n_ends++];
      end.e[0] = s0 + len * (r00 * rx + b0);
      end.e[1] = s1 + len * (r10 * rx + b1);
      end.e[2] = s2 + len * (r20 * rx + b2);
      end.hit = hit;
    }
    for (size_t k = 0; k < n_ends; ++k) {
      const End& end = ends[k];
      const double e0 = end.e[0], e1 = end.e[1], e2 = end.e[2];
      const bool hit = end.hit;
      if (in.dedupe && e0 >= 0 && e1 >= 0 && e2 >= 0 && e0 < sx && e1 < sy && e2 < sz) {
        const int64_t ix = static_cast<int64_t>(e0), iy = static_cast<int64_t>(e1), iz = static_cast<int64_t>(e2);
        const uint64_t lx = static_cast<uint64_t>(ix - c0x), ly = static_cast<uint64_t>(iy - c0y),
                       lz = static_cast<uint64_t>(iz - c0z);
        if ((lx >= static_cast<uint64_t>(cnx)) | (ly >= static_cast<uint64_t>(cny)) | (lz >= static_cast<uint64_t>(cnz)))
          return false;
        const int64_t local = static_cast<int64_t>((lx * cny + ly) * cnz + lz);
        const uint64_t bit = uint64_t{1} << (local & 63);
        uint64_t* word = bits + 2 * (local >> 6);  // word[0]: seen, word[1]: hit
        // Neighbouring pixels mostly end in the same voxel: the last end voxel needs no look-up.
        if (local != last_local) {
          last_local = local;
          if (!(word[0] & bit)) {
            // The first ray to this voxel: kept.
            word[0] |= bit;
            if (hit) word[1] |= bit;
            last_hit = hit;
            rays[n_rays++] = PreparedDepth::Ray{{e0, e1, e2}, hit};
            continue;
          }
          last_hit = word[1] & bit;
        }
        // A repeated end: the ray is dropped; its hit and its end still count.
        if (hit && !last_hit) {
          word[1] |= bit;
          last_hit = true;
          extra_hits.push_back(static_cast<uint32_t>(ix * in.stride_x + iy * in.stride_y + iz));
        }
        lo0 = std::min(lo0, e0);
        lo1 = std::min(lo1, e1);
        lo2 = std::min(lo2, e2);
        hi0 = std::max(hi0, e0);
        hi1 = std::max(hi1, e1);
        hi2 = std::max(hi2, e2);
        continue;
      }
      rays[n_rays++] = PreparedDepth::Ray{{e0, e1, e2}, hit};
    }
  }
  frame->ray_count = n_rays;
  frame->counts.pixels_no_return += no_return;
  frame->counts.pixels_out_of_range += out_of_range;
  frame->dropped_lo[0] = lo0;
  frame->dropped_lo[1] = lo1;
  frame->dropped_lo[2] = lo2;
  frame->dropped_hi[0] = hi0;
  frame->dropped_hi[1] = hi1;
  frame->dropped_hi[2] = hi2;
  frame->last_end = last_local;
  frame->last_end_hit = last_hit;
  return true;
}

// Back to "no rows done" with the given dedupe cube (bits cleared).
void resetPrepared(PreparedDepth* frame) {
  frame->ray_count = 0;
  frame->extra_hit_voxels.clear();
  for (int k = 0; k < 3; ++k) {
    frame->dropped_lo[k] = kInf;
    frame->dropped_hi[k] = -kInf;
  }
  frame->counts.pixels_no_return = 0;
  frame->counts.pixels_out_of_range = 0;
  frame->rows_done = 0;
  frame->last_end = -1;
  frame->last_end_hit = false;
  if (frame->config.skip_repeated_ray_ends) {
    const size_t cube_words =
        (static_cast<size_t>(frame->cube_size[0] * frame->cube_size[1] * frame->cube_size[2]) + 63) / 64;
    if (frame->seen_bits.size() < 2 * cube_words) frame->seen_bits.resize(2 * cube_words);
    std::fill(frame->seen_bits.begin(), frame->seen_bits.begin() + 2 * cube_words, 0);
  }
}

}  // namespace

void OccupancyMap::prepareDepth(const sensing::DepthImage& depth, const sensing::PinholeCamera& camera,
                                const Pose& T_W_C, const IntegrationConfig& config, PreparedDepth* out,
                                int row_limit) const {
  out->counts = IntegrationResult();
  out->grid_min_m = map_box_.min_m;
  out->grid_size = size_;
  out->grid_resolution_m = config_.resolution_m;
  out->camera = camera;
  out->T_W_C = T_W_C;
  out->config = config;
  out->rows_done = out->rows_total = 0;
  out->ray_count = 0;
  out->extra_hit_voxels.clear();
  std::string why;
  if (!config.IsValid(&why) || !camera.IsValid(&why) || !depth.IsValid(&why)) {
    out->counts.ok = false;
    out->counts.message = why;
    return;
  }
  const sensing::PinholeCamera decimated = camera.decimatedBy(config.pixel_skip);
  const bool full = depth.width_px == camera.width_px && depth.height_px == camera.height_px;
  if (!full && (depth.width_px != decimated.width_px || depth.height_px != decimated.height_px)) {
    std::ostringstream os;
    os << "depth image is " << depth.width_px << "x" << depth.height_px << " but the camera is "
       << camera.width_px << "x" << camera.height_px << " (decimated by pixel_skip " << config.pixel_skip << ": "
       << decimated.width_px << "x" << decimated.height_px << ")";
    out->counts.ok = false;
    out->counts.message = os.str();
    return;
  }
  std::vector<double>& column_x = out->column_x;
  std::vector<double>& row_y = out->row_y;
  column_x.clear();
  row_y.clear();
  for (int u = 0; u < camera.width_px; u += config.pixel_skip) column_x.push_back((u - camera.cx_px) / camera.fx_px);
  for (int v = 0; v < camera.height_px; v += config.pixel_skip) row_y.push_back((v - camera.cy_px) / camera.fy_px);
  out->rows_total = static_cast<int>(row_y.size());
  const size_t pixels = column_x.size() * row_y.size();
  if (out->rays.size() < pixels) out->rays.resize(pixels);

  // The dedupe cube: every voxel a ray end can reach (the longest ray is max range along the pixel
  // ray farthest off axis), clipped to the grid; small enough to stay in cache.
  const Vec3 o = (T_W_C.translation() - map_box_.min_m) * inv_res_;
  if (!nearGrid(o.data())) {
    out->counts.ok = false;
    out->counts.message = "the camera position is not finite or too far from the map";
    return;
  }
  double max_norm = 1.0;
  for (const double rx : column_x)
    for (const double ry : {row_y.front(), row_y.back()}) max_norm = std::max(max_norm, std::sqrt(rx * rx + ry * ry + 1.0));
  const double reach = config.max_range_m * (1.0 + kHitPush) * max_norm * inv_res_ + 2.0;
  for (int k = 0; k < 3; ++k) {
    out->origin[k] = o[k];
    out->cube_min[k] = std::max<int64_t>(0, static_cast<int64_t>(std::floor(std::max(-1e9, o[k] - reach))));
    const int64_t hi = std::min<int64_t>(size_[k] - 1, static_cast<int64_t>(std::floor(std::min(1e9, o[k] + reach))));
    out->cube_size[k] = std::max<int64_t>(0, hi - out->cube_min[k] + 1);
  }
  resetPrepared(out);
  prepareRows(depth, out, row_limit < 0 ? out->rows_total : std::min(row_limit, out->rows_total));
}

void OccupancyMap::continueDepth(const sensing::DepthImage& depth, PreparedDepth* out) const {
  if (out->complete()) return;
  prepareRows(depth, out, out->rows_total);
}

void OccupancyMap::prepareRows(const sensing::DepthImage& depth, PreparedDepth* frame, int row_end) const {
  if (row_end <= frame->rows_done) return;
  const sensing::PinholeCamera& camera = frame->camera;
  const IntegrationConfig& config = frame->config;
  PrepareInput in;
  in.data = depth.data.data();
  in.is16 = depth.encoding == sensing::DepthEncoding::k16UC1;
  // A decimated frame holds just the sampled pixels: step 1 over its own rows; the rays stay the
  // full camera's (column_x, row_y), so it maps exactly as the full frame.
  const bool full = depth.width_px == camera.width_px && depth.height_px == camera.height_px;
  in.width_px = depth.width_px;
  in.step = full ? config.pixel_skip : 1;
  in.column_x = frame->column_x.data();
  in.ncols = frame->column_x.size();
  in.row_y = frame->row_y.data();
  // Camera frame -> voxel units of the grid.
  const Eigen::Matrix3d R = frame->T_W_C.linear() * inv_res_;
  for (int i = 0; i < 3; ++i) {
    in.s[i] = frame->origin[i];
    in.size[i] = size_[i];
    in.c0[i] = frame->cube_min[i];
    in.cn[i] = frame->cube_size[i];
    for (int j = 0; j < 3; ++j) in.R[i][j] = R(i, j);
  }
  in.stride_x = static_cast<int64_t>(stride_x_);
  in.stride_y = size_.z();
  in.min_r = config.min_range_m;
  in.max_r = config.max_range_m;
  in.free_no_return = config.no_return_as_free;
  in.dedupe = config.skip_repeated_ray_ends;
  if (!preparePass(in, static_cast<size_t>(frame->rows_done), static_cast<size_t>(row_end), frame)) {
    // Cannot happen with prepareDepth's reach; if it did, start again with the whole grid as cube.
    for (int k = 0; k < 3; ++k) {
      frame->cube_min[k] = in.c0[k] = 0;
      frame->cube_size[k] = in.cn[k] = size_[k];
    }
    resetPrepared(frame);
    preparePass(in, 0, static_cast<size_t>(row_end), frame);
  }
  frame->rows_done = row_end;
}

IntegrationResult OccupancyMap::integratePrepared(const PreparedDepth& frame) {
  IntegrationResult result = frame.counts;
  if (!result.ok) return result;
  if (!frame.complete()) {
    result.ok = false;
    result.message = "the depth frame is only partly prepared (continueDepth)";
    return result;
  }
  if (frame.grid_size != size_ || frame.grid_min_m != map_box_.min_m ||
      frame.grid_resolution_m != config_.resolution_m) {
    result.ok = false;
    result.message = "the depth frame was prepared for another map grid";
    return result;
  }
  const double* s = frame.origin;
  for (int k = 0; k < 3; ++k) {
    upd_min_[k] = upd_max_[k] = std::clamp(s[k], 0.0, static_cast<double>(size_[k]));
    upd_min_[k] = std::min(upd_min_[k], frame.dropped_lo[k]);
    upd_max_[k] = std::max(upd_max_[k], frame.dropped_hi[k]);
  }
  const bool skip_repeated = frame.config.skip_repeated_ray_ends;
  const PreparedDepth::Ray* rays = frame.rays.data();
  for (size_t k = 0; k < frame.ray_count; ++k)
    if (traceRay(s, rays[k].e, rays[k].hit, skip_repeated) == Trace::kCast) ++result.rays_cast;
  // Hits of dropped rays (the OR commutes with the traces: these voxels are marked already).
  for (const uint32_t v : frame.extra_hit_voxels) frame_marks_.at(v) |= kMarkHit;
  return finishIntegration(result);
}

IntegrationResult OccupancyMap::integratePoints(const std::vector<Vec3>& points_W, const Vec3& origin_W,
                                                const IntegrationConfig& config) {
  IntegrationResult result;
  std::string why;
  if (!config.IsValid(&why)) {
    result.ok = false;
    result.message = why;
    return result;
  }
  const Vec3 o = (origin_W - map_box_.min_m) * inv_res_;
  const double s[3] = {o.x(), o.y(), o.z()};
  if (!nearGrid(s)) {
    result.ok = false;
    result.message = "the sensor origin is not finite or too far from the map";
    return result;
  }
  for (int k = 0; k < 3; ++k) upd_min_[k] = upd_max_[k] = std::clamp(s[k], 0.0, static_cast<double>(size_[k]));
  const double min_r = config.min_range_m, max_r = config.max_range_m;
  for (const Vec3& p : points_W) {
    if (!p.allFinite()) {
      ++result.pixels_no_return;  // no direction: nothing to clear
      continue;
    }
    const Vec3 diff = p - origin_W;
    // Scaled norm: a point 1e300 m away still has a direction (a plain norm overflows to inf).
    const double m = diff.cwiseAbs().maxCoeff();
    if (!std::isfinite(m)) {
      ++result.pixels_out_of_range;
      continue;
    }
    const double dist = m > 0 ? m * (diff / m).norm() : 0.0;
    bool hit = true;
    double scale = 1.0 + kHitPush;
    if (dist < min_r) {
      ++result.pixels_out_of_range;
      continue;
    } else if (dist > max_r) {
      ++result.pixels_out_of_range;
      if (!config.no_return_as_free) continue;
      hit = false;
      scale = max_r / dist;
    }
    const Vec3 dv = diff * (scale * inv_res_);
    const double e[3] = {s[0] + dv.x(), s[1] + dv.y(), s[2] + dv.z()};
    if (traceRay(s, e, hit, config.skip_repeated_ray_ends) == Trace::kCast) ++result.rays_cast;
  }
  return finishIntegration(result);
}

}  // namespace faep::map
