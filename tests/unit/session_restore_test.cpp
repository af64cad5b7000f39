// A crash-safe server session restored mid-exploration (tests/integration/crash_restore_test.cpp
// without the server, the sockets and the timing): the maze is flown through a PlanningSession as
// `faep sim-vehicle --compute-time zero` drives a lockstep session; after frame S a snapshot is
// taken (the policy and the map, as the server writes them); after frame K >= S the session is
// lost, a fresh one is restored from the snapshot and takes the frames from K + 1 on (frames
// S + 1 .. K are lost, as those sent between the last snapshot and a SIGKILL), while the vehicle
// flies on with the trajectory it had. The exploration must still finish.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <memory>
#include <string>
#include <vector>

#include "faep/map/map_snapshot.h"
#include "faep/service/planning_session.h"
#include "faep/service/snapshot.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/vehicle.h"

namespace faep::sim {
namespace {

using service::PlanningSession;
using service::PlanningSessionConfig;
using service::PolicySnapshot;
using service::StepResult;

struct Outcome {
  std::string termination = "time_limit";
  double coverage = 0.0;
  int frames = 0;
  int collisions = 0;
  planner::HandoverMax handover;
};

// snapshot_after < 0: no crash.
Outcome flyMaze(int snapshot_after, int lost_after) {
  const RunConfig config;
  SceneOptions so;
  so.resolution_m = config.map.resolution_m;
  so.seed = 1;
  Scene scene;
  std::string why;
  EXPECT_TRUE(loadScene("maze", so, &scene, &why)) << why;
  RunOptions ro;
  ro.planner = "classic";
  ro.compute_time = ComputeTimeMode::kZero;
  const PlanningSessionConfig pc = PlanningSessionConfig::FromRun(config, ro, scene.exploration_box);
  auto session = std::make_unique<PlanningSession>(pc);
  EXPECT_TRUE(session->init(&why)) << why;
  // The vehicle's own map gets every frame (coverage is measured on it, as sim-vehicle does).
  map::OccupancyMap mirror(config.map, scene.exploration_box);

  DepthRendererConfig rc;
  rc.camera = config.sim.camera;
  rc.max_range_m = config.sensing.max_range_m;
  DepthRenderer renderer(scene.truth, rc);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  const double dt = 1.0 / config.sim.camera_rate_hz;
  RunReport report;
  SimulatedVehicle vehicle(scene.truth, config.sim, scene.start_position_W, scene.start_yaw_rad, dt, &report);
  PolicySnapshot snapshot_policy;
  std::string snapshot_map;
  Outcome out;
  for (int step = 0;; ++step) {
    const double t = step * dt;
    if (t > 300.0) break;
    vehicle.advance(t);
    const planner::VehicleState& state = vehicle.state();
    const Pose T_W_C = sensing::cameraPoseFromBody(state.p_W, state.yaw_rad, T_B_C);
    const sensing::DepthImage depth = renderer.render(T_W_C, config.sensing.pixel_skip);
    if (snapshot_after >= 0 && out.frames == lost_after) {
      auto restored = std::make_unique<PlanningSession>(pc);
      EXPECT_TRUE(restored->init(&why)) << why;
      EXPECT_TRUE(restored->restore(snapshot_policy, snapshot_map, &why)) << why;
      session = std::move(restored);
    }
    session->setState(state);
    EXPECT_TRUE(session->integrateDepth(depth, T_W_C).ok);
    mirror.integrateDepth(depth, config.sim.camera, T_W_C, config.sensing);
    ++out.frames;
    const StepResult r = session->step(t);
    if (out.frames == snapshot_after) {
      snapshot_policy = session->policySnapshot();
      snapshot_map = map::serializeMapSnapshot(session->map());
    }
    if (r.planned && r.plan.status == planner::PlanStatus::kOk) vehicle.setPending(r.plan.trajectory, r.activation_s);
    if (!r.termination.empty()) {
      out.termination = r.termination;
      break;
    }
  }
  const std::vector<Vec3> observable = observableVoxels(scene);
  size_t known = 0;
  for (const Vec3& p : observable) known += mirror.isKnown(mirror.worldToIndex(p)) ? 1 : 0;
  out.coverage = static_cast<double>(known) / observable.size();
  out.collisions = report.collisions;
  out.handover = report.handover_max;
  return out;
}

// The two kill points below are those of two CrashRestore failures (server snapshot after frame
// 703, vehicle at frame 710; 734 and 735): there the classic planner ended as no_frontier at
// coverage 0.725421 and 0.725452; this loop gave the same two numbers before the fix. Its last
// cluster kept a viewpoint that an obstacle seen after the cluster was made had put inside the
// inflation; that viewpoint was the planner's pick (the first one farther than 0.75 m), A* found
// it blocked three plans in a row and the cluster, reachable through its other viewpoints, was
// set aside.
// The third (snapshot and restore after frame 743, CrashRestore on a fresh clone) ended
// no_frontier with one collision: the restored flight stopped next to a wall, A*'s start escape
// let the next path run along the wall inside its inflation, the classic planner found that
// path unsafe at once and braked, and each brake-and-replan crept closer until the vehicle
// touched the wall. The escape now leads only outwards and the planner accepts such an escape.
TEST(SnapshotFiles, SessionIdOfAPathIsTheInverseOfSnapshotPath) {
  EXPECT_EQ(service::snapshotPath("/d", "abc"), "/d/session-abc.snap");
  EXPECT_EQ(service::sessionOfSnapshotPath(service::snapshotPath("/var/x", "0f3e")), "0f3e");
  for (const char* not_one : {"/d/session-.snap", "/d/session-a.snap.tmp", "/d/other-a.snap", "/d/session-a.sna", "x"})
    EXPECT_EQ(service::sessionOfSnapshotPath(not_one), "") << not_one;
}

// A partial snapshot may be a write in progress (the keeper thread, another fleet server): only an
// old one is a crash's leftover. Deleting a fresh one made that write fail (CrashRestore, 2026-12-17).
TEST(SnapshotFiles, ListingRemovesOnlyStalePartialSnapshots) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("faep_snapfiles_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"session-a.snap", "session-b.snap.tmp", "session-c.snap.tmp", "notes.tmp"})
    std::ofstream(dir / f) << "x";
  fs::last_write_time(dir / "session-c.snap.tmp", fs::file_time_type::clock::now() - std::chrono::hours(1));
  std::vector<std::string> files;
  std::string why;
  ASSERT_TRUE(service::listSnapshots(dir.string(), &files, &why)) << why;
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(service::sessionOfSnapshotPath(files[0]), "a");
  EXPECT_TRUE(fs::exists(dir / "session-b.snap.tmp"));  // fresh: maybe being written
  EXPECT_FALSE(fs::exists(dir / "session-c.snap.tmp"));  // an hour old: a crash's
  EXPECT_TRUE(fs::exists(dir / "notes.tmp"));            // not ours
  fs::remove_all(dir);
}

TEST(SessionRestore, MazeExplorationRestoredMidFlightFinishes) {
  const std::pair<int, int> crashes[] = {{703, 710}, {734, 735}, {743, 743}};
  for (const auto& [snapshot_after, lost_after] : crashes) {
    const Outcome o = flyMaze(snapshot_after, lost_after);
    EXPECT_EQ(o.termination, "no_frontier") << snapshot_after << " -> " << lost_after;
    EXPECT_GE(o.coverage, 0.95) << "snapshot after frame " << snapshot_after << ", restored after frame "
                                << lost_after << ": ended after " << o.frames << " frames";
    EXPECT_EQ(o.collisions, 0) << snapshot_after << " -> " << lost_after;
    // The restored session knows no trajectory: its first plan (classic: a stop) starts from the
    // measured state carried forward by the 0.1 s start offset at constant acceleration and yaw
    // rate, so the hand-over there is continuous but for the yaw acceleration the odometry does
    // not carry: the yaw rate may differ by up to yaw_acc_max x 0.1 s.
    const planner::HandoverDelta& d = o.handover.max;
    planner::HandoverBounds b;
    b.dyaw_rate_radps = planner::Limits{}.yaw_acc_max_radps2 * 0.1;
    EXPECT_TRUE(o.handover.within(b)) << snapshot_after << " -> " << lost_after << ": dp " << d.dp_m << " dv " << d.dv_mps
                                      << " da " << d.da_mps2 << " dyaw " << d.dyaw_rad << " dyaw rate " << d.dyaw_rate_radps;
  }
}

}  // namespace
}  // namespace faep::sim
