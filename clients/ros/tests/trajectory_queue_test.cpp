// TrajectoryQueue (the bridge's setpoint source) and its hand-over measure, on hand-made
// `trajectory` notifications: each waiting trajectory takes over at its own activation, superseded
// and late ones as PROTOCOL.md and sim/src/vehicle.cpp have them, and jumps measured by hand.
#include "faep/ros/trajectory_queue.h"

#include <gtest/gtest.h>

#include <cmath>

namespace faep::rosbridge {
namespace {

// A straight flight from p0 (at t0) at velocity v and yaw rate w, sampled at 10 Hz from t0 to t1;
// activation at `activation` (default t0). Hand-checkable: p(t) = p0 + v (t - t0).
json line(int id, double t0, double t1, Eigen::Vector3d p0, Eigen::Vector3d v, double yaw0 = 0.0, double w = 0.0,
          double activation = -1.0, Eigen::Vector3d a = Eigen::Vector3d::Zero()) {
  json samples = json::array();
  const int n = static_cast<int>(std::lround((t1 - t0) * 10.0));
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + 0.1 * k;
    const Eigen::Vector3d p = p0 + v * (t - t0);
    samples.push_back({{"t", t},
                       {"p", {p.x(), p.y(), p.z()}},
                       {"v", {v.x(), v.y(), v.z()}},
                       {"a", {a.x(), a.y(), a.z()}},
                       {"yaw", yaw0 + w * (t - t0)},
                       {"yaw_rate", w}});
  }
  return {{"id", id}, {"start_stamp", t0}, {"activation_stamp", activation < 0 ? t0 : activation}, {"samples", samples}};
}

const Eigen::Vector3d kX(1, 0, 0);

void expectJump(const HandoverJump& j, double dp, double dv, double da, double dyaw, double dyaw_rate) {
  EXPECT_NEAR(j.dp_m, dp, 1e-12);
  EXPECT_NEAR(j.dv_mps, dv, 1e-12);
  EXPECT_NEAR(j.da_mps2, da, 1e-12);
  EXPECT_NEAR(j.dyaw_rad, dyaw, 1e-12);
  EXPECT_NEAR(j.dyaw_rate_radps, dyaw_rate, 1e-12);
}

int idAt(TrajectoryQueue& q, double t) {
  const json* j = q.advance(t);
  return j ? j->at("id").get<int>() : -1;
}

TEST(TrajectoryQueue, EachWaitingTrajectoryTakesOverAtItsOwnActivation) {
  // Live: trajectory 3 arrives while 2 still waits (activation 1.0 > now 0.6). A single pending
  // slot would drop 2 and fly 1 until 1.5, then jump to 3.
  TrajectoryQueue q;
  q.push(line(1, 0.0, 3.0, {0, 0, 1}, kX), 0.0);
  EXPECT_EQ(idAt(q, 0.0), 1);
  q.push(line(2, 1.0, 3.0, {1, 0, 1}, kX), 0.5);
  q.push(line(3, 1.5, 3.0, {1.5, 0, 1}, kX), 0.6);
  EXPECT_EQ(q.waiting(), 2u);
  EXPECT_EQ(idAt(q, 0.9), 1);
  EXPECT_EQ(idAt(q, 1.0), 2);
  EXPECT_EQ(idAt(q, 1.2), 2);
  EXPECT_NEAR(sampleTrajectory(*q.current(), 1.2).p.x(), 1.2, 1e-12);
  EXPECT_EQ(idAt(q, 1.5 - 1e-7), 3);  // within the stamp tolerance counts as reached
  EXPECT_EQ(q.waiting(), 0u);
  EXPECT_EQ(q.stats().count, 2);
  EXPECT_EQ(q.stats().superseded, 0);
  EXPECT_EQ(q.stats().late, 0);
  EXPECT_NEAR(q.stats().max.dp_m, 0.0, 1e-12);
}

TEST(TrajectoryQueue, NothingFlownBeforeTheFirstActivation) {
  TrajectoryQueue q;
  q.push(line(1, 0.5, 1.0, {0, 0, 1}, kX), 0.0);
  EXPECT_EQ(q.advance(0.4), nullptr);
  EXPECT_EQ(q.newest()->at("id"), 1);
  EXPECT_EQ(idAt(q, 0.5), 1);
  EXPECT_EQ(q.stats().count, 0);  // the first trajectory takes over from no trajectory: no hand-over
}

TEST(TrajectoryQueue, OneActivatingNoLaterSupersedesTheWaitingOne) {
  TrajectoryQueue q;
  q.push(line(1, 0.0, 3.0, {0, 0, 1}, kX), 0.0);
  q.push(line(2, 1.0, 3.0, {1, 0, 1}, kX), 0.2);
  q.push(line(3, 0.8, 3.0, {0.8, 0, 1}, kX), 0.3);  // activates before 2: 2 is never flown
  EXPECT_EQ(q.stats().superseded, 1);
  EXPECT_EQ(idAt(q, 0.85), 3);
  EXPECT_EQ(idAt(q, 1.1), 3);
}

TEST(TrajectoryQueue, AClockJumpTakesOverEveryDueTrajectoryInOrderAndMeasuresEach) {
  TrajectoryQueue q;
  q.push(line(1, 0.0, 3.0, {0, 0, 1}, kX), 0.0);
  q.advance(0.0);
  q.push(line(2, 1.0, 3.0, {1, 0, 1}, kX), 0.1);
  q.push(line(3, 1.5, 3.0, {1.52, 0, 1}, kX), 0.2);  // 2 cm off trajectory 2 at 1.5
  EXPECT_EQ(idAt(q, 2.0), 3);
  EXPECT_EQ(q.stats().count, 2);
  EXPECT_NEAR(q.stats().max.dp_m, 0.02, 1e-12);
}

TEST(TrajectoryQueue, ALateTrajectoryTakesOverOnArrivalAndIsMeasuredThere) {
  TrajectoryQueue q;
  q.push(line(1, 0.0, 3.0, {0, 0, 1}, kX), 0.0);
  q.advance(0.5);
  // Activation 1.0 but here at 1.3: it hovers at x = 1 while trajectory 1 is at 1.3 by then.
  q.push(line(2, 1.0, 3.0, {1, 0, 1}, Eigen::Vector3d::Zero()), 1.3);
  EXPECT_EQ(q.stats().late, 1);
  EXPECT_EQ(idAt(q, 1.32), 2);
  EXPECT_NEAR(q.stats().max.dp_m, 0.3, 1e-12);
  EXPECT_NEAR(q.stats().max.dv_mps, 1.0, 1e-12);
}

TEST(HandoverJump, AContinuousPairMeasuresZeroAtTheActivation) {
  // Trajectory 2 starts where and as trajectory 1 is at 1.05 (between 1's samples: interpolated).
  const json a = line(1, 0.0, 2.0, {0, 0, 1}, kX, 0.2, 0.5);
  const json b = line(2, 1.05, 2.0, {1.05, 0, 1}, kX, 0.2 + 0.5 * 1.05, 0.5);
  expectJump(handoverJump(a, b, 1.05), 0.0, 0.0, 0.0, 0.0, 0.0);
}

TEST(HandoverJump, ADiscontinuousPairMeasuresEachJumpBeyondTheBounds) {
  // At t = 1: old p = (1, 0, 1), v = (1, 0, 0), a = 0, yaw 0, yaw rate 0; the new one is 3 cm
  // and 4 cm off (5 cm), 0.2 m/s faster, accelerating 0.6 m/s², 0.1 rad turned, turning 0.3 rad/s.
  const json a = line(1, 0.0, 2.0, {0, 0, 1}, kX);
  const json b = line(2, 1.0, 2.0, {1.03, 0.04, 1}, {1.2, 0, 0}, 0.1, 0.3, -1.0, {0, 0.6, 0});
  const HandoverJump j = handoverJump(a, b, 1.0);
  expectJump(j, 0.05, 0.2, 0.6, 0.1, 0.3);
  // #20's bounds (1 cm, 0.05 m/s, 0.5 m/s², 0.02 rad, 0.05 rad/s) are exceeded on every quantity.
  EXPECT_GT(j.dp_m, 0.01);
  EXPECT_GT(j.dv_mps, 0.05);
  EXPECT_GT(j.da_mps2, 0.5);
  EXPECT_GT(j.dyaw_rad, 0.02);
  EXPECT_GT(j.dyaw_rate_radps, 0.05);
}

TEST(HandoverJump, YawIsComparedAsTheAngleBetweenHeadings) {
  // Unwrapped yaws 2 pi apart are the same heading; 3.1 and -3.1 are 2 pi - 6.2 apart.
  const json a = line(1, 0.0, 1.0, {0, 0, 1}, kX, 3.1);
  EXPECT_NEAR(handoverJump(a, line(2, 0.0, 1.0, {0, 0, 1}, kX, 3.1 + 2 * M_PI), 0.0).dyaw_rad, 0.0, 1e-12);
  EXPECT_NEAR(handoverJump(a, line(3, 0.0, 1.0, {0, 0, 1}, kX, -3.1), 0.0).dyaw_rad, 2 * M_PI - 6.2, 1e-12);
}

TEST(SampleTrajectory, InterpolatesBetweenSamplesAndHoldsAtRestAfterTheEnd) {
  const json a = line(1, 0.0, 1.0, {0, 0, 1}, kX, 0.0, 0.5, -1.0, {0.2, 0, 0});
  const Setpoint mid = sampleTrajectory(a, 0.25);
  EXPECT_NEAR(mid.p.x(), 0.25, 1e-12);
  EXPECT_NEAR(mid.yaw, 0.125, 1e-12);
  EXPECT_NEAR(mid.a.x(), 0.2, 1e-12);
  const Setpoint after = sampleTrajectory(a, 5.0);
  EXPECT_NEAR(after.p.x(), 1.0, 1e-12);
  EXPECT_NEAR(after.yaw, 0.5, 1e-12);
  EXPECT_EQ(after.v.norm(), 0.0);
  EXPECT_EQ(after.a.norm(), 0.0);
  EXPECT_EQ(after.yaw_rate, 0.0);
}

}  // namespace
}  // namespace faep::rosbridge
