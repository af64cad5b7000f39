// A server session: one service::PlanningSession with its worker thread (messages in order) and, in
// live mode, its planner thread and ingestion map. Not here: sockets, JSON decoding, what a frame does.
//
// Live mode, planning beside ingestion: a live session has two threads. Its worker runs the
// session's messages in order as in lockstep, but fuses frames into a map of its own
// (service::LiveIngest) and never plans; its planner thread owns the service::PlanningSession and
// runs rounds: hand over every frame fused since the last round (copy the changed voxels, update
// the frontiers), then the policy step at the live clock, then the trajectory / status
// notifications (session_modes.h). A frame fused while a plan runs waits for the next round, so
// frames are never skipped; a round asked for while one is waiting is merged into it (a round
// always takes all fused frames). Queries of the planner's state (frontiers.get, stats) go worker
// -> planner thread, so they see every frame sent before them. The few session fields both
// threads use are under shared_mu.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "faep/service/delivery.h"
#include "faep/service/live_ingest.h"
#include "faep/service/planning_session.h"
#include "faep/server/lease.h"
#include "recorder.h"
#include "session_observer.h"

namespace faep::server {

class Connection;

// A session: a PlanningSession driven by its own worker thread, in message order; in live mode
// the PlanningSession belongs to the planner thread and the worker fuses frames into `ingest`.
class Session {
 public:
  std::string id;      // 128 random bits (hex)
  std::string secret;  // session.resume needs it; session.create returns it (128 random bits, hex)
  std::string mode;  // live | lockstep
  std::string planner_name;
  std::weak_ptr<Connection> owner;
  std::unique_ptr<service::PlanningSession> planning;
  // Live mode only (null in lockstep): the map the worker fuses frames into.
  std::unique_ptr<service::LiveIngest> ingest;
  std::unique_ptr<Recorder> recorder;
  std::shared_ptr<SessionObserver> observer;  // may be null (session_observer.h)
  double sample_rate_hz = 20.0;
  // Where the vehicle and the sensor may be: the map box grown by proto::kReachMarginM.
  Box3 reach;
  double status_interval_s = 1.0;
  // session.create's params (JSON text), kept for snapshots (a restore rebuilds the session from them).
  std::string create_params_json;
  nlohmann::json frame_spec;  // the frame the session needs (session.create's and session.resume's `frame`)
  // Crash safety (empty path: off). Only the worker thread writes snapshots (snapshot_store.h).
  std::string snapshot_path;
  double snapshot_interval_s = 1.0;
  std::atomic<bool> dirty{false};  // changed since the last snapshot
  std::chrono::steady_clock::time_point last_snapshot = std::chrono::steady_clock::now();
  // Guarded by Server::Impl::mu: no live connection owns the session (restored, or its connection
  // vanished); since when.
  bool detached = false;
  std::chrono::steady_clock::time_point detached_since;
  // Fleet (faep/server/lease.h; null: no leases). A snapshot is written only while the lease is
  // valid. parked: detached, final snapshot written and lease released; parked_mtime/size say how
  // this copy left the file, so a resume here reuses the copy only if nobody wrote it since.
  // keep_files: another server owns the session now: this copy never writes or removes its files.
  std::shared_ptr<LeaseStore> leases;
  std::mutex park_mu;  // held while parking, and by a resume that takes a detached session
  std::atomic<bool> parked{false};
  std::atomic<bool> keep_files{false};
  std::filesystem::file_time_type parked_mtime{};
  uintmax_t parked_size = 0;

  // Worker-thread state. In live mode the planner thread uses it too: then every access is under
  // shared_mu (in lockstep only the worker touches it).
  std::mutex shared_mu;
  bool exploring = false;
  bool finished = false;
  std::string termination, termination_detail;
  int64_t next_traj_id = 1;
  nlohmann::json last_trajectory;  // the newest trajectory notification's params (trajectory.current)
  double next_status_stamp = 0.0;
  double last_stamp = 0.0;
  std::chrono::steady_clock::time_point odom_wall;
  bool have_odom = false;
  // Live mode (shared_mu): the last odometry (lockstep hands it to the PlanningSession at once),
  // and what the planner thread published after its last round.
  planner::VehicleState odom;
  service::PolicySnapshot policy;
  int planner_frontiers = 0;  // the planner's frontier count
  int planner_frames = 0;     // frames in the planner's map
  // Live (shared_mu): the vehicle's trajectory_received reports and the delivery time they call for.
  std::unique_ptr<service::DeliveryEstimator> delivery;

