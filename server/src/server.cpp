// The faep/1 server: Asio acceptor and connections (one strand each), framing, dispatch, session
// workers (one thread each, so a busy session never stalls another), live-mode planner threads,
// recording (server.h).
//
// Live mode, planning beside ingestion: a live session has two threads. Its worker runs the
// session's messages in order as in lockstep, but fuses frames into a map of its own
// (sim::LiveIngest) and never plans; its planner thread owns the sim::PlanningSession and runs
// rounds: hand over every frame fused since the last round (copy the changed voxels, update the
// frontiers), then the policy step at the live clock, then the trajectory / status notifications.
// A frame fused while a plan runs waits for the next round, so frames are never skipped; a round
// asked for while one is waiting is merged into it (a round always takes all fused frames).
// Queries of the planner's state (frontiers.get, stats) go worker -> planner thread, so they see
// every frame sent before them. The few session fields both threads use are under shared_mu.
#include "faep/server/server.h"

#include <fcntl.h>
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "faep/map/map_snapshot.h"
#include "faep/proto/config_json.h"
#include "faep/proto/messages.h"
#include "faep/proto/version.h"
#include "faep/server/framer.h"
#include "faep/sim/live_ingest.h"
#include "faep/sim/planning_session.h"

namespace faep::server {

namespace asio = boost::asio;
using asio::ip::tcp;
using proto::ErrorClass;
using proto::json;

namespace {

double unixNowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A line plus its attachment, ready for the socket.
std::string frame(json msg, const std::string& attachment) {
  if (!attachment.empty()) msg["attachment_bytes"] = attachment.size();
  std::string out = msg.dump(-1, ' ', false, json::error_handler_t::replace);
  out += '\n';
  out += attachment;
  return out;
}

json errorReply(const json& id, const proto::Error& e) { return {{"id", id}, {"error", proto::errorToJson(e)}}; }

// Token check whose time does not depend on where the strings differ (only on their lengths).
bool constantTimeEquals(const std::string& a, const std::string& b) {
  volatile unsigned char diff = a.size() == b.size() ? 0 : 1;
  const size_t n = std::max(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  return diff == 0;
}

// Writes path atomically: a temporary file beside it, fsync, rename over path, fsync the folder.
bool writeFileAtomic(const std::string& path, const std::string& header, const std::string& body, std::string* why) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    if (why) *why = "cannot create " + tmp;
    return false;
  }
  bool ok = true;
  for (const std::string* part : {&header, &body}) {
    size_t off = 0;
    while (ok && off < part->size()) {
      const ssize_t w = ::write(fd, part->data() + off, part->size() - off);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) ok = false;
      else off += static_cast<size_t>(w);
    }
  }
  ok = ok && ::fsync(fd) == 0;
  ok = ::close(fd) == 0 && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    if (why) *why = "cannot write " + path;
    return false;
  }
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

json vec3Json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 vec3From(const json& j) { return Vec3(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()); }

// One session's NDJSON recording (PROTOCOL.md, "Recordings").
class Recorder {
 public:
  Recorder(const std::string& path, const std::string& session, double created_unix_s) : out_(path) {
    start_ = std::chrono::steady_clock::now();
    json header = {{"format", "faep-recording/1"}, {"protocol", proto::kProtocolName}, {"session", session},
                   {"created_unix_s", created_unix_s}};
    out_ << header.dump() << '\n';
  }
  bool ok() const { return out_.good(); }
  void write(const char* dir, const json& msg, const std::string& attachment) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    json rec = {{"seq", 0}, {"t_s", t}, {"dir", dir}, {"msg", msg}};
    if (!attachment.empty()) rec["attachment_b64"] = proto::base64Encode(attachment);
    std::lock_guard<std::mutex> lock(mu_);
    rec["seq"] = seq_++;  // connection strand and session threads write: seq_ only under mu_
    out_ << rec.dump(-1, ' ', false, json::error_handler_t::replace) << '\n';
    out_.flush();
  }

 private:
  std::mutex mu_;
  std::ofstream out_;
  uint64_t seq_ = 0;
  std::chrono::steady_clock::time_point start_;
};

class Connection;

// A session: a PlanningSession driven by its own worker thread, in message order; in live mode
// the PlanningSession belongs to the planner thread and the worker fuses frames into `ingest`.
class Session {
 public:
  std::string id;
  std::string mode;  // live | lockstep
  std::string planner_name;
  std::weak_ptr<Connection> owner;
  std::unique_ptr<sim::PlanningSession> planning;
  // Live mode only (null in lockstep): the map the worker fuses frames into.
  std::unique_ptr<sim::LiveIngest> ingest;
  std::unique_ptr<Recorder> recorder;
  double sample_rate_hz = 20.0;
  double status_interval_s = 1.0;
  // session.create's params, kept for snapshots (a restore rebuilds the session from them).
  json create_params;
  // Crash safety (empty path: off). Only the worker thread writes snapshots.
  std::string snapshot_path;
  double snapshot_interval_s = 1.0;
  std::atomic<bool> dirty{false};  // changed since the last snapshot
  std::chrono::steady_clock::time_point last_snapshot = std::chrono::steady_clock::now();
  // Guarded by Server::Impl::mu: no live connection owns the session (restored, or its connection
  // vanished); since when.
  bool detached = false;
  std::chrono::steady_clock::time_point detached_since;

  // Worker-thread state. In live mode the planner thread uses it too: then every access is under
  // shared_mu (in lockstep only the worker touches it).
  std::mutex shared_mu;
  bool exploring = false;
  bool finished = false;
  std::string termination, termination_detail;
  int64_t next_traj_id = 1;
  double next_status_stamp = 0.0;
  double last_stamp = 0.0;
  std::chrono::steady_clock::time_point odom_wall;
  bool have_odom = false;
  // Live mode (shared_mu): the last odometry (lockstep hands it to the PlanningSession at once),
  // and what the planner thread published after its last round.
  planner::VehicleState odom;
  sim::PolicySnapshot policy;
  int planner_frontiers = 0;  // the planner's frontier count
  int planner_frames = 0;     // frames in the planner's map

  // Shared with the connection thread.
  std::atomic<int> frames{0};
  std::atomic<int> replans{0};
  std::atomic<bool> exploring_flag{false};

