// One client connection (connection.h): greeting, reading through the framer in bounded turns, the
// outgoing queue (Outbox) and the incoming budget, the hello deadline, idle, rate and refusal
// limits, close. Not here: the method handlers (dispatch.cpp).
#include "connection.h"

#include <algorithm>

#include "dispatch.h"
#include "faep/proto/version.h"
#include "server_impl.h"
#include "session_host.h"
#include "wire.h"

namespace faep::server {

namespace asio = boost::asio;
using asio::ip::tcp;
using proto::ErrorClass;
using proto::json;

// Messages handled per turn of a connection before its strand yields the I/O thread: a client
// that floods junk or requests gets its share, never the thread (issue #19).
constexpr size_t kMessagesPerTurn = 16;

Connection::Connection(std::shared_ptr<Server::Impl> server, tcp::socket socket)
    : server_(std::move(server)),
      socket_(std::move(socket)),
      strand_(socket_.get_executor()),
      framer_(server_->options.max_line_bytes, server_->options.max_attachment_bytes),
      retry_timer_(socket_.get_executor()),
      idle_timer_(socket_.get_executor()),
      hello_timer_(socket_.get_executor()),
      outbox_(server_->options.max_outgoing_bytes) {
  tokens_ = std::max(1.0, server_->options.max_request_rate_hz);
  last_refill_ = opened_ = std::chrono::steady_clock::now();
  id_ = server_->next_connection++;
  boost::system::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? "?" : ep.address().to_string() + ":" + std::to_string(ep.port());
}

void Connection::start(const std::string& refusal) {
  auto self = shared_from_this();
  asio::dispatch(strand_, [self, refusal] { self->startOnStrand(refusal); });
}

void Connection::startOnStrand(const std::string& refusal) {
  if (!refusal.empty()) {
    // The connection limit, or (unauthenticated_limit) the quota of connections waiting for their hello.
    const bool conn = refusal == "connection_limit";
    const char* key = conn ? "max_connections" : "max_unauthenticated";
    const int limit = conn ? server_->options.max_connections : server_->options.max_unauthenticated;
    refused_ = true;
    server_->log.log(LogLevel::kWarn, "connection.refused", {{"connection", id_}, {"peer", peer_}, {"reason", refusal}, {key, limit}});
    sendAndClose(proto::makeError(ErrorClass::kConnectionLimit,
                                  conn ? "the server already serves " + std::to_string(limit) +
                                             " connections (--max-connections); try again later"
                                       : "the server already has " + std::to_string(limit) +
                                             " connections waiting for their hello (--max-unauthenticated); try again later",
                                  {{key, limit}}));
    return;
  }
  armHelloTimer();
  armIdleTimer();
  json caps = {"lockstep", "live", "frame.depth:16UC1", "frame.depth:32FC1", "frame.depth:16UC1+zstd", "frame.depth:32FC1+zstd",
               "frame.depth:decimated", "frame.points", "attachments", "base64",
               "map.get:octomap-bt", "frontiers.get", "record"};
  json hello = {{"method", "hello"},
                {"params",
                 {{"protocol", proto::kProtocolName},
                  {"protocols", proto::acceptedProtocols()},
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
                    {"max_request_rate_hz", server_->options.max_request_rate_hz},
                    {"max_outgoing_bytes", server_->options.max_outgoing_bytes},
                    {"max_incoming_bytes", server_->options.max_incoming_bytes},
                    {"hello_timeout_s", server_->options.hello_timeout_s},
                    {"max_consecutive_errors", server_->options.max_consecutive_errors},
                    {"max_sessions_per_connection", server_->options.max_sessions_per_connection}}}}}};
  server_->log.log(LogLevel::kInfo, "connection.accepted", {{"connection", id_}, {"peer", peer_}});
  send(hello);
  read();
}

void Connection::send(json msg, std::string attachment, bool droppable, const std::shared_ptr<Session>& record_for) {
  if (record_for && record_for->ended()) return;  // its internal_error was the session's last line
  if (record_for && record_for->recorder) record_for->recorder->write("out", msg, attachment);
  Outgoing o;
  o.line.droppable = droppable;
  if (msg.contains("error") && msg["error"].is_object()) o.error_class = msg["error"].value("class", "unknown");
  if (msg.contains("method") && msg["method"] == "trajectory") {
    o.line.trajectory = true;
    o.line.session = msg["params"].value("session", "");
  }
  o.line.data = frame(std::move(msg), attachment);
  if (record_for) record_for->bytes_out += o.line.data.size();
  auto self = shared_from_this();
  asio::post(strand_, [self, o = std::move(o)]() mutable { self->enqueue(std::move(o)); });
}

