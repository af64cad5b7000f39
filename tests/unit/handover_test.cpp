// Hand-overs (issue #20): the deltas and maxima a report carries, the late-plan rule, emergency
// braking and the yaw planner's hard start, with hand-checkable numbers.
#include "faep/planner/handover.h"

#include <gtest/gtest.h>

#include <cmath>

#include "faep/heading/yaw_planner.h"
#include "faep/planner/braking.h"

using faep::Vec3;
using namespace faep::planner;

TEST(Handover, DeltaPerQuantityAndWrappedYaw) {
  TrajectoryPoint a, b;
  a.p_W = Vec3(0, 0, 1);
  b.p_W = Vec3(0.03, 0.04, 1);  // 5 cm
  a.v_W = Vec3(1, 0, 0);
  b.v_W = Vec3(1, 0.2, 0);      // 0.2 m/s
  b.a_W = Vec3(0, 0, -0.3);     // 0.3 m/s^2
  a.yaw_rad = 3.1;
  b.yaw_rad = -3.1;             // 2 pi - 6.2 = 0.08319 rad apart, not 6.2
  a.yaw_rate_radps = 0.1;
  b.yaw_rate_radps = -0.05;     // 0.15 rad/s
  const HandoverDelta d = handoverDelta(a, b);
  EXPECT_NEAR(d.dp_m, 0.05, 1e-12);
  EXPECT_NEAR(d.dv_mps, 0.2, 1e-12);
  EXPECT_NEAR(d.da_mps2, 0.3, 1e-12);
  EXPECT_NEAR(d.dyaw_rad, 2 * M_PI - 6.2, 1e-12);
  EXPECT_NEAR(d.dyaw_rate_radps, 0.15, 1e-12);
  EXPECT_FALSE(d.within(HandoverBounds{}));
  // An unwrapped yaw 2 pi further on is the same heading.
  b = a;
  b.yaw_rad += 2 * M_PI;
  EXPECT_TRUE(handoverDelta(a, b).within(HandoverBounds{}));

  HandoverMax m;
  m.add(d);
  HandoverDelta small;
  small.dp_m = 0.2;
  m.add(small);
  EXPECT_EQ(m.count, 2);
  EXPECT_NEAR(m.max.dp_m, 0.2, 1e-12);
  EXPECT_NEAR(m.max.dv_mps, 0.2, 1e-12);
}

TEST(Handover, LatePlanRule) {
  // A plan starting at t = 1 at rest at the origin, ready at t = 1.3.
  PiecewiseTrajectory plan(1.0);
  plan.addSmoothStraight(Vec3(0, 0, 1), Vec3(1, 0, 1), 0.0, 0.0, 2.0);
  TrajectoryPoint hold;
  hold.p_W = Vec3(0, 0, 1);
  EXPECT_EQ(classifyLatePlan(hold, hold, plan, 1.0), LatePlan::kOnTime);
  EXPECT_EQ(classifyLatePlan(hold, hold, plan, 1.3), LatePlan::kShift);  // hovering there: start later
  TrajectoryPoint moving = hold;
  moving.v_W = Vec3(0.5, 0, 0);
  EXPECT_EQ(classifyLatePlan(hold, moving, plan, 1.3), LatePlan::kDrop);
  TrajectoryPoint elsewhere = hold;
  elsewhere.p_W.x() = 0.1;
  EXPECT_EQ(classifyLatePlan(hold, elsewhere, plan, 1.3), LatePlan::kDrop);
  // A plan that continues the trajectory being flown exactly may take over whenever it is ready.
  EXPECT_EQ(classifyLatePlan(plan.sample(1.0), plan.sample(1.8), plan, 1.8), LatePlan::kOnTime);
}

