// `faep serve --http ADDR`: the live viewer (faep::viewer) of the server's sessions. The session
// list at /, each session's page at /view?session=ID and its WebSocket at /ws?session=ID; the
// server's token guards them (viewer/README.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "faep/viewer/viewer_server.h"

namespace faep::server {

class SessionObserver;

class HttpView {
 public:
  explicit HttpView(const viewer::ServerOptions& options);
  ~HttpView();
  HttpView(const HttpView&) = delete;
  HttpView& operator=(const HttpView&) = delete;
  // Binds and serves on its own threads; false with a message when the address is unusable.
  bool start(std::string* why);
  void stop();
  uint16_t port() const;
  std::string url() const;  // of the session list, without the token
  // Goes into ServerOptions::observer: each session appears in the list once it has run a task.
  std::shared_ptr<SessionObserver> observer() const;

  struct State;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace faep::server
