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

// session.resume's reply: where the server's copy of the session ends, so the caller knows which
// frames to send again.
struct ResumedSession {
  std::string session;
  std::string state;           // "idle", "exploring", "finished"
  int frames = 0;              // frames the server has integrated
  double last_stamp_s = 0.0;   // stamp of the last of them
  double explored_volume_m3 = 0.0;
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
  // Sends n bytes from data (an attachment in a buffer the caller owns: no copy).
  bool sendRaw(const char* data, size_t n, std::string* why);
  // A notification (no id, no reply).
  bool notify(const std::string& method, const json& params, std::string* why, const std::string& attachment = "");
  // A request; waits for its reply (result or error) and queues the notifications that arrive
  // before it. False on a transport failure only; a protocol error is a reply with `error`.
  bool call(const std::string& method, const json& params, Message* reply, std::string* why,
            const std::string& attachment = "");
  // Like call() but fails (with the error's message) when the reply is an error.
  bool callOk(const std::string& method, const json& params, json* result, std::string* why,
              const std::string& attachment = "");
  // Takes over a detached session of a crash-safe server (`faep serve --state-dir`): one restored
  // after a restart, or one left by a connection that vanished, with the secret its session.create
  // returned (result "secret"). False with why = "session.resume:
  // <class>: <message>" on an error reply (error_class, when given, gets the class alone:
  // session_not_found, wrong_state, ...) or a transport failure (error_class "").
  bool resumeSession(const std::string& session_id, const std::string& secret, ResumedSession* out, std::string* why,
                     std::string* error_class = nullptr);
  // After a lost connection: close, connect again and resume the session, retrying every
  // retry_ms until timeout_s has passed. why holds the last failure.
  bool reconnectAndResume(const std::string& host, uint16_t port, const std::string& token,
                          const std::string& session_id, const std::string& secret, double timeout_s, ResumedSession* out, std::string* why,
                          int retry_ms = 100);
  // The next message: a queued notification first, else from the socket. False on EOF / error.
  bool next(Message* m, std::string* why);
  // Without blocking: reads what the socket has and queues every complete message in pending().
  // False on a lost connection (why says how).
  bool poll(std::string* why);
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
