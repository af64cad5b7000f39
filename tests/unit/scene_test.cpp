// Tests of faep::sim scenes: ground-truth grid, procedural scenes, file loaders, manifests.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "faep/sim/scene.h"

namespace faep::sim {
namespace {

namespace fs = std::filesystem;

const std::string kData = FAEP_TEST_DATA_DIR;

Box3 makeBox(const Vec3& lo, const Vec3& hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

// Voxels whose centres are in the exploration box and not occupied.
size_t freeBoxVoxels(const Scene& s) {
  size_t n = 0;
  const Vec3i size = s.truth.sizeVoxels();
  for (int z = 0; z < size.z(); ++z)
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x) {
        const Vec3i i(x, y, z);
        if (!s.truth.occupied(i) && s.exploration_box.contains(s.truth.indexToWorld(i))) ++n;
      }
  return n;
}

size_t freeCount(const Scene& s, const std::vector<Vec3>& voxels) {
  size_t n = 0;
  for (const Vec3& p : voxels) n += s.truth.occupied(p) ? 0 : 1;
  return n;
}

// A temporary directory removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("faep_scene_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

// ------------------------------------------------------------------------------ GroundTruth
TEST(GroundTruthTest, FillBoxOneCubicMetreIsThousandVoxels) {
  GroundTruth t(makeBox(Vec3(0, 0, 0), Vec3(2, 2, 2)), 0.1);
  EXPECT_EQ(t.sizeVoxels(), Vec3i(20, 20, 20));
  t.fillBox(makeBox(Vec3(0.5, 0.5, 0.5), Vec3(1.5, 1.5, 1.5)));
  EXPECT_EQ(t.occupiedCount(), 1000u);
  EXPECT_TRUE(t.occupied(Vec3(0.55, 0.55, 0.55)));
  EXPECT_FALSE(t.occupied(Vec3(0.45, 0.55, 0.55)));
  EXPECT_FALSE(t.occupied(Vec3(-5, 0, 0)));  // outside: free
  const Box3 ob = t.occupiedBounds();
  EXPECT_NEAR(ob.min_m.x(), 0.5, 1e-9);
  EXPECT_NEAR(ob.max_m.z(), 1.5, 1e-9);
}

TEST(GroundTruthTest, BoundsSnapToTheBoxLattice) {
  GroundTruth t(makeBox(Vec3(-1.23, 0.5, 0.0), Vec3(2.01, 1.0, 1.0)), 0.1, Vec3(-15, -8, 0));
  EXPECT_NEAR(t.bounds().min_m.x(), -1.3, 1e-9);
  EXPECT_NEAR(t.bounds().max_m.x(), 2.1, 1e-9);
  EXPECT_EQ(t.sizeVoxels().x(), 34);
  EXPECT_EQ(t.sizeVoxels().y(), 5);
  EXPECT_EQ(t.worldToIndex(Vec3(-1.25, 0.55, 0.05)), Vec3i(0, 0, 0));
  EXPECT_TRUE(t.indexToWorld(Vec3i(0, 0, 0)).isApprox(Vec3(-1.25, 0.55, 0.05)));
}

TEST(GroundTruthTest, TriangleVoxelisationMarksEveryTouchedVoxel) {
  GroundTruth t(makeBox(Vec3(-1, -1, -1), Vec3(2, 2, 2)), 0.1);
  // Right triangle in the plane z = 0.55 with legs 0.93 m: voxel (i, j) touches it iff
  // 0.1 (i + j) < 1.03, i.e. i + j <= 10 with i, j in [0, 9]: 10 + 10 + 9 + ... + 2 = 64.
  t.fillTriangle(Vec3(0.05, 0.05, 0.55), Vec3(0.98, 0.05, 0.55), Vec3(0.05, 0.98, 0.55));
  EXPECT_EQ(t.occupiedCount(), 64u);
  EXPECT_TRUE(t.occupied(Vec3(0.95, 0.05, 0.55)));
  EXPECT_TRUE(t.occupied(Vec3(0.15, 0.95, 0.55)));
  EXPECT_TRUE(t.occupied(Vec3(0.95, 0.15, 0.55)));   // i + j = 10
  EXPECT_FALSE(t.occupied(Vec3(0.95, 0.25, 0.55)));  // i + j = 11
  // A sliver thinner than a voxel, diagonal in 3D, still leaves a gap-free chain of voxels.
  GroundTruth s(makeBox(Vec3(0, 0, 0), Vec3(2, 2, 2)), 0.1);
  s.fillTriangle(Vec3(0.01, 0.01, 0.01), Vec3(1.99, 1.99, 1.99), Vec3(1.99, 1.99, 1.98));
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(s.occupied(Vec3i(i, i, i))) << i;
}

TEST(GroundTruthTest, RaycastReturnsDistanceToEntryFace) {
  GroundTruth t(makeBox(Vec3(-1, -1, -1), Vec3(5, 1, 1)), 0.1);
  t.fillBox(makeBox(Vec3(2.0, -1, -1), Vec3(2.2, 1, 1)));  // wall, entry face at x = 2
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 10.0), 2.0, 1e-9);
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(7, 0, 0), 10.0), 2.0, 1e-9);  // not unit length
  EXPECT_NEAR(t.raycast(Vec3(4, 0.05, 0.05), Vec3(-1, 0, 0), 10.0), 1.8, 1e-9);  // from behind
  // 45 deg in xy: range = 2 / cos 45.
  EXPECT_NEAR(t.raycast(Vec3(1.5, -0.5, 0.05), Vec3(1, 1, 0) / std::sqrt(2.0), 10.0), 0.5 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(t.raycast(Vec3(1, -0.5, 0.05), Vec3(1, 0.5, 0), 10.0), std::hypot(1.0, 0.5), 1e-9);
  EXPECT_LT(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 1.9), 0.0);   // out of range
  EXPECT_LT(t.raycast(Vec3(0, 0.05, 0.05), Vec3(-1, 0, 0), 10.0), 0.0);  // nothing that way
  EXPECT_EQ(t.raycast(Vec3(2.1, 0.05, 0.05), Vec3(1, 0, 0), 10.0), 0.0);  // starts inside
  // From outside the grid: clipped, then the same wall.
  EXPECT_NEAR(t.raycast(Vec3(-3, 0.05, 0.05), Vec3(1, 0, 0), 10.0), 5.0, 1e-9);
  EXPECT_LT(t.raycast(Vec3(-3, 5, 0.05), Vec3(1, 0, 0), 10.0), 0.0);  // misses the grid
}

