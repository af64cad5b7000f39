// The faep/1 server (server.h): the acceptor, the session table (close, detach, expiry) and the I/O
// threads. Not here: a connection's socket (connection.cpp), the methods (dispatch.cpp), session threads.
//
// Files: connection (socket, framer, outgoing queue, limits), dispatch + session_methods (the method
// table), session_factory (session.create's params), session_host (a session's threads),
// session_modes (lockstep and live), snapshot_store (crash-safe sessions), recorder (recordings).
#include "faep/server/server.h"

#include <algorithm>
#include <boost/asio.hpp>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "connection.h"
#include "server_impl.h"
#include "session_host.h"
#include "wire.h"

namespace faep::server {

namespace asio = boost::asio;
using asio::ip::tcp;

void Server::Impl::accept() {
  auto self = shared_from_this();
  acceptor.async_accept(asio::make_strand(io), [self](boost::system::error_code ec, tcp::socket socket) {
    if (self->stopping) return;
    if (!ec) {
      socket.set_option(tcp::no_delay(true), ec);
      auto c = std::make_shared<Connection>(self, std::move(socket));
      std::string refusal;
      std::shared_ptr<Connection> evicted;
      {
        std::lock_guard<std::mutex> lock(self->mu);
        refusal = self->admission(&evicted);
        if (refusal.empty()) {
          self->connections.insert(c);  // refused ones close themselves
          if (!self->options.token.empty()) c->countAsAwaitingHello();
        }
      }
      if (evicted) evicted->evict();
      c->start(refusal);
    }
    self->accept();
  });
}

std::string Server::Impl::admission(std::shared_ptr<Connection>* evict) {
  const int quota = std::max(1, std::min(options.max_unauthenticated, options.max_connections - 1));
  if (!options.token.empty() && unauthenticated >= quota) {
    // Connections without an authenticated hello never hold more than the quota: the oldest
    // waiting one makes room (a client with the token is through its hello in milliseconds).
    std::shared_ptr<Connection> oldest;
    for (const auto& c : connections)
      if (c->awaitingHello() && (!oldest || c->id() < oldest->id())) oldest = c;
    if (!oldest) return "unauthenticated_limit";
    connections.erase(oldest);  // no longer counted; it closes itself
    oldest->releaseAwaitingHello();
    *evict = oldest;
  }
  if (static_cast<int>(connections.size()) >= options.max_connections) return "connection_limit";
  return "";
}

proto::json Server::Impl::sessionFigures(const Session& s) {
  return {{"session", s.id},         {"mode", s.mode},       {"planner", s.planner_name}, {"frames", s.frames.load()},
          {"replans", s.replans.load()}, {"stamp", s.last_stamp}};
}

void Server::Impl::closeSession(const std::string& id, const std::string& reason) {
  std::shared_ptr<Session> s;
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = sessions.find(id);
    if (it == sessions.end()) return;
    s = it->second;
    sessions.erase(it);
  }
  // Joining its threads may wait for a long call: never on an I/O thread.
  auto self = shared_from_this();
  auto job = [self, s, id, reason] {
    if (self->leases) self->claimForClose(*s);  // fleet.cpp
    s->shutdown();
    if (self->leases) self->leases->release(id);
    proto::json f = sessionFigures(*s);  // the worker has stopped: its fields are quiet
    f["reason"] = reason;
    f["state"] = s->finished ? "finished" : s->exploring ? "exploring" : "idle";
    f["termination"] = s->finished ? proto::json(s->termination) : proto::json();
    self->log.log(LogLevel::kInfo, "session.closed", f);
  };
  if (jobs) jobs->post(job);
  else job();  // the server is being destroyed: no I/O thread runs
}

void Server::Impl::detachSession(const std::shared_ptr<Session>& s) {
  {
    std::lock_guard<std::mutex> lock(mu);
    if (!sessions.count(s->id)) return;
    s->detached = true;
    s->detached_since = std::chrono::steady_clock::now();
    s->owner.reset();
    log.log(LogLevel::kInfo, "session.detached", {{"session", s->id}, {"reason", "connection gone; kept for session.resume"}});
  }
  if (leases) parkSession(s);  // fleet.cpp: any server may resume it now
}

void Server::Impl::watchFailures(const std::shared_ptr<Session>& s) {
  std::weak_ptr<Impl> server = shared_from_this();
  std::weak_ptr<Session> session = s;
  s->on_failure = [server, session](const std::string& what) {
    auto impl = server.lock();
    auto held = session.lock();
    if (impl && held) impl->failSession(held, what + " (a server bug)");
  };
}

