// Server::Impl: what the whole server shares -- the I/O context, the acceptor, the session table and
// the connection set under one mutex. Not here: per-connection or per-session logic.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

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
  // Once a second: detached sessions older than idle_timeout_s are closed.
  void tick();
  // snapshot_store.cpp: every snapshot in state_dir becomes a detached session.
  bool restoreSnapshots(std::string* why);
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