// The skip field is built on the first raycast and again after the grid changes; a copy that
// changes its grid does not change what the original sees.
TEST(GroundTruthTest, RaycastSeesGridChangesAfterItsFirstRay) {
  GroundTruth t(makeBox(Vec3(-1, -1, -1), Vec3(12, 1, 1)), 0.1);
  t.fillBox(makeBox(Vec3(10.0, -1, -1), Vec3(10.2, 1, 1)));
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 20.0), 10.0, 1e-9);  // skips the empty 10 m
  GroundTruth copy = t;
  copy.setOccupied(Vec3(5.05, 0.05, 0.05));
  EXPECT_NEAR(copy.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 20.0), 5.0, 1e-9);
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 20.0), 10.0, 1e-9);
  t.fillBox(makeBox(Vec3(3.0, -1, -1), Vec3(3.1, 1, 1)));
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 20.0), 3.0, 1e-9);
  t.setOccupied(t.worldToIndex(Vec3(3.05, 0.05, 0.05)), false);  // a hole in the x = 3 m wall, on the ray
  EXPECT_NEAR(t.raycast(Vec3(0, 0.05, 0.05), Vec3(1, 0, 0), 20.0), 10.0, 1e-9);
}

TEST(GroundTruthTest, CollidesUsesVoxelCentres) {
  GroundTruth t(makeBox(Vec3(0, 0, 0), Vec3(2, 2, 2)), 0.1);
  t.setOccupied(Vec3(1.05, 1.05, 1.05));
  EXPECT_TRUE(t.collides(Vec3(1.05, 1.05, 1.05), 0.01));
  EXPECT_TRUE(t.collides(Vec3(1.05, 1.05, 1.25), 0.21));
  EXPECT_FALSE(t.collides(Vec3(1.05, 1.05, 1.25), 0.19));
  EXPECT_FALSE(t.collides(Vec3(0.5, 0.5, 0.5), 0.5));
  EXPECT_TRUE(t.collides(Vec3(0.5, 0.5, 0.5), 0.97));
}

