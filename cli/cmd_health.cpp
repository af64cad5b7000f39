// `faep health`: asks a running `faep serve` whether it is alive (it answers hello and `stats`
// within --timeout-s) and, with --ready, whether it takes new sessions (sessions < max_sessions).
// Exit 0 yes, 1 no; one JSON line on stdout either way. Kubernetes' probes run it (deploy/k8s/).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "commands.h"
#include "faep/client/client.h"
#include "option_checks.h"

namespace faep::cli {
namespace {

struct HealthArgs {
  std::string connect = "127.0.0.1:7447";
  std::string token_file;
  bool ready = false;
  double timeout_s = 2.0;
};

void printVerdict(const client::json& line) { std::cout << line.dump() << std::endl; }

void runHealth(const HealthArgs& args) {
  std::string host;
  uint16_t port = 0;
  parseAddress("--connect", args.connect, 1, &host, &port);
  std::string token;
  if (!args.token_file.empty()) {
    token = readTokenFile("--token-file", args.token_file);
  } else if (const char* e = std::getenv("FAEP_TOKEN"); e && *e) {
    token = e;
  }

  // A server that accepts but never answers must fail the probe, not hang it: the watchdog ends
  // the process with exit 1 once the timeout has passed.
  std::atomic<bool> done{false};
  std::thread([&done, t = args.timeout_s, where = args.connect] {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(t);
    while (std::chrono::steady_clock::now() < until) {
      if (done) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::printf("{\"status\":\"down\",\"reason\":\"no answer from %s within %g s\"}\n", where.c_str(), t);
    std::fflush(stdout);
    _exit(kExitFailure);
  }).detach();

  client::Client cl;
  std::string why;
  client::json stats;
  if (!cl.connect(host, port, &why, token) || !cl.callOk("stats", client::json::object(), &stats, &why)) {
    done = true;
    printVerdict({{"status", "down"}, {"reason", why}});
    throw CommandError("health: " + args.connect + ": " + why, kExitFailure);
  }
  done = true;
  const client::json& limits = cl.serverHello().value("limits", client::json::object());
  const int64_t sessions = stats.value("sessions", int64_t{0});
  const int64_t max_sessions = limits.value("max_sessions", int64_t{0});
  client::json verdict = {{"status", "ok"},
                          {"sessions", sessions},
                          {"max_sessions", max_sessions},
                          {"connections", stats.value("connections", int64_t{0})},
                          {"uptime_s", stats.value("uptime_s", 0.0)}};
  if (args.ready && sessions >= max_sessions) {
    verdict["status"] = "full";
    printVerdict(verdict);
    throw CommandError("health: " + args.connect + ": not ready: " + std::to_string(sessions) + " of " +
                           std::to_string(max_sessions) + " sessions in use",
                       kExitFailure);
  }
  printVerdict(verdict);
}

void setupHealth(CLI::App& app) {
  auto args = std::make_shared<HealthArgs>();
  auto* sub = app.add_subcommand(
      "health", "Probe a running faep serve: alive (answers hello + stats), or with --ready, takes new sessions");
  sub->add_option("--connect", args->connect, "Server address HOST:PORT")->capture_default_str();
  sub->add_option("--token-file", args->token_file, "The server's token (first line of the file); else $FAEP_TOKEN");
  sub->add_flag("--ready", args->ready, "Also require a free session slot (sessions < max_sessions)");
  sub->add_option("--timeout-s", args->timeout_s, "Fail when the server has not answered within this (s)")
      ->check(numberIn(0.0, 3600.0, true))
      ->capture_default_str();
  sub->callback([args] { runHealth(*args); });
}

}  // namespace

FAEP_COMMAND(health, setupHealth);

}  // namespace faep::cli
