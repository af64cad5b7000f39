// The ATSP cost terms on hand-made cases (FUEL Eq. (3)-(6), FAEP Eq. (1)-(2)).
#include "faep/tour/cost_terms.h"

#include <gtest/gtest.h>

#include <cmath>

#include "faep/tour/tour_planner.h"

using faep::Box3;
using faep::Vec3;
using faep::Vec3i;
using faep::map::Occupancy;
using faep::map::OccupancyMap;
using namespace faep::tour;

namespace {

Box3 makeBox(Vec3 lo, Vec3 hi) {
  Box3 b;
  b.min_m = lo;
  b.max_m = hi;
  return b;
}

TEST(CostTerms, TimeLowerBoundTakesTheSlowerOfFlightAndYaw) {
  // 4 m at 2 m/s = 2 s; a 90 deg turn at 1 rad/s = 1.571 s -> 2 s.
  EXPECT_NEAR(timeLowerBound(4.0, 0.0, M_PI / 2, 2.0, 1.0), 2.0, 1e-12);
  // 1 m = 0.5 s; from 170 deg to -170 deg is 20 deg the short way = 0.349 s -> 0.5 s.
  EXPECT_NEAR(timeLowerBound(1.0, 170 * M_PI / 180, -170 * M_PI / 180, 2.0, 1.0), 0.5, 1e-12);
  // 0.2 m = 0.1 s; 180 deg = 3.1416 s.
  EXPECT_NEAR(timeLowerBound(0.2, 0.0, M_PI, 2.0, 1.0), M_PI, 1e-12);
}

TEST(CostTerms, MotionConsistencyIsTheAngleToTheVelocity) {
  EXPECT_NEAR(motionConsistency(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(3, 0, 1)), 0.0, 1e-12);
  EXPECT_NEAR(motionConsistency(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 2, 1)), M_PI / 2, 1e-12);
  EXPECT_NEAR(motionConsistency(Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(-1, 0, 1)), M_PI, 1e-12);
  EXPECT_EQ(motionConsistency(Vec3(0, 0, 1), Vec3::Zero(), Vec3(-1, 0, 1)), 0.0);  // at rest
}

TEST(CostTerms, FuelCodePutsConsistencyInsideTheMax) {
  // 1 m at 2 m/s + 1.5 x 0.5 rad = 1.25 s against a 180 deg turn at 1 rad/s = 3.1416 s -> 3.1416.
  EXPECT_NEAR(consistencyInsideMax(1.0, 0.0, M_PI, 2.0, 1.0, 1.5, 0.5), M_PI, 1e-12);
  // The papers' form adds it: max(0.5, 3.1416) + 0.75 = 3.8916.
  EXPECT_NEAR(timeLowerBound(1.0, 0.0, M_PI, 2.0, 1.0) + 1.5 * 0.5, M_PI + 0.75, 1e-12);
  // 4 m + 1.5 x 90 deg = 2 + 2.3562 = 4.3562 s beats the 1.5708 s turn: both forms agree.
  EXPECT_NEAR(consistencyInsideMax(4.0, 0.0, M_PI / 2, 2.0, 1.0, 1.5, M_PI / 2), 2.0 + 0.75 * M_PI, 1e-12);
}

TEST(CostTerms, EdgeDistanceDropsShortAxes) {
  // Office-like box 30 x 16 x 2 m with B_min (13.5, 13.5, 6.75): z is left out.
  const Box3 box = makeBox(Vec3(-15, -8, 0), Vec3(15, 8, 2));
  const Vec3 b_min(13.5, 13.5, 6.75);
  // A cluster 1 m from the x = 15 face (and 0.5 m from the floor, which does not count).
  EXPECT_NEAR(edgeDistance(Vec3(14, 0, 0.5), box, b_min), 1.0, 1e-12);
  // Nearest face is y = -8 at 2 m.
  EXPECT_NEAR(edgeDistance(Vec3(0, -6, 1), box, b_min), 2.0, 1e-12);
  // A 10 x 10 x 2 box has no axis >= 13.5: the term is off.
  EXPECT_EQ(edgeDistance(Vec3(4, 4, 1), makeBox(Vec3(0, 0, 0), Vec3(10, 10, 2)), b_min), 0.0);
}