TEST(Handover, SmoothStraightStartsAndEndsWithoutAcceleration) {
  // d = 1 m over T = 2 s: A = 8 d / T^2 = 2 m/s^2 at t = T/4 = 0.5 s, peak speed 2 d / T = 1 m/s at
  // t = 1 s, and zero acceleration at both ends; the yaw turns 0.5 rad on a rest-to-rest cubic.
  PiecewiseTrajectory s(0.0);
  s.addSmoothStraight(Vec3(0, 0, 1), Vec3(1, 0, 1), 0.2, 0.5, 2.0);
  ASSERT_EQ(s.segments().size(), 3u);
  EXPECT_NEAR(s.sample(0).a_W.norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.sample(0.5).a_W.x(), 2.0, 1e-9);
  EXPECT_NEAR(s.sample(1.0).v_W.x(), 1.0, 1e-9);
  EXPECT_NEAR(s.sample(1.0).p_W.x(), 0.5, 1e-9);
  EXPECT_NEAR(s.sample(1.5).a_W.x(), -2.0, 1e-9);
  EXPECT_NEAR(s.sample(1.999999).a_W.norm(), 0.0, 1e-5);
  EXPECT_NEAR(s.sample(2.0).p_W.x(), 1.0, 1e-9);
  EXPECT_NEAR(s.sample(1.0).yaw_rad, 0.45, 1e-9);              // half-way through the turn
  EXPECT_NEAR(s.sample(1.0).yaw_rate_radps, 1.5 * 0.5 / 2, 1e-9);  // peak 1.5 d / T
  EXPECT_NEAR(s.sample(2.0).yaw_rad, 0.7, 1e-9);
}

TEST(Handover, BrakingFromTwoMetresPerSecond) {
  // v0 = 2 m/s along x, a0 = 0, a_max = 2 m/s^2 (jerk 20 m/s^3): the ramp to a_b = -2 lasts
  // T1 = 0.1 s and leaves v1 = 2 - 0.5 * 2 * 0.1 = 1.9 m/s; the fade lasts T2 = 2 * 1.9 / 2 = 1.9 s.
  // Distance: 0.2 - 20 * 0.1^3 / 6 = 0.19667 m, then 1.9^2 / 3 = 1.20333 m: 1.4 m in 2.0 s.
  // Yaw rate 0.5 rad/s with 1.57 rad/s^2: Ty = 1 / 1.57 = 0.63694 s, turning 0.5 Ty / 3 = 0.10616 rad.
  Limits limits;
  limits.yaw_acc_max_radps2 = 1.57;
  TrajectoryPoint s;
  s.p_W = Vec3(1, 2, 1);
  s.v_W = Vec3(2, 0, 0);
  s.yaw_rad = 0.3;
  s.yaw_rate_radps = 0.5;
  const auto brake = brakingTrajectory(s, 10.0, limits);
  EXPECT_NEAR(brake->startTimeS(), 10.0, 1e-12);
  EXPECT_NEAR(brake->durationS(), 2.0, 1e-9);
  EXPECT_TRUE(handoverDelta(s, brake->sample(10.0)).within(HandoverBounds{}));
  EXPECT_NEAR(handoverDelta(s, brake->sample(10.0)).dv_mps, 0.0, 1e-12);
  const TrajectoryPoint end = brake->sample(12.0);
  EXPECT_NEAR(end.p_W.x(), 2.4, 1e-9);
  EXPECT_NEAR(end.p_W.y(), 2.0, 1e-12);
  EXPECT_NEAR(brake->sample(11.999999).v_W.norm(), 0.0, 1e-5);
  EXPECT_NEAR(end.yaw_rad, 0.3 + 0.5 / 1.57 / 3, 1e-9);
  EXPECT_NEAR(brake->sample(10.1).v_W.x(), 1.9, 1e-9);
  double max_acc = 0, max_speed = 0, max_yaw_acc = 0, prev_rate = s.yaw_rate_radps;
  for (double t = 10.0; t <= 12.0; t += 0.001) {
    const TrajectoryPoint p = brake->sample(t);
    max_acc = std::max(max_acc, p.a_W.norm());
    max_speed = std::max(max_speed, p.v_W.norm());
    max_yaw_acc = std::max(max_yaw_acc, std::fabs(p.yaw_rate_radps - prev_rate) / 0.001);
    prev_rate = p.yaw_rate_radps;
  }
  EXPECT_LE(max_acc, 2.0 + 1e-9);
  EXPECT_LE(max_speed, 2.0 + 1e-9);
  EXPECT_LE(max_yaw_acc, 1.57 + 1e-3);
}

