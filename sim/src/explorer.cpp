// The simulated exploration loop and its measures (DESIGN.md, "Measures").
#include "faep/sim/explorer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>

#include "faep/service/planning_session.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/vehicle.h"

namespace faep::sim {

using service::PlanningSession;
using service::PlanningSessionConfig;
using service::StepResult;

Explorer::Explorer(const Scene& scene, const RunConfig& config, const RunOptions& options)
    : scene_(scene), config_(config), options_(options) {}

Explorer::~Explorer() = default;

const map::OccupancyMap& Explorer::map() const { return session_->map(); }

bool Explorer::init(std::string* why) {
  if (!config_.IsValid(why)) return false;
  if (!(options_.time_limit_s > 0)) {
    if (why) *why = "time limit " + std::to_string(options_.time_limit_s) + " s must be > 0";
    return false;
  }
  session_ = std::make_unique<PlanningSession>(PlanningSessionConfig::FromRun(config_, options_, scene_.exploration_box));
  if (!session_->init(why)) return false;
  // Coverage counts what a vehicle of this size can reach: its radius plus the map's inflation.
  const ObservableSet set = observableSet(scene_, config_.sim.vehicle_radius_m + config_.map.inflation_m);
  observable_count_ = set.count;
  unreachable_volume_m3_ = set.unreachable_volume_m3;
  std::vector<uint64_t> observable_bits((map().voxelCount() + 63) / 64, 0);
  const Vec3i& n = set.size;
  for (size_t w = 0; w < set.bits.size(); ++w)
    for (uint64_t word = set.bits[w]; word; word &= word - 1) {
      const size_t g = (w << 6) + static_cast<size_t>(__builtin_ctzll(word));
      const Vec3i gi(static_cast<int>(g % n.x()), static_cast<int>((g / n.x()) % n.y()),
                     static_cast<int>(g / (static_cast<size_t>(n.x()) * n.y())));
      const Vec3i idx = map().worldToIndex(scene_.truth.indexToWorld(gi));
      if (!map().isInMap(idx)) continue;
      const size_t lin = map().linearIndex(idx);
      observable_bits[lin >> 6] |= uint64_t{1} << (lin & 63);
    }
  // The map counts the known observable voxels as they change (coverage without a scan).
  session_->setCountedVoxels(std::move(observable_bits));
  return true;
}

double Explorer::coverageRatio() const {
  if (observable_count_ == 0) return 0.0;
  return static_cast<double>(map().knownCountedVoxels()) / observable_count_;
}

RunReport Explorer::run(const ProgressCallback& on_progress) {
  Stopwatch wall;
  RunReport report;
  report.scene = scene_.name;
  report.planner = options_.planner;
  report.seed = options_.seed;
  report.observable_voxels = observable_count_;
  report.unreachable_volume_m3 = unreachable_volume_m3_;
  report.box_volume_m3 = scene_.exploration_box.volume_m3();

  DepthRendererConfig render_config;
  render_config.camera = config_.sim.camera;
  render_config.max_range_m = config_.sensing.max_range_m;
  DepthRenderer renderer(scene_.truth, render_config);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  const double dt = 1.0 / config_.sim.camera_rate_hz;
  StageTimingLog render_timings;
  // The vehicle keeps its own copy of the trajectory being flown (as `faep sim-vehicle` does); the
  // planning session (the same class the server wraps) owns the map, planner and replanning policy.
  SimulatedVehicle vehicle(scene_.truth, config_.sim, scene_.start_position_W, scene_.start_yaw_rad, dt, &report);
  // The worker renders up to kFramesAhead frames ahead (poses predicted from the trajectory being
  // flown), so it keeps working while the main thread plans. It also turns each frame into the
  // rays the map must trace (the part of the integration that reads no voxel): all of it for a
  // frame rendered ahead of the next, the first worker_rows rows of the next one; the main thread
  // prepares the rest, then traces and fuses. worker_rows follows the load: fewer when the main
  // thread had to wait for the worker, more when it did not. Only the timing depends on it.
  constexpr int kFramesAhead = 4;
  const PlanningSession& session = *session_;
  std::atomic<int> worker_rows{config_.sim.camera.height_px / config_.sensing.pixel_skip / 2};
  AheadRenderer ahead_renderer(
      renderer, config_.sensing.pixel_skip, config_.sim.render_ahead,
      [&session, &worker_rows](const sensing::DepthImage& frame, const Pose& pose, map::PreparedDepth* out, bool next) {
        session.prepareDepth(frame, pose, out, next ? worker_rows.load(std::memory_order_relaxed) : -1);
      },
      kFramesAhead);
  // Camera poses of the next frames as the vehicle would fly them with no new trajectory.
  auto requestAhead = [&](int step) {
    std::vector<double> times;
    for (int k = 1; k <= kFramesAhead && (step + k) * dt <= options_.time_limit_s; ++k) times.push_back((step + k) * dt);
    std::vector<Pose> poses;
    for (const planner::VehicleState& s : vehicle.predict(times))
      poses.push_back(sensing::cameraPoseFromBody(s.p_W, s.yaw_rad, T_B_C));
    ahead_renderer.request(poses);
  };
  map::PreparedDepth prepared;
  int frames_ahead = 0;

  double next_progress_s = 0.0;
  report.termination = "time_limit";

  auto sampleProgress = [&](double t) {
    ProgressSample s;
    s.t_s = t;
    s.explored_volume_m3 = map().exploredVolumeM3();
    s.coverage_ratio = coverageRatio();
    s.frontiers = session_->planner().frontierCount();
    report.progress.push_back(s);
    if (on_progress) on_progress(s);
  };

  int step = 0;
  double t = 0.0;
  for (;; ++step) {
    t = step * dt;
    if (t > options_.time_limit_s) {
      t = options_.time_limit_s;
      break;
    }
    // 1-2. Vehicle: switch to a pending trajectory once it is active, track the command, measure.
    vehicle.advance(t);
    const planner::VehicleState& state = vehicle.state();

    // 3. Sense and map (odometry, then the frame, as a vehicle would send them).
    session_->setState(state);
    const Pose T_W_C = sensing::cameraPoseFromBody(state.p_W, state.yaw_rad, T_B_C);
    double render_ms = 0.0;
    bool ahead = false;
    double prepare_ms = 0.0;
    bool waited = false;
    const sensing::DepthImage depth = ahead_renderer.take(T_W_C, &render_ms, &ahead, &prepared, &prepare_ms, &waited);
    render_timings.add("render", render_ms);
    render_timings.add("integrate_prepare", prepare_ms);
    // A frame the worker prepared only in part: give it more rows unless the caller had to wait.
    if (ahead && (waited || !prepared.complete())) {
      constexpr int kRowStep = 2;
      const int rows = std::clamp(worker_rows.load(std::memory_order_relaxed) + (waited ? -kRowStep : kRowStep), 0,
                                  prepared.rows_total);
      worker_rows.store(rows, std::memory_order_relaxed);
    }
    frames_ahead += ahead ? 1 : 0;
    // The next frames render while this one is integrated and the policy runs; they are used when
    // no new trajectory takes over before then (otherwise they are rendered again).
    requestAhead(step);
    session_->integratePrepared(depth, &prepared);
    ++report.frames_integrated;
    if (t >= next_progress_s) {
      sampleProgress(t);
      next_progress_s += config_.sim.progress_interval_s;
    }

    // 4. The replanning policy.
    const StepResult r = session_->step(t);
    if (on_step_) on_step_(StepView{t, *session_, r, T_W_C, report.progress.back()});
    if (r.planned && r.plan.status == planner::PlanStatus::kOk && !r.dropped_late) {
      vehicle.setPending(r.plan.trajectory, r.activation_s);
      requestAhead(step);  // the frames after the switch change
    }
    if (!r.termination.empty()) {
      report.termination = r.termination;
      report.termination_detail = r.termination_detail;
      break;
    }
  }
  report.exploration_time_s = t;
  vehicle.finish(t);
  sampleProgress(t);
  report.explored_volume_m3 = map().exploredVolumeM3();
  report.coverage_ratio = coverageRatio();
  report.frames_rendered_ahead = frames_ahead;
  report.replans = session_->replans();
  report.plan_failures = session_->planFailures();
  report.late_plans = session_->latePlans();
  StageTimingLog timings = session_->timings();
  timings.merge(render_timings);
  report.stage_ms = timings.summary();
  report.wall_time_s = wall.elapsedMs() / 1000.0;
  report.realtime_factor = report.wall_time_s > 0 ? report.exploration_time_s / report.wall_time_s : 0.0;
  return report;
}

}  // namespace faep::sim
