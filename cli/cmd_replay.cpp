// `faep replay FILE`: replays a session recording (faep serve --record) into a running server or
// an in-process one, and checks that the trajectories coming back match the recorded ones.
// `faep replay --bag FILE`: plans on a ROS bag's depth + odometry (replay_bag.cpp).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "commands.h"
#include "faep/client/client.h"
#include "faep/proto/depth_codec.h"
#include "faep/proto/messages.h"
#include "faep/server/server.h"
#include "replay_bag.h"
#include "option_checks.h"

namespace faep::cli {
namespace {

using proto::json;

struct ReplayArgs {
  std::string file;
  std::string connect;  // empty: in-process server
  double tolerance = 1e-9;
  BagReplayArgs bag;  // --bag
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

// The bytes an "in" record's message was sent with: attachment_b64 as sent (both formats), or
// attachment_zstd_b64 (faep-recording/2), decompressed to exactly the message's attachment_bytes.
std::string recordedAttachment(const json& rec, const std::string& where) {
  std::string att;
  if (rec.contains("attachment_b64") &&
      !(rec["attachment_b64"].is_string() && proto::base64Decode(rec["attachment_b64"].get<std::string>(), &att)))
    throw CommandError(where + ": bad attachment_b64 (expected base64 text)");
  if (!rec.contains("attachment_zstd_b64")) return att;
  std::string z, why;
  if (!(rec["attachment_zstd_b64"].is_string() && proto::base64Decode(rec["attachment_zstd_b64"].get<std::string>(), &z)))
    throw CommandError(where + ": bad attachment_zstd_b64 (expected base64 text)");
  const json& declared = rec["msg"].is_object() && rec["msg"].contains("attachment_bytes") ? rec["msg"]["attachment_bytes"] : json();
  if (!declared.is_number_unsigned())
    throw CommandError(where + ": attachment_zstd_b64 without msg.attachment_bytes (the size it decompresses to)");
  if (!proto::zstdDecompressExact(z, declared.get<size_t>(), &att, &why))
    throw CommandError(where + ": attachment_zstd_b64: " + why);
  return att;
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
      if (rec["format"] != "faep-recording/2" && rec["format"] != "faep-recording/1")
        throw CommandError(args.file + ": unknown format " + rec["format"].dump() +
                           "; expected \"faep-recording/2\" or \"faep-recording/1\"");
      recorded_session = rec.value("session", "");
      continue;
    }
    const std::string dir = rec.value("dir", "");
    const json& msg = rec["msg"];
    if (dir == "in") {
      inputs.push_back(msg);
      attachments.push_back(recordedAttachment(rec, args.file + ":" + std::to_string(n)));
    } else if (dir == "out" && msg.value("method", "") == "trajectory") {
      recorded_traj.push_back(msg["params"]);
    }
  }
  if (inputs.empty() || inputs[0].value("method", "") != "session.create")
    throw CommandError(args.file + ": a recording starts with session.create");

  std::vector<json> got_traj;
  std::string why, sid;
  bool ok = true;
  {
    ReplayServer srv(args.connect, "");
    client::Client cl;
    if (!cl.connect(srv.host, srv.port, &why)) throw CommandError(why, kExitFailure);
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
  }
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
  auto* sub = app.add_subcommand("replay", "Replay a session recording and check the trajectories match, "
                                           "or plan on a ROS bag (--bag)");
  sub->add_option("file", args->file, "Recording (session-<id>.ndjson from faep serve --record)");
  sub->add_option("--connect", args->connect, "Server HOST:PORT (default: an in-process server)");
  sub->add_option("--tolerance", args->tolerance, "Relative tolerance on numbers")
      ->capture_default_str()
      ->check(numberIn(0, 1));
  sub->add_option("--bag", args->bag.bag, "ROS bag to plan on (depth + odometry; read directly, no roscore)");
  sub->add_option("--depth-topic", args->bag.depth_topic, "--bag: sensor_msgs/Image depth topic")->capture_default_str();
  sub->add_option("--odom-topic", args->bag.odom_topic, "--bag: nav_msgs/Odometry topic")->capture_default_str();
  sub->add_option("--info-topic", args->bag.info_topic, "--bag: sensor_msgs/CameraInfo topic (default: sim.camera)");
  sub->add_option("--exploration-box", args->bag.box, "--bag: xmin ymin zmin xmax ymax zmax (m)")->expected(6);
  sub->add_option("--planner", args->bag.planner, "--bag: planner of the session")->capture_default_str();
  sub->add_option("--config", args->bag.config, "--bag: JSON configuration override (faep config --dump)");
  sub->add_option("--compute-time", args->bag.compute_time, "--bag: zero, measured or seconds")->capture_default_str();
  sub->add_option("--sample-rate-hz", args->bag.sample_rate_hz, "--bag: trajectory sample rate")->capture_default_str();
  sub->add_option("--record", args->bag.record, "--bag, in-process server: record the session into DIR");
  sub->callback([args] {
    if (!args->bag.bag.empty()) return runBagReplay(args->bag, args->connect);
    if (args->file.empty()) throw CommandError("replay: no recording file given (faep replay FILE, or --bag FILE)");
    runReplay(*args);
  });
}

}  // namespace

FAEP_COMMAND(replay, setupReplay);

}  // namespace faep::cli
