// trajectoryFromJson: piecewise trajectories round-trip, and malformed segments (found by
// fuzz/fuzz_protocol.cpp) are errors naming the field, never out-of-bounds reads.
#include <gtest/gtest.h>

#include "faep/planner/trajectory.h"
#include "faep/proto/messages.h"

using faep::proto::json;

namespace {

// One 1 s segment: x = -2.8 + 0.5 t, y = -2.7, z = 1; yaw = 1.5 t^2 - t^3.
json pieceWiseMessage() {
  faep::planner::PiecewiseTrajectory traj(10.0);
  faep::planner::PiecewiseTrajectory::Segment s;
  s.duration_s = 1.0;
  s.pos_coeffs.col(0) << -2.8, -2.7, 1.0;
  s.pos_coeffs(0, 1) = 0.5;
  s.yaw_coeffs << 0, 0, 1.5, -1;
  traj.addSegment(s);
  return faep::proto::trajectoryToJson(traj, 1, 10.0, 0.0);
}

}  // namespace

TEST(TrajectoryJson, PiecewiseRoundTrip) {
  std::string why;
  const auto traj = faep::proto::trajectoryFromJson(pieceWiseMessage(), &why);
  ASSERT_NE(traj, nullptr) << why;
  const auto p = traj->sample(10.5);  // t = 0.5 s into the segment
  EXPECT_NEAR(p.p_W.x(), -2.55, 1e-12);
  EXPECT_NEAR(p.p_W.y(), -2.7, 1e-12);
  EXPECT_NEAR(p.yaw_rad, 1.5 * 0.25 - 0.125, 1e-12);
}

TEST(TrajectoryJson, MalformedSegmentsAreNamedErrors) {
  struct Case {
    const char* name;
    void (*mutate)(json&);
    const char* expect;
  };
  const Case cases[] = {
      {"two position rows (the fuzz finding)", [](json& j) { j["segments"][0]["position_coeffs"].erase(2); }, "position_coeffs"},
      {"a row of three", [](json& j) { j["segments"][0]["position_coeffs"][1].erase(3); }, "position_coeffs"},
      {"a string coefficient", [](json& j) { j["segments"][0]["position_coeffs"][0][0] = "x"; }, "position_coeffs"},
      {"no yaw coefficients", [](json& j) { j["segments"][0].erase("yaw_coeffs"); }, "yaw_coeffs"},
      {"two yaw coefficients", [](json& j) { j["segments"][0]["yaw_coeffs"] = {0, 1}; }, "yaw_coeffs"},
      {"segments not an array", [](json& j) { j["segments"] = json::object(); }, "segments"},
      {"a segment not an object", [](json& j) { j["segments"][0] = 3; }, "segments"},
  };
  for (const Case& c : cases) {
    json j = pieceWiseMessage();
    c.mutate(j);
    std::string why;
    EXPECT_EQ(faep::proto::trajectoryFromJson(j, &why), nullptr) << c.name;
    EXPECT_NE(why.find(c.expect), std::string::npos) << c.name << ": " << why;
  }
}