  void startWorker() {
    worker_ = std::thread([this] { loop(); });
  }
  // Live mode: the planner thread (see the top of this file).
  void startPlanner() {
    planner_ = std::thread([this] { plannerLoop(); });
  }
  // Live mode: asks the planner thread for a round; a round already waiting is replaced.
  void requestRound(std::function<void()> round) {
    {
      std::lock_guard<std::mutex> lock(pmu_);
      if (pstop_) return;
      round_ = std::move(round);
    }
    pcv_.notify_one();
  }
  // Live mode: a task for the planner thread (queries of the planner's state), run in order and
  // before the next round.
  void postPlanner(std::function<void()> task) {
    {
      std::lock_guard<std::mutex> lock(pmu_);
      if (pstop_) return;
      ptasks_.push_back(std::move(task));
    }
    pcv_.notify_one();
  }
  void post(std::function<void()> task) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stop_) return;
      tasks_.push_back(std::move(task));
    }
    cv_.notify_one();
  }
  size_t queueDepth() {
    std::lock_guard<std::mutex> lock(mu_);
    return tasks_.size();
  }
  // Stops after the task being run; queued tasks are dropped. With final_snapshot the worker
  // writes a last snapshot before it ends (graceful stop); otherwise the snapshot file is removed
  // (the session is closed for good).
  // The planner thread (live) stops first, after its current round or task.
  void shutdown(bool final_snapshot = false) {
    std::deque<std::function<void()>> dropped;
    std::function<void()> dropped_round;
    {
      std::lock_guard<std::mutex> lock(pmu_);
      pstop_ = true;
      dropped.swap(ptasks_);
      dropped_round.swap(round_);
    }
    pcv_.notify_one();
    if (planner_.joinable() && planner_.get_id() != std::this_thread::get_id()) planner_.join();
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!stop_) final_snapshot_ = final_snapshot;
      stop_ = true;
      tasks_.clear();
    }
    cv_.notify_one();
    if (worker_.joinable() && worker_.get_id() != std::this_thread::get_id()) worker_.join();
  }
  ~Session() {
    bool on_own_thread = false;
    if (worker_.joinable() || planner_.joinable()) {
      shutdown();
      for (std::thread* t : {&worker_, &planner_}) {
        if (t->joinable()) {
          t->detach();
          on_own_thread = true;
        }
      }
    }
    if (on_own_thread) return;  // the last reference went on a session thread: leave the rest to it
    ingest.reset();
    planning.reset();
    recorder.reset();
    // A session's map and planner are large, short-lived allocations spread over per-thread malloc
    // arenas; hand the freed pages back so that a long-running server's RSS tracks its live
    // sessions (scripts/soak) instead of its fragmentation high-water mark.
    malloc_trim(0);
  }

  // Worker thread (or before the worker starts): the snapshot header (everything but the map). In
  // live mode the policy is the planner thread's last published one, with the odometry and frame
  // count of the ingesting side, whose map is the one written.
  json snapshotHeader() {
    std::lock_guard<std::mutex> lock(shared_mu);
    sim::PolicySnapshot p = ingest ? policy : planning->policySnapshot();
    if (ingest) {
      p.state = odom;
      p.frames = ingest->frames();
    }
    return {{"format", "faep-session-snapshot/1"},
            {"session", id},
            {"create_params", create_params},
            {"exploring", exploring},
            {"finished", finished},
            {"termination", termination},
            {"termination_detail", termination_detail},
            {"next_traj_id", next_traj_id},
            {"next_status_stamp", next_status_stamp},
            {"last_stamp", last_stamp},
            {"have_odom", have_odom},
            {"policy",
             {{"t_s", p.state.t_s}, {"p_W", vec3Json(p.state.p_W)}, {"v_W", vec3Json(p.state.v_W)},
              {"a_W", vec3Json(p.state.a_W)}, {"yaw_rad", p.state.yaw_rad}, {"yaw_rate_radps", p.state.yaw_rate_radps},
              {"last_success_s", p.last_success_s}, {"next_retry_s", p.next_retry_s}, {"termination", p.termination},
              {"replans", p.replans}, {"plan_failures", p.plan_failures}, {"frames", p.frames},
              {"late_plans", p.late_plans}}}};
  }
  // Worker thread: writes the snapshot now (atomically).
  void snapshotNow() {
    if (snapshot_path.empty() || !planning) return;
    dirty = false;  // before reading: a change made meanwhile (live planner thread) marks it again
    std::string why;
    const std::string header = snapshotHeader().dump() + "\n";
    const map::OccupancyMap& m = ingest ? ingest->map() : planning->map();
    if (!writeFileAtomic(snapshot_path, header, map::serializeMapSnapshot(m), &why))
      std::fprintf(stderr, "faep serve: snapshot of %s failed: %s\n", id.c_str(), why.c_str());
    last_snapshot = std::chrono::steady_clock::now();
  }
  void snapshotIfDue() {
    if (snapshot_path.empty() || !dirty) return;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_snapshot).count() >= snapshot_interval_s)
      snapshotNow();
  }

 private:
  void loop() {
    const auto wait = std::chrono::duration<double>(std::max(0.01, snapshot_interval_s));
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock<std::mutex> lock(mu_);
        if (snapshot_path.empty()) cv_.wait(lock, [&] { return stop_ || !tasks_.empty(); });
        else cv_.wait_for(lock, wait, [&] { return stop_ || !tasks_.empty(); });
        if (stop_) {
          const bool keep = final_snapshot_;
          lock.unlock();
          if (keep) snapshotNow();
          else if (!snapshot_path.empty()) std::remove(snapshot_path.c_str());
          return;
        }
        if (!tasks_.empty()) {
          task = std::move(tasks_.front());
          tasks_.pop_front();
        }
      }
      if (task) task();
      snapshotIfDue();
    }
  }
  void plannerLoop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(pmu_);
        pcv_.wait(lock, [&] { return pstop_ || !ptasks_.empty() || round_; });
        if (pstop_) return;
        if (!ptasks_.empty()) {
          job = std::move(ptasks_.front());
          ptasks_.pop_front();
        } else {
          job.swap(round_);
        }
      }
      try {
        job();
      } catch (const std::exception& e) {
        // A planner that throws is a bug; say so and keep the session (and the server) alive.
        std::fprintf(stderr, "faep serve: session %s: planner thread: %s\n", id.c_str(), e.what());
      }
    }
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  bool stop_ = false;
  bool final_snapshot_ = false;
  std::thread worker_;
  // Live mode: the planner thread, its tasks and the waiting round.
  std::mutex pmu_;
  std::condition_variable pcv_;
  std::deque<std::function<void()>> ptasks_;
  std::function<void()> round_;
  bool pstop_ = false;
  std::thread planner_;
};

// A session from session.create's params (throws ProtocolError with the typed error); not yet
// registered, no id, no worker. *config_out: the effective configuration for the reply.
std::shared_ptr<Session> buildSession(const json& params, const ServerOptions& options, json* config_out) {
  // Configuration: the format of `faep config --dump`, applied onto the defaults.
  sim::RunConfig run;
  if (proto::has(params, "config")) {
    std::string why;
    if (!params["config"].is_object())
      proto::fail(ErrorClass::kInvalidParams, "params.config: expected an object", {{"field", "params.config"}});
    if (!proto::applyConfigJson(params["config"], &run, &why))
      proto::fail(ErrorClass::kInvalidConfig, "params.config: " + why, {{"field", "params.config"}});
  }
  sim::RunOptions ro;
  ro.planner = proto::has(params, "planner") ? proto::getString(params, "params", "planner") : "classic";
  const std::string mode = proto::has(params, "mode") ? proto::getString(params, "params", "mode") : "lockstep";
  if (mode != "live" && mode != "lockstep")
    proto::fail(ErrorClass::kInvalidParams, "params.mode: must be \"live\" or \"lockstep\", got \"" + mode + "\"",
                {{"field", "params.mode"}});
  ro.compute_time = mode == "live" ? sim::ComputeTimeMode::kMeasured : sim::ComputeTimeMode::kZero;
  if (proto::has(params, "compute_time") && mode == "lockstep") {
    const json& ct = params["compute_time"];
    if (ct.is_string() && ct == "zero") ro.compute_time = sim::ComputeTimeMode::kZero;
    else if (ct.is_string() && ct == "measured") ro.compute_time = sim::ComputeTimeMode::kMeasured;
    else if (ct.is_number() && ct.get<double>() >= 0) {
      ro.compute_time = sim::ComputeTimeMode::kFixed;
      ro.compute_time_fixed_s = ct.get<double>();
    } else {
      proto::fail(ErrorClass::kInvalidParams, "params.compute_time: \"zero\", \"measured\" or seconds >= 0",
                  {{"field", "params.compute_time"}});
    }
  }
  const Box3 box = proto::getBox(params, "params", "exploration_box");
  auto cfg = sim::PlanningSessionConfig::FromRun(run, ro, box);
  if (proto::has(params, "camera")) {
    cfg.camera = proto::getCamera(params["camera"], "params.camera");
    run.sim.camera = cfg.camera;
  }
  if (proto::has(params, "body_to_camera")) cfg.T_B_C = proto::getPose(params, "params", "body_to_camera");
  std::string why;
  if (!run.IsValid(&why) || !cfg.IsValid(&why))
    proto::fail(ErrorClass::kInvalidConfig, why, {{"field", "params.config"}});
  {
    const double res = cfg.map.resolution_m;
    double voxels = 1.0;
    for (int k = 0; k < 3; ++k) voxels *= std::ceil((box.max_m[k] - box.min_m[k] + 2 * cfg.map.margin_m) / res);
    if (voxels > static_cast<double>(options.max_map_voxels))
      proto::fail(ErrorClass::kInvalidParams,
                  "params.exploration_box: the map would have " + std::to_string(static_cast<uint64_t>(voxels)) +
                      " voxels ((box + margin) / resolution^3), more than the server's limit of " +
                      std::to_string(options.max_map_voxels) + " (--max-map-voxels)",
                  {{"field", "params.exploration_box"}, {"voxels", voxels}, {"limit_voxels", options.max_map_voxels}});
  }
  auto s = std::make_shared<Session>();
  s->create_params = params;
  s->mode = mode;
  s->planner_name = ro.planner;
  s->sample_rate_hz = proto::getNumberOr(params, "params", "sample_rate_hz", 20.0);
  if (!(s->sample_rate_hz >= 0 && s->sample_rate_hz <= 1000))
    proto::fail(ErrorClass::kInvalidParams, "params.sample_rate_hz: must be in [0, 1000]", {{"field", "params.sample_rate_hz"}});
  s->status_interval_s = proto::getNumberOr(params, "params", "status_interval_s", 1.0);
  if (!(s->status_interval_s > 0))
    proto::fail(ErrorClass::kInvalidParams, "params.status_interval_s: must be > 0", {{"field", "params.status_interval_s"}});
  s->planning = std::make_unique<sim::PlanningSession>(cfg);
  if (!s->planning->init(&why)) {
    const ErrorClass c = why.find("planner") != std::string::npos ? ErrorClass::kInvalidParams : ErrorClass::kInvalidConfig;
    proto::fail(c, why, {{"field", c == ErrorClass::kInvalidParams ? "params.planner" : "params.config"}});
  }
  if (mode == "live") s->ingest = std::make_unique<sim::LiveIngest>(cfg);
  *config_out = proto::configToJson(run);
  return s;
}

}  // namespace

