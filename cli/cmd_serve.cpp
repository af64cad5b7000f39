// `faep serve`: the faep/1 exploration planning server (loopback by default).
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <thread>

#include "commands.h"
#include "faep/client/client.h"
#include "faep/server/server.h"

namespace faep::cli {
namespace {

struct ServeArgs {
  std::string listen = "127.0.0.1:7447";
  int max_sessions = 8;
  std::string record;
  size_t max_line_bytes = 1u << 20;
  size_t max_attachment_bytes = 16u << 20;
  std::string token;
};

void runServe(const ServeArgs& args) {
  server::ServerOptions o;
  if (!client::parseHostPort(args.listen, &o.host, &o.port))
    throw CommandError("--listen " + args.listen + ": expected HOST:PORT, e.g. 127.0.0.1:7447");
  if (args.max_sessions < 1) throw CommandError("--max-sessions must be >= 1");
  o.max_sessions = args.max_sessions;
  o.record_dir = args.record;
  o.max_line_bytes = args.max_line_bytes;
  o.max_attachment_bytes = args.max_attachment_bytes;
  o.token = args.token;
  o.server_version = FAEP_VERSION;
  // SIGINT / SIGTERM go to one waiting thread (blocked everywhere else), which stops the server.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  server::Server srv(o);
  std::string why;
  if (!srv.start(&why)) throw CommandError(why);
  // The first stdout line names the bound port (tests listen on port 0).
  std::printf("listening %s:%u\n", o.host.c_str(), static_cast<unsigned>(srv.port()));
  std::fflush(stdout);
  std::thread signals([&srv, set] {
    int sig = 0;
    sigwait(&set, &sig);
    std::fprintf(stderr, "faep serve: signal %d, stopping\n", sig);
    srv.stop();
  });
  srv.run();
  // Wake the signal thread if run() ended for another reason.
  pthread_kill(signals.native_handle(), SIGTERM);
  signals.join();
  std::fprintf(stderr, "faep serve: stopped\n");
}

void setupServe(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  auto* sub = app.add_subcommand("serve", "Serve exploration planning sessions over TCP (protocol faep/1)");
  sub->add_option("--listen", args->listen, "HOST:PORT to listen on (port 0: ephemeral, printed on stdout)")
      ->capture_default_str();
  sub->add_option("--max-sessions", args->max_sessions, "Concurrent sessions")->capture_default_str();
  sub->add_option("--record", args->record, "Write each session's messages to DIR/session-<id>.ndjson");
  sub->add_option("--max-line-bytes", args->max_line_bytes, "Longest accepted message line")->capture_default_str();
  sub->add_option("--max-attachment-bytes", args->max_attachment_bytes, "Largest accepted attachment")
      ->capture_default_str();
  sub->add_option("--token", args->token, "Require this token in the client hello");
  sub->callback([args] { runServe(*args); });
}

}  // namespace

FAEP_COMMAND(serve, setupServe);

}  // namespace faep::cli