TEST(CostTerms, FirstRowCostIsEquationTwo) {
  // 2 + 1.5 * 0.5 + 0.3 * 1 - 0.3 * (3 - 2) = 2.75
  EXPECT_NEAR(firstRowCost(2.0, 0.5, 1.0, 2.0, 3.0, 1.5, 0.3, 0.3), 2.75, 1e-12);
}

class BottomRayTest : public ::testing::Test {
 protected:
  BottomRayTest() {
    faep::map::MapConfig mc;
    mc.margin_m = 0.5;
    map_ = std::make_unique<OccupancyMap>(mc, makeBox(Vec3(0, 0, 0), Vec3(10, 6, 2)));
  }
  void set(const Vec3& lo, const Vec3& hi, Occupancy occ) {
    const Vec3i a = map_->worldToIndex(lo), b = map_->worldToIndex(hi);
    for (int x = a.x(); x <= b.x(); ++x)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int z = a.z(); z <= b.z(); ++z) map_->setOccupancy(Vec3i(x, y, z), occ);
  }
  std::unique_ptr<OccupancyMap> map_;
};

TEST_F(BottomRayTest, ClosedPocketGivesItsDepth) {
  // Known free up to x = 3; the pocket beyond is unknown and its back wall at x = 5 is occupied
  // (voxel x in [5.0, 5.1)). Viewpoint at (1, 3, 1), cluster mean on the frontier at (3.05, 3, 1):
  // the ray from the mean along +x meets the wall voxel at x = 5.05, h_k = 5.05 - 3.05 = 2.0 m.
  set(Vec3(0.05, 0.05, 0.05), Vec3(3.05, 5.95, 1.95), Occupancy::kFree);
  set(Vec3(5.05, 0.05, 0.05), Vec3(5.05, 5.95, 1.95), Occupancy::kOccupied);
  EXPECT_NEAR(bottomRayDepth(*map_, Vec3(1.05, 3.05, 1.05), Vec3(3.05, 3.05, 1.05), 3.0), 2.0, 1e-9);
  // Open space beyond (no back wall within h_max = 3 m): h_k = h_max.
  set(Vec3(5.05, 0.05, 0.05), Vec3(5.05, 5.95, 1.95), Occupancy::kUnknown);
  EXPECT_NEAR(bottomRayDepth(*map_, Vec3(1.05, 3.05, 1.05), Vec3(3.05, 3.05, 1.05), 3.0), 3.0, 1e-9);
  // The box boundary stops the ray: in the unknown part (x = 4.05), from y = 4.05 towards y = 6
  // the first sample outside the box is 2.0 m along.
  EXPECT_NEAR(bottomRayDepth(*map_, Vec3(4.05, 2.05, 1.05), Vec3(4.05, 4.05, 1.05), 3.0), 2.0, 1e-6);
  // From a mean inside the known free part (x = 1.05) towards +y: the free voxels before any
  // unknown one are passed, and the box face at y = 6 stops the ray 2.0 m along. The literal
  // reading (pass_start_free off) stops at the first free voxel, after one step.
  EXPECT_NEAR(bottomRayDepth(*map_, Vec3(1.05, 2.05, 1.05), Vec3(1.05, 4.05, 1.05), 3.0), 2.0, 1e-6);
  EXPECT_NEAR(bottomRayDepth(*map_, Vec3(1.05, 2.05, 1.05), Vec3(1.05, 4.05, 1.05), 3.0, false), 0.1, 1e-6);
}

TEST_F(BottomRayTest, ObliqueRayPassesTheFrontiersOwnFreeCells) {
  // Known free up to x = 3.05 (the frontier at x = 3.05), unknown beyond, a back wall at x = 4.05.
  // Viewpoint (2.05, 1.05), mean (3.05, 3.05): direction (1, 2) / sqrt(5), 26.6 deg to the
  // frontier plane, so the first sample (3.095, 3.139) is the free voxel beside the mean's. Passing
  // the start's free cells, it crosses unknown x = 3.1-4.0; in 0.1 m steps the first sample with
  // x >= 4.0 (the wall) is step 22 (x = 3.05 + 2.2 / sqrt(5) = 4.034): h = 2.2 m. The literal
  // reading stops at the first sample, h = 0.1 m (the full small-area bonus for an oblique view).
  set(Vec3(0.05, 0.05, 0.05), Vec3(3.05, 5.95, 1.95), Occupancy::kFree);
  set(Vec3(4.05, 0.05, 0.05), Vec3(4.05, 5.95, 1.95), Occupancy::kOccupied);
  const Vec3 vp(2.05, 1.05, 1.05), mean(3.05, 3.05, 1.05);
  EXPECT_NEAR(bottomRayDepth(*map_, vp, mean, 3.0), 2.2, 1e-6);
  EXPECT_NEAR(bottomRayDepth(*map_, vp, mean, 3.0, false), 0.1, 1e-6);
}

