// The faep/1 TCP server (Boost.Asio): connections, framing, per-session workers, recording.
// Nothing algorithmic lives here: each session wraps a sim::PlanningSession.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace faep::server {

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
  // Bounded outgoing queue per connection (bytes): past it, droppable notifications (status) are
  // dropped; past twice it the connection is closed with an `overloaded` error.
  size_t max_outgoing_bytes = 64u << 20;
  // Incoming messages queued per session before the connection stops reading (back-pressure).
  size_t max_session_queue = 64;
  // When non-empty, clients must send this token in their `hello` before anything else.
  std::string token;
  std::string server_version = "0.1.0";
};

class Server {
 public:
  explicit Server(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds and listens; false with a message when the address cannot be bound.
  bool start(std::string* why);
  // The bound port (after start()).
  uint16_t port() const;
  // Serves until stop() (runs the I/O loop on the calling thread).
  void run();
  // Graceful stop from any thread: closes the listener, every connection and session, then run()
  // returns.
  void stop();

  // Implementation detail (public so that the connection code can name it).
  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace faep::server
