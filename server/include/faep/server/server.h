// The faep/1 TCP server (Boost.Asio): connections, framing, per-session workers, recording.
// Nothing algorithmic lives here: each session wraps a service::PlanningSession.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace faep::server {

class SessionObserver;

struct ServerOptions {
  // Address to bind; loopback by default. Port 0 picks an ephemeral port (see Server::port()).
  std::string host = "127.0.0.1";
  uint16_t port = 7447;
  // Concurrent sessions over all connections.
  int max_sessions = 8;
  // When set, each session's incoming and outgoing messages go to DIR/session-<id>.ndjson.
  std::string record_dir;
  // Framing limits (bytes): a longer line or attachment is answered with an error and skipped.
  size_t max_line_bytes = 1u << 20;
  size_t max_attachment_bytes = 16u << 20;
  // Bounded outgoing queue per connection (bytes): past it, droppable notifications (status) and
  // superseded trajectories are dropped; past twice it the client gets one `overloaded` error and
  // the connection is closed (server/include/faep/server/outbox.h).
  size_t max_outgoing_bytes = 64u << 20;
  // Incoming messages queued per session before the connection stops reading (back-pressure).
  size_t max_session_queue = 64;
  // Bytes of incoming messages (lines + attachments) a connection may have queued to its sessions
  // and not yet run; past it the connection stops reading until the sessions catch up.
  size_t max_incoming_bytes = 256u << 20;
  // With a token: a connection must complete its hello within this many seconds, and at most
  // max_unauthenticated connections may wait for theirs (one more is refused, connection_limit).
  double hello_timeout_s = 10.0;
  int max_unauthenticated = 16;
  // Messages in a row refused while read and dispatched (framing, JSON, request shape, params,
  // unknown session, limits, rate): past it the connection gets one final too_many_errors and is
  // closed, so junk costs the I/O threads a bounded amount (0: never).
  int max_consecutive_errors = 100;
  // Sessions one connection may hold (created, being created or resumed); one more session.create
  // answers session_limit (0: only max_sessions).
  int max_sessions_per_connection = 4;
  // One call of a session's planner or worker (a frame, a policy round) running longer than this
  // ends the session with internal_error (s; 0: no budget).
  double planning_budget_s = 60.0;
  // When non-empty, clients must send this token in their `hello` before anything else (compared
  // in constant time).
  std::string token;
  // Concurrent connections; one more is answered with a final `connection_limit` error and closed.
  int max_connections = 64;
  // Largest map per session, in voxels of (exploration box + margin) / resolution^3; a larger
  // session.create is rejected (invalid_params). 64 Mi voxels are about 450 MB at 7 bytes each.
  uint64_t max_map_voxels = 64ull << 20;
  // A connection that sends nothing for this long is told `shutdown` and closed (s; 0: never).
  double idle_timeout_s = 300.0;
  // Incoming messages per second and connection (token bucket, burst of one second's worth);
  // a message over the rate is answered with `rate_limited` and not processed. 0: unlimited.
  double max_request_rate_hz = 10000.0;
  // Crash-safe sessions: when set, every session is snapshotted to DIR/session-<id>.snap (map,
  // configuration, vehicle state, policy timers) at most every snapshot_interval_s while it
  // changes and on a graceful stop; start() restores the snapshots found there as detached
  // sessions that a client takes over with `session.resume`. A connection that vanishes leaves its
  // sessions detached (not closed); detached sessions expire after idle_timeout_s.
  std::string state_dir;
  double snapshot_interval_s = 1.0;
  // Several servers may share state_dir (a fleet, deploy/k8s): a session is planned only by the
  // server holding its lease (faep/server/lease.h), which lasts lease_s without renewal. A
  // detached session is parked in the store (final snapshot, lease released) and any server's
  // session.resume takes it over. 0: no leases (one server per state_dir).
  double lease_s = 3.0;
  // Told to clients in the `shutdown` notification of a graceful stop (`reconnect`, HOST:PORT):
  // where to reconnect and resume, e.g. the fleet's Service address. Empty: not told.
  std::string advertise;
  std::string server_version = "0.1.0";
  // Event log on stderr (server/src/log.h): "error" | "warn" | "info" | "debug" (per-message lines),
  // format "text" | "json" (JSON lines).
  std::string log_level = "info";
  std::string log_format = "text";
  // Watches every session on the thread that owns its planner (faep serve --http: HttpView::observer()).
  std::shared_ptr<SessionObserver> observer;
};

class Server {
 public:
  explicit Server(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Restores state_dir's snapshots (when set), binds and listens; false with a message when the
  // address cannot be bound or a snapshot cannot be read.
  bool start(std::string* why);
  // The bound port (after start()).
  uint16_t port() const;
  // Sessions restored from state_dir by start().
  int restoredSessions() const;
  // Serves until stop() (runs the I/O loop on the calling thread).
  void run();
  // Graceful stop from any thread: closes the listener, every connection and session, then run()
  // returns.
  // reason (e.g. "SIGTERM") goes into the server.stopping log line.
  void stop(const std::string& reason = "stop()");

  // Implementation detail (public so that the connection code can name it).
  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace faep::server
