// Tests of faep::sim::SimulatedVehicle: predict (the state advance() will reach, without side
// effects, with and without a pending trajectory and with the tracking lag), the queue of pending
// trajectories by activation and trajectories that arrive after their activation.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "faep/planner/trajectory.h"
#include "faep/sim/vehicle.h"

namespace faep::sim {
namespace {

// A straight 3 m rest-to-rest segment along +x over 3 s, starting at t0.
std::shared_ptr<const planner::Trajectory> straight(double t0) {
  auto t = std::make_shared<planner::PiecewiseTrajectory>(t0);
  t->addStraight(Vec3(0, 0, 1), Vec3(3, 0, 1), 0.0, 3.0);
  return t;
}

void expectSameState(const planner::VehicleState& a, const planner::VehicleState& b) {
  EXPECT_EQ(a.p_W, b.p_W);
  EXPECT_EQ(a.v_W, b.v_W);
  EXPECT_EQ(a.a_W, b.a_W);
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  EXPECT_EQ(a.yaw_rate_radps, b.yaw_rate_radps);
  EXPECT_EQ(a.t_s, b.t_s);
}

TEST(SimulatedVehicle, PredictIsTheNextAdvanceAndRecordsNothing) {
  GroundTruth truth(Box3{Vec3(-1, -2, 0), Vec3(5, 2, 2)}, 0.1);
  for (double lag : {0.0, 0.2}) {
    SimConfig sim;
    sim.tracking_lag_s = lag;
    RunReport report;
    const double dt = 0.1;
    SimulatedVehicle vehicle(truth, sim, Vec3(0, 0, 1), 0.0, dt, &report);
    vehicle.advance(0.0);
    // Pending from t = 0.3 s: the prediction switches to it exactly when advance() would.
    vehicle.setPending(straight(0.3), 0.3);
    for (int k = 1; k <= 15; ++k) {
      const size_t flown = report.flown.size();
      const double distance = report.flight_distance_m;
      const planner::VehicleState predicted = vehicle.predict(k * dt);
      EXPECT_EQ(report.flown.size(), flown);  // predict() recorded nothing
      EXPECT_EQ(report.flight_distance_m, distance);
      vehicle.advance(k * dt);
      expectSameState(predicted, vehicle.state());
    }
    // Halfway through the segment (t = 1.8 s, 1.5 s into it) a cubic rest-to-rest profile is at
    // 1.5 m, at its peak speed 1.5 * 3 m / 3 s = 1.5 m/s (perfect tracking).
    if (lag == 0.0) {
      vehicle.advance(1.8);
      EXPECT_NEAR(vehicle.state().p_W.x(), 1.5, 1e-9);
      EXPECT_NEAR(vehicle.state().v_W.x(), 1.5, 1e-9);
    }
  }
}

// predict(times) over several steps is the sequence of advance() calls, across the switch to a
// pending trajectory and with the lag (whose state carries from step to step).
TEST(SimulatedVehicle, PredictSeveralStepsIsTheAdvanceSequence) {
  GroundTruth truth(Box3{Vec3(-1, -2, 0), Vec3(5, 2, 2)}, 0.1);
  for (double lag : {0.0, 0.2}) {
    SimConfig sim;
    sim.tracking_lag_s = lag;
    RunReport report;
    const double dt = 0.1;
    SimulatedVehicle vehicle(truth, sim, Vec3(0, 0, 1), 0.0, dt, &report);
    vehicle.setPending(straight(0.0), 0.0);
    vehicle.advance(0.0);
    vehicle.advance(0.1);
    vehicle.setPending(straight(0.45), 0.45);  // switches between the 4th and 5th predicted step
    std::vector<double> times;
    for (int k = 2; k <= 9; ++k) times.push_back(k * dt);
    const std::vector<planner::VehicleState> predicted = vehicle.predict(times);
    ASSERT_EQ(predicted.size(), times.size());
    EXPECT_TRUE(report.flown.size() == 2u);  // nothing recorded by predict()
    for (size_t i = 0; i < times.size(); ++i) {
      vehicle.advance(times[i]);
      expectSameState(predicted[i], vehicle.state());
    }
  }
}

// A hover at p from t0 on (yaw 0), as a trajectory.
std::shared_ptr<const planner::Trajectory> hover(const Vec3& p, double t0) {
  auto t = std::make_shared<planner::PiecewiseTrajectory>(t0);
  t->addTurn(p, 0.0, 0.0, 10.0);
  return t;
}

// Two trajectories sent before the first is active both fly, each from its own activation (the
// second does not replace the first); one activating no later than a waiting one supersedes it.
TEST(SimulatedVehicle, QueuesPendingTrajectoriesByActivation) {
  GroundTruth truth(Box3{Vec3(-1, -2, 0), Vec3(5, 2, 2)}, 0.1);
  SimConfig sim;
  RunReport report;
  SimulatedVehicle vehicle(truth, sim, Vec3(0, 0, 1), 0.0, 0.1, &report);
  vehicle.advance(0.0);
  vehicle.setPending(hover(Vec3(0, 0, 1), 0.2), 0.2);
  vehicle.setPending(hover(Vec3(0, 0, 1.5), 0.5), 0.5);
  vehicle.advance(0.3);
  EXPECT_DOUBLE_EQ(vehicle.state().p_W.z(), 1.0);  // the first, not yet the second
  vehicle.advance(0.6);
  EXPECT_DOUBLE_EQ(vehicle.state().p_W.z(), 1.5);
  EXPECT_EQ(report.handover_max.count, 2);
  EXPECT_NEAR(report.handover_max.max.dp_m, 0.5, 1e-12);
  vehicle.setPending(hover(Vec3(0, 0, 2), 1.0), 1.0);
  vehicle.setPending(hover(Vec3(0, 0, 1.2), 0.9), 0.9);  // supersedes the one at 1.0
  vehicle.advance(1.1);
  EXPECT_DOUBLE_EQ(vehicle.state().p_W.z(), 1.2);
  EXPECT_EQ(report.late_arrivals, 0);
}

// A trajectory that arrives after its activation stamp: counted in late_arrivals, and the
// hand-over is measured where the vehicle leaves the old one (the time it arrived), not at the
// activation stamp where the two agree.
TEST(SimulatedVehicle, LateArrivalIsCountedAndMeasuredWhereItSwitches) {
  GroundTruth truth(Box3{Vec3(-1, -2, 0), Vec3(5, 2, 2)}, 0.1);
  SimConfig sim;
  RunReport report;
  SimulatedVehicle vehicle(truth, sim, Vec3(0, 0, 1), 0.0, 0.1, &report);
  vehicle.setPending(straight(0.0), 0.0);
  vehicle.advance(0.0);
  vehicle.advance(1.5);  // 1.5 m along at 1.5 m/s (the middle of the cubic profile)
  // Activation 1.0 s, where it agrees with the flown one's position (0.78 m); it then holds there.
  const Vec3 p_at_1 = straight(0.0)->sample(1.0).p_W;
  vehicle.setPending(hover(p_at_1, 1.0), 1.0);
  EXPECT_EQ(report.late_arrivals, 1);
  vehicle.advance(1.6);
  EXPECT_EQ(report.handover_max.count, 2);
  // At 1.5 s the old one is at 1.5 m with 1.5 m/s, the new one holds at 0.78 m.
  EXPECT_NEAR(report.handover_max.max.dp_m, 1.5 - p_at_1.x(), 1e-9);
  EXPECT_NEAR(report.handover_max.max.dv_mps, 1.5, 1e-9);
}

}  // namespace
}  // namespace faep::sim
