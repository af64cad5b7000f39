// `faep sim-vehicle`: the simulated vehicle of `faep explore` flown through a faep/1 server. The
// loop is Explorer::run's (sim/src/explorer.cpp) step for step; the map + planner side is the
// remote session (lockstep: each frame's reply arrives before the next frame), so with the same
// planner, seed and compute time the report is the same as in-process (wall times aside).
// With --mode live the vehicle flies in real time (one frame per camera period of wall time) and
// takes each trajectory notification as it comes, since live sessions plan beside ingestion and
// frame replies carry no plan; the end of the exploration comes as a `finished` status.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <map>
#include <thread>

#include "commands.h"
#include "faep/client/client.h"
#include "faep/proto/config_json.h"
#include "faep/proto/depth_codec.h"
#include "faep/proto/messages.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/vehicle.h"
#include "option_checks.h"
#include "report_files.h"
#include "run_setup.h"

namespace faep::cli {
namespace {

struct SimVehicleArgs {
  std::string connect = "127.0.0.1:7447";
  std::string scene = "office";
  std::string planner = "classic";
  uint64_t seed = 1;
  std::string out = "out/sim-vehicle";
  double time_limit_s = 600.0;
  std::string compute_time = "zero";
  std::string config;
  std::string mode = "lockstep";
  std::string token;
  // On a lost connection, reconnect and session.resume for up to this long (s; 0: fail at once).
  double reconnect_s = 0.0;
  // Wire encoding of the depth frames: 16UC1 (raw) or 16UC1+zstd (lossless, faep/1.1).
  std::string depth_encoding = "16UC1";
  // full: the camera's frame; decimated: the frame the server advertises (session.create's
  // result.frame: every pixel_skip-th column and row), a quarter of the bytes at pixel_skip 2.
  std::string frame = "full";
  // sampled: render only the pixels the map uses (the rest 0); all: every pixel, as a real camera.
  std::string camera_pixels = "sampled";
};

// The frame of session.create's result.frame from a full one: pixel (i, j) = full (i * skip, j * skip).
sensing::DepthImage decimate(const sensing::DepthImage& full, int skip, int width_px, int height_px) {
  sensing::DepthImage d = sensing::DepthImage::Make(width_px, height_px, full.encoding);
  const size_t bpp = full.bytesPerPixel();
  for (int j = 0; j < height_px; ++j)
    for (int i = 0; i < width_px; ++i)
      std::memcpy(&d.data[(static_cast<size_t>(j) * width_px + i) * bpp],
                  &full.data[(static_cast<size_t>(j) * skip * full.width_px + static_cast<size_t>(i) * skip) * bpp], bpp);
  return d;
}

proto::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

void runSimVehicle(const SimVehicleArgs& args) {
  using proto::json;
  const sim::RunConfig config = loadRunConfig(args.config);
  sim::RunOptions options;
  options.planner = args.planner;
  options.seed = args.seed;
  options.time_limit_s = args.time_limit_s;
  parseComputeTime(args.compute_time, &options);
  const auto known = planner::plannerNames();
  if (std::find(known.begin(), known.end(), args.planner) == known.end()) {
    std::string names;
    for (const auto& n : known) names += (names.empty() ? "" : ", ") + n;
    throw CommandError("--planner '" + args.planner + "': unknown planner; known: " + names);
  }
  proto::DepthWireEncoding wire;
  if (!proto::parseDepthEncoding(args.depth_encoding, &wire) || wire.pixels != sensing::DepthEncoding::k16UC1)
    throw CommandError("--depth-encoding '" + args.depth_encoding + "' must be 16UC1 or 16UC1+zstd");
  // --connect A[,B...]: a fleet's servers; the first that answers takes the session, and after a
  // lost connection the vehicle resumes it on whichever answers (cycling through the list).
  std::vector<std::pair<std::string, uint16_t>> servers;
  for (size_t from = 0; from <= args.connect.size();) {
    const size_t comma = std::min(args.connect.find(',', from), args.connect.size());
    std::string host;
    uint16_t port = 0;
    parseAddress("--connect", args.connect.substr(from, comma - from), 1, &host, &port);
    servers.emplace_back(host, port);
    from = comma + 1;
  }
  std::string why;
  const sim::Scene scene = loadSceneOrThrow(args.scene, config, args.seed);

  // From here on a failure is the server's or the connection's (exit 1), not the command line's.
  client::Client cl;
  size_t server_index = 0;
  for (;; ++server_index) {
    if (server_index == servers.size()) throw CommandError(why, kExitFailure);
    std::string w;
    if (cl.connect(servers[server_index].first, servers[server_index].second, &w, args.token)) break;
    why += (why.empty() ? "" : "; ") + w;
  }

  json create = {{"config", proto::configToJson(config)},
                 {"planner", args.planner},
                 {"mode", args.mode},
                 {"exploration_box", proto::boxToJson(scene.exploration_box)},
                 {"camera", proto::cameraToJson(config.sim.camera)},
                 {"body_to_camera", proto::poseToJson(sensing::defaultBodyToCamera(), true)},
                 {"sample_rate_hz", 20.0}};
  if (options.compute_time == sim::ComputeTimeMode::kZero) create["compute_time"] = "zero";
  if (options.compute_time == sim::ComputeTimeMode::kMeasured) create["compute_time"] = "measured";
  if (options.compute_time == sim::ComputeTimeMode::kFixed) create["compute_time"] = options.compute_time_fixed_s;
  json created;
  if (!cl.callOk("session.create", create, &created, &why)) throw CommandError(why, kExitFailure);
  const std::string sid = created["session"];
  const std::string secret = created.value("secret", "");  // for session.resume after a lost connection
  const bool decimated = args.frame == "decimated";
  const json frame_spec = created.value("frame", json());
  if (decimated && !(frame_spec.is_object() && frame_spec.contains("width") && frame_spec.contains("pixel_skip")))
    throw CommandError("--frame decimated: the server's session.create result has no `frame` (an older server?)",
                       kExitFailure);
  if (!cl.callOk("explore.start", {{"session", sid}}, nullptr, &why)) throw CommandError(why, kExitFailure);
  // The vehicle's own copy of the map, fed the same frames: coverage needs the ground truth,
  // which only the simulator has, and the report's map.bt comes from it.
  map::OccupancyMap mirror(config.map, scene.exploration_box);
  std::vector<Vec3i> observable_idx;
  // The same observable set as faep explore (clearance: vehicle radius + inflation).
  const sim::ObservableSet observable = sim::observableSet(scene, config.sim.vehicle_radius_m + config.map.inflation_m);
  for (const Vec3& p : sim::observableCentres(scene.truth, observable)) observable_idx.push_back(mirror.worldToIndex(p));
  auto coverageRatio = [&] {
    if (observable_idx.empty()) return 0.0;
    size_t known = 0;
    for (const Vec3i& idx : observable_idx) known += mirror.isKnown(idx) ? 1 : 0;
    return static_cast<double>(known) / observable_idx.size();
  };

  Stopwatch wall;
  sim::RunReport report;
  report.scene = scene.name;
  report.planner = options.planner;
  report.seed = options.seed;
  report.observable_voxels = observable_idx.size();
  report.unreachable_volume_m3 = observable.unreachable_volume_m3;
  report.box_volume_m3 = scene.exploration_box.volume_m3();
  sim::DepthRendererConfig render_config;
  render_config.camera = config.sim.camera;
  render_config.max_range_m = config.sensing.max_range_m;
  sim::DepthRenderer renderer(scene.truth, render_config);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  const double dt = 1.0 / config.sim.camera_rate_hz;
  StageTimingLog timings, wire_timings;
  std::map<int64_t, std::shared_ptr<const planner::Trajectory>> received;

  sim::SimulatedVehicle vehicle(scene.truth, config.sim, scene.start_position_W, scene.start_yaw_rad, dt, &report);
  double next_progress_s = 0.0;
  report.termination = "time_limit";
  double last_volume = 0.0;
  int last_frontiers = 0;
  const bool tty = isatty(fileno(stderr));
  const bool live = args.mode == "live";
  bool live_finished = false;
  json last_read;  // live: odometry's trajectory_received (the newest trajectory read, and when)

  auto sampleProgress = [&](double t, double volume, int frontiers) {
    sim::ProgressSample s;
    s.t_s = t;
    s.explored_volume_m3 = volume;
    s.coverage_ratio = coverageRatio();
    s.frontiers = frontiers;
    report.progress.push_back(s);
    if (tty) {
      std::fprintf(stderr, "\r[%s/%s via %s] t=%6.1f s  explored %7.1f m3  coverage %5.1f %%  frontiers %3d ",
                   scene.name.c_str(), args.planner.c_str(), sid.c_str(), t, volume, 100.0 * s.coverage_ratio, frontiers);
      std::fflush(stderr);
    }
  };
  auto drainNotifications = [&] {
    while (!cl.pending().empty()) {
      client::Message m = std::move(cl.pending().front());
      cl.pending().pop_front();
      if (m.msg.value("method", "") == "trajectory") {
        std::string w;
        auto traj = proto::trajectoryFromJson(m.msg["params"], &w);
        if (!traj) throw CommandError("trajectory notification: " + w, kExitFailure);
        received[m.msg["params"]["id"].get<int64_t>()] = traj;
        if (live) {
          vehicle.setPending(traj, m.msg["params"]["activation_stamp"].get<double>());
          ++report.replans;
          // Read when the vehicle had flown up to its current time: the next odometry says so.
          last_read = {{"id", m.msg["params"]["id"]}, {"stamp", vehicle.state().t_s}};
        }
      } else if (live && m.msg.value("method", "") == "status" && m.msg["params"].value("state", "") == "finished") {
        const json& p = m.msg["params"];
        report.termination = p["termination"].get<std::string>();
        report.termination_detail = p["termination_detail"].is_string() ? p["termination_detail"].get<std::string>() : "";
        live_finished = true;
      } else if (m.isError()) {
        throw CommandError("server error: " + m.msg["error"].dump(), kExitFailure);
      }
    }
  };

  // Crash-safe servers (--state-dir): after a lost connection, connect again and take the session
  // over; the frame in flight is sent again.
  int reconnects = 0;
  json failovers = json::array();  // per reconnect: where, wall time lost, frames and flight lost
  auto reconnect = [&](const std::string& lost) {
    if (!(args.reconnect_s > 0)) throw CommandError(lost, kExitFailure);
    std::fprintf(stderr, "sim-vehicle: connection lost (%s); reconnecting to %s\n", lost.c_str(), args.connect.c_str());
    client::ResumedSession res;
    std::string w;
    const auto lost_at = std::chrono::steady_clock::now();
    const auto deadline = lost_at + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(args.reconnect_s));
    for (;;) {
      server_index = (server_index + (servers.size() > 1 ? 1 : 0)) % servers.size();
      const auto& [h, p] = servers[server_index];
      if (cl.reconnectAndResume(h, p, args.token, sid, secret, 0.0, &res, &w)) break;
      if (std::chrono::steady_clock::now() >= deadline)
        throw CommandError("could not resume " + sid + " within " + std::to_string(args.reconnect_s) + " s: " + w,
                           kExitFailure);
      std::this_thread::sleep_for(std::chrono::milliseconds(servers.size() > 1 ? 50 : 200));
    }
    ++reconnects;
    last_read = json();  // ids of the server that was lost are not reported to the new one
    failovers.push_back({{"server", servers[server_index].first + ":" + std::to_string(servers[server_index].second)},
                         {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - lost_at).count()},
                         // The frame in flight may have reached the server's last snapshot: nothing lost.
                         {"frames_lost", std::max(0, report.frames_integrated - res.frames)},
                         {"flight_s_lost", std::max(0.0, vehicle.state().t_s - res.last_stamp_s)},
                         {"at_flight_s", vehicle.state().t_s}});
    std::fprintf(stderr,
                 "sim-vehicle: resumed %s: the server has %d frames up to stamp %.2f s; the vehicle had sent %d "
                 "frames up to %.2f s (lost: %d frames, %.2f s of simulated flight)\n",
                 sid.c_str(), res.frames, res.last_stamp_s, report.frames_integrated, vehicle.state().t_s,
                 report.frames_integrated - res.frames, vehicle.state().t_s - res.last_stamp_s);
  };

