// One client connection (connection.h): greeting, reading through the framer, the outgoing queue
// and its slow-client policy, idle and rate limits, close. Not here: the method handlers (dispatch.cpp).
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

Connection::Connection(std::shared_ptr<Server::Impl> server, tcp::socket socket)
    : server_(std::move(server)),
      socket_(std::move(socket)),
      strand_(socket_.get_executor()),
      framer_(server_->options.max_line_bytes, server_->options.max_attachment_bytes),
      retry_timer_(socket_.get_executor()),
      idle_timer_(socket_.get_executor()) {
  tokens_ = std::max(1.0, server_->options.max_request_rate_hz);
  last_refill_ = opened_ = std::chrono::steady_clock::now();
  id_ = server_->next_connection++;
  boost::system::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? "?" : ep.address().to_string() + ":" + std::to_string(ep.port());
}

void Connection::start(bool over_limit) {
  auto self = shared_from_this();
  asio::dispatch(strand_, [self, over_limit] { self->startOnStrand(over_limit); });
}

void Connection::startOnStrand(bool over_limit) {
  if (over_limit) {
    refused_ = true;
    server_->log.log(LogLevel::kWarn, "connection.refused",
                     {{"connection", id_}, {"peer", peer_}, {"reason", "connection_limit"},
                      {"max_connections", server_->options.max_connections}});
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
  server_->log.log(LogLevel::kInfo, "connection.accepted", {{"connection", id_}, {"peer", peer_}});
  send(hello);
  read();
}

void Connection::send(json msg, std::string attachment, bool droppable, const std::shared_ptr<Session>& record_for) {
  if (record_for && record_for->recorder) record_for->recorder->write("out", msg, attachment);
  Outgoing o;
  o.droppable = droppable;
  if (msg.contains("error") && msg["error"].is_object()) o.error_class = msg["error"].value("class", "unknown");
  if (msg.contains("method") && msg["method"] == "trajectory") {
    o.trajectory = true;
    o.session = msg["params"].value("session", "");
  }
  o.data = frame(std::move(msg), attachment);
  auto self = shared_from_this();
  asio::post(strand_, [self, o = std::move(o)]() mutable { self->enqueue(std::move(o)); });
}

void Connection::sendAndClose(const proto::Error& e) {
  auto self = shared_from_this();
  asio::post(strand_, [self, data = frame(errorReply(nullptr, e), ""), cls = std::string(proto::errorClassName(e.cls))]() mutable {
    Outgoing o = Outgoing::plain(std::move(data));
    o.error_class = cls;
    if (self->close_reason_.empty()) self->close_reason_ = "error " + cls;
    self->enqueue(std::move(o));
    self->close_after_write_ = true;
    if (!self->writing_) self->close();
  });
}

void Connection::closeFromServer() {
  auto self = shared_from_this();
  asio::post(strand_, [self] {
    self->close_reason_ = "server stopping";
    self->enqueue(Outgoing::plain(frame({{"method", "shutdown"}, {"params", {{"reason", "server stopping"}}}}, "")));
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

// Slow-client policy: past max_outgoing_bytes queued, the oldest droppable lines (status) and
// trajectories superseded by a newer one of the same session are dropped first (the newest
// trajectory is always kept); a new status line that still does not fit is dropped; past twice
// the bound the client is not reading at all and the connection is closed (`overloaded`).
void Connection::enqueue(Outgoing o) {
  if (closed_) return;
  if (!o.error_class.empty()) {
    ++errors_[o.error_class];
    server_->log.log(LogLevel::kDebug, "error.sent", {{"connection", id_}, {"class", o.error_class}});
  }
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
    close_reason_ = "overloaded: the client does not read (--max-outgoing-bytes)";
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

void Connection::armIdleTimer() {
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
                        if (self->close_reason_.empty()) self->close_reason_ = "write failed: " + ec.message();
                        self->close();
                        return;
                      }
                      self->writeNext();
                    }));
}

void Connection::read() {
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
                              if (self->close_reason_.empty())
                                self->close_reason_ = ec == boost::asio::error::eof ? "client closed" : "read failed: " + ec.message();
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
        break;
      }
      handleMessage(*this, e.message);
      break;
    case FramerEvent::Kind::kError: send(errorReply(e.id, e.error)); break;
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
  cleanup();
}

void Connection::cleanup() {
  if (cleaned_) return;
  cleaned_ = true;
  // A vanished client's sessions: closed, or kept (detached) for a reconnect when they are
  // crash-safe; on a server stop they are snapshotted by the stop itself.
  for (const auto& s : sessions_) {
    if (server_->stopping) continue;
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
