// OccupancyMap::writeBt: the OctoMap binary (.bt) file written straight from the grid, without
// building an octomap::OcTree (which took about 1 GB for a city-sized map at the end of a run).
//
// The format (OctoMap's OcTree::writeBinary): a text header, then the pruned tree depth first,
// 2 bytes per inner node holding a 2-bit code per child (child i = x bit + 2 y bit + 4 z bit of the
// key at that depth): 00 unknown, 01 free leaf, 10 occupied leaf, 11 inner node (written next).
// A cube whose voxels are all known and of one class is one leaf (OctoMap's prune). Output is
// byte for byte what the OcTree path gives (tests/unit/occupancy_map_test.cpp checks it), which
// remains for boxes whose voxels do not map one to one onto consecutive OctoMap keys.
#include <array>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <sstream>
#include <vector>

#include "faep/map/octomap_io.h"

namespace faep::map {
namespace {

constexpr int kTreeDepth = 16;      // OctoMap's key depth
constexpr int kKeyOffset = 32768;   // OctoMap's tree_max_val
constexpr int kBlockDepth = 13;     // class arrays down to 8^3-key cubes; below, the voxels are read
enum Code : uint8_t { kNone = 0, kFreeLeaf = 1, kOccLeaf = 2, kInner = 3 };

// OctoMap's coordToKey for one coordinate (float, as its point3d holds it); -1 outside its range.
int octomapKey(double coordinate, double resolution) {
  const double scaled = std::floor((1.0 / resolution) * static_cast<double>(static_cast<float>(coordinate)));
  if (!(scaled >= -kKeyOffset && scaled < kKeyOffset)) return -1;
  return static_cast<int>(scaled) + kKeyOffset;
}

// The class of a cube from its 8 children's codes.
Code combine(const std::array<Code, 8>& c) {
  bool all_free = true, all_occ = true, all_none = true;
  for (const Code k : c) {
    all_free &= k == kFreeLeaf;
    all_occ &= k == kOccLeaf;
    all_none &= k == kNone;
  }
  return all_free ? kFreeLeaf : all_occ ? kOccLeaf : all_none ? kNone : kInner;
}

// One level of cube codes over the key range the map covers at that depth.
struct Level {
  Vec3i lo = Vec3i::Zero(), dims = Vec3i::Zero();
  std::vector<Code> codes;
  Code at(const Vec3i& n) const {
    const Vec3i r = n - lo;
    if ((r.array() < 0).any() || (r.array() >= dims.array()).any()) return kNone;
    return codes[(static_cast<size_t>(r.x()) * dims.y() + r.y()) * dims.z() + r.z()];
  }
};

class BtTree {
 public:
  BtTree(const OccupancyMap& map, const Vec3i& key0) : map_(map), key0_(key0), size_(map.sizeVoxels()) {
    buildLevels();
  }

  // Depth-first over the inner nodes; emit(lo_byte, hi_byte) per inner node. Returns the node count.
  template <typename Emit>
  uint64_t walk(Emit&& emit) const {
    const Code root = codeAt(0, Vec3i::Zero());
    if (root == kNone) return 0;
    if (root != kInner) {  // the whole key space one leaf: not reachable with real boxes
      emit(uint8_t{0}, uint8_t{0});
      return 1;
    }
    uint64_t nodes = 1;
    visit(0, Vec3i::Zero(), emit, &nodes);
    return nodes;
  }

 private:
  template <typename Emit>
  void visit(int depth, const Vec3i& n, Emit& emit, uint64_t* nodes) const {
    std::array<Code, 8> child{};
    uint16_t bits = 0;
    for (int i = 0; i < 8; ++i) {
      child[i] = codeAt(depth + 1, childOf(n, i));
      bits = static_cast<uint16_t>(bits | (child[i] << (2 * i)));
      *nodes += child[i] != kNone;
    }
    emit(static_cast<uint8_t>(bits & 0xff), static_cast<uint8_t>(bits >> 8));
    for (int i = 0; i < 8; ++i)
      if (child[i] == kInner) visit(depth + 1, childOf(n, i), emit, nodes);
  }

  static Vec3i childOf(const Vec3i& n, int i) { return 2 * n + Vec3i(i & 1, (i >> 1) & 1, (i >> 2) & 1); }

  Code codeAt(int depth, const Vec3i& n) const {
    return depth <= kBlockDepth ? levels_[depth].at(n) : scanCube(depth, n);
  }