TEST(Handover, BrakingWhileAccelerating) {
  // Accelerating at 2 m/s^2 at 1 m/s: the ramp to -2 lasts 4 / 20 = 0.2 s and peaks at
  // 1 + 2^2 / (2 * 20) = 1.1 m/s; every acceleration stays within 2 m/s^2.
  Limits limits;
  TrajectoryPoint s;
  s.v_W = Vec3(0, 1, 0);
  s.a_W = Vec3(0, 2, 0);
  const auto brake = brakingTrajectory(s, 0.0, limits);
  double max_acc = 0, max_speed = 0;
  for (double t = 0; t <= brake->durationS(); t += 0.001) {
    max_acc = std::max(max_acc, brake->sample(t).a_W.norm());
    max_speed = std::max(max_speed, brake->sample(t).v_W.norm());
  }
  EXPECT_LE(max_acc, 2.0 + 1e-9);
  EXPECT_NEAR(max_speed, 1.1, 1e-3);
  EXPECT_NEAR(brake->sample(0).a_W.y(), 2.0, 1e-12);
  EXPECT_LT(brake->sample(brake->durationS() - 1e-6).v_W.norm(), 1e-4);
}

TEST(Handover, BrakingAtRestHolds) {
  TrajectoryPoint s;
  s.p_W = Vec3(1, 1, 1);
  s.yaw_rad = 2.0;
  const auto brake = brakingTrajectory(s, 5.0, Limits{});
  EXPECT_NEAR(brake->durationS(), 0.1, 1e-12);
  EXPECT_TRUE(handoverDelta(s, brake->sample(5.05)).within(HandoverBounds{}));
}

TEST(Handover, YawHardStartKeepsYawAndRate) {
  // FUEL-style heading with look-ahead waypoints that pull the other way right after the start:
  // the soft gamma2 term gave way to them; the hard start keeps yaw 0.3 rad and 0.4 rad/s exactly.
  faep::heading::HeadingConfig cfg;
  std::vector<faep::heading::YawWaypoint> wps{{0.25, -0.5}, {0.5, -0.6}, {0.75, -0.6}};
  const auto plan = faep::heading::planYaw(0.3, -0.6, 3.0, cfg, 0.4, wps);
  ASSERT_TRUE(plan.ok()) << plan.message;
  EXPECT_NEAR(plan.yaw.evaluate(0)(0), 0.3, 1e-9);
  EXPECT_NEAR(plan.yaw.derivative().evaluate(0)(0), 0.4, 1e-9);
  cfg.hard_start = false;
  const auto soft = faep::heading::planYaw(0.3, -0.6, 3.0, cfg, 0.4, wps);
  EXPECT_GT(std::fabs(soft.yaw.derivative().evaluate(0)(0) - 0.4), 0.05);  // what the hard start fixes
  // Stretching to slow a turn keeps the start with the hard start (the rates are divided by 1.2).
  cfg.hard_start = true;
  const auto stretched = faep::heading::stretchYaw(plan.yaw, 1.2, cfg, 0.3, 0.4);
  EXPECT_NEAR(stretched.durationS(), plan.yaw.durationS() * 1.2, 1e-12);
  EXPECT_NEAR(stretched.evaluate(0)(0), 0.3, 1e-9);
  EXPECT_NEAR(stretched.derivative().evaluate(0)(0), 0.4, 1e-9);
}