struct Server::Impl : std::enable_shared_from_this<Server::Impl> {
  explicit Impl(const ServerOptions& o) : options(o), acceptor(io), tick_timer(io) {}
  ServerOptions options;
  asio::io_context io;
  tcp::acceptor acceptor;
  std::mutex mu;
  std::map<std::string, std::shared_ptr<Session>> sessions;
  std::set<std::shared_ptr<Connection>> connections;
  uint64_t next_session = 1;
  std::atomic<bool> stopping{false};
  std::atomic<uint64_t> dropped_total{0};
  int restored = 0;
  asio::steady_timer tick_timer;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  void accept();
  void closeSession(const std::string& id);
  void detachSession(const std::shared_ptr<Session>& s);
  // Once a second: detached sessions older than idle_timeout_s are closed.
  void tick();
  bool restoreSnapshots(std::string* why);
};

namespace {

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<Server::Impl> server, tcp::socket socket)
      : server_(std::move(server)),
        socket_(std::move(socket)),
        strand_(socket_.get_executor()),
        framer_(server_->options.max_line_bytes, server_->options.max_attachment_bytes),
        retry_timer_(socket_.get_executor()),
        idle_timer_(socket_.get_executor()) {
    tokens_ = std::max(1.0, server_->options.max_request_rate_hz);
    last_refill_ = std::chrono::steady_clock::now();
  }

  // over_limit: the connection limit was reached; the client gets a final error and nothing else.
  // Thread-safe: the rest runs on the connection's strand (the accept handler is not on it, and
  // the socket and timers must only be touched from the strand).
  void start(bool over_limit = false) {
    auto self = shared_from_this();
    asio::dispatch(strand_, [self, over_limit] { self->startOnStrand(over_limit); });
  }

 private:
  void startOnStrand(bool over_limit) {
    if (over_limit) {
      sendAndClose(proto::makeError(ErrorClass::kConnectionLimit,
                                    "the server already serves " + std::to_string(server_->options.max_connections) +
                                        " connections (--max-connections); try again later",
                                    {{"max_connections", server_->options.max_connections}}));
      return;
    }
    armIdleTimer();
    json caps = {"lockstep", "live", "frame.depth:16UC1", "frame.depth:32FC1", "frame.points", "attachments", "base64",
                 "map.get:octomap-bt", "frontiers.get", "record"};
    json hello = {{"method", "hello"},
                  {"params",
                   {{"protocol", proto::kProtocolName},
                    {"server", "faep"},
                    {"version", server_->options.server_version},
                    {"capabilities", caps},
                    {"token_required", !server_->options.token.empty()},
                    {"limits",
                     {{"max_line_bytes", server_->options.max_line_bytes},
                      {"max_attachment_bytes", server_->options.max_attachment_bytes},
                      {"max_sessions", server_->options.max_sessions},
                      {"max_connections", server_->options.max_connections},
                      {"max_map_voxels", server_->options.max_map_voxels},
                      {"idle_timeout_s", server_->options.idle_timeout_s},
                      {"max_request_rate_hz", server_->options.max_request_rate_hz}}}}}};
    send(hello);
    read();
  }

 public:
  // Thread-safe: queue a message (and attachment) for the socket.
  void send(json msg, std::string attachment = std::string(), bool droppable = false,
            const std::shared_ptr<Session>& record_for = nullptr) {
    if (record_for && record_for->recorder) record_for->recorder->write("out", msg, attachment);
    Outgoing o;
    o.droppable = droppable;
    if (msg.contains("method") && msg["method"] == "trajectory") {
      o.trajectory = true;
      o.session = msg["params"].value("session", "");
    }
    o.data = frame(std::move(msg), attachment);
    auto self = shared_from_this();
    asio::post(strand_, [self, o = std::move(o)]() mutable { self->enqueue(std::move(o)); });
  }

  // Thread-safe: a final error line, then close.
  void sendAndClose(const proto::Error& e) {
    auto self = shared_from_this();
    asio::post(strand_, [self, data = frame(errorReply(nullptr, e), "")]() mutable {
      self->enqueue(Outgoing::plain(std::move(data)));
      self->close_after_write_ = true;
      if (!self->writing_) self->close();
    });
  }

  void closeFromServer() {
    auto self = shared_from_this();
    asio::post(strand_, [self] {
      self->enqueue(Outgoing::plain(frame({{"method", "shutdown"}, {"params", {{"reason", "server stopping"}}}}, "")));
      self->close_after_write_ = true;
      if (!self->writing_) self->close();
    });
  }

 private:
  struct Outgoing {
    std::string data;
    bool droppable = false;   // status: a newer one follows
    bool trajectory = false;  // superseded by a newer trajectory of the same session
    std::string session;
    static Outgoing plain(std::string d) {
      Outgoing o;
      o.data = std::move(d);
      return o;
    }
  };

  // Slow-client policy: past max_outgoing_bytes queued, the oldest droppable lines (status) and
  // trajectories superseded by a newer one of the same session are dropped first (the newest
  // trajectory is always kept); a new status line that still does not fit is dropped; past twice
  // the bound the client is not reading at all and the connection is closed (`overloaded`).
  void enqueue(Outgoing o) {
    if (closed_) return;
    const size_t limit = server_->options.max_outgoing_bytes;
    if (out_bytes_ + o.data.size() > limit) {
      // The front line may be on the wire already: never drop it.
      for (auto it = outq_.size() > 1 ? std::next(outq_.begin()) : outq_.end();
           it != outq_.end() && out_bytes_ + o.data.size() > limit;) {
        const bool superseded = o.trajectory && it->trajectory && it->session == o.session;
        if (it->droppable || superseded) {
          out_bytes_ -= it->data.size();
          it = outq_.erase(it);
          ++dropped_;
          ++server_->dropped_total;
        } else {
          ++it;
        }
      }
    }
    if (out_bytes_ + o.data.size() > limit && o.droppable) {
      ++dropped_;
      ++server_->dropped_total;
      return;
    }
    if (out_bytes_ + o.data.size() > 2 * limit) {
      closed_ = true;  // a client that does not read; nothing more can be delivered in order
      boost::system::error_code ec;
      socket_.close(ec);
      retry_timer_.cancel();
      idle_timer_.cancel();
      cleanup();
      return;
    }
    out_bytes_ += o.data.size();
    outq_.push_back(std::move(o));
    if (!writing_) writeNext();
  }

  void armIdleTimer() {
    if (!(server_->options.idle_timeout_s > 0) || closed_) return;
    idle_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(server_->options.idle_timeout_s)));
    auto self = shared_from_this();
    idle_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code ec) {
      if (ec || self->closed_) return;  // re-armed or closed
      self->enqueue(Outgoing::plain(frame({{"method", "shutdown"},
                                    {"params", {{"reason", "idle for " + std::to_string(self->server_->options.idle_timeout_s) +
                                                               " s (--idle-timeout-s)"}}}},
                                   "")));
      self->close_after_write_ = true;
      if (!self->writing_) self->close();
    }));
  }

  // Token bucket: false when this message is over the connection's request rate.
  bool takeToken() {
    const double rate = server_->options.max_request_rate_hz;
    if (!(rate > 0)) return true;
    const auto now = std::chrono::steady_clock::now();
    tokens_ = std::min(std::max(1.0, rate), tokens_ + rate * std::chrono::duration<double>(now - last_refill_).count());
    last_refill_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

  void writeNext() {
    if (outq_.empty()) {
      writing_ = false;
      if (close_after_write_) close();
      return;
    }
    writing_ = true;
    auto self = shared_from_this();
    asio::async_write(socket_, asio::buffer(outq_.front().data),
                      asio::bind_executor(strand_, [self](boost::system::error_code ec, size_t) {
                        self->out_bytes_ -= self->outq_.front().data.size();
                        self->outq_.pop_front();
                        if (ec) {
                          self->close();
                          return;
                        }
                        self->writeNext();
                      }));
  }

  void read() {
    if (closed_) return;
    // Back-pressure: while a session of this connection has a long queue, wait before reading.
    for (const auto& s : sessions_) {
      if (s->queueDepth() > server_->options.max_session_queue) {
        auto self = shared_from_this();
        retry_timer_.expires_after(std::chrono::milliseconds(2));
        retry_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code) { self->read(); }));
        return;
      }
    }
    auto self = shared_from_this();
    socket_.async_read_some(asio::buffer(buf_), asio::bind_executor(strand_, [self](boost::system::error_code ec, size_t n) {
                              if (ec) {
                                // EOF or reset; a client vanishing mid-attachment loses that message only.
                                self->close();
                                return;
                              }
                              self->armIdleTimer();
                              std::vector<FramerEvent> events;
                              self->framer_.feed(self->buf_.data(), n, &events);
                              for (auto& e : events) {
                                if (self->closed_) return;
                                self->onEvent(e);
                              }
                              if (self->framer_.dead()) return;
                              self->read();
                            }));
  }

  void onEvent(FramerEvent& e) {
    switch (e.kind) {
      case FramerEvent::Kind::kMessage:
        if (!takeToken()) {
          const json& m = e.message.msg;
          const json id = m.contains("id") && (m["id"].is_number_integer() || m["id"].is_string()) ? m["id"] : json();
          send(errorReply(id, proto::makeError(ErrorClass::kRateLimited,
                                               "more than " + std::to_string(server_->options.max_request_rate_hz) +
                                                   " messages per second on this connection (--max-request-rate); message dropped",
                                               {{"max_request_rate_hz", server_->options.max_request_rate_hz}})));
          break;
        }
        handle(e.message);
        break;
      case FramerEvent::Kind::kError: send(errorReply(e.id, e.error)); break;
      case FramerEvent::Kind::kFatal: sendAndClose(e.error); break;
    }
  }

  void close() {
    if (closed_) {
      cleanup();
      return;
    }
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    retry_timer_.cancel();
    idle_timer_.cancel();
    cleanup();
  }

  void cleanup() {
    if (cleaned_) return;
    cleaned_ = true;
    // A vanished client's sessions: closed, or kept (detached) for a reconnect when they are
    // crash-safe; on a server stop they are snapshotted by the stop itself.
    for (const auto& s : sessions_) {
      if (server_->stopping) continue;
      if (!server_->options.state_dir.empty()) server_->detachSession(s);
      else server_->closeSession(s->id);
    }
    sessions_.clear();
    std::lock_guard<std::mutex> lock(server_->mu);
    server_->connections.erase(shared_from_this());
  }

  std::shared_ptr<Session> findSession(const json& params) {
    const std::string sid = proto::getString(params, "params", "session");
    for (const auto& s : sessions_)
      if (s->id == sid) return s;
    proto::fail(ErrorClass::kSessionNotFound, "params.session: no session '" + sid + "' on this connection",
                {{"field", "params.session"}});
  }

  void handle(FramedMessage& m) {
    const json& msg = m.msg;
    const json id = msg.contains("id") ? msg["id"] : json();
    const bool has_id = msg.contains("id");
    try {
      if (has_id && !(id.is_number_integer() || id.is_string()))
        proto::fail(ErrorClass::kInvalidRequest, "id must be an integer or a string", {{"field", "id"}});
      if (!msg.contains("method") || !msg["method"].is_string())
        proto::fail(ErrorClass::kInvalidRequest, "method: missing or not a string", {{"field", "method"}});
      const std::string method = msg["method"].get<std::string>();
      const json params = msg.contains("params") ? msg["params"] : json::object();
      if (!params.is_object())
        proto::fail(ErrorClass::kInvalidParams, std::string("params: expected an object, got ") + params.type_name(),
                    {{"field", "params"}});
      if (method == "hello") return onHello(id, params);
      if (!server_->options.token.empty() && !authenticated_)
        proto::fail(ErrorClass::kUnauthorized, "send hello with the server's token first");
      if (method == "session.create") return onCreate(id, has_id, msg, params);
      if (method == "session.list") return onList(id);
      if (method == "session.resume") return onResume(id, has_id, params);
      if (method == "stats" && !proto::has(params, "session")) return onServerStats(id);
      static const std::set<std::string> kSessionMethods = {"session.close", "frame.depth", "frame.points", "odometry",
                                                            "explore.start", "explore.stop", "map.get",
                                                            "frontiers.get", "stats"};
      if (!kSessionMethods.count(method))
        proto::fail(ErrorClass::kMethodNotFound, "unknown method '" + method + "'", {{"method", method}});
      auto session = findSession(params);
      if (session->recorder) session->recorder->write("in", msg, m.attachment);
      onSessionMethod(session, method, id, has_id, params, m.attachment);
    } catch (const proto::ProtocolError& e) {
      send(errorReply(id, e.error));
    } catch (const std::exception& e) {
      send(errorReply(id, proto::makeError(ErrorClass::kInternalError, e.what())));
    }
  }

  void reply(const std::shared_ptr<Session>& s, const json& id, bool has_id, json result, std::string att = std::string()) {
    if (!has_id) return;
    send({{"id", id}, {"result", std::move(result)}}, std::move(att), false, s);
  }

  void onHello(const json& id, const json& params) {
    if (proto::has(params, "protocol")) {
      const std::string p = proto::getString(params, "params", "protocol");
      if (p != proto::kProtocolName)
        proto::fail(ErrorClass::kInvalidParams, "params.protocol: server speaks " + std::string(proto::kProtocolName) + ", not " + p,
                    {{"field", "params.protocol"}});
    }
    if (!server_->options.token.empty()) {
      const std::string t = proto::has(params, "token") ? proto::getString(params, "params", "token") : "";
      if (!constantTimeEquals(t, server_->options.token))
        proto::fail(ErrorClass::kUnauthorized, "params.token: missing or wrong", {{"field", "params.token"}});
      authenticated_ = true;
    }
    send({{"id", id}, {"result", {{"protocol", proto::kProtocolName}, {"version", server_->options.server_version}}}});
  }

  void onCreate(const json& id, bool has_id, const json& msg, const json& params) {
    json config_json;
    auto s = buildSession(params, server_->options, &config_json);
    {
      std::lock_guard<std::mutex> lock(server_->mu);
      if (static_cast<int>(server_->sessions.size()) >= server_->options.max_sessions)
        proto::fail(ErrorClass::kSessionLimit,
                    "the server already runs " + std::to_string(server_->sessions.size()) + " sessions (--max-sessions)",
                    {{"max_sessions", server_->options.max_sessions}});
      s->id = "s" + std::to_string(server_->next_session++);
      server_->sessions[s->id] = s;
    }
    s->owner = weak_from_this();
    if (!server_->options.state_dir.empty()) {
      s->snapshot_path = server_->options.state_dir + "/session-" + s->id + ".snap";
      s->snapshot_interval_s = server_->options.snapshot_interval_s;
      s->dirty = true;
    }
    if (!server_->options.record_dir.empty()) {
      const std::string path = server_->options.record_dir + "/session-" + s->id + ".ndjson";
      s->recorder = std::make_unique<Recorder>(path, s->id, unixNowS());
      s->recorder->write("in", msg, "");
    }
    sessions_.push_back(s);
    s->startWorker();
    if (s->ingest) s->startPlanner();
    reply(s, id, has_id,
          {{"session", s->id}, {"mode", s->mode}, {"planner", s->planner_name}, {"config", config_json},
           {"map_box", proto::boxToJson(s->planning->map().mapBox())}});
  }

  // Takes over a detached session (restored after a restart, or left by a vanished connection).
  void onResume(const json& id, bool has_id, const json& params) {
    const std::string sid = proto::getString(params, "params", "session");
    std::shared_ptr<Session> s;
    {
      std::lock_guard<std::mutex> lock(server_->mu);
      auto it = server_->sessions.find(sid);
      if (it != server_->sessions.end()) s = it->second;
      if (!s)
        proto::fail(ErrorClass::kSessionNotFound, "params.session: no session '" + sid + "' on this server",
                    {{"field", "params.session"}});
      if (!s->detached) {
        for (const auto& own : sessions_)
          if (own == s) proto::fail(ErrorClass::kWrongState, "params.session: '" + sid + "' is already this connection's",
                                    {{"field", "params.session"}});
        proto::fail(ErrorClass::kWrongState, "params.session: '" + sid + "' belongs to a live connection",
                    {{"field", "params.session"}});
      }
      s->detached = false;
    }
    s->owner = weak_from_this();
    sessions_.push_back(s);
    auto self = shared_from_this();
    s->post([self, s, id, has_id] {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      const int frames = s->ingest ? s->ingest->frames() : s->planning->framesIntegrated();
      const double explored = s->ingest ? s->ingest->exploredVolumeM3() : s->planning->map().exploredVolumeM3();
      self->reply(s, id, has_id,
                  {{"session", s->id}, {"resumed", true}, {"state", stateName(*s)}, {"frames", frames},
                   {"last_stamp", s->last_stamp}, {"explored_volume_m3", explored}});
    });
  }

  void onList(const json& id) {
    json list = json::array();
    for (const auto& s : sessions_)
      list.push_back({{"session", s->id}, {"mode", s->mode}, {"planner", s->planner_name},
                      {"state", s->exploring_flag ? "exploring" : "idle"}, {"frames", s->frames.load()},
                      {"replans", s->replans.load()}});
    size_t total;
    {
      std::lock_guard<std::mutex> lock(server_->mu);
      total = server_->sessions.size();
    }
    send({{"id", id}, {"result", {{"sessions", list}, {"server_sessions", total}}}});
  }

  void onServerStats(const json& id) {
    size_t sessions, connections;
    {
      std::lock_guard<std::mutex> lock(server_->mu);
      sessions = server_->sessions.size();
      connections = server_->connections.size();
    }
    const double up = std::chrono::duration<double>(std::chrono::steady_clock::now() - server_->started).count();
    send({{"id", id},
          {"result",
           {{"uptime_s", up}, {"sessions", sessions}, {"connections", connections}, {"dropped_notifications", dropped_},
            {"dropped_notifications_total", server_->dropped_total.load()}, {"restored_sessions", server_->restored}}}});
  }

  void onSessionMethod(const std::shared_ptr<Session>& s, const std::string& method, const json& id, bool has_id,
                       const json& params, std::string& attachment) {
    auto self = shared_from_this();
    if (method == "session.close") {
      sessions_.erase(std::remove(sessions_.begin(), sessions_.end(), s), sessions_.end());
      reply(s, id, has_id, {{"session", s->id}, {"closed", true}});
      server_->closeSession(s->id);
      return;
    }
    if (method == "odometry") {
      planner::VehicleState st;
      st.t_s = proto::getNumber(params, "params", "stamp");
      st.p_W = proto::getVec3(params, "params", "position");
      st.v_W = proto::has(params, "velocity") ? proto::getVec3(params, "params", "velocity") : Vec3::Zero();
      st.a_W = proto::has(params, "acceleration") ? proto::getVec3(params, "params", "acceleration") : Vec3::Zero();
      st.yaw_rad = proto::getNumber(params, "params", "yaw");
      st.yaw_rate_radps = proto::getNumberOr(params, "params", "yaw_rate", 0.0);
      s->post([self, s, st, id, has_id] {
        if (s->ingest) {
          std::lock_guard<std::mutex> lock(s->shared_mu);
          s->odom = st;  // the planner thread takes it at its next round
          s->have_odom = true;
          s->odom_wall = std::chrono::steady_clock::now();
        } else {
          s->planning->setState(st);
          s->have_odom = true;
          s->odom_wall = std::chrono::steady_clock::now();
        }
        s->dirty = true;
        self->reply(s, id, has_id, {{"stamp", st.t_s}});
      });
      return;
    }
    if (method == "frame.depth") {
      const double stamp = proto::getNumber(params, "params", "stamp");
      const Pose T_W_C = proto::getPose(params, "params", "pose");
      const std::string enc = proto::getString(params, "params", "encoding");
      sensing::DepthImage img;
      if (enc == "16UC1") img.encoding = sensing::DepthEncoding::k16UC1;
      else if (enc == "32FC1") img.encoding = sensing::DepthEncoding::k32FC1;
      else
        proto::fail(ErrorClass::kBadFrame, "params.encoding: must be \"16UC1\" or \"32FC1\", got \"" + enc + "\"",
                    {{"field", "params.encoding"}});
      img.width_px = static_cast<int>(proto::getInt(params, "params", "width", 1, 8192));
      img.height_px = static_cast<int>(proto::getInt(params, "params", "height", 1, 8192));
      const auto& cam = s->planning->config().camera;
      if (img.width_px != cam.width_px || img.height_px != cam.height_px)
        proto::fail(ErrorClass::kBadFrame,
                    "params.width x params.height = " + std::to_string(img.width_px) + " x " + std::to_string(img.height_px) +
                        " does not match the session camera " + std::to_string(cam.width_px) + " x " + std::to_string(cam.height_px),
                    {{"field", "params.width"}});
      std::string bytes;
      if (proto::has(params, "data")) {
        if (!params["data"].is_string() || !proto::base64Decode(params["data"].get<std::string>(), &bytes))
          proto::fail(ErrorClass::kBadFrame, "params.data: expected base64 text", {{"field", "params.data"}});
      } else {
        bytes.swap(attachment);
      }
      const size_t expect = static_cast<size_t>(img.width_px) * img.height_px * img.bytesPerPixel();
      if (bytes.size() != expect)
        proto::fail(ErrorClass::kBadFrame,
                    "image data is " + std::to_string(bytes.size()) + " bytes; " + std::to_string(img.width_px) + " x " +
                        std::to_string(img.height_px) + " " + enc + " needs " + std::to_string(expect),
                    {{"field", proto::has(params, "data") ? "params.data" : "attachment_bytes"},
                     {"expected_bytes", expect}, {"got_bytes", bytes.size()}});
      img.data.assign(bytes.begin(), bytes.end());
      s->post([self, s, stamp, T_W_C, img = std::move(img), id, has_id]() mutable {
        if (s->ingest) return self->afterLiveFrame(s, stamp, s->ingest->integrateDepth(img, T_W_C), id, has_id);
        const sim::FrameUpdate u = s->planning->integrateDepth(img, T_W_C);
        self->afterFrame(s, stamp, u, id, has_id);
      });
      return;
    }
    if (method == "frame.points") {
      const double stamp = proto::getNumber(params, "params", "stamp");
      const Vec3 origin = proto::getVec3(params, "params", "origin");
      std::vector<Vec3> pts;
      if (proto::has(params, "points")) {
        const json& p = params["points"];
        if (!p.is_array()) proto::fail(ErrorClass::kInvalidParams, "params.points: expected an array of [x, y, z]", {{"field", "params.points"}});
        pts.reserve(p.size());
        for (size_t i = 0; i < p.size(); ++i) {
          if (!p[i].is_array() || p[i].size() != 3 || !p[i][0].is_number() || !p[i][1].is_number() || !p[i][2].is_number())
            proto::fail(ErrorClass::kInvalidParams, "params.points[" + std::to_string(i) + "]: expected [x, y, z]",
                        {{"field", "params.points"}});
          pts.emplace_back(p[i][0].get<double>(), p[i][1].get<double>(), p[i][2].get<double>());
        }
      } else {
        if (attachment.size() % 12 != 0)
          proto::fail(ErrorClass::kBadFrame, "attachment of " + std::to_string(attachment.size()) +
                                                 " bytes is not a whole number of float32 x, y, z triples (12 bytes)",
                      {{"field", "attachment_bytes"}});
        const size_t n = attachment.size() / 12;
        pts.reserve(n);
        for (size_t i = 0; i < n; ++i) {
          float f[3];
          std::memcpy(f, attachment.data() + 12 * i, 12);
          pts.emplace_back(f[0], f[1], f[2]);
        }
      }
      for (const Vec3& p : pts)
        if (!p.allFinite()) proto::fail(ErrorClass::kBadFrame, "params.points: every coordinate must be finite", {{"field", "params.points"}});
      s->post([self, s, stamp, origin, pts = std::move(pts), id, has_id] {
        if (s->ingest) return self->afterLiveFrame(s, stamp, s->ingest->integratePoints(pts, origin), id, has_id);
        const sim::FrameUpdate u = s->planning->integratePoints(pts, origin);
        self->afterFrame(s, stamp, u, id, has_id);
      });
      return;
    }
    if (method == "explore.start" || method == "explore.stop") {
      const bool start = method == "explore.start";
      s->post([self, s, start, id, has_id] {
        {
          std::lock_guard<std::mutex> lock(s->shared_mu);
          if (start && s->finished) {
            self->send(errorReply(id, proto::makeError(ErrorClass::kWrongState, "exploration already finished: " + s->termination)),
                       "", false, s);
            return;
          }
          s->exploring = start;
          s->exploring_flag = start;
          s->dirty = true;
          self->reply(s, id, has_id, {{"state", self->stateName(*s)}});
          self->sendStatus(s, s->last_stamp);
        }
        // As in lockstep, the first policy step comes with the next frame (not here, on a map
        // that may still be empty: that would end the exploration as no_frontier at once).
      });
      return;
    }
    if (method == "map.get") {
      const bool b64 = proto::has(params, "encoding") && proto::getString(params, "params", "encoding") == "base64";
      s->post([self, s, id, has_id, b64] {
        char tmpl[] = "/tmp/faep-map-XXXXXX";
        const int fd = mkstemp(tmpl);
        if (fd < 0) {
          self->send(errorReply(id, proto::makeError(ErrorClass::kInternalError, "cannot create a temporary file")), "", false, s);
          return;
        }
        ::close(fd);
        const std::string path = std::string(tmpl) + ".bt";
        std::rename(tmpl, path.c_str());
        std::string why, bytes;
        const map::OccupancyMap& m = s->ingest ? s->ingest->map() : s->planning->map();
        if (m.writeBt(path, &why)) {
          std::ifstream in(path, std::ios::binary);
          bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        }
        std::remove(path.c_str());
        if (bytes.empty()) {
          self->send(errorReply(id, proto::makeError(ErrorClass::kInternalError, "map export failed: " + why)), "", false, s);
          return;
        }
        json r = {{"format", "octomap-bt"}, {"bytes", bytes.size()}, {"resolution_m", m.resolution()},
                  {"explored_volume_m3", m.exploredVolumeM3()}};
        if (b64) {
          r["data"] = proto::base64Encode(bytes);
          self->reply(s, id, has_id, r);
        } else {
          self->reply(s, id, has_id, r, bytes);
        }
      });
      return;
    }
    if (method == "frontiers.get") {
      auto answer = [self, s, id, has_id] {
        if (s->ingest) self->handOverLive(s);  // live: every frame sent before the query counts
        json clusters = json::array();
        for (const auto& f : s->planning->planner().frontiers().frontiers()) {
          json vps = json::array();
          for (size_t i = 0; i < f.viewpoints.size() && i < 5; ++i)
            vps.push_back({{"position", {f.viewpoints[i].p_W.x(), f.viewpoints[i].p_W.y(), f.viewpoints[i].p_W.z()}},
                           {"yaw", f.viewpoints[i].yaw_rad},
                           {"visible_cells", f.viewpoints[i].visible_cells}});
          clusters.push_back({{"uid", f.uid}, {"cell_count", f.cells.size()},
                              {"mean", {f.mean_W.x(), f.mean_W.y(), f.mean_W.z()}}, {"box", proto::boxToJson(f.box_W)},
                              {"viewpoints", vps}});
        }
        self->reply(s, id, has_id, {{"clusters", clusters}, {"frontier_count", s->planning->planner().frontierCount()}});
      };
      // Live: the worker forwards the query to the planner thread, which owns the frontiers.
      if (s->ingest) s->post([s, answer] { s->postPlanner(answer); });
      else s->post(answer);
      return;
    }
    if (method == "stats") {
      s->post([self, s, id, has_id] {
        if (!s->ingest) {
          const auto& p = *s->planning;
          self->reply(s, id, has_id,
                      {{"session", s->id}, {"frames", p.framesIntegrated()}, {"replans", p.replans()},
                       {"plan_failures", p.planFailures()}, {"explored_volume_m3", p.map().exploredVolumeM3()},
                       {"frontier_count", p.planner().frontierCount()}, {"queue_depth", s->queueDepth()},
                       {"stage_ms", proto::stageStatsToJson(p.timings().summary())}});
          return;
        }
        // Live: the ingesting side's numbers now (every frame sent before stats is fused), the
        // planner's after it took those frames over.
        const int frames = s->ingest->frames();
        const size_t queue_depth = s->queueDepth();
        auto stages = s->ingest->timings().summary();
        s->postPlanner([self, s, id, has_id, frames, queue_depth, stages]() mutable {
          self->handOverLive(s);
          const auto& p = *s->planning;
          for (const auto& [stage, st] : p.timings().summary()) stages[stage] = st;
          self->reply(s, id, has_id,
                      {{"session", s->id}, {"frames", frames}, {"planner_frames", p.framesIntegrated()},
                       {"replans", p.replans()}, {"plan_failures", p.planFailures()},
                       {"explored_volume_m3", p.map().exploredVolumeM3()}, {"frontier_count", p.planner().frontierCount()},
                       {"queue_depth", queue_depth}, {"stage_ms", proto::stageStatsToJson(stages)}});
        });
      });
      return;
    }
  }

  static const char* stateName(const Session& s) {
    if (s.finished) return "finished";
    return s.exploring ? "exploring" : "idle";
  }

  // Worker thread, live mode: the reply to a frame fused into the ingesting map. Planning is the
  // planner thread's: the reply has no plan; trajectories and status arrive as notifications.
  void afterLiveFrame(const std::shared_ptr<Session>& s, double stamp, const sim::FrameUpdate& u, const json& id,
                      bool has_id) {
    if (!u.ok) {
      send(errorReply(id, proto::makeError(ErrorClass::kBadFrame, u.message)), "", false, s);
      return;
    }
    ++s->frames;
    s->dirty = true;
    json result;
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      s->last_stamp = stamp;
      result = {{"stamp", stamp}, {"explored_volume_m3", u.explored_volume_m3}, {"frontier_count", s->planner_frontiers},
                {"rays_cast", u.rays_cast}, {"stage_ms", proto::stageTimesToJson(u.stage_ms)}, {"plan", nullptr},
                {"termination", s->finished ? json(s->termination) : json()}};
    }
    auto self = shared_from_this();
    s->requestRound([self, s] { self->liveRound(s); });
    reply(s, id, has_id, result);
  }

  // Planner thread (live): takes over the frames fused so far and publishes the planner's counts.
  void handOverLive(const std::shared_ptr<Session>& s) {
    const sim::LiveIngest::HandOver h = s->ingest->handOver(s->planning.get());
    if (h.frames == 0) return;
    std::lock_guard<std::mutex> lock(s->shared_mu);
    s->planner_frontiers = s->planning->planner().frontierCount();
    s->planner_frames = s->planning->framesIntegrated();
  }

  // Planner thread (live): one round -- the hand-over, then (when exploring) the policy step at the
  // live clock and its notifications. Frames keep being fused on the worker meanwhile.
  void liveRound(const std::shared_ptr<Session>& s) {
    handOverLive(s);
    sim::PlanningSession& p = *s->planning;
    double stamp = 0.0, t = 0.0;
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      if (!s->exploring || s->finished) return;
      stamp = t = s->last_stamp;
      if (s->have_odom) {
        // The live clock: the last odometry stamp plus the wall time since it arrived.
        planner::VehicleState st = s->odom;
        t = st.t_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - s->odom_wall).count();
        st.t_s = t;
        p.setState(st);
      }
    }
    const sim::StepResult r = p.step(t);
    const bool ok = r.planned && r.plan.status == planner::PlanStatus::kOk;
    int64_t tid = 0;
    {
      std::lock_guard<std::mutex> lock(s->shared_mu);
      s->policy = p.policySnapshot();
      s->planner_frontiers = p.planner().frontierCount();
      s->dirty = true;
      if (ok) tid = s->next_traj_id++;
    }
    if (ok) {
      // Built outside the lock (samples of a long trajectory take a while); only this thread sends
      // the session's trajectories, so their order holds.
      ++s->replans;
      json tp = proto::trajectoryToJson(*r.plan.trajectory, tid, r.activation_s, s->sample_rate_hz);
      tp["session"] = s->id;
      send({{"method", "trajectory"}, {"params", tp}}, "", false, s);
    }
    std::lock_guard<std::mutex> lock(s->shared_mu);
    if (!r.termination.empty()) {
      markFinished(s.get(), r);
    }
    if (r.planned || !r.termination.empty() || stamp >= s->next_status_stamp) sendStatus(s, stamp, nullptr, &r);
  }

  // The exploration of s ended with r's termination (callers hold what guards these fields).
  static void markFinished(Session* s, const sim::StepResult& r) {
    s->finished = true;
    s->exploring = false;
    s->exploring_flag = false;
    s->termination = r.termination;
    s->termination_detail = r.termination_detail;
  }

  // Worker thread, lockstep: after a frame, the policy step at its stamp (when exploring) and the
  // replies.
  void afterFrame(const std::shared_ptr<Session>& s, double stamp, const sim::FrameUpdate& u, const json& id, bool has_id) {
    if (!u.ok) {
      send(errorReply(id, proto::makeError(ErrorClass::kBadFrame, u.message)), "", false, s);
      return;
    }
    ++s->frames;
    s->last_stamp = stamp;
    s->dirty = true;
    json result = {{"stamp", stamp}, {"explored_volume_m3", u.explored_volume_m3}, {"frontier_count", u.frontier_count},
                   {"rays_cast", u.rays_cast}, {"stage_ms", proto::stageTimesToJson(u.stage_ms)}, {"plan", nullptr},
                   {"termination", nullptr}};
    if (s->exploring && !s->finished) {
      const sim::StepResult r = s->planning->step(stamp);
      if (r.planned) {
        json plan = {{"status", planner::toString(r.plan.status)}, {"message", r.plan.message},
                     {"stage_ms", proto::stageTimesToJson(r.plan.stage_ms)}, {"trajectory_id", nullptr}};
        if (r.plan.status == planner::PlanStatus::kOk) {
          ++s->replans;
          const int64_t tid = s->next_traj_id++;
          json tp = proto::trajectoryToJson(*r.plan.trajectory, tid, r.activation_s, s->sample_rate_hz);
          tp["session"] = s->id;
          send({{"method", "trajectory"}, {"params", tp}}, "", false, s);
          plan["trajectory_id"] = tid;
          plan["activation_stamp"] = r.activation_s;
        }
        result["plan"] = plan;
      }
      if (!r.termination.empty()) {
        markFinished(s.get(), r);
        result["termination"] = r.termination;
      }
      if (r.planned || !r.termination.empty() || stamp >= s->next_status_stamp) sendStatus(s, stamp, &u, &r);
    }
    reply(s, id, has_id, result);
  }

  // Worker thread in lockstep; in live mode the worker or the planner thread, with shared_mu held.
  void sendStatus(const std::shared_ptr<Session>& s, double stamp, const sim::FrameUpdate* u = nullptr,
                  const sim::StepResult* r = nullptr) {
    s->next_status_stamp = stamp + s->status_interval_s;
    double explored_m3 = 0.0;
    int frontiers = 0, frames = 0, replans = 0, failures = 0;
    if (s->ingest) {
      // Live: the ingesting map's frames and volume; the planner's numbers as of its last round.
      explored_m3 = s->ingest->exploredVolumeM3();
      frames = s->ingest->frames();
      frontiers = s->planner_frontiers;
      replans = s->policy.replans;
      failures = s->policy.plan_failures;
    } else {
      const auto& p = *s->planning;
      explored_m3 = p.map().exploredVolumeM3();
      frames = p.framesIntegrated();
      frontiers = p.planner().frontierCount();
      replans = p.replans();
      failures = p.planFailures();
    }
    json st = {{"session", s->id},
               {"stamp", stamp},
               {"state", stateName(*s)},
               {"explored_volume_m3", explored_m3},
               {"frontier_count", frontiers},
               {"frames", frames},
               {"replans", replans},
               {"plan_failures", failures},
               {"stage_ms", r && r->planned ? proto::stageTimesToJson(r->plan.stage_ms) : json::object()},
               {"termination", s->finished ? json(s->termination) : json()},
               {"termination_detail", s->finished ? json(s->termination_detail) : json()}};
    if (s->ingest) st["planner_frames"] = s->planner_frames;
    // Status is droppable: a newer one follows.
    send({{"method", "status"}, {"params", st}}, "", !s->finished, s);
  }

  std::shared_ptr<Server::Impl> server_;
  tcp::socket socket_;
  asio::strand<tcp::socket::executor_type> strand_;
  Framer framer_;
  std::array<char, 1 << 16> buf_{};
  asio::steady_timer retry_timer_;
  asio::steady_timer idle_timer_;
  double tokens_ = 1.0;
  std::chrono::steady_clock::time_point last_refill_;
  std::deque<Outgoing> outq_;
  size_t out_bytes_ = 0;
  bool writing_ = false, closed_ = false, cleaned_ = false, close_after_write_ = false, authenticated_ = false;
  uint64_t dropped_ = 0;
  std::vector<std::shared_ptr<Session>> sessions_;
};

}  // namespace