TEST(CostTerms, PublicCodeEdgeTermOnTheOfficeBox) {
  const Box3 box = makeBox(Vec3(-15, -8, 0), Vec3(15, 8, 2));
  // 3 m from the y = 8 face, viewpoint 5 m away: e = 3 (not above 5, so not scaled).
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(0, 5, 1), box, 5.0), 3.0, 1e-12);
  // The box centre line: e = 8; 5 m away x 1.3 = 10.4, 10 m away x 1.5 = 12, 2 m away 8.
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(0, 0, 1), box, 5.0), 10.4, 1e-12);
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(0, 0, 1), box, 10.0), 12.0, 1e-12);
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(0, 0, 1), box, 2.0), 8.0, 1e-12);
  // Near the y face only, 2 m away: 2 - 3 x |10 - 0| = -28.
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(10, 6, 1), box, 2.0), -28.0, 1e-12);
  // A corner (2 m from x = 15 and from y = 8), 2 m away: 2 - 20 = -18.
  EXPECT_NEAR(publicCodeEdgeTerm(Vec3(13, 6, 1), box, 2.0), -18.0, 1e-12);
}

TEST_F(BottomRayTest, PublicCodeSmallAreaBonusFollowsTheMarch) {
  // Known free up to x = 3; viewpoint (1, 3, 1), mean (3.05, 3, 1); the march goes along +x.
  set(Vec3(0.05, 0.05, 0.05), Vec3(3.05, 5.95, 1.95), Occupancy::kFree);
  const Vec3 vp(1.05, 3.05, 1.05), mean(3.05, 3.05, 1.05);
  // Nothing met within 29 steps: no bonus.
  EXPECT_NEAR(publicCodeSmallAreaBonus(*map_, vp, mean), 0.0, 1e-12);
  // A wall at x = 4.05 is met at step 10: pre_info 1.0, pre_para 15 -> (5 - 1) x 15 = 60.
  set(Vec3(4.05, 0.05, 0.05), Vec3(4.05, 5.95, 1.95), Occupancy::kOccupied);
  EXPECT_NEAR(publicCodeSmallAreaBonus(*map_, vp, mean), 60.0, 1e-9);
  // Moved to x = 5.05 (step 20): pre_info 2.0, pre_para 5 -> 15.
  set(Vec3(4.05, 0.05, 0.05), Vec3(4.05, 5.95, 1.95), Occupancy::kUnknown);
  set(Vec3(5.05, 0.05, 0.05), Vec3(5.05, 5.95, 1.95), Occupancy::kOccupied);
  EXPECT_NEAR(publicCodeSmallAreaBonus(*map_, vp, mean), 15.0, 1e-9);
  // Free there instead (step 20 > 15): pre_info 3.5 -> (5 - 3.5) x 5 = 7.5.
  set(Vec3(5.05, 0.05, 0.05), Vec3(5.05, 5.95, 1.95), Occupancy::kFree);
  EXPECT_NEAR(publicCodeSmallAreaBonus(*map_, vp, mean), 7.5, 1e-9);
  // A wall at step 4 (x = 3.45) is too close to count: pre_info stays 5 -> 0.
  set(Vec3(3.45, 0.05, 0.05), Vec3(3.45, 5.95, 1.95), Occupancy::kOccupied);
  EXPECT_NEAR(publicCodeSmallAreaBonus(*map_, vp, mean), 0.0, 1e-12);
}

TEST(TourConfig, DefaultsValidAndErrorsNamed) {
  TourConfig c;
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  c.h_max_m = 0;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("tour.h_max_m = 0"), std::string::npos) << why;
}

}  // namespace
