// The observable set behind coverage_ratio (scene.h: observableSet): a flood in configuration space
// does not pass a hole narrower than the vehicle; with clearance 0 it is the voxel-level flood.
#include <gtest/gtest.h>

#include "faep/sim/scene.h"

namespace faep::sim {
namespace {

// Box [0,6]x[0,3]x[0,2] at 0.1 m; a wall x in [3.0, 3.2] across it with a 0.4 x 0.4 m hole around
// (y, z) = (1.5, 1); start (1, 1.5, 1).
Scene wallWithHole() {
  Scene s;
  s.name = "wall-with-hole";
  s.exploration_box = Box3{Vec3(0, 0, 0), Vec3(6, 3, 2)};
  s.truth = GroundTruth(Box3{Vec3(-1, -1, -1), Vec3(7, 4, 3)}, 0.1, Vec3(0, 0, 0));
  s.truth.fillBox(Box3{Vec3(3.0, -1, -1), Vec3(3.2, 4, 3)});
  for (double y = 1.35; y < 1.7; y += 0.1)
    for (double z = 0.85; z < 1.2; z += 0.1)
      for (double x = 3.05; x < 3.2; x += 0.1) s.truth.setOccupied(s.truth.worldToIndex(Vec3(x, y, z)), false);
  s.start_position_W = Vec3(1, 1.5, 1);
  return s;
}

TEST(ObservableSet, AHoleSmallerThanTheVehicleStopsTheFlood) {
  const Scene s = wallWithHole();
  ASSERT_FALSE(s.truth.occupied(Vec3(3.1, 1.5, 1.0)));  // the hole is open at voxel level
  const ObservableSet set = observableSet(s, 0.35);      // 0.15 m vehicle + 0.2 m inflation
  const GroundTruth& t = s.truth;
  EXPECT_TRUE(set.contains(t.worldToIndex(Vec3(1, 1.5, 1))));
  EXPECT_TRUE(set.contains(t.worldToIndex(Vec3(2.95, 0.05, 0.05))));  // a corner the body sweeps
  EXPECT_TRUE(set.contains(t.worldToIndex(Vec3(3.05, 0.5, 1.0))));    // the wall's near face
  EXPECT_FALSE(set.contains(t.worldToIndex(Vec3(3.15, 0.5, 1.0))));   // inside the wall
  EXPECT_FALSE(set.contains(t.worldToIndex(Vec3(5, 1.5, 1))));        // behind the wall
  EXPECT_FALSE(set.contains(t.worldToIndex(Vec3(3.25, 1.5, 1))));     // just behind the hole
  // Behind the wall: centres 3.25 .. 5.95 in x (28 x 30 x 20 voxels). Centres reach x = 2.75 in
  // front of the hole (3 and 2 voxels from its edge: 13 >= 3.5^2), so the body sweeps both hole
  // columns (x = 3.05, 3.15) but not x = 3.25.
  EXPECT_NEAR(set.unreachable_volume_m3, 28 * 30 * 20 * 1e-3, 1e-6);
  // Near side: 30 x 30 x 20 free voxels, the wall's near face (30 x 20 minus the 16 hole voxels),
  // the 2 x 16 hole voxels and the 16 wall voxels around the hole's far column.
  EXPECT_EQ(set.count, size_t{30 * 30 * 20 + (30 * 20 - 16) + 2 * 16 + 16});
}

TEST(ObservableSet, ClearanceZeroIsTheVoxelFlood) {
  const Scene s = wallWithHole();
  const ObservableSet set = observableSet(s, 0.0);
  EXPECT_TRUE(set.contains(s.truth.worldToIndex(Vec3(5, 1.5, 1))));  // through the hole
  EXPECT_DOUBLE_EQ(set.unreachable_volume_m3, 0.0);
  // All free box voxels (60 x 30 x 20 minus the wall's 2 x 30 x 20, plus the 2 x 16 hole voxels)
  // and the wall's two faces (2 x (30 x 20 - 16)).
  const size_t free_voxels = 60 * 30 * 20 - 2 * 30 * 20 + 2 * 16;
  EXPECT_EQ(set.count, free_voxels + 2 * (30 * 20 - 16));
  EXPECT_EQ(observableVoxels(s).size(), set.count);
}

TEST(ObservableSet, AWideEnoughHoleLetsTheVehicleThrough) {
  Scene s = wallWithHole();
  // Widen the hole to 1.0 x 1.0 m around (1.5, 1.0): a 0.35 m clearance fits.
  for (double y = 1.05; y < 2.0; y += 0.1)
    for (double z = 0.55; z < 1.5; z += 0.1)
      for (double x = 3.05; x < 3.2; x += 0.1) s.truth.setOccupied(s.truth.worldToIndex(Vec3(x, y, z)), false);
  const ObservableSet set = observableSet(s, 0.35);
  EXPECT_TRUE(set.contains(s.truth.worldToIndex(Vec3(5, 1.5, 1))));
  EXPECT_LT(set.unreachable_volume_m3, 0.05);
}

// A start within the clearance of a wall (a scene file's start 0.2 m from a wall): the vehicle
// leaves it outwards, as the planners' start escape does, and the room beyond counts.
TEST(ObservableSet, AStartTooNearAWallEscapesOutwards) {
  Scene s = wallWithHole();
  s.start_position_W = Vec3(2.85, 0.5, 1.0);  // centre 0.2 m from the wall face at x = 3.0
  const ObservableSet near = observableSet(s, 0.35);
  s.start_position_W = Vec3(1, 1.5, 1);
  const ObservableSet clear = observableSet(s, 0.35);
  // Everything a clear start reaches, plus what the body sweeps on its way out (before: the start's
  // pocket alone, 0 of the room).
  EXPECT_GE(near.count, clear.count);
  EXPECT_LE(near.count, clear.count + 200);
  EXPECT_LE(near.unreachable_volume_m3, clear.unreachable_volume_m3 + 1e-9);
  EXPECT_TRUE(near.contains(s.truth.worldToIndex(Vec3(1, 1.5, 1))));
  EXPECT_TRUE(near.contains(s.truth.worldToIndex(Vec3(0.05, 2.95, 1.95))));  // the room's far corner
  EXPECT_FALSE(near.contains(s.truth.worldToIndex(Vec3(5, 1.5, 1))));  // still not through the hole
}

TEST(ObservableSet, OccupiedOrOutsideStartGivesAnEmptySet) {
  Scene s = wallWithHole();
  s.start_position_W = Vec3(3.1, 0.5, 1);  // inside the wall
  EXPECT_EQ(observableSet(s, 0.35).count, 0u);
  s.start_position_W = Vec3(-0.5, 1.5, 1);  // outside the box
  EXPECT_EQ(observableSet(s, 0.35).count, 0u);
}

}  // namespace
}  // namespace faep::sim