void Server::Impl::accept() {
  auto self = shared_from_this();
  acceptor.async_accept(asio::make_strand(io), [self](boost::system::error_code ec, tcp::socket socket) {
    if (self->stopping) return;
    if (!ec) {
      socket.set_option(tcp::no_delay(true), ec);
      auto c = std::make_shared<Connection>(self, std::move(socket));
      bool over = false;
      {
        std::lock_guard<std::mutex> lock(self->mu);
        over = static_cast<int>(self->connections.size()) >= self->options.max_connections;
        self->connections.insert(c);
      }
      c->start(over);
    }
    self->accept();
  });
}

void Server::Impl::closeSession(const std::string& id) {
  std::shared_ptr<Session> s;
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = sessions.find(id);
    if (it == sessions.end()) return;
    s = it->second;
    sessions.erase(it);
  }
  s->shutdown();
}

void Server::Impl::detachSession(const std::shared_ptr<Session>& s) {
  std::lock_guard<std::mutex> lock(mu);
  if (!sessions.count(s->id)) return;
  s->detached = true;
  s->detached_since = std::chrono::steady_clock::now();
  s->owner.reset();
}

void Server::Impl::tick() {
  if (stopping) return;
  std::vector<std::string> expired;
  if (options.idle_timeout_s > 0) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [id, s] : sessions)
      if (s->detached && std::chrono::duration<double>(now - s->detached_since).count() > options.idle_timeout_s)
        expired.push_back(id);
  }
  for (const auto& id : expired) {
    std::fprintf(stderr, "faep serve: detached session %s expired (--idle-timeout-s)\n", id.c_str());
    closeSession(id);
  }
  auto self = shared_from_this();
  tick_timer.expires_after(std::chrono::seconds(1));
  tick_timer.async_wait([self](boost::system::error_code ec) {
    if (!ec) self->tick();
  });
}

