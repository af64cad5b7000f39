// `faep replay FILE`: replays a session recording (faep serve --record) into a running server or
// an in-process one, and checks that the trajectories coming back match the recorded ones.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "commands.h"
#include "faep/client/client.h"
#include "faep/proto/messages.h"
#include "faep/server/server.h"
#include "option_checks.h"

namespace faep::cli {
namespace {

using proto::json;

struct ReplayArgs {
  std::string file;
  std::string connect;  // empty: in-process server
  double tolerance = 1e-9;
};

// Compares two JSON values, numbers within tol (relative to max(1, |a|)); says where they differ.
bool sameJson(const json& a, const json& b, double tol, const std::string& where, std::string* diff) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (std::fabs(x - y) <= tol * std::max(1.0, std::fabs(x))) return true;
    *diff = where + ": " + a.dump() + " vs " + b.dump();
    return false;
  }
  if (a.type() != b.type()) {
    *diff = where + ": type " + a.type_name() + " vs " + b.type_name();
    return false;
  }
  if (a.is_array()) {
    if (a.size() != b.size()) {
      *diff = where + ": " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " elements";
      return false;
    }
    for (size_t i = 0; i < a.size(); ++i)
      if (!sameJson(a[i], b[i], tol, where + "[" + std::to_string(i) + "]", diff)) return false;
    return true;
  }
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (it.key() == "session") continue;
      if (!b.contains(it.key())) {
        *diff = where + "." + it.key() + ": missing";
        return false;
      }
      if (!sameJson(it.value(), b[it.key()], tol, where + "." + it.key(), diff)) return false;
    }
    return true;
  }
  if (a != b) {
    *diff = where + ": " + a.dump() + " vs " + b.dump();
    return false;
  }
  return true;
}

void runReplay(const ReplayArgs& args) {
  std::ifstream in(args.file);
  if (!in) throw CommandError("cannot read " + args.file);
  std::string line;
  std::vector<json> inputs, recorded_traj;
  std::vector<std::string> attachments;
  std::string recorded_session;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    json rec = json::parse(line, nullptr, false);
    if (rec.is_discarded()) throw CommandError(args.file + ":" + std::to_string(n) + ": not JSON");
    if (rec.contains("format")) {
      if (rec["format"] != "faep-recording/1") throw CommandError(args.file + ": unknown format " + rec["format"].dump());
      recorded_session = rec.value("session", "");
      continue;
    }
    const std::string dir = rec.value("dir", "");
    const json& msg = rec["msg"];
    if (dir == "in") {
      inputs.push_back(msg);
      std::string att;
      if (rec.contains("attachment_b64") && !proto::base64Decode(rec["attachment_b64"].get<std::string>(), &att))
        throw CommandError(args.file + ":" + std::to_string(n) + ": bad attachment_b64");
      attachments.push_back(att);
    } else if (dir == "out" && msg.value("method", "") == "trajectory") {
      recorded_traj.push_back(msg["params"]);
    }
  }
  if (inputs.empty() || inputs[0].value("method", "") != "session.create")
    throw CommandError(args.file + ": a recording starts with session.create");

  std::unique_ptr<server::Server> local;
  std::thread local_thread;
  std::string host = "127.0.0.1";
  uint16_t port = 0;
  if (args.connect.empty()) {
    server::ServerOptions o;
    o.port = 0;
    local = std::make_unique<server::Server>(o);
    std::string why;
    if (!local->start(&why)) throw CommandError(why, kExitFailure);
    port = local->port();
    local_thread = std::thread([&] { local->run(); });
  } else {
    parseAddress("--connect", args.connect, 1, &host, &port);
  }
  auto finish = [&] {
    if (local) {
      local->stop();
      local_thread.join();
    }
  };

  std::vector<json> got_traj;
  std::string why, sid;
  bool ok = true;
  try {
    client::Client cl;
    if (!cl.connect(host, port, &why)) throw CommandError(why, kExitFailure);
    auto collect = [&] {
      while (!cl.pending().empty()) {
        const auto m = std::move(cl.pending().front());
        cl.pending().pop_front();
        if (m.msg.value("method", "") == "trajectory") got_traj.push_back(m.msg["params"]);
      }
    };
    for (size_t i = 0; i < inputs.size(); ++i) {
      json msg = inputs[i];
      json params = msg.value("params", json::object());
      if (i > 0 && params.contains("session")) params["session"] = sid;
      const std::string method = msg.value("method", "");
      if (msg.contains("id")) {
        client::Message reply;
        if (!cl.call(method, params, &reply, &why, attachments[i])) throw CommandError(why, kExitFailure);
        if (i == 0) {
          if (reply.isError()) throw CommandError("session.create: " + reply.msg["error"].dump(), kExitFailure);
          sid = reply.msg["result"]["session"];
        }
      } else if (!cl.notify(method, params, &why, attachments[i])) {
        throw CommandError(why, kExitFailure);
      }
      collect();
    }
    json stats;
    cl.callOk("stats", {{"session", sid}}, &stats, &why);  // flushes the last notifications
    collect();
  } catch (...) {
    finish();
    throw;
  }
  finish();
  std::string diff;
  if (got_traj.size() != recorded_traj.size()) {
    ok = false;
    diff = "recorded " + std::to_string(recorded_traj.size()) + " trajectories, got " + std::to_string(got_traj.size());
  }
  for (size_t i = 0; ok && i < recorded_traj.size(); ++i)
    ok = sameJson(recorded_traj[i], got_traj[i], args.tolerance, "trajectory[" + std::to_string(i) + "]", &diff);
  std::printf("replay %s: %zu messages, %zu recorded trajectories, %zu replayed: %s\n", args.file.c_str(), inputs.size(),
              recorded_traj.size(), got_traj.size(), ok ? "match" : ("MISMATCH " + diff).c_str());
  if (!ok) throw CommandError("replayed trajectories differ from the recording: " + diff, kExitFailure);
}

void setupReplay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  auto* sub = app.add_subcommand("replay", "Replay a session recording and check the trajectories match");
  sub->add_option("file", args->file, "Recording (session-<id>.ndjson from faep serve --record)")->required();
  sub->add_option("--connect", args->connect, "Server HOST:PORT (default: an in-process server)");
  sub->add_option("--tolerance", args->tolerance, "Relative tolerance on numbers")
      ->capture_default_str()
      ->check(numberIn(0, 1));
  sub->callback([args] { runReplay(*args); });
}

}  // namespace

FAEP_COMMAND(replay, setupReplay);

}  // namespace faep::cli
