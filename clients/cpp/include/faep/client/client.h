// The faep/1 C++ client: a blocking connection (Boost.Asio) that sends requests, notifications and
// attachments and hands back replies and server-pushed notifications (trajectory, status).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace faep::client {

using json = nlohmann::json;

struct Message {
  json msg;
  std::string attachment;
  bool isNotification() const { return !msg.contains("id") && msg.contains("method"); }
  bool isError() const { return msg.contains("error"); }
};

// "host:port" -> host, port; false when malformed.
bool parseHostPort(const std::string& text, std::string* host, uint16_t* port);

class Client {
 public:
  Client();
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Connects and reads the server's hello; then sends the client hello (with the token if any).
  bool connect(const std::string& host, uint16_t port, std::string* why, const std::string& token = "");
  const json& serverHello() const { return server_hello_; }

  // Sends raw bytes (tests of malformed input).
  bool sendRaw(const std::string& bytes, std::string* why);
  // A notification (no id, no reply).
  bool notify(const std::string& method, const json& params, std::string* why, const std::string& attachment = "");
  // A request; waits for its reply (result or error) and queues the notifications that arrive
  // before it. False on a transport failure only; a protocol error is a reply with `error`.
  bool call(const std::string& method, const json& params, Message* reply, std::string* why,
            const std::string& attachment = "");
  // Like call() but fails (with the error's message) when the reply is an error.
  bool callOk(const std::string& method, const json& params, json* result, std::string* why,
              const std::string& attachment = "");
  // The next message: a queued notification first, else from the socket. False on EOF / error.
  bool next(Message* m, std::string* why);
  std::deque<Message>& pending() { return pending_; }
  void close();

 private:
  bool readMessage(Message* m, std::string* why);
  bool send(json msg, const std::string& attachment, std::string* why);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  json server_hello_;
  std::deque<Message> pending_;
  int64_t next_id_ = 1;
};

}  // namespace faep::client
