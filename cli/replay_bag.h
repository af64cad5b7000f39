// `faep replay` helpers: the server a replay talks to, and `--bag` (a ROS bag planned on through
// the bridge's FrameAssembler; needs the ROS build, clients/ros).
#pragma once

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "faep/client/client.h"
#include "faep/server/server.h"

namespace faep::cli {

// An in-process server (when no --connect) or the address of a running one.
struct ReplayServer {
  std::unique_ptr<server::Server> local;
  std::thread thread;
  std::string host = "127.0.0.1";
  uint16_t port = 0;
  ReplayServer(const std::string& connect, const std::string& record_dir) {
    if (connect.empty()) {
      server::ServerOptions o;
      o.port = 0;
      o.record_dir = record_dir;
      local = std::make_unique<server::Server>(o);
      std::string why;
      if (!local->start(&why)) throw CommandError(why, kExitFailure);
      port = local->port();
      thread = std::thread([this] { local->run(); });
    } else if (!client::parseHostPort(connect, &host, &port)) {
      throw CommandError("--connect: expected HOST:PORT");
    }
  }
  ~ReplayServer() {
    if (local) {
      local->stop();
      thread.join();
    }
  }
};

struct BagReplayArgs {
  std::string bag, depth_topic = "/pcl_render_node/depth", odom_topic = "/state_ukf/odom", info_topic;
  std::vector<double> box;  // xmin ymin zmin xmax ymax zmax
  std::string planner = "faep", config, compute_time = "zero", record;
  double sample_rate_hz = 20.0;
};

// Plans on the bag's frames in a lockstep session (in-process server, or `connect`), prints the
// frames, trajectories and termination; throws CommandError on bad input or without ROS.
void runBagReplay(const BagReplayArgs& args, const std::string& connect);

}  // namespace faep::cli