  int step = 0;
  double t = 0.0;
  size_t depth_bytes_sent = 0;  // depth payload on the wire (after --depth-encoding)
  const auto live_start = std::chrono::steady_clock::now();
  for (;; ++step) {
    if (live_finished) break;
    t = step * dt;
    if (t > options.time_limit_s) {
      t = options.time_limit_s;
      break;
    }
    if (live) {
      std::this_thread::sleep_until(live_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                     std::chrono::duration<double>(t)));
      // Trajectories that came while the vehicle waited take over at this step, not the next.
      if (!cl.poll(&why)) reconnect(why);
      drainNotifications();
    }
    vehicle.advance(t);
    const planner::VehicleState& state = vehicle.state();

    // Sense; the server maps and plans.
    const Pose T_W_C = sensing::cameraPoseFromBody(state.p_W, state.yaw_rad, T_B_C);
    Stopwatch sw;
    const sensing::DepthImage depth = renderer.render(T_W_C, args.camera_pixels == "all" ? 1 : config.sensing.pixel_skip);
    const double render_ms = sw.elapsedMs();
    sw.restart();
    const sensing::DepthImage sent = decimated ? decimate(depth, frame_spec["pixel_skip"].get<int>(), frame_spec["width"].get<int>(),
                                                          frame_spec["height"].get<int>())
                                               : sensing::DepthImage();
    const sensing::DepthImage& wire_image = decimated ? sent : depth;
    json odom = {{"session", sid},       {"stamp", t},           {"position", vec(state.p_W)},
                 {"velocity", vec(state.v_W)}, {"acceleration", vec(state.a_W)}, {"yaw", state.yaw_rad},
                 {"yaw_rate", state.yaw_rate_radps}};
    if (!last_read.is_null()) odom["trajectory_received"] = last_read;
    json fp = {{"session", sid},
               {"stamp", t},
               {"pose", proto::poseToJson(T_W_C, /*as_matrix=*/true)},  // lossless: same map as in-process
               {"encoding", args.depth_encoding},
               {"width", wire_image.width_px},
               {"height", wire_image.height_px}};
    client::Message reply;
    const std::string depth_bytes =
        wire.zstd ? proto::compressDepth(wire_image) : std::string(wire_image.data.begin(), wire_image.data.end());
    const double encode_ms = sw.elapsedMs();  // decimation + compression (or the copy of a raw frame)
    depth_bytes_sent += depth_bytes.size();
    while (!cl.notify("odometry", odom, &why) || !cl.call("frame.depth", fp, &reply, &why, depth_bytes)) reconnect(why);
    if (reply.isError()) throw CommandError("frame.depth: " + reply.msg["error"].dump(), kExitFailure);
    mirror.integrateDepth(depth, config.sim.camera, T_W_C, config.sensing);
    ++report.frames_integrated;
    drainNotifications();
    const json& r = reply.msg["result"];
    StageTimes frame_times;
    for (auto it = r["stage_ms"].begin(); it != r["stage_ms"].end(); ++it) frame_times[it.key()] = it.value();
    frame_times["render"] = render_ms;
    // The wire's own stages go to wire.json: report.json stays the one of faep explore.
    wire_timings.add("encode", encode_ms);
    if (frame_times.count("decode")) wire_timings.add("decode", frame_times["decode"]);
    if (frame_times.count("decode")) wire_timings.add("decode_integrate", frame_times["decode"] + frame_times["integrate"]);
    frame_times.erase("decode");
    timings.add(frame_times);
    last_volume = r["explored_volume_m3"].get<double>();
    last_frontiers = r["frontier_count"].get<int>();
    if (t >= next_progress_s) {
      sampleProgress(t, last_volume, last_frontiers);
      next_progress_s += config.sim.progress_interval_s;
    }

