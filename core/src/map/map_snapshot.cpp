// Map snapshots and region copies (map_snapshot.h). Snapshot layout, little endian:
//   "FAEPMAP1", int32 size x/y/z, float64 resolution, float64 map box min x/y/z, uint64 voxels,
//   then runs (uint32 count, int16 log-odds fixed point) covering every voxel in linear order.
#include "faep/map/map_snapshot.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace faep::map {

struct MapSnapshotAccess {
  static int16_t at(const OccupancyMap& m, size_t linear) { return m.log_odds_.get(linear); }
  static void set(OccupancyMap* m, size_t linear, int16_t v) {
    m->setLogOddsFixed(linear, m->fromLinear(linear), v);
  }
  static int16_t unknown() { return OccupancyMap::kUnknownLogOdds; }
  static void setAt(OccupancyMap* m, size_t linear, const Vec3i& idx, int16_t v) { m->setLogOddsFixed(linear, idx, v); }
};

namespace {
const char kMagic[8] = {'F', 'A', 'E', 'P', 'M', 'A', 'P', '1'};

template <typename T>
void put(std::string* out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->append(b, sizeof(T));
}

template <typename T>
bool take(const std::string& in, size_t* pos, T* v) {
  if (in.size() - *pos < sizeof(T)) return false;
  std::memcpy(v, in.data() + *pos, sizeof(T));
  *pos += sizeof(T);
  return true;
}
}  // namespace

std::string serializeMapSnapshot(const OccupancyMap& map) {
  std::string out(kMagic, sizeof kMagic);
  for (int k = 0; k < 3; ++k) put<int32_t>(&out, map.sizeVoxels()[k]);
  put<double>(&out, map.resolution());
  for (int k = 0; k < 3; ++k) put<double>(&out, map.mapBox().min_m[k]);
  const size_t n = map.voxelCount();
  put<uint64_t>(&out, n);
  size_t i = 0;
  while (i < n) {
    const int16_t v = MapSnapshotAccess::at(map, i);
    size_t j = i + 1;
    while (j < n && MapSnapshotAccess::at(map, j) == v && j - i < 0xffffffffu) ++j;
    put<uint32_t>(&out, static_cast<uint32_t>(j - i));
    put<int16_t>(&out, v);
    i = j;
  }
  return out;
}

bool deserializeMapSnapshot(const std::string& blob, OccupancyMap* map, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = "map snapshot: " + m;
    return false;
  };
  if (blob.size() < sizeof kMagic || std::memcmp(blob.data(), kMagic, sizeof kMagic) != 0)
    return fail("not a FAEPMAP1 blob");
  size_t pos = sizeof kMagic;
  int32_t size[3];
  double res, mn[3];
  uint64_t n = 0;
  for (int k = 0; k < 3; ++k)
    if (!take(blob, &pos, &size[k])) return fail("truncated header");
  if (!take(blob, &pos, &res)) return fail("truncated header");
  for (int k = 0; k < 3; ++k)
    if (!take(blob, &pos, &mn[k])) return fail("truncated header");
  if (!take(blob, &pos, &n)) return fail("truncated header");
  for (int k = 0; k < 3; ++k) {
    if (size[k] != map->sizeVoxels()[k]) return fail("grid size does not match the session's map");
    if (std::fabs(mn[k] - map->mapBox().min_m[k]) > 1e-9) return fail("map box does not match the session's map");
  }
  if (std::fabs(res - map->resolution()) > 1e-12) return fail("resolution does not match the session's map");
  if (n != map->voxelCount()) return fail("voxel count does not match the session's map");
  const int16_t unknown = MapSnapshotAccess::unknown();
  size_t linear = 0;
  while (linear < n) {
    uint32_t run = 0;
    int16_t v = 0;
    if (!take(blob, &pos, &run) || !take(blob, &pos, &v)) return fail("truncated voxel runs");
    if (run == 0 || run > n - linear) return fail("voxel run out of range");
    if (v != unknown)
      for (size_t i = linear; i < linear + run; ++i) MapSnapshotAccess::set(map, i, v);
    linear += run;
  }
  if (pos != blob.size()) return fail("trailing bytes");
  return true;
}

size_t copyMapRegion(const OccupancyMap& source, const Box3& box_W, OccupancyMap* target) {
  assert(source.sizeVoxels() == target->sizeVoxels() && source.resolution() == target->resolution());
  if (box_W.empty()) return 0;
  const Vec3i n = source.sizeVoxels();
  Vec3i lo = source.worldToIndex(box_W.min_m) - Vec3i::Ones();
  Vec3i hi = source.worldToIndex(box_W.max_m) + Vec3i::Ones();
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::max(lo[k], 0);
    hi[k] = std::min(hi[k], n[k] - 1);
    if (lo[k] > hi[k]) return 0;
  }
  size_t changed = 0;
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      // z is the contiguous axis.
      const size_t row = source.linearIndex(Vec3i(x, y, lo.z()));
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const size_t i = row + static_cast<size_t>(z - lo.z());
        const int16_t from = MapSnapshotAccess::at(source, i);
        if (from == MapSnapshotAccess::at(*target, i)) continue;
        MapSnapshotAccess::setAt(target, i, Vec3i(x, y, z), from);
        ++changed;
      }
    }
  return changed;
}

}  // namespace faep::map