void Connection::sendAndClose(const proto::Error& e) {
  auto self = shared_from_this();
  asio::post(strand_, [self, e] { self->finalError(e); });
}

void Connection::finalError(const proto::Error& e) {
  const std::string cls = proto::errorClassName(e.cls);
  Outgoing o = Outgoing::plain(frame(errorReply(nullptr, e), ""));
  o.error_class = cls;
  if (close_reason_.empty()) close_reason_ = "error " + cls;
  enqueue(std::move(o));
  close_after_write_ = final_queued_ = true;
  if (!writing_) close();
}

void Connection::closeFromServer() {
  auto self = shared_from_this();
  asio::post(strand_, [self] {
    self->close_reason_ = "server stopping";
    proto::json params = {{"reason", "server stopping"}};
    if (!self->server().options.advertise.empty()) params["reconnect"] = self->server().options.advertise;  // fleet
    self->enqueue(Outgoing::plain(frame({{"method", "shutdown"}, {"params", params}}, "")));
    self->close_after_write_ = true;
    if (!self->writing_) self->close();
  });
}

void Connection::forgetSession(const std::shared_ptr<Session>& s) {
  auto self = shared_from_this();
  asio::post(strand_, [self, s] {
    auto& v = self->sessions_;
    v.erase(std::remove(v.begin(), v.end(), s), v.end());
  });
}

void Connection::post(std::function<void()> fn) {
  auto self = shared_from_this();
  asio::post(strand_, [self, fn = std::move(fn)] { fn(); });
}

void Connection::countAsAwaitingHello() {
  awaiting_hello_ = true;
  ++server_->unauthenticated;
}

void Connection::releaseAwaitingHello() {
  if (awaiting_hello_.exchange(false)) --server_->unauthenticated;
}

void Connection::evict() {
  auto self = shared_from_this();
  asio::post(strand_, [self] {
    if (self->closed_) return;  // (it may have just sent its hello: it was uncounted anyway)
    self->close_reason_ = "evicted: a newer connection waits for its hello (--max-unauthenticated)";
    self->sendAndClose(proto::makeError(ErrorClass::kConnectionLimit,
                                        "closed for a newer connection: more than " +
                                            std::to_string(self->server_->options.max_unauthenticated) +
                                            " connections waited for their hello (--max-unauthenticated)",
                                        {{"max_unauthenticated", self->server_->options.max_unauthenticated}}));
  });
}

void Connection::setAuthenticated() {
  authenticated_ = true;
  hello_timer_.cancel();
  releaseAwaitingHello();
}

void Connection::armHelloTimer() {
  if (server_->options.token.empty() || !(server_->options.hello_timeout_s > 0)) return;
  hello_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(server_->options.hello_timeout_s)));
  auto self = shared_from_this();
  hello_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code ec) {
    if (ec || self->closed_ || self->authenticated_) return;
    self->close_reason_ = "no authenticated hello within --hello-timeout-s";
    self->sendAndClose(proto::makeError(ErrorClass::kUnauthorized,
                                        "no hello with the server's token within " +
                                            std::to_string(self->server_->options.hello_timeout_s) + " s (--hello-timeout-s)",
                                        {{"hello_timeout_s", self->server_->options.hello_timeout_s}}));
  }));
}

// Slow-client policy (outbox.h): status lines and superseded trajectories are dropped past the
// budget; past twice it the client is not reading and gets one `overloaded` line, then the close.
void Connection::enqueue(Outgoing o) {
  if (closed_ || overloaded_ || final_queued_) return;  // nothing goes behind a final error line
  if (!o.error_class.empty()) {
    ++errors_[o.error_class];
    server_->log.log(LogLevel::kDebug, "error.sent", {{"connection", id_}, {"class", o.error_class}});
  }
  const uint64_t dropped_before = outbox_.dropped();
  const Outbox::Verdict v = outbox_.push(std::move(o.line));
  server_->dropped_total += outbox_.dropped() - dropped_before;
  if (v == Outbox::Verdict::kOverloaded) return overload();
  if (!writing_) writeNext();
}