// --------------------------------------------------------------------------- built-in scenes
struct BuiltinCase {
  const char* name;
  Vec3 box_min, box_max, start;
  double yaw;
};

void PrintTo(const BuiltinCase& c, std::ostream* os) { *os << c.name; }

class BuiltinSceneTest : public ::testing::TestWithParam<BuiltinCase> {};

TEST_P(BuiltinSceneTest, BoxStartAndConnectivity) {
  const BuiltinCase& c = GetParam();
  Scene s;
  std::string why;
  ASSERT_TRUE(loadScene(c.name, SceneOptions{}, &s, &why)) << why;
  EXPECT_EQ(s.name, c.name);
  EXPECT_EQ(s.source, std::string("built-in:") + c.name + ":1");
  EXPECT_TRUE(s.exploration_box.min_m.isApprox(c.box_min));
  EXPECT_TRUE(s.exploration_box.max_m.isApprox(c.box_max));
  EXPECT_TRUE(s.start_position_W.isApprox(c.start));
  EXPECT_NEAR(s.start_yaw_rad, c.yaw, 1e-12);
  // Ground truth: the box plus the 1.5 m margin, on the box lattice.
  EXPECT_TRUE(s.truth.bounds().min_m.isApprox(c.box_min - Vec3::Constant(1.5)));
  EXPECT_FALSE(s.truth.collides(s.start_position_W, 1.0));
  // A floor slab just below z = 0.
  EXPECT_TRUE(s.truth.occupied(Vec3(s.start_position_W.x(), s.start_position_W.y(), -0.05)));
  // Every free voxel of the box is reachable from the start (so every room is).
  const auto obs = observableVoxels(s);
  EXPECT_GE(static_cast<double>(freeCount(s, obs)), 0.99 * freeBoxVoxels(s));
  EXPECT_GT(obs.size(), freeCount(s, obs));  // and some occupied surface
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, BuiltinSceneTest,
    ::testing::Values(BuiltinCase{"office", Vec3(-15, -8, 0), Vec3(15, 8, 2), Vec3(-13, 0, 1), 0.0},
                      BuiltinCase{"outdoor", Vec3(-10, -15, 0), Vec3(10, 15, 3), Vec3(0, -13, 1), M_PI / 2},
                      BuiltinCase{"maze", Vec3(-4, -4, 0), Vec3(4, 4, 2), Vec3(-2.8, -2.7, 1), 0.0}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(BuiltinScenes, SameSeedSameGridDifferentSeedDifferentGrid) {
  for (const std::string name : {"office", "outdoor", "maze"}) {
    SceneOptions o;
    o.seed = 7;
    Scene a, b, c;
    std::string why;
    ASSERT_TRUE(loadScene(name, o, &a, &why)) << why;
    ASSERT_TRUE(loadScene(name, o, &b, &why)) << why;
    o.seed = 8;
    ASSERT_TRUE(loadScene(name, o, &c, &why)) << why;
    EXPECT_EQ(a.truth.occupancyBytes(), b.truth.occupancyBytes()) << name;
    EXPECT_NE(a.truth.occupancyBytes(), c.truth.occupancyBytes()) << name;
  }
}

TEST(BuiltinScenes, OfficeHasIndoorStructure) {
  Scene s;
  std::string why;
  ASSERT_TRUE(loadScene("office", SceneOptions{}, &s, &why)) << why;
  EXPECT_TRUE(s.truth.occupied(Vec3(0, 0, 2.05)));    // ceiling
  EXPECT_TRUE(s.truth.occupied(Vec3(-15.05, 0, 1)));  // west outer wall
  EXPECT_TRUE(s.truth.occupied(Vec3(0, 8.15, 1)));    // north outer wall
  // The corridor |y| < 1.3 is clear along its whole length at flight height (1 m from the end
  // walls; floor and ceiling voxel centres are 1.05 m away).
  for (double x = -13.95; x < 14; x += 0.1) EXPECT_FALSE(s.truth.collides(Vec3(x, 0, 1), 1.0)) << x;
  // Its walls have doors: along y = 1.4 at z = 1, some voxels are free.
  int open = 0;
  for (double x = -14.95; x < 15; x += 0.1) open += s.truth.occupied(Vec3(x, 1.35, 1)) ? 0 : 1;
  EXPECT_GE(open, 4 * 13);  // >= 4 doors >= 1.3 m on the north side
  // Works at other resolutions too.
  SceneOptions coarse;
  coarse.resolution_m = 0.2;
  ASSERT_TRUE(loadScene("office", coarse, &s, &why)) << why;
  EXPECT_FALSE(s.truth.collides(s.start_position_W, 1.0));
}

// ------------------------------------------------------------------------------ file loaders
// The 12-triangle cube [0.05, 1.05]^3 on a 0.1 m lattice at the origin: its faces run through
// voxel centres, so it touches the voxels with some index 0 or 10 in 0..10: 11^3 - 9^3 = 602.
constexpr size_t kCubeVoxels = 602;

// Loads `file` through a manifest with box [-2, 3]^2 x [0, 2] (lattice at integers).
Scene loadViaManifest(const TempDir& dir, const std::string& file) {
  const std::string manifest = dir.write("m.json", R"({"file": ")" + file + R"(",
    "box_min": [-2, -2, 0], "box_max": [3, 3, 2], "start": {"position": [-1.5, -1.5, 1], "yaw": 0}})");
  Scene s;
  std::string why;
  EXPECT_TRUE(loadScene(manifest, SceneOptions{}, &s, &why)) << file << ": " << why;
  return s;
}

TEST(SceneFiles, MeshesVoxeliseToTheCubeSurface) {
  TempDir dir;
  for (const char* f : {"cube_ascii.stl", "cube_binary.stl", "cube.ply", "cube.obj"}) {
    const Scene s = loadViaManifest(dir, kData + "/" + f);
    EXPECT_EQ(s.truth.occupiedCount(), kCubeVoxels) << f;
    EXPECT_TRUE(s.truth.occupied(Vec3(0.05, 0.55, 0.55))) << f;
    EXPECT_TRUE(s.truth.occupied(Vec3(1.05, 1.05, 1.05))) << f;
    EXPECT_FALSE(s.truth.occupied(Vec3(0.55, 0.55, 0.55))) << f;  // hollow
    EXPECT_FALSE(s.truth.occupied(Vec3(-0.05, 0.55, 0.55))) << f;
  }
}

TEST(SceneFiles, PointCloudsMarkTheVoxelOfEachPoint) {
  TempDir dir;
  for (const char* f : {"points_ascii.pcd", "points_binary.pcd", "points_binary.ply"}) {
    const Scene s = loadViaManifest(dir, kData + "/" + f);
    EXPECT_EQ(s.truth.occupiedCount(), 4u) << f;
    for (const Vec3& p : {Vec3(0.15, 0.25, 0.35), Vec3(1.05, -0.55, 0.75), Vec3(-0.95, 0.45, 1.25), Vec3(0.55, 0.55, 0.55)})
      EXPECT_TRUE(s.truth.occupied(p)) << f << " " << p.transpose();
  }
}

TEST(SceneFiles, OctomapLeavesBecomeVoxels) {
  TempDir dir;
  octomap::OcTree tree(0.1);
  tree.updateNode(octomap::point3d(0.55f, 0.55f, 0.55f), true);
  tree.updateNode(octomap::point3d(1.05f, 0.25f, 0.75f), true);
  tree.updateNode(octomap::point3d(-0.55f, 0.25f, 0.75f), false);  // free: ignored
  // A coarse occupied leaf 0.4 m wide: [0, 0.4)^2 x [1.2, 1.6) of 64 children, pruned to one.
  for (double x = 0.05; x < 0.4; x += 0.1)
    for (double y = 0.05; y < 0.4; y += 0.1)
      for (double z = 1.25; z < 1.6; z += 0.1) tree.updateNode(octomap::point3d(x, y, z), true);
  tree.updateInnerOccupancy();
  tree.prune();
  const std::string bt = dir.path("tree.bt");
  ASSERT_TRUE(tree.writeBinary(bt));
  const Scene s = loadViaManifest(dir, bt);
  EXPECT_EQ(s.truth.occupiedCount(), 2u + 64u);
  EXPECT_TRUE(s.truth.occupied(Vec3(0.55, 0.55, 0.55)));
  EXPECT_TRUE(s.truth.occupied(Vec3(0.35, 0.35, 1.55)));
  EXPECT_FALSE(s.truth.occupied(Vec3(-0.55, 0.25, 0.75)));
}

TEST(SceneFiles, CommittedManifestAppliesTransformAndGroundPlane) {
  Scene s;
  std::string why;
  ASSERT_TRUE(loadScene(kData + "/cube.json", SceneOptions{}, &s, &why)) << why;
  EXPECT_EQ(s.name, "cube_shifted");
  // The cube moved +1 m in x, plus a one-voxel ground slab under the 4 x 3 m box.
  EXPECT_EQ(s.truth.occupiedCount(), kCubeVoxels + 40u * 30u);
  EXPECT_TRUE(s.truth.occupied(Vec3(1.05, 0.55, 0.55)));
  EXPECT_FALSE(s.truth.occupied(Vec3(0.05, 0.55, 0.55)));
  EXPECT_TRUE(s.truth.occupied(Vec3(-0.95, -0.95, -0.05)));
  EXPECT_FALSE(s.truth.occupied(Vec3(-0.95, -0.95, -0.15)));
  EXPECT_TRUE(s.start_position_W.isApprox(Vec3(-0.5, 0.5, 1)));
  // Observable: all free box voxels outside the hollow cube, plus the outer surface seen from them.
  const auto obs = observableVoxels(s);
  const size_t box_voxels = 40 * 30 * 20, cube_inside = 9 * 9 * 9;
  EXPECT_EQ(freeCount(s, obs), box_voxels - kCubeVoxels - cube_inside);
  // Occupied observable: the cube's outer surface voxels (the slab is outside the box).
  // Occupied observable: the cube's shell except the 9 x 9 inner voxels of its bottom face, whose
  // only free face-neighbours are below z = 0 (outside the box) or inside the cube.
  EXPECT_EQ(obs.size() - freeCount(s, obs), kCubeVoxels - 81u);
}

TEST(SceneFiles, BareFileGetsTheContentBox) {
  Scene s;
  std::string why;
  ASSERT_TRUE(loadScene(kData + "/points_ascii.pcd", SceneOptions{}, &s, &why)) << why;
  EXPECT_EQ(s.name, "points_ascii");
  EXPECT_TRUE(s.exploration_box.min_m.isApprox(Vec3(-0.95, -0.55, 0.0)));
  EXPECT_TRUE(s.exploration_box.max_m.isApprox(Vec3(1.05, 0.55, 1.25)));
  EXPECT_EQ(s.truth.occupiedCount(), 4u);
  EXPECT_FALSE(s.truth.collides(s.start_position_W, 0.5));
  EXPECT_TRUE(s.exploration_box.contains(s.start_position_W));
}

// -------------------------------------------------------------------------------- errors
TEST(SceneErrors, UnknownNameListsBuiltinsAndExtensions) {
  Scene s;
  std::string why;
  EXPECT_FALSE(loadScene("offfice", SceneOptions{}, &s, &why));
  EXPECT_EQ(why,
            "unknown scene \"offfice\": not a built-in scene (office, outdoor, maze, city) and a scene path must end in "
            ".json, .pcd, .ply, .stl, .obj or .bt");
}

TEST(SceneErrors, UnreadableFileNamesPathAndReason) {
  Scene s;
  std::string why;
  EXPECT_FALSE(loadScene("/nonexistent/dir/scene.json", SceneOptions{}, &s, &why));
  EXPECT_EQ(why, "/nonexistent/dir/scene.json: No such file or directory");
  EXPECT_FALSE(loadScene("/nonexistent/dir/scene.stl", SceneOptions{}, &s, &why));
  EXPECT_EQ(why, "/nonexistent/dir/scene.stl: No such file or directory");
}

TEST(SceneErrors, ManifestFieldErrorsAreExact) {
  TempDir dir;
  Scene s;
  std::string why;
  const std::string good_tail = R"("start": {"position": [0, 0, 1], "yaw": 0})";
  struct Case {
    std::string body, message;
  };
  const std::vector<Case> cases = {
      {R"({"file": "x.stl", "box_min": "zero", "box_max": [1, 1, 2], )" + good_tail + "}",
       R"(field "box_min" must be an array of 3 numbers, got a string)"},
      {R"({"file": "x.stl", "box_min": [0, 0], "box_max": [1, 1, 2], )" + good_tail + "}",
       R"(field "box_min" must be an array of 3 numbers, got an array of 2 elements)"},
      {R"({"file": "x.stl", "box_min": [-1, -1, 0], "box_max": [1, true, 2], )" + good_tail + "}",
       R"(field "box_max" must be an array of 3 numbers, got true at index 1)"},
      {R"({"file": "x.stl", "box_min": [-1, -1, 0], "box_max": [1, 1, 2]})", R"(missing required field "start")"},
      {R"({"file": "x.stl", "box_min": [-1, -1, 0], "box_max": [1, 1, 2], "start": {"position": [0, 0, 1]}})",
       R"(missing required field "start.yaw")"},
      {R"({"file": 3, "box_min": [-1, -1, 0], "box_max": [1, 1, 2], )" + good_tail + "}",
       R"(field "file" must be a non-empty string, got a number)"},
      {R"({"file": "x.stl", "world_from_file": [[1, 0, 0, 0]], "box_min": [-1, -1, 0], "box_max": [1, 1, 2], )" +
           good_tail + "}",
       R"(field "world_from_file" must be a 4x4 row-major matrix (an array of 4 arrays of 4 numbers), got an array of 1 element)"},
      {R"({"file": "x.stl", "box_min": [1, -1, 0], "box_max": [1, 1, 2], )" + good_tail + "}",
       R"(field "box_max" must be greater than "box_min" on every axis (axis x: 1.000000 >= 1.000000))"},
      {R"({"file": "x.stl", "box_min": [-1, -1, 0], "box_max": [1, 1, 2], "start": {"position": [5, 0, 1], "yaw": 0}})",
       R"(field "start.position" must lie inside the box [box_min, box_max])"},
      {R"({"file": "x.txt", "box_min": [-1, -1, 0], "box_max": [1, 1, 2], )" + good_tail + "}",
       R"(field "file" must name a .pcd, .ply, .stl, .obj or .bt file, got "x.txt")"},
      {R"([1, 2])", R"(the manifest must be a JSON object, got an array of 2 elements)"},
      // Syntax errors: line and column of the problem.
      {R"({"name": "x",})", R"(line 1, column 14: expected a member name in double quotes, got '}')"},
      {"{\n  \"file\": \"x.stl\"\n  \"box_min\": [0, 0, 0]\n}", R"(line 3, column 3: expected ',' or '}' after object member, got '"')"},
      {R"({"file": "a", "file": "b"})", R"(line 1, column 15: expected unique member names, got a second "file")"},
      {R"({"box_min": [1, 2,]})", R"(line 1, column 19: expected a value (object, array, string, number, true, false or null), got ']')"},
      {R"({"yaw": 01})", R"(line 1, column 10: expected ',' or '}' after object member, got '1')"},
  };
  for (const Case& c : cases) {
    const std::string p = dir.write("bad.json", c.body);
    EXPECT_FALSE(loadScene(p, SceneOptions{}, &s, &why)) << c.body;
    EXPECT_EQ(why, p + ": " + c.message) << c.body;
  }
}

TEST(SceneErrors, ManifestNamesAMissingSceneFile) {
  TempDir dir;
  const std::string p = dir.write("m.json", R"({"file": "missing.stl", "box_min": [-1, -1, 0], "box_max": [1, 1, 2],
    "start": {"position": [0, 0, 1], "yaw": 0}})");
  Scene s;
  std::string why;
  EXPECT_FALSE(loadScene(p, SceneOptions{}, &s, &why));
  EXPECT_EQ(why, dir.path("missing.stl") + ": No such file or directory");
}

TEST(SceneErrors, MalformedFilesSayWhereAndWhat) {
  TempDir dir;
  Scene s;
  std::string why;
  auto load = [&](const std::string& name, const std::string& text) {
    EXPECT_FALSE(loadScene(dir.write(name, text), SceneOptions{}, &s, &why)) << name;
    return why.substr(dir.path(name).size());
  };
  EXPECT_EQ(load("c.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                          "POINTS 1\nDATA binary_compressed\n"),
            ": PCD DATA binary_compressed is unsupported; save the cloud as ascii or binary");
  EXPECT_EQ(load("a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 five 6\n"),
            ":8: expected a number, got \"five\"");
  EXPECT_EQ(load("b.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA binary\n123456789012"),
            ": binary data truncated: expected 24 bytes for 2 points, found 12");
  EXPECT_EQ(load("i.pcd", "FIELDS x y z\nSIZE 2 4 4\nTYPE I F F\nWIDTH 1\nDATA ascii\n1 2 3\n"),
            ": PCD field x must be TYPE F, SIZE 4 or 8, COUNT 1; got TYPE I, SIZE 2, COUNT 1");
  EXPECT_EQ(load("s.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0\n  endloop\n"),
            ":6: expected 3 numbers after \"vertex\"");
  EXPECT_EQ(load("t.stl", std::string(80, ' ') + std::string("\x05\0\0\0", 4) + std::string(50, '\0')),
            ": binary STL declares 5 triangles (334 bytes) but the file has 134 bytes");
  EXPECT_EQ(load("p.ply", "ply\nformat binary_big_endian 1.0\nelement vertex 0\nproperty float x\nend_header\n"),
            ": PLY format \"binary_big_endian\" is unsupported (expected ascii or binary_little_endian)");
  EXPECT_EQ(load("q.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
            ": face 0 refers to vertex 7 but there are 3 vertices");
}

// ------------------------------------------------------------------------- shared scenes
std::string sharedScenesDir() {
  for (const std::string& d : {std::string("/work/shared/scenes"), std::string(FAEP_TEST_DATA_DIR) + "/../../../shared/scenes"})
    if (fs::exists(d + "/complex_office.json")) return d;
  return "";
}

TEST(SharedScenes, LoadWithCollisionFreeStart) {
  const std::string dir = sharedScenesDir();
  if (dir.empty()) GTEST_SKIP() << "shared/scenes not available";
  for (const std::string name : {"complex_office", "duplex_office", "pillar"}) {
    Scene s;
    std::string why;
    ASSERT_TRUE(loadScene(dir + "/" + name + ".json", SceneOptions{}, &s, &why)) << why;
    EXPECT_EQ(s.name, name);
    EXPECT_GT(s.truth.occupiedCount(), 100000u) << name;
    EXPECT_FALSE(s.truth.collides(s.start_position_W, 0.15)) << name;
    const auto obs = observableVoxels(s);
    EXPECT_GT(freeCount(s, obs), 0.5 * freeBoxVoxels(s)) << name;
    const Box3 ob = s.truth.occupiedBounds();
    std::printf("%s: %zu occupied voxels, bounds [%.2f %.2f %.2f]-[%.2f %.2f %.2f], %zu observable\n", name.c_str(),
                s.truth.occupiedCount(), ob.min_m.x(), ob.min_m.y(), ob.min_m.z(), ob.max_m.x(), ob.max_m.y(),
                ob.max_m.z(), obs.size());
  }
}

}  // namespace
}  // namespace faep::sim
