// The viewer's HTTP + WebSocket server (Boost.Beast, one I/O thread): the page and its scripts,
// three.js from Debian's libjs-three, the session list and one WebSocket per watching page.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "faep/viewer/viewer_hub.h"

namespace faep::viewer {

struct ServerOptions {
  std::string address = "127.0.0.1";
  uint16_t port = 7448;  // 0: any free port (see ViewerServer::port())
  // When set, the pages (/, /view), /sessions.json and /ws need the token, as ?token=<token> or an
  // `Authorization: Bearer <token>` header (the page passes its own on); else 401. The scripts and
  // styles are served to anyone (they hold no session data).
  std::string token;
  // What / serves: the viewer of the first session (faep explore --view) or the session list
  // ("sessions.html", faep serve --http). /view?session=ID is always the viewer.
  std::string root_page = "index.html";
  // Where libjs-three installs three.js (served under /three/).
  std::string three_dir = "/usr/share/javascript/three";
  int max_pages = 64;
};

// Parses "ADDR:PORT", "ADDR" or ":PORT" (default 127.0.0.1:7448); false with a message on bad input.
bool parseAddress(const std::string& text, std::string* address, uint16_t* port, std::string* why);

class ViewerServer {
 public:
  explicit ViewerServer(const ServerOptions& options);
  ~ViewerServer();
  // Binds and starts serving on its own thread; false with a message when the address is unusable.
  bool start(std::string* why);
  void stop();
  uint16_t port() const;
  std::string url() const;  // http://address:port/ (with ?token= when set)

  // Sessions the pages may watch (/ws?session=ID; without one, the first added); label: what the
  // session list shows beside the id.
  void addSession(const std::string& id, std::shared_ptr<ViewerHub> hub, const std::string& label = "");
  void removeSession(const std::string& id);
  std::vector<std::string> sessionIds() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace faep::viewer