void Connection::overload() {
  overloaded_ = true;
  close_reason_ = "overloaded: the client does not read (--max-outgoing-bytes)";
  ++errors_["overloaded"];
  server_->log.log(LogLevel::kWarn, "connection.overloaded",
                   {{"connection", id_}, {"peer", peer_}, {"queued_bytes", outbox_.bytes()},
                    {"max_outgoing_bytes", server_->options.max_outgoing_bytes}});
  const size_t budget = server_->options.max_outgoing_bytes;
  outbox_.clearForFinal(frame(errorReply(nullptr, proto::makeError(ErrorClass::kOverloaded,
                                                                  "more than " + std::to_string(2 * budget) +
                                                                      " bytes of replies queued for a client that does not "
                                                                      "read (--max-outgoing-bytes); closing the connection",
                                                                  {{"max_outgoing_bytes", budget}})),
                              ""));
  close_after_write_ = true;
  retry_timer_.cancel();  // no more reading
  // The final line may never be read either: close after a short grace regardless.
  idle_timer_.expires_after(std::chrono::milliseconds(500));
  auto self = shared_from_this();
  idle_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code ec) {
    if (!ec) self->close();
  }));
  if (!writing_) writeNext();
}

void Connection::armIdleTimer() {
  if (!(server_->options.idle_timeout_s > 0) || closed_ || overloaded_) return;
  idle_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(server_->options.idle_timeout_s)));
  auto self = shared_from_this();
  idle_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code ec) {
    if (ec || self->closed_) return;  // re-armed or closed
    self->enqueue(Outgoing::plain(frame({{"method", "shutdown"},
                                  {"params", {{"reason", "idle for " + std::to_string(self->server_->options.idle_timeout_s) +
                                                             " s (--idle-timeout-s)"}}}},
                                 "")));
    self->close_reason_ = "idle timeout (--idle-timeout-s)";
    self->close_after_write_ = true;
    if (!self->writing_) self->close();
  }));
}