  // Shared with the connection thread.
  std::atomic<int> frames{0};
  std::atomic<int> replans{0};
  std::atomic<bool> exploring_flag{false};
  // stats' bytes_in / bytes_out: the lines (with newline) and attachments of the messages
  // addressed to this session, and of its replies, errors and notifications as queued to send.
  std::atomic<uint64_t> bytes_in{0}, bytes_out{0};
  // Called on the session's thread when its worker or planner thread threw (what): the session is
  // already stopped; the server drops it and tells its owner (set by whoever registers the session).
  std::function<void(const std::string& what)> on_failure;

  // Dispatch (the owning connection's strand): stamp must not be earlier than the last accepted
  // one (invalid_params on field otherwise); then it is the last.
  void acceptStamp(double stamp, const std::string& field = "params.stamp");
  // Restore: the last accepted stamp.
  void setLastAcceptedStamp(double stamp) { last_accepted_stamp_ = stamp; }

  void startWorker();
  // Live mode: the planner thread (see the top of this file).
  void startPlanner();
  // Live mode: asks the planner thread for a round; a round already waiting is replaced.
  void requestRound(std::function<void()> round);
  // Live mode: a task for the planner thread (queries of the planner's state), run in order and
  // before the next round.
  void postPlanner(std::function<void()> task);
  // A task for the worker. When the calling thread has a charge (chargeNextPost), the task's
  // bytes count in queuedBytes() until it has run.
  void post(std::function<void()> task);
  size_t queueDepth();
  // Bytes of incoming messages posted and not yet run (the connection's incoming budget).
  size_t queuedBytes() const { return queued_bytes_->load(); }
  // The next post() from this thread carries `bytes` (dispatch sets it around a session method).
  static void chargeNextPost(size_t bytes);
  // Seconds of the longest call of the worker or the planner thread since the last look: the one
  // running now or one that finished in between (the planning budget misses no call, however short).
  double takeLongestCallS();
  // Stops both threads after their current call without waiting for it (the planning budget):
  // queued work is dropped, no snapshot is kept.
  void abandon();
  // abandon() ran: whatever the session's threads still send is dropped (Connection::send).
  bool ended() const { return ended_.load(); }
  // Stops after the task being run; queued tasks are dropped. With final_snapshot the worker
  // writes a last snapshot before it ends (graceful stop); otherwise the snapshot file is removed
  // (the session is closed for good).
  // The planner thread (live) stops first, after its current round or task.
  void shutdown(bool final_snapshot = false);
  ~Session();

 private:
  void loop();
  void plannerLoop();
  // A task of the thread that owns `planning`, followed by the observer's look (unless stopping).
  std::function<void()> observed(std::function<void()> task);
  void observe();
  // A thread of the session threw: log it, stop both threads (no snapshot kept), call on_failure.
  void fail(const char* thread, const std::string& what);
  // Runs job, timing it in busy_since and longest_done_ns_; false (and what) when it threw.
  bool runTimed(const std::function<void()>& job, std::atomic<int64_t>* busy_since, std::string* what);

  // steady_clock nanoseconds at the start of the current call (0: idle), per thread.
  std::atomic<int64_t> worker_busy_since_{0}, planner_busy_since_{0};
  // Nanoseconds of the longest call that finished since the last takeLongestCallS().
  std::atomic<int64_t> longest_done_ns_{0};
  // Shared with the tasks' charges, which may outlive the session (Charge in session_host.cpp).
  std::shared_ptr<std::atomic<size_t>> queued_bytes_ = std::make_shared<std::atomic<size_t>>(0);
  std::atomic<bool> ended_{false};
  std::atomic<double> last_accepted_stamp_{-1e300};
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  bool stop_ = false;
  bool final_snapshot_ = false;
  bool abandoned_ = false;  // abandon(): no snapshot, nothing more
  std::thread worker_;
  // Live mode: the planner thread, its tasks and the waiting round.
  std::mutex pmu_;
  std::condition_variable pcv_;
  std::deque<std::function<void()>> ptasks_;
  std::function<void()> round_;
  bool pstop_ = false;
  std::thread planner_;
};

}  // namespace faep::server
