// The blocking faep/1 client (client.h).
#include "faep/client/client.h"

#include <algorithm>
#include <chrono>
#include <string_view>
#include <thread>

#include <boost/asio.hpp>

namespace faep::client {

namespace asio = boost::asio;
using asio::ip::tcp;

struct Client::Impl {
  asio::io_context io;
  tcp::socket socket{io};
  std::string buf;  // bytes read but not consumed
};

bool parseHostPort(const std::string& text, std::string* host, uint16_t* port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size()) return false;
  try {
    const int p = std::stoi(text.substr(colon + 1));
    if (p < 0 || p > 65535) return false;
    *host = text.substr(0, colon);
    *port = static_cast<uint16_t>(p);
    return true;
  } catch (...) {
    return false;
  }
}

Client::Client() : impl_(std::make_unique<Impl>()) {}
Client::~Client() { close(); }

void Client::close() {
  boost::system::error_code ec;
  if (impl_->socket.is_open()) {
    impl_->socket.shutdown(tcp::socket::shutdown_both, ec);
    impl_->socket.close(ec);
  }
  // A later connect() starts afresh (reconnects).
  impl_->buf.clear();
  pending_.clear();
}

bool Client::connect(const std::string& host, uint16_t port, std::string* why, const std::string& token) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address(host, ec);
  if (ec) {
    if (why) *why = "bad address '" + host + "'";
    return false;
  }
  impl_->socket.connect(tcp::endpoint(addr, port), ec);
  if (ec) {
    if (why) *why = "cannot connect to " + host + ":" + std::to_string(port) + ": " + ec.message();
    return false;
  }
  impl_->socket.set_option(tcp::no_delay(true), ec);
  Message hello;
  if (!readMessage(&hello, why)) return false;
  if (hello.msg.value("method", "") != "hello") {
    if (why) *why = "the server did not greet with hello";
    return false;
  }
  server_hello_ = hello.msg["params"];
  json params = {{"protocol", "faep/1.1"}, {"client", "faep-cpp"}};  // faep/1.1 (proto::kProtocolName)
  if (!token.empty()) params["token"] = token;
  json result;
  return callOk("hello", params, &result, why);
}

bool Client::send(json msg, const std::string& attachment, std::string* why) {
  if (!attachment.empty()) msg["attachment_bytes"] = attachment.size();
  std::string line = msg.dump();
  line += '\n';
  std::array<asio::const_buffer, 2> bufs = {asio::buffer(line), asio::buffer(attachment)};
  boost::system::error_code ec;
  asio::write(impl_->socket, bufs, ec);
  if (ec) {
    if (why) *why = "send failed: " + ec.message();
    return false;
  }
  return true;
}

bool Client::sendRaw(const std::string& bytes, std::string* why) { return sendRaw(bytes.data(), bytes.size(), why); }

bool Client::sendRaw(const char* data, size_t n, std::string* why) {
  boost::system::error_code ec;
  asio::write(impl_->socket, asio::buffer(data, n), ec);
  if (ec) {
    if (why) *why = "send failed: " + ec.message();
    return false;
  }
  return true;
}

bool Client::notify(const std::string& method, const json& params, std::string* why, const std::string& attachment) {
  return send({{"method", method}, {"params", params}}, attachment, why);
}

bool Client::readMessage(Message* m, std::string* why) {
  boost::system::error_code ec;
  size_t nl;
  while ((nl = impl_->buf.find('\n')) == std::string::npos) {
    char tmp[65536];
    const size_t n = impl_->socket.read_some(asio::buffer(tmp), ec);
    if (ec) {
      if (why) *why = ec == asio::error::eof ? "connection closed by the server" : "read failed: " + ec.message();
      return false;
    }
    impl_->buf.append(tmp, n);
  }
  const std::string line = impl_->buf.substr(0, nl);
  impl_->buf.erase(0, nl + 1);
  m->msg = json::parse(line, nullptr, false);
  m->attachment.clear();
  if (m->msg.is_discarded()) {
    if (why) *why = "malformed line from the server";
    return false;
  }
  if (m->msg.contains("attachment_bytes")) {
    const size_t n = m->msg["attachment_bytes"].get<size_t>();
    while (impl_->buf.size() < n) {
      char tmp[65536];
      const size_t got = impl_->socket.read_some(asio::buffer(tmp), ec);
      if (ec) {
        if (why) *why = "connection lost inside an attachment";
        return false;
      }
      impl_->buf.append(tmp, got);
    }
    m->attachment = impl_->buf.substr(0, n);
    impl_->buf.erase(0, n);
  }
  return true;
}

