// `faep serve`: the faep/1 exploration planning server (loopback by default). Limits, the token and
// crash-safe sessions are options; `--config FILE` reads the same options from a TOML/INI file
// (deploy/faep.toml is an example).
#include <pthread.h>
#include <signal.h>

#include <boost/asio/ip/address.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <thread>

#include "commands.h"
#include "faep/server/http_view.h"
#include "faep/server/server.h"
#include "option_checks.h"

namespace faep::cli {
namespace {

struct ServeArgs {
  std::string listen = "127.0.0.1:7447";
  int max_sessions = 8;
  std::string record;
  size_t max_line_bytes = 1u << 20;
  size_t max_attachment_bytes = 16u << 20;
  std::string token;
  std::string token_file;
  bool insecure = false;
  int max_connections = 64;
  uint64_t max_map_voxels = 64ull << 20;
  double idle_timeout_s = 300.0;
  double max_request_rate_hz = 10000.0;
  size_t max_outgoing_bytes = 64u << 20;
  size_t max_incoming_bytes = 256u << 20;
  double hello_timeout_s = 10.0;
  int max_unauthenticated = 16;
  int max_consecutive_errors = 100;
  int max_sessions_per_connection = 4;
  double planning_budget_s = 60.0;
  std::string state_dir;
  double snapshot_interval_s = 1.0;
  double lease_s = 3.0;
  std::string advertise;
  std::string config;
  std::string log_level = "info";
  std::string log_format = "text";
  std::string http;  // --http ADDR: the live viewer; empty: none
};

// `--config FILE`: lines `key = value` (TOML-like; # comments, optional quotes), keys are the
// option names without "--". An option also given on the command line keeps that value.
void applyConfigFile(const std::string& path, CLI::App* sub) {
  std::ifstream in(path);
  if (!in) throw CommandError("--config " + path + ": cannot read");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '"') quoted = !quoted;
      if (line[i] == '#' && !quoted) {
        line.erase(i);
        break;
      }
    }
    const auto trim = [](std::string t) {
      const size_t a = t.find_first_not_of(" \t\r"), b = t.find_last_not_of(" \t\r");
      return a == std::string::npos ? std::string() : t.substr(a, b - a + 1);
    };
    line = trim(line);
    if (line.empty() || line[0] == '[') continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) throw CommandError("--config " + path + ":" + std::to_string(n) + ": expected key = value");
    const std::string key = trim(line.substr(0, eq));
    std::string value = trim(line.substr(eq + 1));
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
    CLI::Option* opt = nullptr;
    try {
      opt = sub->get_option("--" + key);
    } catch (const CLI::Error&) {
      throw CommandError("--config " + path + ":" + std::to_string(n) + ": unknown option '" + key + "'");
    }
    if (opt->count() > 0) continue;  // the command line wins
    try {
      if (opt->get_type_size() == 0) {
        if (value == "true") opt->add_result("true");
      } else {
        opt->add_result(value);
      }
      opt->run_callback();
    } catch (const CLI::Error& e) {
      throw CommandError("--config " + path + ":" + std::to_string(n) + ": " + key + ": " + e.what());
    }
  }
}

// The token: --token-file, else $FAEP_TOKEN, else --token (visible in `ps`: tests only).
std::string resolveToken(const ServeArgs& args) {
  // The first line, as --help says.
  if (!args.token_file.empty()) return readTokenFile("--token-file", args.token_file);
  if (const char* e = std::getenv("FAEP_TOKEN"); e && *e) return e;
  return args.token;
}

