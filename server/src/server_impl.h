// Server::Impl: what the whole server shares -- the I/O context, the acceptor, the session table and
// the connection set under one mutex. Not here: per-connection or per-session logic.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <condition_variable>
#include <thread>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "faep/server/background.h"
#include "faep/server/lease.h"
#include "faep/server/server.h"
#include "log.h"

namespace faep::server {

class Connection;
class Session;

struct Server::Impl : std::enable_shared_from_this<Server::Impl> {
  explicit Impl(const ServerOptions& o) : options(o), log(levelOf(o), formatOf(o)), acceptor(io), tick_timer(io) {}
  ServerOptions options;
  Logger log;
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor acceptor;
  std::mutex mu;
  std::map<std::string, std::shared_ptr<Session>> sessions;
  std::set<std::shared_ptr<Connection>> connections;
  std::atomic<uint64_t> next_connection{1};
  // Connections waiting for their authenticated hello (token set), under mu at accept.
  std::atomic<int> unauthenticated{0};
  // session.create requests being built off the I/O threads: they count against max_sessions (mu).
  int creating = 0;
  // Off the I/O threads: building sessions (their maps) and joining the threads of closed ones.
  // ~Server drains it first (a job may hold a connection, which holds this).
  std::unique_ptr<BackgroundJobs> jobs = std::make_unique<BackgroundJobs>("session", 2);
  // Error replies by class over the closed connections (under mu), for the server.stopped line.
  std::map<std::string, uint64_t> error_counts;
  std::atomic<bool> stopping{false};
  std::atomic<uint64_t> dropped_total{0};
  int restored = 0;
  boost::asio::steady_timer tick_timer;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  void accept();
  // reason: why, for the session.closed log line.
  void closeSession(const std::string& id, const std::string& reason);
  void detachSession(const std::shared_ptr<Session>& s);
  // s's worker or planner thread threw (what) and s stopped: drop it and tell its owner
  // (`internal_error` naming the session). Sets s->on_failure to call this.
  void watchFailures(const std::shared_ptr<Session>& s);
  void failSession(const std::shared_ptr<Session>& s, const std::string& what);
  // The quota of accept(): "" (accept), "connection_limit" or "unauthenticated_limit"; under mu.
  // Past --max-unauthenticated the oldest connection waiting for its hello goes (*evict).
  std::string admission(std::shared_ptr<Connection>* evict);
  // Once a second: detached sessions older than idle_timeout_s are closed; sessions whose current
  // call has run longer than planning_budget_s are ended (internal_error).

  void tick();
  // snapshot_store.cpp: every snapshot in state_dir becomes a detached session.
  bool restoreSnapshots(std::string* why);
  // Fleet (fleet.cpp): servers sharing state_dir, each session planned by its lease holder only.
  // Null leases: off (no state_dir, or lease_s 0).
  std::shared_ptr<LeaseStore> leases;
  std::thread keeper;  // renews the leases every lease_s / 4; a lost one closes its session
  std::mutex keeper_mu;
  std::condition_variable keeper_cv;
  bool keeper_stop = false;
  void startFleet();
  void stopFleet();
  void keeperLoop();
  void collectOrphans();
  // Detached: write the final snapshot on the session's worker and release the lease.
  void parkSession(const std::shared_ptr<Session>& s);
  // Start-up restore: take the lease of a snapshot's session (false: another server has it);
  // a restored session is parked at once.
  bool claimForRestore(const Session& s, const std::string& file);
  void parkRestored(Session& s);
  // session.close / expiry: a parked copy removes its file only if it gets the lease.
  void claimForClose(Session& s);
  // session.resume: the session attached for the caller (attached = true), or a live connection's
  // session (attached = false: the caller refuses), or throws (held by another server, not found).
  // Only a client with the session's secret learns that it exists.
  std::shared_ptr<Session> claimForResume(const std::string& sid, const std::string& secret, bool* attached);
  // A stale parked copy: out of the table, stopped, its files untouched.
  void dropCopy(const std::shared_ptr<Session>& s);
  // session.finished / session.closed figures of s (its worker or planner thread, or s quiet).
  static proto::json sessionFigures(const Session& s);

  static LogLevel levelOf(const ServerOptions& o) {
    LogLevel l = LogLevel::kInfo;
    parseLogLevel(o.log_level, &l);
    return l;
  }
  static LogFormat formatOf(const ServerOptions& o) {
    LogFormat f = LogFormat::kText;
    parseLogFormat(o.log_format, &f);
    return f;
  }
};

}  // namespace faep::server