    if (r["plan"].is_null()) continue;  // always so in live mode (see the top of this file)
    const json& plan = r["plan"];
    StageTimes plan_times;
    for (auto it = plan["stage_ms"].begin(); it != plan["stage_ms"].end(); ++it) plan_times[it.key()] = it.value();
    timings.add(plan_times);
    const std::string status = plan["status"];
    if (!plan["trajectory_id"].is_null()) {
      auto it = received.find(plan["trajectory_id"].get<int64_t>());
      if (it == received.end()) throw CommandError("reply names a trajectory that was never sent", kExitFailure);
      vehicle.setPending(it->second, plan["activation_stamp"].get<double>());
      ++report.replans;
      continue;
    }
    if (status == "late") {  // dropped by the server's policy (never sent): it plans again
      ++report.late_plans;
      continue;
    }
    const std::string term = r["termination"].is_null() ? "" : r["termination"].get<std::string>();
    if (term == "no_frontier") {
      report.termination = "no_frontier";
      report.termination_detail = plan["message"];
      break;
    }
    ++report.plan_failures;
    if (term == "stuck") {
      report.termination = "stuck";
      report.termination_detail = plan["message"];
      break;
    }
  }
  json stats;
  if (!cl.callOk("stats", {{"session", sid}}, &stats, &why)) {
    reconnect(why);
    if (!cl.callOk("stats", {{"session", sid}}, &stats, &why)) throw CommandError(why, kExitFailure);
  }
  if (live) report.plan_failures = stats["plan_failures"].get<int>();
  report.exploration_time_s = t;
  vehicle.finish(t);
  sampleProgress(t, stats["explored_volume_m3"].get<double>(), stats["frontier_count"].get<int>());
  if (tty) std::fprintf(stderr, "\n");
  report.explored_volume_m3 = stats["explored_volume_m3"].get<double>();
  report.coverage_ratio = coverageRatio();
  report.stage_ms = timings.summary();
  report.wall_time_s = wall.elapsedMs() / 1000.0;
  report.realtime_factor = report.wall_time_s > 0 ? report.exploration_time_s / report.wall_time_s : 0.0;
  cl.callOk("session.close", {{"session", sid}}, nullptr, &why);
  cl.close();
  writeRunFiles(args.out, report, mirror, proto::configToJson(config).dump());
  if (reconnects > 0) std::ofstream(args.out + "/reconnects.json") << failovers.dump(2) << "\n";
  // What the stream cost: payload bytes, the wire stages per frame, and the server's session stats
  // (bytes_in / bytes_out) just before the close.
  const json wire_report = {{"depth_encoding", args.depth_encoding}, {"frame", args.frame},
                            {"camera_pixels", args.camera_pixels}, {"depth_bytes_sent", depth_bytes_sent},
                            {"frames", report.frames_integrated}, {"exploration_time_s", t},
                            {"stage_ms", proto::stageStatsToJson(wire_timings.summary())}, {"session_stats", stats}};
  std::ofstream(args.out + "/wire.json") << wire_report.dump(2) << "\n";
  std::printf("depth frames: %zu bytes as %s (%.0f bytes per simulated second)\n", depth_bytes_sent,
              args.depth_encoding.c_str(), t > 0 ? depth_bytes_sent / t : 0.0);
  std::printf("%s via %s: %s after %.1f s, %.1f m flown, coverage %.3f, %d collisions, %d reconnects; report: %s/report.json\n",
              scene.name.c_str(), args.connect.c_str(), report.termination.c_str(), report.exploration_time_s,
              report.flight_distance_m, report.coverage_ratio, report.collisions, reconnects, args.out.c_str());
}