bool Server::Impl::restoreSnapshots(std::string* why) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(options.state_dir, ec);
  if (ec) {
    if (why) *why = "--state-dir " + options.state_dir + ": " + ec.message();
    return false;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(options.state_dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 9 && name.rfind("session-", 0) == 0 && e.path().extension() == ".snap") files.push_back(e.path());
    if (e.path().extension() == ".tmp") fs::remove(e.path(), ec);  // a snapshot cut short by a crash
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t nl = content.find('\n');
    std::string err;
    try {
      if (nl == std::string::npos) throw std::runtime_error("no header line");
      const json h = json::parse(content.substr(0, nl));
      if (h.value("format", "") != "faep-session-snapshot/1") throw std::runtime_error("not a session snapshot");
      json config_json;
      auto s = buildSession(h.at("create_params"), options, &config_json);
      s->id = h.at("session").get<std::string>();
      s->exploring = h.at("exploring").get<bool>();
      s->exploring_flag = s->exploring;
      s->finished = h.at("finished").get<bool>();
      s->termination = h.at("termination").get<std::string>();
      s->termination_detail = h.at("termination_detail").get<std::string>();
      s->next_traj_id = h.at("next_traj_id").get<int64_t>();
      s->next_status_stamp = h.at("next_status_stamp").get<double>();
      s->last_stamp = h.at("last_stamp").get<double>();
      s->have_odom = h.at("have_odom").get<bool>();
      s->odom_wall = std::chrono::steady_clock::now();
      const json& p = h.at("policy");
      sim::PolicySnapshot ps;
      ps.state.t_s = p.at("t_s").get<double>();
      ps.state.p_W = vec3From(p.at("p_W"));
      ps.state.v_W = vec3From(p.at("v_W"));
      ps.state.a_W = vec3From(p.at("a_W"));
      ps.state.yaw_rad = p.at("yaw_rad").get<double>();
      ps.state.yaw_rate_radps = p.at("yaw_rate_radps").get<double>();
      ps.last_success_s = p.at("last_success_s").get<double>();
      ps.next_retry_s = p.at("next_retry_s").get<double>();
      ps.termination = p.at("termination").get<std::string>();
      ps.replans = p.at("replans").get<int>();
      ps.plan_failures = p.at("plan_failures").get<int>();
      ps.frames = p.at("frames").get<int>();
      ps.late_plans = p.at("late_plans").get<int>();
      if (!s->planning->restore(ps, content.substr(nl + 1), &err)) throw std::runtime_error(err);
      if (s->ingest) {
        if (!s->ingest->restore(content.substr(nl + 1), ps.frames, &err)) throw std::runtime_error(err);
        s->odom = ps.state;
        s->policy = ps;
        s->planner_frames = ps.frames;
        s->planner_frontiers = s->planning->planner().frontierCount();
      }
      s->frames = ps.frames;
      s->replans = ps.replans;
      s->snapshot_path = f.string();
      s->snapshot_interval_s = options.snapshot_interval_s;
      s->detached = true;
      s->detached_since = std::chrono::steady_clock::now();
      const std::string& id = s->id;
      if (id.size() > 1 && id[0] == 's') {
        const uint64_t n = std::strtoull(id.c_str() + 1, nullptr, 10);
        next_session = std::max(next_session, n + 1);
      }
      sessions[id] = s;
      s->startWorker();
      if (s->ingest) s->startPlanner();
      ++restored;
      std::fprintf(stderr, "faep serve: restored session %s (%d frames, %.1f m3 explored) from %s\n", id.c_str(),
                   ps.frames, s->planning->map().exploredVolumeM3(), f.string().c_str());
    } catch (const proto::ProtocolError& e) {
      std::fprintf(stderr, "faep serve: skipping snapshot %s: %s\n", f.string().c_str(), e.error.message.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "faep serve: skipping snapshot %s: %s\n", f.string().c_str(), e.what());
    }
  }
  return true;
}

