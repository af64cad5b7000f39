// PlanningSession's delivery time (live sessions, PlanningSessionConfig::delivery_s) and
// withdrawPending(): a trajectory's activation leaves the vehicle delivery_s to receive it after
// the plan is ready, hand-overs stay continuous, and a withdrawn plan counts as late and is planned
// again. Flies the maze with FAEP through a PlanningSession as `faep explore` does.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "faep/service/planning_session.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/vehicle.h"

namespace faep::sim {
namespace {

struct Flight {
  int plans = 0, withdrawn = 0;
  double min_lead_s = 1e9;  // smallest activation - planning stamp over the plans
  planner::HandoverMax vehicle_handovers;
  int late_plans = 0, late_arrivals = 0;
};

// withdraw_every > 0: every n-th successful plan is withdrawn (as a live server does when it could
// not send it in time).
Flight fly(double delivery_s, int withdraw_every, double seconds) {
  const RunConfig config;
  SceneOptions so;
  so.resolution_m = config.map.resolution_m;
  so.seed = 1;
  Scene scene;
  std::string why;
  EXPECT_TRUE(loadScene("maze", so, &scene, &why)) << why;
  RunOptions ro;
  ro.planner = "faep";
  ro.compute_time = ComputeTimeMode::kZero;
  service::PlanningSessionConfig pc = service::PlanningSessionConfig::FromRun(config, ro, scene.exploration_box);
  pc.delivery_s = delivery_s;
  service::PlanningSession session(pc);
  EXPECT_TRUE(session.init(&why)) << why;
  DepthRendererConfig rc;
  rc.camera = config.sim.camera;
  rc.max_range_m = config.sensing.max_range_m;
  DepthRenderer renderer(scene.truth, rc);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  const double dt = 1.0 / config.sim.camera_rate_hz;
  RunReport report;
  SimulatedVehicle vehicle(scene.truth, config.sim, scene.start_position_W, scene.start_yaw_rad, dt, &report);
  Flight out;
  for (int step = 0; step * dt <= seconds; ++step) {
    const double t = step * dt;
    vehicle.advance(t);
    const Pose T_W_C = sensing::cameraPoseFromBody(vehicle.state().p_W, vehicle.state().yaw_rad, T_B_C);
    session.setState(vehicle.state());
    EXPECT_TRUE(session.integrateDepth(renderer.render(T_W_C, config.sensing.pixel_skip), T_W_C).ok);
    const service::StepResult r = session.step(t);
    if (!r.planned || r.plan.status != planner::PlanStatus::kOk) continue;
    ++out.plans;
    out.min_lead_s = std::min(out.min_lead_s, r.activation_s - t);
    EXPECT_GE(r.activation_s + 1e-9, r.plan.trajectory->startTimeS());
    if (withdraw_every > 0 && out.plans % withdraw_every == 0) {
      EXPECT_TRUE(session.withdrawPending());
      EXPECT_FALSE(session.withdrawPending());  // nothing pending any more
      ++out.withdrawn;
      continue;
    }
    vehicle.setPending(r.plan.trajectory, r.activation_s);
  }
  out.vehicle_handovers = report.handover_max;
  out.late_plans = session.latePlans();
  out.late_arrivals = report.late_arrivals;
  return out;
}

TEST(LiveDelivery, ActivationLeavesTheDeliveryTimeAndHandsOverContinuously) {
  const Flight f = fly(0.1, 0, 12.0);
  EXPECT_GE(f.plans, 5);
  EXPECT_GE(f.min_lead_s, 0.1 - 1e-9);  // never earlier than ready (t + 0) + delivery
  EXPECT_EQ(f.late_arrivals, 0);
  EXPECT_TRUE(f.vehicle_handovers.within(planner::HandoverBounds{})) << f.vehicle_handovers.max.dp_m << " m, "
                                                                     << f.vehicle_handovers.max.dyaw_rad << " rad";
}

TEST(LiveDelivery, WithdrawnPlansCountAsLateAndArePlannedAgain) {
  const Flight f = fly(0.1, 3, 12.0);
  EXPECT_GE(f.withdrawn, 2);
  EXPECT_EQ(f.late_plans, f.withdrawn);
  EXPECT_EQ(f.late_arrivals, 0);
  // The vehicle never flew a withdrawn plan, and the next plan continues the one it flies.
  EXPECT_TRUE(f.vehicle_handovers.within(planner::HandoverBounds{})) << f.vehicle_handovers.max.dp_m << " m";
}

}  // namespace
}  // namespace faep::sim
