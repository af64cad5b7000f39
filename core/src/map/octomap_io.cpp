// OctoMap (.bt) import, and export through liboctomap's tree (writeBt's fallback, bt_writer.cpp).
//
// OctoMap's lattice has faces on multiples of the resolution; when the exploration box's min corner
// is a multiple of the resolution too (the usual case) voxels map one to one. Otherwise each voxel
// lands in the OctoMap voxel that contains its centre.
#include <octomap/OcTree.h>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "faep/map/octomap_io.h"

namespace faep::map {
namespace {

// liboctomap's writeBinary/readBinary print debug progress (" done.") with fprintf(stderr); this
// points file descriptor 2 at /dev/null while it lives.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null_fd >= 0) ::dup2(null_fd, 2);
    if (null_fd >= 0) ::close(null_fd);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }

 private:
  int saved_ = -1;
};

}  // namespace

bool OccupancyMap::writeBt(const std::string& path, std::string* why) const {
  std::ofstream out(path, std::ios::binary);
  std::string sub;
  if (out && !writeBt(out, &sub)) {
    if (why) *why = sub + " ('" + path + "')";
    return false;
  }
  if (!out || !out.flush()) {
    if (why) *why = "writeBt: cannot write OctoMap file '" + path + "'";
    return false;
  }
  return true;
}

// Through an octomap::OcTree: for grids whose voxels do not map one to one onto consecutive OctoMap
// keys (writeBt's direct path, bt_writer.cpp, handles every other grid).
bool writeBtViaOctree(const OccupancyMap& map, std::ostream& out, std::string* why) {
  if (why) why->clear();
  octomap::OcTree tree(map.resolution());
  const Vec3i size = map.sizeVoxels();
  // The binary format keeps one bit per leaf (occupied or free), so write clamped extremes: our
  // threshold p_occ then survives the round trip whatever OctoMap's own threshold is.
  const float occ_lo = tree.getClampingThresMaxLog();
  const float free_lo = tree.getClampingThresMinLog();
  size_t outside = 0;
  for (int x = 0; x < size.x(); ++x) {
    for (int y = 0; y < size.y(); ++y) {
      for (int z = 0; z < size.z(); ++z) {
        const Vec3i idx(x, y, z);
        const Occupancy occ = map.occupancy(idx);
        if (occ == Occupancy::kUnknown) continue;
        const Vec3 c = map.indexToWorld(idx);
        if (!tree.setNodeValue(octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                                static_cast<float>(c.z())),
                               occ == Occupancy::kOccupied ? occ_lo : free_lo, /*lazy_eval=*/true))
          ++outside;
      }
    }
  }
  if (outside > 0) {
    if (why) *why = "writeBt: " + std::to_string(outside) + " voxels lie outside OctoMap's range";
    return false;
  }
  tree.updateInnerOccupancy();
  tree.prune();
  bool written = false;
  {
    const QuietStderr quiet;
    written = static_cast<bool>(tree.writeBinary(out));
  }
  if (!written) {
    if (why) *why = "writeBt: cannot write the OctoMap stream";
    return false;
  }
  return true;
}

bool readBtIntoMap(const std::string& path, OccupancyMap* map, std::string* why) {
  if (map == nullptr) {
    if (why) *why = "readBtIntoMap('" + path + "'): map is null";
    return false;
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
      if (why) *why = "readBtIntoMap: cannot open '" + path + "' (missing or unreadable)";
      return false;
    }
  }
  octomap::OcTree tree(map->resolution());
  bool read = false;
  {
    const QuietStderr quiet;
    read = tree.readBinary(path);
  }
  if (!read) {
    if (why) *why = "readBtIntoMap: '" + path + "' is not a valid OctoMap binary tree (.bt) file";
    return false;
  }
  const double res = map->resolution();
  const Vec3 origin = map->mapBox().min_m;
  const Vec3i size = map->sizeVoxels();
  // Free leaves first, then occupied ones: where leaves share a voxel, occupied wins.
  for (int pass = 0; pass < 2; ++pass) {
    const bool want_occupied = pass == 1;
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      if (tree.isNodeOccupied(*it) != want_occupied) continue;
      const Occupancy occ = want_occupied ? Occupancy::kOccupied : Occupancy::kFree;
      const double leaf = it.getSize();
      const octomap::point3d c = it.getCoordinate();
      const Vec3 c_W(c.x(), c.y(), c.z());
      if (leaf <= res * 1.001) {
        map->setOccupancy(map->worldToIndex(c_W), occ);
        continue;
      }
      // A coarse (pruned) leaf: every map voxel whose centre lies inside the leaf's cube.
      Vec3i lo, hi;
      for (int k = 0; k < 3; ++k) {
        const double a = (c_W[k] - 0.5 * leaf - origin[k]) / res - 0.5;
        const double b = (c_W[k] + 0.5 * leaf - origin[k]) / res - 0.5;
        lo[k] = std::max(0, static_cast<int>(std::ceil(a - 1e-6)));
        hi[k] = std::min(size[k] - 1, static_cast<int>(std::ceil(b - 1e-6)) - 1);
      }
      for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int z = lo.z(); z <= hi.z(); ++z) map->setOccupancy(Vec3i(x, y, z), occ);
    }
  }
  return true;
}

}  // namespace faep::map
