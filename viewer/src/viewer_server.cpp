// Boost.Beast HTTP + WebSocket server of the viewer: static page, three.js, session list, and one
// WebSocket per page fed from its session's ViewerHub (writes one message at a time; what arrives
// meanwhile is merged by the hub).
#include "faep/viewer/viewer_server.h"

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "faep/viewer/web_assets.h"

namespace faep::viewer {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

bool parseAddress(const std::string& text, std::string* address, uint16_t* port, std::string* why) {
  *address = "127.0.0.1";
  *port = 7448;
  if (text.empty()) return true;
  const size_t colon = text.rfind(':');
  const std::string host = colon == std::string::npos ? text : text.substr(0, colon);
  if (!host.empty()) *address = host;
  if (colon != std::string::npos) {
    const std::string p = text.substr(colon + 1);
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v < 0 || v > 65535) {
      if (why) *why = "viewer address '" + text + "': port '" + p + "' must be a number in [0, 65535]";
      return false;
    }
    *port = static_cast<uint16_t>(v);
  }
  boost::system::error_code ec;
  net::ip::make_address(*address, ec);
  if (ec) {
    if (why) *why = "viewer address '" + text + "': '" + *address + "' is not an IP address (e.g. 127.0.0.1)";
    return false;
  }
  return true;
}

namespace {

// Query parameter `key` of a target "/path?a=1&b=2" (no percent-decoding: ids and tokens are plain).
std::string queryParam(const std::string& target, const std::string& key) {
  const size_t q = target.find('?');
  if (q == std::string::npos) return "";
  std::istringstream in(target.substr(q + 1));
  std::string kv;
  while (std::getline(in, kv, '&')) {
    const size_t eq = kv.find('=');
    if (kv.substr(0, eq) == key) return eq == std::string::npos ? "" : kv.substr(eq + 1);
  }
  return "";
}

std::string pathOf(const std::string& target) { return target.substr(0, target.find('?')); }

bool sameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

// No token set, or the request carries it (?token= or Authorization: Bearer), compared in constant time.
bool tokenOk(const http::request<http::string_body>& req, const std::string& target, const std::string& token) {
  if (token.empty()) return true;
  const auto auth = req.find(http::field::authorization);
  if (auth != req.end()) {
    const std::string v(auth->value());
    const std::string bearer = "Bearer ";
    if (v.rfind(bearer, 0) == 0 && sameToken(v.substr(bearer.size()), token)) return true;
  }
  return sameToken(queryParam(target, "token"), token);
}

bool readFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return true;
}

const char* mimeType(const std::string& path) {
  auto ends = [&](const char* e) {
    const std::string s(e);
    return path.size() >= s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "application/javascript";
  if (ends(".css")) return "text/css";
  if (ends(".json")) return "application/json";
  return "application/octet-stream";
}

}  // namespace

struct ViewerServer::Impl {
  // Declared before the io_context: pages still queued there touch them when it is destroyed.
  ServerOptions options;
  mutable std::mutex mutex;
  struct Entry {
    std::string id, label;
    std::shared_ptr<ViewerHub> hub;
  };
  std::vector<Entry> sessions;
  int open_pages = 0;
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;

  std::shared_ptr<ViewerHub> findSession(const std::string& id) const {
    std::lock_guard<std::mutex> lock(mutex);
    for (const Entry& e : sessions)
      if (id.empty() || e.id == id) return e.hub;
    return nullptr;
  }
  void accept();
};

