// One client connection: its socket on a strand, the framer, the outgoing queue with back-pressure
// and slow-client dropping, the idle timer and the request-rate limit. Not here: what a method does
// (dispatch.h), session threads (session_host.h).
#pragma once

#include <array>
#include <boost/asio.hpp>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "faep/proto/messages.h"
#include "faep/server/framer.h"
#include "faep/server/server.h"

namespace faep::server {

class Session;

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<Server::Impl> server, boost::asio::ip::tcp::socket socket);

  // over_limit: the connection limit was reached; the client gets a final error and nothing else.
  // Thread-safe: the rest runs on the connection's strand (the accept handler is not on it, and
  // the socket and timers must only be touched from the strand).
  void start(bool over_limit = false);
  // Thread-safe: queue a message (and attachment) for the socket; recorded as "out" in
  // record_for's recording when it has one.
  void send(proto::json msg, std::string attachment = std::string(), bool droppable = false,
            const std::shared_ptr<Session>& record_for = nullptr);
  // Thread-safe: a final error line, then close.
  void sendAndClose(const proto::Error& e);
  void closeFromServer();
  // Thread-safe: s is no longer this connection's (it ended on a failure).
  void forgetSession(const std::shared_ptr<Session>& s);
  // A result for a request that had an id (none without one), recorded in s's recording.
  void reply(const std::shared_ptr<Session>& s, const proto::json& id, bool has_id, proto::json result,
             std::string att = std::string());

  // For the method handlers (dispatch.h); strand only.
  Server::Impl& server() { return *server_; }
  std::vector<std::shared_ptr<Session>>& sessions() { return sessions_; }
  bool authenticated() const { return authenticated_; }
  void setAuthenticated() { authenticated_ = true; }
  uint64_t dropped() const { return dropped_; }
  uint64_t id() const { return id_; }

 private:
  struct Outgoing {
    std::string data;
    bool droppable = false;   // status: a newer one follows
    bool trajectory = false;  // superseded by a newer trajectory of the same session
    std::string session;
    std::string error_class;  // an error line: its class (counted for the log)
    static Outgoing plain(std::string d) {
      Outgoing o;
      o.data = std::move(d);
      return o;
    }
  };

  void startOnStrand(bool over_limit);
  void enqueue(Outgoing o);
  void armIdleTimer();
  bool takeToken();
  void writeNext();
  void read();
  void onEvent(FramerEvent& e);
  void close();
  void cleanup();

  std::shared_ptr<Server::Impl> server_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::strand<boost::asio::ip::tcp::socket::executor_type> strand_;
  Framer framer_;
  std::array<char, 1 << 16> buf_{};
  boost::asio::steady_timer retry_timer_;
  boost::asio::steady_timer idle_timer_;
  double tokens_ = 1.0;
  std::chrono::steady_clock::time_point last_refill_;
  std::deque<Outgoing> outq_;
  size_t out_bytes_ = 0;
  bool writing_ = false, closed_ = false, cleaned_ = false, close_after_write_ = false, authenticated_ = false;
  uint64_t dropped_ = 0;
  // For the log: connection number, peer address, why it closed, messages read, errors by class.
  uint64_t id_ = 0;
  std::string peer_, close_reason_;
  std::chrono::steady_clock::time_point opened_;
  uint64_t messages_ = 0;
  bool refused_ = false;
  std::map<std::string, uint64_t> errors_;
  std::vector<std::shared_ptr<Session>> sessions_;
};

}  // namespace faep::server