// Token bucket: false when this message is over the connection's request rate.
bool Connection::takeToken() {
  const double rate = server_->options.max_request_rate_hz;
  if (!(rate > 0)) return true;
  const auto now = std::chrono::steady_clock::now();
  tokens_ = std::min(std::max(1.0, rate), tokens_ + rate * std::chrono::duration<double>(now - last_refill_).count());
  last_refill_ = now;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

void Connection::writeNext() {
  if (outbox_.empty()) {
    writing_ = false;
    if (close_after_write_) close();
    return;
  }
  writing_ = true;
  auto self = shared_from_this();
  // The front line stays in the outbox (and is never dropped) until it is written.
  asio::async_write(socket_, asio::buffer(outbox_.front()),
                    asio::bind_executor(strand_, [self](boost::system::error_code ec, size_t) {
                      if (self->closed_) return;
                      self->outbox_.popFront();
                      if (ec) {
                        if (self->close_reason_.empty()) self->close_reason_ = "write failed: " + ec.message();
                        self->close();
                        return;
                      }
                      self->writeNext();
                    }));
}

void Connection::read() {
  if (closed_ || overloaded_ || stop_reading_) return;
  // Back-pressure: while a session of this connection has a long queue, or the connection's
  // queued incoming bytes are over --max-incoming-bytes, wait before reading.
  size_t queued_bytes = 0;
  bool wait = false;
  for (const auto& s : sessions_) {
    queued_bytes += s->queuedBytes();
    if (s->queueDepth() > server_->options.max_session_queue) wait = true;
  }
  if (wait || queued_bytes > server_->options.max_incoming_bytes) {
    auto self = shared_from_this();
    retry_timer_.expires_after(std::chrono::milliseconds(2));
    retry_timer_.async_wait(asio::bind_executor(strand_, [self](boost::system::error_code ec) {
      if (!ec) self->read();
    }));
    return;
  }
  auto self = shared_from_this();
  socket_.async_read_some(asio::buffer(buf_), asio::bind_executor(strand_, [self](boost::system::error_code ec, size_t n) {
                            if (self->closed_ || self->overloaded_) return;
                            if (ec) {
                              // EOF or reset; a client vanishing mid-attachment loses that message only.
                              if (self->close_reason_.empty())
                                self->close_reason_ = ec == boost::asio::error::eof ? "client closed" : "read failed: " + ec.message();
                              self->close();
                              return;
                            }
                            self->buf_fed_ = 0;
                            self->buf_len_ = n;
                            self->drain();
                          }));
}

void Connection::drain() {
  if (closed_ || overloaded_) return;
  std::vector<FramerEvent> events;
  buf_fed_ += framer_.feed(buf_.data() + buf_fed_, buf_len_ - buf_fed_, &events, kMessagesPerTurn);
  // Only messages (and malformed ones) count as activity: blank lines do not.
  if (!events.empty()) armIdleTimer();
  for (auto& e : events) {
    if (closed_ || overloaded_ || stop_reading_) return;
    onEvent(e);
  }
  if (closed_ || overloaded_ || stop_reading_ || framer_.dead()) return;
  if (buf_fed_ < buf_len_) {
    // The next turn goes behind every handler already queued on the I/O threads.
    auto self = shared_from_this();
    asio::post(strand_, [self] { self->drain(); });
    return;
  }
  read();
}

void Connection::countOutcome(bool refused, const std::string& cls) {
  if (!refused) {
    consecutive_errors_ = 0;
    return;
  }
  last_error_class_ = cls;
  const int limit = server_->options.max_consecutive_errors;
  if (limit <= 0 || ++consecutive_errors_ < limit || stop_reading_) return;
  close_reason_ = "too many errors: " + std::to_string(limit) + " refused messages in a row (--max-consecutive-errors)";
  stop_reading_ = true;  // nothing more is read; the final line goes behind the replies already posted
  retry_timer_.cancel();
  sendAndClose(proto::makeError(ErrorClass::kTooManyErrors,
                                std::to_string(limit) + " messages in a row were refused (the last: " + cls +
                                    "); closing the connection (--max-consecutive-errors)",
                                {{"max_consecutive_errors", limit}, {"last_class", cls}}));
}

void Connection::onEvent(FramerEvent& e) {
  switch (e.kind) {
    case FramerEvent::Kind::kMessage:
      ++messages_;
      if (server_->log.enabled(LogLevel::kDebug)) {  // per-message lines: debug only
        const json& m = e.message.msg;
        server_->log.log(LogLevel::kDebug, "message",
                         {{"connection", id_}, {"method", m.contains("method") ? m["method"] : json()},
                          {"session", m.contains("params") && m["params"].is_object() && m["params"].contains("session")
                                          ? m["params"]["session"] : json()},
                          {"attachment_bytes", e.message.attachment.size()}});
      }
      if (!takeToken()) {
        const json& m = e.message.msg;
        const json id = m.contains("id") && (m["id"].is_number_integer() || m["id"].is_string()) ? m["id"] : json();
        send(errorReply(id, proto::makeError(ErrorClass::kRateLimited,
                                             "more than " + std::to_string(server_->options.max_request_rate_hz) +
                                                 " messages per second on this connection (--max-request-rate); message dropped",
                                             {{"max_request_rate_hz", server_->options.max_request_rate_hz}})));
        countOutcome(true, "rate_limited");
        break;
      }
      {
        std::string cls;
        const bool refused = !handleMessage(*this, e.message, &cls);
        countOutcome(refused, cls);
      }
      break;
    case FramerEvent::Kind::kError:
      send(errorReply(e.id, e.error));
      countOutcome(true, proto::errorClassName(e.error.cls));
      break;
    case FramerEvent::Kind::kFatal: sendAndClose(e.error); break;
  }
}

void Connection::close() {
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
  hello_timer_.cancel();
  cleanup();
}

void Connection::cleanup() {
  if (cleaned_) return;
  cleaned_ = true;
  releaseAwaitingHello();
  // A vanished client's sessions: closed, or kept (detached) for a reconnect when they are
  // crash-safe; on a server stop they are snapshotted by the stop itself.
  for (const auto& s : sessions_) {
    if (server_->stopping) continue;
    {
      std::lock_guard<std::mutex> lock(server_->mu);  // taken over by a resume (dispatch.cpp) meanwhile
      if (s->owner.lock().get() != this) continue;
    }
    if (!server_->options.state_dir.empty()) server_->detachSession(s);
    else server_->closeSession(s->id, "connection closed: " + close_reason_);
  }
  sessions_.clear();
  proto::json errors = proto::json::object();
  {
    std::lock_guard<std::mutex> lock(server_->mu);
    server_->connections.erase(shared_from_this());
    for (const auto& [cls, n] : errors_) {
      errors[cls] = n;
      server_->error_counts[cls] += n;
    }
  }
  if (refused_) return;  // logged as connection.refused
  server_->log.log(LogLevel::kInfo, "connection.closed",
                   {{"connection", id_}, {"peer", peer_}, {"reason", close_reason_.empty() ? "closed" : close_reason_},
                    {"duration_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_).count()},
                    {"messages", messages_}, {"errors", errors}});
}

void Connection::reply(const std::shared_ptr<Session>& s, const json& id, bool has_id, json result, std::string att) {
  if (!has_id) return;
  send({{"id", id}, {"result", std::move(result)}}, std::move(att), false, s);
}

}  // namespace faep::server