bool Client::call(const std::string& method, const json& params, Message* reply, std::string* why,
                  const std::string& attachment) {
  const int64_t id = next_id_++;
  if (!send({{"id", id}, {"method", method}, {"params", params}}, attachment, why)) return false;
  for (;;) {
    Message m;
    if (!readMessage(&m, why)) return false;
    if (m.msg.contains("id") && m.msg["id"] == id) {
      *reply = std::move(m);
      return true;
    }
    pending_.push_back(std::move(m));  // notifications and unrelated errors (id null)
  }
}

bool Client::callOk(const std::string& method, const json& params, json* result, std::string* why,
                    const std::string& attachment) {
  Message reply;
  if (!call(method, params, &reply, why, attachment)) return false;
  if (reply.isError()) {
    if (why) *why = method + ": " + reply.msg["error"].value("class", "") + ": " + reply.msg["error"].value("message", "");
    return false;
  }
  if (result) *result = reply.msg["result"];
  return true;
}

bool Client::resumeSession(const std::string& session_id, const std::string& secret, ResumedSession* out, std::string* why,
                           std::string* error_class) {
  if (error_class) error_class->clear();
  if (session_id.empty()) {
    if (why) *why = "session.resume: the session id is empty (expected an id such as \"s1\")";
    if (error_class) *error_class = "invalid_params";
    return false;
  }
  if (secret.empty()) {
    if (why) *why = "session.resume: the secret is empty (expected the \"secret\" session.create returned)";
    if (error_class) *error_class = "invalid_params";
    return false;
  }
  Message reply;
  if (!call("session.resume", {{"session", session_id}, {"secret", secret}}, &reply, why)) return false;
  if (reply.isError()) {
    const json& e = reply.msg["error"];
    if (error_class) *error_class = e.value("class", "");
    if (why) *why = "session.resume: " + e.value("class", "") + ": " + e.value("message", "");
    return false;
  }
  const json& r = reply.msg["result"];
  if (out) {
    out->session = r.value("session", session_id);
    out->state = r.value("state", "");
    out->frames = r.value("frames", 0);
    out->last_stamp_s = r.value("last_stamp", 0.0);
    out->explored_volume_m3 = r.value("explored_volume_m3", 0.0);
  }
  return true;
}

bool Client::reconnectAndResume(const std::string& host, uint16_t port, const std::string& token,
                                const std::string& session_id, const std::string& secret, double timeout_s, ResumedSession* out,
                                std::string* why, int retry_ms) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string last = "not tried";
  for (;;) {
    close();
    std::string w;
    if (connect(host, port, &w, token) && resumeSession(session_id, secret, out, &w)) return true;
    last = w;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= timeout_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(std::max(1, retry_ms)));
  }
  if (why) *why = "could not resume " + session_id + " within " + std::to_string(timeout_s) + " s: " + last;
  return false;
}

bool Client::poll(std::string* why) {
  boost::system::error_code ec;
  for (size_t n; (n = impl_->socket.available(ec)) > 0 && !ec;) {
    std::string tmp(std::min<size_t>(n, 1 << 20), '\0');
    const size_t got = impl_->socket.read_some(asio::buffer(tmp), ec);
    if (ec) break;
    impl_->buf.append(tmp, 0, got);
  }
  if (ec) {
    if (why) *why = "read failed: " + ec.message();
    return false;
  }
  // Complete messages only (a line and, when it announces one, its whole attachment). Only a line
  // that names an attachment is parsed here for its size (trajectories are long lines).
  for (size_t nl; (nl = impl_->buf.find('\n')) != std::string::npos;) {
    if (std::string_view(impl_->buf).substr(0, nl).find("\"attachment_bytes\"") != std::string_view::npos) {
      const json head = json::parse(impl_->buf.begin(), impl_->buf.begin() + nl, nullptr, false);
      const size_t att = head.is_object() && head.contains("attachment_bytes") && head["attachment_bytes"].is_number_unsigned()
                             ? head["attachment_bytes"].get<size_t>() : 0;
      if (impl_->buf.size() < nl + 1 + att) break;
    }
    Message m;
    if (!readMessage(&m, why)) return false;  // consumes exactly that message from the buffer
    pending_.push_back(std::move(m));
  }
  return true;
}

bool Client::next(Message* m, std::string* why) {
  if (!pending_.empty()) {
    *m = std::move(pending_.front());
    pending_.pop_front();
    return true;
  }
  return readMessage(m, why);
}

}  // namespace faep::client