void runServe(const ServeArgs& args) {
  server::ServerOptions o;
  parseAddress("--listen", args.listen, 0, &o.host, &o.port);  // the numeric options: ranges in setupServe
  o.max_sessions = args.max_sessions;
  o.record_dir = args.record;
  o.max_line_bytes = args.max_line_bytes;
  o.max_attachment_bytes = args.max_attachment_bytes;
  o.token = resolveToken(args);
  o.max_connections = args.max_connections;
  o.max_map_voxels = args.max_map_voxels;
  o.idle_timeout_s = args.idle_timeout_s;
  o.max_request_rate_hz = args.max_request_rate_hz;
  o.max_outgoing_bytes = args.max_outgoing_bytes;
  o.max_incoming_bytes = args.max_incoming_bytes;
  o.hello_timeout_s = args.hello_timeout_s;
  o.max_unauthenticated = args.max_unauthenticated;
  o.max_consecutive_errors = args.max_consecutive_errors;
  o.max_sessions_per_connection = args.max_sessions_per_connection;
  o.planning_budget_s = args.planning_budget_s;
  o.state_dir = args.state_dir;
  o.snapshot_interval_s = args.snapshot_interval_s;
  o.lease_s = args.lease_s;
  if (!args.advertise.empty()) {
    std::string host;
    uint16_t port = 0;
    parseAddress("--advertise", args.advertise, 1, &host, &port);
    o.advertise = args.advertise;
  }
  o.server_version = FAEP_VERSION;
  o.log_level = args.log_level;
  o.log_format = args.log_format;
  boost::system::error_code ec;
  const auto addr = boost::asio::ip::make_address(o.host, ec);
  if (ec) throw CommandError("--listen " + args.listen + ": bad address: " + ec.message());
  if (!addr.is_loopback() && o.token.empty()) {
    if (!args.insecure)
      throw CommandError("refusing to listen on " + o.host +
                         " (not a loopback address) without a token: give --token-file FILE or set FAEP_TOKEN, "
                         "or pass --insecure to serve anyone who can reach the port");
    // server.started says so (a warn line: not loopback, no token).
  }
  // --http: the live viewer of the sessions, behind the same token (viewer/README.md).
  std::unique_ptr<server::HttpView> view;
  if (!args.http.empty()) {
    viewer::ServerOptions vo;
    std::string why;
    if (!viewer::parseAddress(args.http, &vo.address, &vo.port, &why)) throw CommandError("--http: " + why);
    vo.token = o.token;
    if (!boost::asio::ip::make_address(vo.address).is_loopback() && o.token.empty() && !args.insecure)
      throw CommandError("refusing to serve the viewer on " + vo.address +
                         " (not a loopback address) without a token: give --token-file FILE or set FAEP_TOKEN, "
                         "or pass --insecure");
    view = std::make_unique<server::HttpView>(vo);
    if (!view->start(&why)) throw CommandError("--http: " + why, kExitFailure);
    o.observer = view->observer();
  }
  // SIGINT / SIGTERM go to one waiting thread (blocked everywhere else), which stops the server.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  server::Server srv(o);
  std::string why;
  if (!srv.start(&why)) throw CommandError(why, kExitFailure);  // e.g. the port is taken
  // The first stdout line names the bound port (tests listen on port 0).
  std::printf("listening %s:%u\n", o.host.c_str(), static_cast<unsigned>(srv.port()));
  // With --http the second line names the viewer's address (its port too may be 0 = any).
  if (view) std::printf("http %s%s\n", view->url().c_str(), o.token.empty() ? "" : " (add ?token=TOKEN)");
  std::fflush(stdout);
  std::thread signals([&srv, set] {
    int sig = 0;
    sigwait(&set, &sig);
    srv.stop(sig == SIGINT ? "SIGINT" : "SIGTERM");
  });
  srv.run();
  // Wake the signal thread if run() ended for another reason.
  pthread_kill(signals.native_handle(), SIGTERM);
  signals.join();  // run() logged server.stopped
}