namespace {

// One watching page.
class Page : public std::enable_shared_from_this<Page> {
 public:
  Page(tcp::socket socket, std::shared_ptr<ViewerHub> hub, ViewerServer::Impl* server)
      : ws_(std::move(socket)), hub_(std::move(hub)), server_(server) {}

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(4096);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      std::weak_ptr<Page> weak = self;
      net::io_context& ioc = self->server_->ioc;
      self->id_ = self->hub_->attach([weak, &ioc] {
        net::post(ioc, [weak] {
          if (auto p = weak.lock()) p->pump();
        });
      });
      self->read();
      self->pump();
    });
  }
  ~Page() {
    if (id_ != 0) hub_->detach(id_);
    std::lock_guard<std::mutex> lock(server_->mutex);
    --server_->open_pages;
  }

 private:
  // Pages send nothing the server uses; reading keeps pings and the close handshake working.
  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) {
        self->closed_ = true;
        return;
      }
      self->in_.consume(self->in_.size());
      self->read();
    });
  }
  void pump() {
    if (writing_ || closed_) return;
    if (queue_.empty()) {
      std::vector<OutMessage> msgs = hub_->take(id_);
      queue_.assign(msgs.begin(), msgs.end());
    }
    if (queue_.empty()) return;  // idle: the hub notifies when something arrives
    writing_ = true;
    ws_.binary(queue_.front().binary);
    ws_.async_write(net::buffer(*queue_.front().data), [self = shared_from_this()](beast::error_code ec, size_t) {
      self->writing_ = false;
      if (ec) {
        self->closed_ = true;
        return;
      }
      self->queue_.pop_front();
      self->pump();
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<ViewerHub> hub_;
  ViewerServer::Impl* server_;
  int id_ = 0;
  beast::flat_buffer in_;
  std::deque<OutMessage> queue_;
  bool writing_ = false, closed_ = false;
};

// One HTTP connection: serves requests until it upgrades to a WebSocket or closes.
class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
 public:
  HttpConnection(tcp::socket socket, ViewerServer::Impl* server) : stream_(std::move(socket)), server_(server) {}
  void start() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(8192);
    parser_->body_limit(1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (!ec) self->handle(self->parser_->release());
    });
  }

  void respond(http::status status, const std::string& type, std::string body, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::server, "faep-viewer");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    if (status == http::status::unauthorized) res->set(http::field::www_authenticate, "Bearer");
    res->keep_alive(keep_alive);
    res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, size_t) {
      if (ec || !res->keep_alive()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    });
  }

  void handle(http::request<http::string_body> req) {
    const std::string target(req.target());
    const std::string path = pathOf(target);
    const bool keep = req.keep_alive();
    const ServerOptions& o = server_->options;
    if (req.method() != http::verb::get) return respond(http::status::method_not_allowed, "text/plain", "GET only\n", false);
    const bool guarded = path == "/" || path == "/view" || path == "/ws" || path == "/sessions.json";
    if (guarded && !tokenOk(req, target, o.token))
      return respond(http::status::unauthorized, "text/plain",
                     "401: bad or missing token (give ?token=TOKEN or the header Authorization: Bearer TOKEN)\n", false);
    if (path == "/ws") {
      if (!websocket::is_upgrade(req)) return respond(http::status::bad_request, "text/plain", "WebSocket upgrade expected\n", false);
      const std::string id = queryParam(target, "session");
      std::shared_ptr<ViewerHub> hub = server_->findSession(id);
      if (!hub) return respond(http::status::not_found, "text/plain", "no session '" + id + "'\n", false);
      {
        std::lock_guard<std::mutex> lock(server_->mutex);
        if (server_->open_pages >= o.max_pages)
          return respond(http::status::service_unavailable, "text/plain", "too many pages\n", false);
        ++server_->open_pages;
      }
      stream_.expires_never();
      std::make_shared<Page>(stream_.release_socket(), hub, server_)->start(std::move(req));
      return;
    }
    if (path == "/sessions.json") {
      nlohmann::json list = nlohmann::json::array();
      {
        std::lock_guard<std::mutex> lock(server_->mutex);
        for (const auto& e : server_->sessions)
          list.push_back({{"id", e.id}, {"label", e.label}, {"pages", e.hub->pages()}});
      }
      return respond(http::status::ok, "application/json", list.dump(), keep);
    }
    std::string body;
    std::string name = path == "/" ? o.root_page : path == "/view" ? "index.html" : path.substr(1);
    if (name.rfind("three/", 0) == 0) {
      // Only the two files the page loads, from the libjs-three installation.
      const std::string file = name == "three/three.min.js"        ? o.three_dir + "/three.min.js"
                               : name == "three/OrbitControls.js" ? o.three_dir + "/examples/js/controls/OrbitControls.js"
                                                                  : "";
      if (file.empty() || !readFile(file, &body))
        return respond(http::status::not_found, "text/plain",
                       "three.js not found under " + o.three_dir + " (apt-get install libjs-three)\n", keep);
      return respond(http::status::ok, mimeType(name), std::move(body), keep);
    }
    if (!webAsset(name, &body)) return respond(http::status::not_found, "text/plain", "not found\n", keep);
    respond(http::status::ok, mimeType(name), std::move(body), keep);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  ViewerServer::Impl* server_;
};

}  // namespace

void ViewerServer::Impl::accept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (!ec) std::make_shared<HttpConnection>(std::move(socket), this)->start();
    accept();
  });
}

ViewerServer::ViewerServer(const ServerOptions& options) : impl_(std::make_unique<Impl>()) { impl_->options = options; }

ViewerServer::~ViewerServer() { stop(); }

bool ViewerServer::start(std::string* why) {
  beast::error_code ec;
  const auto address = net::ip::make_address(impl_->options.address, ec);
  if (ec) {
    if (why) *why = "viewer address '" + impl_->options.address + "' is not an IP address";
    return false;
  }
  const tcp::endpoint ep(address, impl_->options.port);
  impl_->acceptor.open(ep.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(ep, ec);
  if (!ec) impl_->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    if (why)
      *why = "viewer cannot listen on " + impl_->options.address + ":" + std::to_string(impl_->options.port) + ": " +
             ec.message();
    return false;
  }
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->ioc.run(); });
  return true;
}

void ViewerServer::stop() {
  if (!impl_->thread.joinable()) return;
  net::post(impl_->ioc, [this] {
    beast::error_code ec;
    impl_->acceptor.close(ec);
  });
  impl_->ioc.stop();
  impl_->thread.join();
}

uint16_t ViewerServer::port() const {
  beast::error_code ec;
  const auto ep = impl_->acceptor.local_endpoint(ec);
  return ec ? impl_->options.port : ep.port();
}

std::string ViewerServer::url() const {
  std::string u = "http://" + impl_->options.address + ":" + std::to_string(port()) + "/";
  if (!impl_->options.token.empty()) u += "?token=" + impl_->options.token;
  return u;
}

void ViewerServer::addSession(const std::string& id, std::shared_ptr<ViewerHub> hub, const std::string& label) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->sessions.push_back({id, label, std::move(hub)});
}

void ViewerServer::removeSession(const std::string& id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (auto it = impl_->sessions.begin(); it != impl_->sessions.end(); ++it)
    if (it->id == id) {
      impl_->sessions.erase(it);
      return;
    }
}

std::vector<std::string> ViewerServer::sessionIds() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<std::string> ids;
  for (const auto& s : impl_->sessions) ids.push_back(s.id);
  return ids;
}

}  // namespace faep::viewer