  // The code of the cube of key side 2^(16 - depth) at node index n, read from the voxels.
  Code scanCube(int depth, const Vec3i& n) const {
    const int side = 1 << (kTreeDepth - depth);
    Vec3i lo, hi;
    bool full = true;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, n[k] * side - key0_[k]);
      hi[k] = std::min(size_[k], (n[k] + 1) * side - key0_[k]);  // exclusive
      if (hi[k] <= lo[k]) return kNone;
      full &= hi[k] - lo[k] == side;
    }
    bool any_free = false, any_occ = false, any_unknown = false;
    for (int x = lo.x(); x < hi.x(); ++x)
      for (int y = lo.y(); y < hi.y(); ++y) {
        const size_t base = map_.linearIndex(Vec3i(x, y, 0));
        for (int z = lo.z(); z < hi.z(); ++z) {
          const size_t i = base + z;
          if (!map_.isKnownLinear(i)) {
            any_unknown = true;
          } else if (map_.isOccupiedLinear(i)) {
            any_occ = true;
          } else {
            any_free = true;
          }
        }
        if (any_unknown && (any_free || any_occ)) return kInner;
      }
    if (!any_free && !any_occ) return kNone;
    if (full && !any_unknown && any_free != any_occ) return any_free ? kFreeLeaf : kOccLeaf;
    return kInner;
  }

  void buildLevels() {
    const Vec3i key_lo = key0_, key_hi = key0_ + size_ - Vec3i::Ones();
    for (int depth = kBlockDepth; depth >= 0; --depth) {
      Level& L = levels_[depth];
      const int shift = kTreeDepth - depth;
      for (int k = 0; k < 3; ++k) {
        L.lo[k] = key_lo[k] >> shift;
        L.dims[k] = (key_hi[k] >> shift) - L.lo[k] + 1;
      }
      L.codes.assign(static_cast<size_t>(L.dims.x()) * L.dims.y() * L.dims.z(), kNone);
      size_t j = 0;
      for (int x = 0; x < L.dims.x(); ++x)
        for (int y = 0; y < L.dims.y(); ++y)
          for (int z = 0; z < L.dims.z(); ++z, ++j) {
            const Vec3i n = L.lo + Vec3i(x, y, z);
            if (depth == kBlockDepth) {
              L.codes[j] = scanCube(depth, n);
              continue;
            }
            std::array<Code, 8> child{};
            for (int i = 0; i < 8; ++i) child[i] = levels_[depth + 1].at(childOf(n, i));
            L.codes[j] = combine(child);
          }
    }
  }

  const OccupancyMap& map_;
  const Vec3i key0_, size_;
  std::array<Level, kBlockDepth + 1> levels_;
};

}  // namespace

bool OccupancyMap::writeBt(std::ostream& out, std::string* why) const {
  if (why) why->clear();
  // Voxel index i on each axis must have OctoMap key key0 + i, all within OctoMap's range.
  Vec3i key0;
  bool direct = true;
  for (int k = 0; k < 3 && direct; ++k) {
    for (int i = 0; i < size_[k] && direct; ++i) {
      Vec3i idx = Vec3i::Zero();
      idx[k] = i;
      const int key = octomapKey(indexToWorld(idx)[k], config_.resolution_m);
      if (i == 0) key0[k] = key;
      direct = key >= 0 && key == key0[k] + i;
    }
  }
  if (!direct) return writeBtViaOctree(*this, out, why);

  const BtTree tree(*this, key0);
  // The header's node count comes first: one walk counts, a second writes (no buffered copy of the
  // file, which is tens of MB for a city).
  const uint64_t nodes = tree.walk([](uint8_t, uint8_t) {});
  std::ostringstream header;
  header << "# Octomap OcTree binary file\n"
         << "# (feel free to add / change comments, but leave the first line as it is!)\n#\n"
         << "id OcTree\nsize " << nodes << "\nres " << config_.resolution_m << "\ndata\n";
  out << header.str();
  std::array<char, 1 << 16> buffer;
  size_t used = 0;
  tree.walk([&](uint8_t lo, uint8_t hi) {
    if (used + 2 > buffer.size()) {
      out.write(buffer.data(), static_cast<std::streamsize>(used));
      used = 0;
    }
    buffer[used++] = static_cast<char>(lo);
    buffer[used++] = static_cast<char>(hi);
  });
  out.write(buffer.data(), static_cast<std::streamsize>(used));
  if (!out) {
    if (why) *why = "writeBt: cannot write the OctoMap stream";
    return false;
  }
  return true;
}

}  // namespace faep::map
