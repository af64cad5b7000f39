// OccupancyMap::writeBt's direct writer (bt_writer.cpp) against liboctomap's own tree: the same
// bytes on grids with pruned cubes of both classes, cubes cut by the grid's faces, a grid across
// OctoMap's key origin, sparse and dense layouts, an empty grid; and liboctomap reads it back.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <random>
#include <sstream>
#include <string>

#include "faep/map/occupancy_map.h"
#include "faep/map/octomap_io.h"

namespace faep::map {
namespace {

OccupancyMap makeMap(const Vec3& lo, const Vec3& hi, MapLayout layout) {
  MapConfig c;
  c.margin_m = 0.0;
  c.layout = layout;
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return OccupancyMap(c, b);
}

void fill(OccupancyMap* map, const Vec3i& lo, const Vec3i& hi, Occupancy occ) {
  for (int x = lo.x(); x < hi.x(); ++x)
    for (int y = lo.y(); y < hi.y(); ++y)
      for (int z = lo.z(); z < hi.z(); ++z) map->setOccupancy(Vec3i(x, y, z), occ);
}

// Solid cubes (pruned by OctoMap) of both classes, one touching the grid's far faces, and random
// single voxels over the whole grid.
void paint(OccupancyMap* map, unsigned seed) {
  const Vec3i s = map->sizeVoxels();
  fill(map, Vec3i(0, 0, 0), Vec3i(16, 16, 8), Occupancy::kFree);
  fill(map, Vec3i(16, 0, 0), Vec3i(24, 8, 8), Occupancy::kOccupied);
  fill(map, Vec3i(5, 17, 3), Vec3i(21, 30, 12), Occupancy::kFree);
  fill(map, s - Vec3i(9, 9, 9), s, Occupancy::kOccupied);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ux(0, s.x() - 1), uy(0, s.y() - 1), uz(0, s.z() - 1), uc(0, 2);
  for (int i = 0; i < 4000; ++i) {
    const int c = uc(rng);
    map->setOccupancy(Vec3i(ux(rng), uy(rng), uz(rng)),
                      c == 0 ? Occupancy::kFree : c == 1 ? Occupancy::kOccupied : Occupancy::kUnknown);
  }
}

std::string direct(const OccupancyMap& map) {
  std::ostringstream out;
  std::string why;
  EXPECT_TRUE(map.writeBt(out, &why)) << why;
  return out.str();
}

std::string viaOctree(const OccupancyMap& map) {
  std::ostringstream out;
  std::string why;
  EXPECT_TRUE(writeBtViaOctree(map, out, &why)) << why;
  return out.str();
}

TEST(BtWriter, SameBytesAsOctomapsTree) {
  struct Case {
    Vec3 lo, hi;
    MapLayout layout;
  };
  const Case cases[] = {
      {Vec3(-1.6, -2.0, -0.8), Vec3(3.2, 2.4, 2.4), MapLayout::kDense},   // across key 32768 on every axis
      {Vec3(-1.6, -2.0, -0.8), Vec3(3.2, 2.4, 2.4), MapLayout::kSparse},
      {Vec3(10.3, 7.7, 0.0), Vec3(14.8, 12.0, 3.3), MapLayout::kDense},   // keys not aligned to cubes
      {Vec3(-25.0, -25.0, -0.1), Vec3(-21.0, -20.9, 2.0), MapLayout::kSparse},
  };
  unsigned seed = 1;
  for (const Case& c : cases) {
    OccupancyMap map = makeMap(c.lo, c.hi, c.layout);
    paint(&map, seed++);
    const std::string a = direct(map), b = viaOctree(map);
    EXPECT_GT(a.size(), 200u);
    EXPECT_EQ(a.size(), b.size()) << "box " << c.lo.transpose() << " / " << c.hi.transpose();
    EXPECT_TRUE(a == b) << "box " << c.lo.transpose() << " / " << c.hi.transpose();
  }
}

TEST(BtWriter, EmptyGridIsAnEmptyTree) {
  const OccupancyMap map = makeMap(Vec3(0, 0, 0), Vec3(2, 2, 1), MapLayout::kSparse);
  const std::string a = direct(map);
  EXPECT_EQ(a, viaOctree(map));
  EXPECT_NE(a.find("\nsize 0\n"), std::string::npos) << a;
  std::istringstream in(a);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(in));
  EXPECT_EQ(tree.size(), 0u);
}

// liboctomap reads the direct file back with every voxel's class, and its node count matches the
// header (readBinary checks it).
TEST(BtWriter, OctomapReadsEveryVoxelBack) {
  OccupancyMap map = makeMap(Vec3(-1.6, -2.0, -0.8), Vec3(3.2, 2.4, 2.4), MapLayout::kDense);
  paint(&map, 7);
  std::istringstream in(direct(map));
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(in));
  int differ = 0, known = 0;
  const Vec3i s = map.sizeVoxels();
  for (int x = 0; x < s.x(); ++x)
    for (int y = 0; y < s.y(); ++y)
      for (int z = 0; z < s.z(); ++z) {
        const Occupancy want = map.occupancy(Vec3i(x, y, z));
        const Vec3 c = map.indexToWorld(Vec3i(x, y, z));
        const octomap::OcTreeNode* node =
            tree.search(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
        const Occupancy got = node == nullptr             ? Occupancy::kUnknown
                              : tree.isNodeOccupied(node) ? Occupancy::kOccupied
                                                          : Occupancy::kFree;
        differ += got != want;
        known += want != Occupancy::kUnknown;
      }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(known, 5000);
}

// A box whose voxel centres sit on OctoMap's voxel faces: writeBt takes liboctomap's path there.
TEST(BtWriter, OffLatticeBoxGivesTheOctreePathsBytes) {
  OccupancyMap map = makeMap(Vec3(0.05, 0.05, 0.05), Vec3(3.05, 3.05, 2.05), MapLayout::kDense);
  paint(&map, 3);
  EXPECT_EQ(direct(map), viaOctree(map));
}

}  // namespace
}  // namespace faep::map