void setupServe(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  auto* sub = app.add_subcommand("serve", "Serve exploration planning sessions over TCP (protocol faep/1)");
  sub->add_option("--config", args->config,
                  "Read options from FILE (key = value per line, option names without --; the command line wins)");
  sub->add_option("--listen", args->listen, "HOST:PORT to listen on (port 0: ephemeral, printed on stdout)")
      ->capture_default_str();
  sub->add_option("--max-sessions", args->max_sessions, "Concurrent sessions (detached ones count)")
      ->capture_default_str()
      ->check(integerIn(1, 100000));
  sub->add_option("--max-connections", args->max_connections, "Concurrent connections")
      ->capture_default_str()
      ->check(integerIn(1, 100000));
  sub->add_option("--max-map-voxels", args->max_map_voxels,
                  "Largest session map: (exploration box + margin) / resolution^3 voxels")
      ->capture_default_str()
      ->check(integerIn(1, 1ull << 40));
  sub->add_option("--idle-timeout-s", args->idle_timeout_s,
                  "Close a connection silent for this long; expire detached sessions after it (0: never)")
      ->capture_default_str()
      ->check(numberIn(0, 1e6));
  sub->add_option("--max-request-rate", args->max_request_rate_hz,
                  "Messages per second per connection; more get `rate_limited` (0: unlimited)")
      ->capture_default_str()
      ->check(numberIn(0, 1e9));
  sub->add_option("--max-outgoing-bytes", args->max_outgoing_bytes,
                  "Outgoing queue per connection: past it status lines and superseded trajectories are dropped, "
                  "past twice it the client gets one `overloaded` error and the connection is closed")
      ->capture_default_str()
      ->check(integerIn(1024, 1ull << 40));
  sub->add_option("--max-incoming-bytes", args->max_incoming_bytes,
                  "Incoming messages (lines + attachments) a connection may have queued to its sessions; past it "
                  "the server stops reading from it until they catch up")
      ->capture_default_str()
      ->check(integerIn(1024, 1ull << 40));
  sub->add_option("--hello-timeout-s", args->hello_timeout_s,
                  "With a token: close a connection without an authenticated hello after this long (0: never)")
      ->capture_default_str()
      ->check(numberIn(0, 1e6));
  sub->add_option("--max-unauthenticated", args->max_unauthenticated,
                  "With a token: connections waiting for their hello (at most --max-connections - 1); one more is refused")
      ->capture_default_str()
      ->check(integerIn(1, 100000));
  sub->add_option("--max-consecutive-errors", args->max_consecutive_errors,
                  "Refused messages in a row after which a connection gets `too_many_errors` and is closed (0: never)")
      ->capture_default_str()
      ->check(integerIn(0, 1000000000));
  sub->add_option("--max-sessions-per-connection", args->max_sessions_per_connection,
                  "Sessions one connection may hold; one more session.create answers `session_limit` (0: only --max-sessions)")
      ->capture_default_str()
      ->check(integerIn(0, 100000));
  sub->add_option("--planning-budget-s", args->planning_budget_s,
                  "A session call (a frame, a planning round) running longer ends the session with internal_error (0: none)")
      ->capture_default_str()
      ->check(numberIn(0, 1e6));
  sub->add_option("--record", args->record, "Write each session's messages to DIR/session-<id>.ndjson");
  sub->add_option("--max-line-bytes", args->max_line_bytes, "Longest accepted message line")
      ->capture_default_str()
      ->check(integerIn(256, 1ull << 30));
  sub->add_option("--max-attachment-bytes", args->max_attachment_bytes, "Largest accepted attachment")
      ->capture_default_str()
      ->check(integerIn(1024, 1ull << 32));
  sub->add_option("--token-file", args->token_file, "Require the token in this file (first line) in the client hello");
  sub->add_option("--token", args->token, "Require this token (prefer --token-file or FAEP_TOKEN: argv is public)");
  sub->add_flag("--insecure", args->insecure, "Allow a non-loopback --listen or --http address without a token");
  auto* http = sub->add_option("--http", args->http,
                               "Also serve the live viewer at ADDR (default 127.0.0.1:7448; port 0 = any, printed on "
                               "stdout): / lists the sessions, /view?session=ID shows one; the token guards both")
                   ->expected(0, 1);
  sub->add_option("--state-dir", args->state_dir,
                  "Crash-safe sessions: snapshot them here and restore them on start (session.resume)");
  sub->add_option("--snapshot-interval-s", args->snapshot_interval_s, "Snapshot a changing session this often")
      ->capture_default_str()
      ->check(numberIn(0, 86400, true));
  sub->add_option("--lease-s", args->lease_s,
                  "Servers sharing --state-dir: a session's lease lasts this long unrenewed (0: no leases, one server)")
      ->capture_default_str()
      ->check(numberIn(0, 3600));
  sub->add_option("--advertise", args->advertise,
                  "HOST:PORT told to clients in the shutdown notification: where to reconnect (the fleet's address)");
  sub->add_option("--log-level", args->log_level,
                  "Event log on stderr: error, warn, info (one line per connection/session event), debug (+ per message)")
      ->capture_default_str()
      ->check(CLI::IsMember({"error", "warn", "info", "debug"}));
  sub->add_option("--log-format", args->log_format, "Event log format: text or json (JSON lines, for log collectors)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  sub->callback([args, sub, http] {
    if (!args->config.empty()) applyConfigFile(args->config, sub);
    if (http->count() > 0 && args->http.empty()) args->http = "127.0.0.1:7448";
    runServe(*args);
  });
}

}  // namespace

FAEP_COMMAND(serve, setupServe);

}  // namespace faep::cli
