// The built-in `city` scene (scene.h): it loads, is deterministic by seed, its start is free, and
// its hollow buildings can be entered through a door by a vehicle of the simulator's size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string_view>

#include "faep/sim/scene.h"

namespace faep::sim {
namespace {

size_t gridHash(const Scene& s) {
  const auto& b = s.truth.occupancyBytes();
  return std::hash<std::string_view>()(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()));
}

Scene loadCity(uint64_t seed, double resolution_m = 0.1) {
  SceneOptions o;
  o.seed = seed;
  o.resolution_m = resolution_m;
  Scene s;
  std::string why;
  EXPECT_TRUE(loadScene("city", o, &s, &why)) << why;
  return s;
}

// Loaded once at 0.1 m (a load takes seconds): seed 1 and its observable set for the simulator's
// vehicle (0.15 m radius plus 0.2 m inflation).
class CityScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    city_ = new Scene(loadCity(1));
    set_ = new ObservableSet(observableSet(*city_, 0.35));
  }
  static void TearDownTestSuite() {
    delete set_;
    delete city_;
  }
  static Scene* city_;
  static ObservableSet* set_;
};
Scene* CityScene::city_ = nullptr;
ObservableSet* CityScene::set_ = nullptr;

TEST_F(CityScene, LoadsWithItsBoxStartAndPerimeter) {
  const Scene& s = *city_;
  EXPECT_EQ(s.name, "city");
  EXPECT_EQ(s.source, "built-in:city:1");
  EXPECT_TRUE(s.exploration_box.min_m.isApprox(Vec3(-60, -60, 0)));
  EXPECT_TRUE(s.exploration_box.max_m.isApprox(Vec3(60, 60, 10)));
  EXPECT_TRUE(s.start_position_W.isApprox(Vec3(-57.5, -57.5, 1.5)));
  EXPECT_FALSE(s.truth.collides(s.start_position_W, 1.0));
  EXPECT_TRUE(s.truth.occupied(Vec3(0, -57.5, -0.05)));  // ground
  EXPECT_TRUE(s.truth.occupied(Vec3(-60.15, 0, 5)));    // perimeter
  EXPECT_TRUE(s.truth.occupied(Vec3(0, 60.15, 9.9)));
  EXPECT_FALSE(s.truth.occupied(Vec3(0, 0, 10.5)));      // no ceiling
  // The streets are clear at flight height along the perimeter street.
  for (double x = -57.5; x < 57.5; x += 0.5) EXPECT_FALSE(s.truth.collides(Vec3(x, -57.5, 1.5), 1.0)) << x;
  EXPECT_GT(builtinSceneNames().size(), 3u);
  EXPECT_NE(std::find(builtinSceneNames().begin(), builtinSceneNames().end(), "city"), builtinSceneNames().end());
}

TEST_F(CityScene, DeterministicBySeed) {
  // At 0.2 m (the same generator at any resolution; 8x fewer voxels).
  const size_t a = gridHash(loadCity(3, 0.2));
  EXPECT_EQ(a, gridHash(loadCity(3, 0.2)));
  EXPECT_NE(a, gridHash(loadCity(4, 0.2)));
}

// A point under a flat roof: the ray up hits at the same height at p and 2 m around it.
bool underFlatRoof(const GroundTruth& t, const Vec3& p) {
  const Vec3 up(0, 0, 1);
  const double h = t.raycast(p, up, 6.0);
  if (h < 0) return false;
  for (const Vec3& d : {Vec3(2, 0, 0), Vec3(-2, 0, 0), Vec3(0, 2, 0), Vec3(0, -2, 0)})
    if (std::abs(t.raycast(p + d, up, 6.0) - h) > 1e-6) return false;
  return true;
}

TEST_F(CityScene, HollowBuildingsAreReachableThroughTheirDoors) {
  {
    const Scene& s = *city_;
    const ObservableSet& set = *set_;
    const int seed = 1;
    ASSERT_GT(set.count, 0u);
    // Reachable places at 1.25 m with a flat roof above: inside hollow buildings.
    int inside = 0;
    for (double x = -59.75; x < 60; x += 1.0)
      for (double y = -59.75; y < 60; y += 1.0) {
        const Vec3 p(x, y, 1.25);
        if (set.contains(s.truth.worldToIndex(p)) && !s.truth.collides(p, 0.35) && underFlatRoof(s.truth, p)) ++inside;
      }
    EXPECT_GE(inside, 50) << "seed " << seed;
    // Most of the free box is reachable (streets, parks, roofs, building interiors).
    const double free_box = 120.0 * 120.0 * 10.0;
    EXPECT_LT(set.unreachable_volume_m3, 0.5 * free_box) << "seed " << seed;
  }
}

}  // namespace
}  // namespace faep::sim
