// One client connection: its socket on a strand, the framer (a bounded number of messages per
// turn), the outgoing queue (outbox.h) and the incoming byte budget, the hello deadline, the idle
// timer, the request-rate limit and the limit on refused messages in a row. Not here: what a method
// does (dispatch.h), session threads (session_host.h).
#pragma once

#include <array>
#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "faep/proto/messages.h"
#include "faep/server/framer.h"
#include "faep/server/outbox.h"
#include "faep/server/server.h"

namespace faep::server {

class Session;

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<Server::Impl> server, boost::asio::ip::tcp::socket socket);

  // refusal: empty, or why the connection is refused (the connection limit or the quota of
  // connections waiting for their hello); then the client gets a final error and nothing else.
  // Thread-safe: the rest runs on the connection's strand (the accept handler is not on it, and
  // the socket and timers must only be touched from the strand).
  void start(const std::string& refusal = std::string());
  // Thread-safe: queue a message (and attachment) for the socket; recorded as "out" in
  // record_for's recording when it has one.
  void send(proto::json msg, std::string attachment = std::string(), bool droppable = false,
            const std::shared_ptr<Session>& record_for = nullptr);
  // Thread-safe: a final error line, then close.
  void sendAndClose(const proto::Error& e);
  void closeFromServer();
  // Thread-safe: s is no longer this connection's (it ended on a failure).
  void forgetSession(const std::shared_ptr<Session>& s);
  // Thread-safe: run fn on the connection's strand (where sessions() and the socket live).
  void post(std::function<void()> fn);
  // A result for a request that had an id (none without one), recorded in s's recording.
  void reply(const std::shared_ptr<Session>& s, const proto::json& id, bool has_id, proto::json result,
             std::string att = std::string());

  // For the method handlers (dispatch.h); strand only.
  Server::Impl& server() { return *server_; }
  std::vector<std::shared_ptr<Session>>& sessions() { return sessions_; }
  bool authenticated() const { return authenticated_; }
  // A successful hello: the hello deadline is off and the connection leaves the quota of
  // connections waiting for theirs.
  void setAuthenticated();
  // Thread-safe: a token is required and this connection has not sent it yet.
  bool awaitingHello() const { return awaiting_hello_.load(); }
  // Thread-safe: closed to make room for a newer connection waiting for its hello.
  void evict();
  // Server::Impl::accept (under its mu): counted in Server::Impl::unauthenticated until
  // releaseAwaitingHello (the hello, the close or an eviction; only the first counts).
  void countAsAwaitingHello();
  void releaseAwaitingHello();
  uint64_t dropped() const { return outbox_.dropped(); }
  // Sessions held or being built (session.create admitted, not yet registered): the quota of
  // --max-sessions-per-connection. Strand only.
  int sessionCount() const { return static_cast<int>(sessions_.size()) + creating_; }
  void beginCreate() { ++creating_; }
  void endCreate() { --creating_; }
  uint64_t id() const { return id_; }
  bool closed() const { return closed_; }

 private:
  struct Outgoing {
    Outbox::Line line;
    std::string error_class;  // an error line: its class (counted for the log)
    static Outgoing plain(std::string d) {
      Outgoing o;
      o.line.data = std::move(d);
      return o;
    }
  };

  void startOnStrand(const std::string& refusal);
  // Strand: e as the final line (id null), then close.
  void finalError(const proto::Error& e);
  void armHelloTimer();
  // The client does not read: one final `overloaded` line, then the socket is closed (at the
  // latest after a short grace, since that line may never be read either).
  void overload();
  void enqueue(Outgoing o);
  void armIdleTimer();
  bool takeToken();
  void writeNext();
  void read();
  // One turn: feeds at most kMessagesPerTurn messages of the bytes read, then yields the I/O
  // thread (re-posts itself) so that every other connection gets its turn before the next one.
  void drain();
  void onEvent(FramerEvent& e);
  // A message was refused (refused) or accepted; past --max-consecutive-errors refusals in a row
  // the connection gets a final too_many_errors line and is closed.
  void countOutcome(bool refused, const std::string& cls);
  void close();
  void cleanup();

  std::shared_ptr<Server::Impl> server_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::strand<boost::asio::ip::tcp::socket::executor_type> strand_;
  Framer framer_;
  std::array<char, 1 << 16> buf_{};
  size_t buf_fed_ = 0, buf_len_ = 0;  // buf_[buf_fed_, buf_len_): read, not yet fed to the framer
  int consecutive_errors_ = 0;
  std::string last_error_class_;
  int creating_ = 0;
  boost::asio::steady_timer retry_timer_;
  boost::asio::steady_timer idle_timer_;
  boost::asio::steady_timer hello_timer_;
  double tokens_ = 1.0;
  std::chrono::steady_clock::time_point last_refill_;
  Outbox outbox_;
  bool writing_ = false, closed_ = false, cleaned_ = false, close_after_write_ = false, authenticated_ = false;
  bool overloaded_ = false;
  bool stop_reading_ = false;  // a final error is on its way: nothing more is read
  bool final_queued_ = false;  // the final error line is queued: nothing goes behind it
  std::atomic<bool> awaiting_hello_{false};  // counted in Server::Impl::unauthenticated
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