void setupSimVehicle(CLI::App& app) {
  auto args = std::make_shared<SimVehicleArgs>();
  auto* sub = app.add_subcommand("sim-vehicle", "Fly the simulated vehicle through a faep/1 server and write its report");
  sub->add_option("--connect", args->connect, "Server HOST:PORT, or HOST:PORT,HOST:PORT,... of servers sharing a state dir (the next one is tried after a lost connection)")->capture_default_str();
  sub->add_option("--scene", args->scene, "Built-in scene (office, outdoor, maze, city) or a scene path")->capture_default_str();
  sub->add_option("--planner", args->planner, "Planner of the remote session")->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the procedural scene")
      ->capture_default_str()
      ->check(integerIn(0, kMaxSeed));
  sub->add_option("--out", args->out, "Output folder")->capture_default_str();
  sub->add_option("--time-limit-s", args->time_limit_s, "Simulated time limit (s)")
      ->capture_default_str()
      ->check(numberIn(0, kMaxSimTimeS, true));
  sub->add_option("--compute-time", args->compute_time, "Planning latency charged: measured, zero or seconds")
      ->capture_default_str();
  sub->add_option("--config", args->config, "JSON configuration override (see faep config --dump)");
  sub->add_option("--mode", args->mode, "Session mode: lockstep or live (flies in real time)")
      ->capture_default_str()
      ->check(CLI::IsMember({"lockstep", "live"}));
  sub->add_option("--token", args->token, "Token for the server's hello");
  sub->add_option("--reconnect-s", args->reconnect_s,
                  "After a lost connection, reconnect and session.resume for up to this long (0: fail)")
      ->capture_default_str()
      ->check(numberIn(0, 3600));
  sub->add_option("--depth-encoding", args->depth_encoding,
                  "Depth frames on the wire: 16UC1 (raw) or 16UC1+zstd (lossless compressed)")
      ->capture_default_str()
      ->check(CLI::IsMember({"16UC1", "16UC1+zstd"}));
  sub->add_option("--frame", args->frame,
                  "full: the camera's frames; decimated: the frame the server advertises (session.create result.frame)")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "decimated"}));
  sub->add_option("--camera-pixels", args->camera_pixels,
                  "sampled: render only the pixels sensing.pixel_skip uses (the rest 0); all: every pixel, as a camera")
      ->capture_default_str()
      ->check(CLI::IsMember({"sampled", "all"}));
  sub->callback([args] { runSimVehicle(*args); });
}

}  // namespace

FAEP_COMMAND(sim_vehicle, setupSimVehicle);

}  // namespace faep::cli
