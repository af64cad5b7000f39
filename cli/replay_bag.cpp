// `faep replay --bag FILE`: the bag's depth + odometry, checked and synchronised as faep_ros_bridge
// does (FrameAssembler), sent to a lockstep session; the trajectories are the bridge's on the same bag.
#include "replay_bag.h"

#include <cstdio>
#include <fstream>

#include "faep/proto/config_json.h"
#include "faep/proto/messages.h"
#include "faep/sensing/camera.h"

#ifdef FAEP_WITH_ROSBAG
#include "faep/ros/bag_reader.h"
#endif

namespace faep::cli {

#ifndef FAEP_WITH_ROSBAG
void runBagReplay(const BagReplayArgs&, const std::string&) {
  throw CommandError("replay --bag: this faep was built without ROS (scripts/install-deps --ros, then rebuild)");
}
#else
void runBagReplay(const BagReplayArgs& args, const std::string& connect) {
  using proto::json;
  if (args.box.size() != 6) throw CommandError("replay --bag: --exploration-box needs 6 numbers (xmin ymin zmin xmax ymax zmax)");
  json config = json::object();
  if (!args.config.empty()) {
    std::ifstream in(args.config);
    if (!in) throw CommandError("--config: cannot read " + args.config);
    config = json::parse(in, nullptr, false);
    if (config.is_discarded() || !config.is_object()) throw CommandError("--config " + args.config + ": not a JSON object");
  }
  rosbridge::FrameAssembler assembler;
  if (args.info_topic.empty()) assembler.setCamera(proto::cameraToJson(sensing::PinholeCamera{}));

  ReplayServer srv(connect, args.record);
  client::Client cl;
  std::string why, sid;
  if (!cl.connect(srv.host, srv.port, &why)) throw CommandError(why, kExitFailure);
  int trajectories = 0, frames = 0;
  std::string termination;
  auto drain = [&] {
    while (!cl.pending().empty()) {
      if (cl.pending().front().msg.value("method", "") == "trajectory") ++trajectories;
      cl.pending().pop_front();
    }
  };
  // The session starts with the first frame: the camera and body_to_camera come from the bag.
  auto create = [&] {
    if (!assembler.hasBodyToCamera()) assembler.setBodyToCamera(sensing::defaultBodyToCamera());
    json params = {{"planner", args.planner},
                   {"mode", "lockstep"},
                   {"exploration_box", {{"min", {args.box[0], args.box[1], args.box[2]}}, {"max", {args.box[3], args.box[4], args.box[5]}}}},
                   {"camera", assembler.camera()},
                   {"body_to_camera", rosbridge::poseJson(assembler.bodyToCamera())},
                   {"config", config},
                   {"sample_rate_hz", args.sample_rate_hz}};
    char* end = nullptr;
    const double s = std::strtod(args.compute_time.c_str(), &end);
    params["compute_time"] = (end != args.compute_time.c_str() && *end == '\0') ? json(s) : json(args.compute_time);
    json created;
    if (!cl.callOk("session.create", params, &created, &why)) throw CommandError(why, kExitFailure);
    sid = created["session"];
    if (!cl.callOk("explore.start", {{"session", sid}}, nullptr, &why)) throw CommandError(why, kExitFailure);
  };
  rosbridge::BagTopics topics{args.depth_topic, args.odom_topic, args.info_topic};
  rosbridge::BagReadStats stats;
  const bool ok = rosbridge::readBag(args.bag, topics, &assembler, [&](const rosbridge::ReadyFrame& f) {
    if (sid.empty()) create();
    if (!cl.notify("odometry", rosbridge::odometryParams(sid, f.odom), &why)) throw CommandError(why, kExitFailure);
    client::Message reply;
    const std::string rows(f.data(), f.size());  // the image's rows (a copy: offline, no latency to save)
    if (!cl.call("frame.depth", rosbridge::frameParams(sid, f), &reply, &why, rows)) throw CommandError(why, kExitFailure);
    ++frames;
    drain();
    if (reply.isError()) {
      std::fprintf(stderr, "replay --bag: frame at %.3f s: %s\n", f.stamp, reply.msg["error"].dump().c_str());
      return true;
    }
    const json& r = reply.msg["result"];
    if (!r["termination"].is_null()) {
      termination = r["termination"];
      return false;  // finished: the bridge stops sending too
    }
    return true;
  }, &stats, &why);
  if (!ok) throw CommandError("replay --bag: " + why);
  if (!sid.empty()) {
    json st;
    cl.callOk("stats", {{"session", sid}}, &st, &why);
    drain();
    cl.callOk("session.close", {{"session", sid}}, nullptr, &why);
  }
  std::string rejected;
  for (const auto& [k, n] : stats.rejected) rejected += " " + k + "=" + std::to_string(n);
  for (const auto& [k, n] : stats.skipped) rejected += " " + k + "=" + std::to_string(n);
  std::printf("replay --bag %s: %d images, %d odometry, %d camera_info; %d frames sent, %d trajectories, termination %s%s%s\n",
              args.bag.c_str(), stats.images, stats.odometry, stats.camera_infos, frames, trajectories,
              termination.empty() ? "none" : termination.c_str(), rejected.empty() ? "" : "; skipped:", rejected.c_str());
}
#endif

}  // namespace faep::cli