void Server::Impl::failSession(const std::shared_ptr<Session>& s, const std::string& what) {
  log.log(LogLevel::kError, "session.failed", {{"session", s->id}, {"reason", what}});
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = sessions.find(s->id);
    if (it != sessions.end() && it->second == s) sessions.erase(it);
  }
  if (leases) leases->release(s->id);  // the snapshot stays (as without leases); anyone may resume it
  if (auto c = s->owner.lock()) {
    c->send(errorReply(nullptr, proto::makeError(proto::ErrorClass::kInternalError,
                                                 "session " + s->id + " ended: " + what,
                                                 {{"session", s->id}})));
    c->forgetSession(s);
  }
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
  for (const auto& id : expired) closeSession(id, "detached longer than --idle-timeout-s");
  // The per-call planning budget: a call that ran too long, still running or finished since the
  // last tick, ends its session (its thread is left to finish that call; every loop in it is bounded).
  std::vector<std::pair<std::shared_ptr<Session>, double>> over;
  if (options.planning_budget_s > 0) {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [id, s] : sessions) {
      const double busy = s->takeLongestCallS();
      if (busy > options.planning_budget_s) over.emplace_back(s, busy);
    }
  }
  for (const auto& [s, busy] : over) {
    s->abandon();
    failSession(s, "a call ran " + std::to_string(busy) + " s, more than the planning budget of " +
                       std::to_string(options.planning_budget_s) + " s (--planning-budget-s)");
  }
  auto self = shared_from_this();
  tick_timer.expires_after(std::chrono::seconds(1));
  tick_timer.async_wait([self](boost::system::error_code ec) {
    if (!ec) self->tick();
  });
}

Server::Server(const ServerOptions& options) : impl_(std::make_shared<Impl>(options)) {}

Server::~Server() {
  stop();
  impl_->jobs.reset();  // runs the queued creates and closes, joins
  std::vector<std::shared_ptr<Session>> left;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    for (auto& [id, s] : impl_->sessions) left.push_back(s);
    impl_->sessions.clear();
    impl_->connections.clear();
  }
  // A graceful end keeps crash-safe sessions: each worker writes its last snapshot, then (fleet)
  // its lease is released so that another server resumes it at once.
  for (auto& s : left) s->shutdown(/*final_snapshot=*/true);
  if (impl_->leases)
    for (auto& s : left) impl_->leases->release(s->id);
  impl_->stopFleet();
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
    impl_->startFleet();
    if (!impl_->options.state_dir.empty() && !impl_->restoreSnapshots(why)) return false;
  } catch (const std::exception& e) {
    if (why) *why = "cannot listen on " + impl_->options.host + ":" + std::to_string(impl_->options.port) + ": " + e.what();
    return false;
  }
  impl_->accept();
  impl_->tick();
  const bool loopback = asio::ip::make_address(impl_->options.host).is_loopback();
  impl_->log.log(loopback || !impl_->options.token.empty() ? LogLevel::kInfo : LogLevel::kWarn, "server.started",
                 {{"host", impl_->options.host}, {"state_dir", impl_->options.state_dir},
                  {"snapshot_interval_s", impl_->options.snapshot_interval_s},
                  {"insecure", !loopback && impl_->options.token.empty()}, {"port", port()}, {"max_sessions", impl_->options.max_sessions},
                  {"max_connections", impl_->options.max_connections}, {"restored_sessions", impl_->restored},
                  {"token_required", !impl_->options.token.empty()}, {"version", impl_->options.server_version}});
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
  proto::json errors = proto::json::object();
  size_t sessions = 0;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    for (const auto& [cls, n] : impl_->error_counts) errors[cls] = n;
    sessions = impl_->sessions.size();
  }
  impl_->log.log(LogLevel::kInfo, "server.stopped", {{"sessions_left", sessions}, {"errors", errors}});
}

void Server::stop(const std::string& reason) {
  if (impl_->stopping.exchange(true)) return;
  impl_->log.log(LogLevel::kInfo, "server.stopping", {{"reason", reason}});
  // A weak reference: when the loop never runs (start() failed), the queued handler must not keep
  // Impl, and with it the io_context that holds the handler, alive (a cycle LeakSanitizer reported).
  asio::post(impl_->io, [weak = std::weak_ptr<Impl>(impl_)] {
    const auto impl = weak.lock();
    if (!impl) return;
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