Server::Server(const ServerOptions& options) : impl_(std::make_shared<Impl>(options)) {}

Server::~Server() {
  stop();
  std::vector<std::shared_ptr<Session>> left;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    for (auto& [id, s] : impl_->sessions) left.push_back(s);
    impl_->sessions.clear();
    impl_->connections.clear();
  }
  // A graceful end keeps crash-safe sessions: each worker writes its last snapshot.
  for (auto& s : left) s->shutdown(/*final_snapshot=*/true);
}

int Server::restoredSessions() const { return impl_->restored; }

bool Server::start(std::string* why) {
  try {
    boost::system::error_code ec;
    const auto addr = asio::ip::make_address(impl_->options.host, ec);
    if (ec) {
      if (why) *why = "bad listen address '" + impl_->options.host + "': " + ec.message();
      return false;
    }
    tcp::endpoint ep(addr, impl_->options.port);
    impl_->acceptor.open(ep.protocol());
    impl_->acceptor.set_option(tcp::acceptor::reuse_address(true));
    impl_->acceptor.bind(ep);
    impl_->acceptor.listen();
    if (!impl_->options.record_dir.empty()) std::filesystem::create_directories(impl_->options.record_dir);
    if (!impl_->options.state_dir.empty() && !impl_->restoreSnapshots(why)) return false;
  } catch (const std::exception& e) {
    if (why) *why = "cannot listen on " + impl_->options.host + ":" + std::to_string(impl_->options.port) + ": " + e.what();
    return false;
  }
  impl_->accept();
  impl_->tick();
  return true;
}

uint16_t Server::port() const {
  boost::system::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

void Server::run() {
  auto guard = asio::make_work_guard(impl_->io);
  std::thread second([this] { impl_->io.run(); });  // two I/O threads; connections are strands
  impl_->io.run();
  second.join();
}

void Server::stop() {
  if (impl_->stopping.exchange(true)) return;
  auto impl = impl_;
  asio::post(impl->io, [impl] {
    boost::system::error_code ec;
    impl->acceptor.close(ec);
    impl->tick_timer.cancel();
    std::vector<std::shared_ptr<Connection>> conns;
    {
      std::lock_guard<std::mutex> lock(impl->mu);
      conns.assign(impl->connections.begin(), impl->connections.end());
    }
    for (auto& c : conns) c->closeFromServer();
    // Give the final lines a moment to leave, then stop the loop.
    auto timer = std::make_shared<asio::steady_timer>(impl->io, std::chrono::milliseconds(200));
    timer->async_wait([impl, timer](boost::system::error_code) { impl->io.stop(); });
  });
}

}  // namespace faep::server
