// faep_ros_bridge's outputs (bridge.h): each frame's result and diagnostics, the periodic map and
// marker queries, the published trajectory and the setpoint stream flown from the trajectory queue.
#include "bridge.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Path.h>
#include <trajectory_msgs/MultiDOFJointTrajectory.h>
#include <visualization_msgs/MarkerArray.h>

#include "faep/ros/ros_output.h"

namespace faep::rosbridge {
namespace {

diagnostic_msgs::KeyValue kv(const std::string& k, const std::string& v) {
  diagnostic_msgs::KeyValue x;
  x.key = k;
  x.value = v;
  return x;
}
std::string str(const json& j) { return j.is_string() ? j.get<std::string>() : j.dump(); }

}  // namespace

const json& member(const json& j, const char* key) {
  static const json null_json;
  if (!j.is_object()) return null_json;
  const auto it = j.find(key);
  return it == j.end() ? null_json : *it;
}

std::string errorField(const json& error, const std::string& fallback) {
  const json& f = member(member(error, "data"), "field");
  return f.is_string() ? f.get<std::string>() : fallback;
}

void Bridge::handleFrameReply(double stamp, const client::Message& reply) {
  diagnostic_msgs::DiagnosticArray result;
  result.header.stamp = ::ros::Time(stamp);
  diagnostic_msgs::DiagnosticStatus st;
  st.name = "faep_ros_bridge: frame";
  st.hardware_id = session_;
  if (reply.isError()) {
    const json& e = member(reply.msg, "error");
    reject(depth_topic_, {errorField(e, "params"), e.value("class", "") + ": " + e.value("message", "")});
    st.level = diagnostic_msgs::DiagnosticStatus::WARN;
    st.message = e.value("message", "");
  } else {
    last_reply_ = reply.msg["result"];
    const json& plan = last_reply_["plan"];
    if (!plan.is_null()) last_plan_ = plan;
    // A plan without a trajectory (failed, or the last one: no frontier) has a null trajectory_id
    // and no activation_stamp.
    const json &tid = member(plan, "trajectory_id"), &activation = member(plan, "activation_stamp");
    st.values.push_back(kv("trajectory_id", tid.is_null() ? "-1" : tid.dump()));
    st.values.push_back(kv("activation_stamp", tid.is_null() || activation.is_null() ? "" : activation.dump()));
    st.values.push_back(kv("plan_status", plan.is_null() ? "" : str(member(plan, "status"))));
    if (!last_reply_["termination"].is_null()) {
      state_ = "finished";
      termination_ = last_reply_["termination"];
    }
    st.values.push_back(kv("termination", termination_));
  }
  result.status.push_back(st);
  result_pub_.publish(result);
  // Not from inside another request's wait: its reply would be taken for someone else's.
  if (wait_depth_ == 0 && (stamp - last_query_stamp_ >= query_period_s_ || state_ == "finished")) {
    last_query_stamp_ = stamp;
    publishQueries(stamp);
  }
  if (stamp - last_diag_stamp_ >= 1.0 || state_ == "finished") {
    last_diag_stamp_ = stamp;
    publishDiagnostics(stamp);
  }
}

void Bridge::publishTrajectory(const json& traj) {
  traj_pub_.publish(trajectoryMsg(traj, frame_id_));
  path_pub_.publish(pathMsg(traj, frame_id_));
}

void Bridge::publishQueries(double stamp) {
  client::Message reply;
  if (map_pub_.getNumSubscribers() > 0 && request("map.get", {{"session", session_}}, "", &reply, nullptr) &&
      !reply.isError()) {
    sensor_msgs::PointCloud2 cloud;
    std::string why;
    if (occupiedCloud(reply.attachment, frame_id_, stamp, &cloud, &why)) map_pub_.publish(cloud);
    else ROS_WARN("%s", why.c_str());
  }
  if (marker_pub_.getNumSubscribers() == 0) return;
  visualization_msgs::MarkerArray markers;
  if (request("frontiers.get", {{"session", session_}}, "", &reply, nullptr) && !reply.isError())
    markers = frontierMarkers(reply.msg["result"], frame_id_, stamp);
  const json* traj = traj_queue_.current() ? traj_queue_.current() : traj_queue_.newest();
  if (traj) markers.markers.push_back(trajectoryMarker(*traj, frame_id_, stamp));
  if (last_tour_.is_object())
    for (auto& m : tourMarkers(last_tour_, last_tour_start_, frame_id_, stamp)) markers.markers.push_back(m);
  if (assembler_.hasCamera()) markers.markers.push_back(frustumMarker(assembler_.camera(), last_T_W_C_, max_range_m_, frame_id_, stamp));
  marker_pub_.publish(markers);
}

void Bridge::publishDiagnostics(double stamp) {
  diagnostic_msgs::DiagnosticArray arr;
  arr.header.stamp = ::ros::Time(stamp);
  diagnostic_msgs::DiagnosticStatus st;
  st.name = "faep_ros_bridge";
  st.hardware_id = server_;
  st.level = rejected_.empty() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN;
  st.message = state_ + (termination_.empty() ? "" : " (" + termination_ + ")");
  st.values.push_back(kv("session", session_));
  st.values.push_back(kv("mode", mode_));
  st.values.push_back(kv("state", state_));
  st.values.push_back(kv("termination", termination_));
  st.values.push_back(kv("explored_volume_m3", last_reply_.contains("explored_volume_m3") ? last_reply_["explored_volume_m3"].dump() : "0"));
  st.values.push_back(kv("frontier_count", last_reply_.contains("frontier_count") ? last_reply_["frontier_count"].dump() : "0"));
  st.values.push_back(kv("frames_sent", std::to_string(frames_sent_)));
  st.values.push_back(kv("frames_waiting", std::to_string(assembler_.pendingFrames())));
  st.values.push_back(kv("trajectories", std::to_string(trajectories_)));
  // The setpoint stream's hand-overs so far (trajectory_queue.h), full precision.
  const HandoverStats& ho = traj_queue_.stats();
  st.values.push_back(kv("trajectories_waiting", std::to_string(traj_queue_.waiting())));
  st.values.push_back(kv("handover_max.dp_m", json(ho.max.dp_m).dump()));
  st.values.push_back(kv("handover_max.dv_mps", json(ho.max.dv_mps).dump()));
  st.values.push_back(kv("handover_max.da_mps2", json(ho.max.da_mps2).dump()));
  st.values.push_back(kv("handover_max.dyaw_rad", json(ho.max.dyaw_rad).dump()));
  st.values.push_back(kv("handover_max.dyaw_rate_radps", json(ho.max.dyaw_rate_radps).dump()));
  st.values.push_back(kv("handover_max.count", std::to_string(ho.count)));
  st.values.push_back(kv("handover_late", std::to_string(ho.late)));
  st.values.push_back(kv("handover_superseded", std::to_string(ho.superseded)));
  if (last_reply_.contains("stage_ms"))
    for (auto it = last_reply_["stage_ms"].begin(); it != last_reply_["stage_ms"].end(); ++it)
      st.values.push_back(kv("stage_ms." + it.key(), it.value().dump()));
  if (last_plan_.is_object() && last_plan_.contains("stage_ms"))
    for (auto it = last_plan_["stage_ms"].begin(); it != last_plan_["stage_ms"].end(); ++it)
      st.values.push_back(kv("plan_stage_ms." + it.key(), it.value().dump()));
  for (const auto& [k, n] : assembler_.counters()) st.values.push_back(kv("skipped." + k, std::to_string(n)));
  int total = 0;
  for (const auto& [k, n] : rejected_) {
    st.values.push_back(kv("rejected " + k, std::to_string(n)));
    total += n;
  }
  st.values.push_back(kv("rejected_total", std::to_string(total)));
  st.values.push_back(kv("bridge_ms_mean", std::to_string(bridge_ms_.mean())));
  st.values.push_back(kv("bridge_ms_max", std::to_string(bridge_ms_.max)));
  // Where the bridge's part goes: waiting in the assembler, taking the frame, the socket writes.
  st.values.push_back(kv("bridge_wait_ms_mean", std::to_string(wait_ms_.mean())));
  st.values.push_back(kv("bridge_take_ms_mean", std::to_string(take_ms_.mean())));
  st.values.push_back(kv("bridge_send_ms_mean", std::to_string(send_ms_.mean())));
  st.values.push_back(kv("latency_ms_mean", std::to_string(latency_ms_.mean())));
  st.values.push_back(kv("latency_ms_max", std::to_string(latency_ms_.max)));
  st.values.push_back(kv("latency_count", std::to_string(latency_ms_.count)));
  arr.status.push_back(st);
  diag_pub_.publish(arr);
}

void Bridge::onDiagnosticsTimer(const ::ros::WallTimerEvent&) {
  publishDiagnostics(::ros::Time::now().toSec());
}

void Bridge::onSetpointTimer(const ::ros::TimerEvent&) {
  const double t = ::ros::Time::now().toSec();
  const json* traj = traj_queue_.advance(t);  // each waiting trajectory takes over at its activation
  if (!traj) return;
  geometry_msgs::PoseStamped pose;
  geometry_msgs::TwistStamped twist;
  setpointMsgs(sampleTrajectory(*traj, t), t, frame_id_, &pose, &twist);
  pose_pub_.publish(pose);
  twist_pub_.publish(twist);
}

}  // namespace faep::rosbridge
