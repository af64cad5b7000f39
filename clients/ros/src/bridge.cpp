// faep_ros_bridge (bridge.h): parameters, input checks and stamp sync via FrameAssembler, one faep/1
// session (requests, replies, notifications), the services. Outputs: bridge_outputs.cpp.
#include "bridge.h"

#include <chrono>
#include <fstream>

#include <sensor_msgs/point_cloud2_iterator.h>

#include "faep/ros/ros_output.h"

namespace faep::rosbridge {
namespace {

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// A list parameter of numbers, integers or not ([0, 0, 1] and [0.0, 0.0, 1.0] alike), or the
// string "[0, 0, 1]" (what roscpp makes of `_name:=[0,0,1]` on the command line).
bool getNumbers(const ::ros::NodeHandle& nh, const std::string& name, std::vector<double>* out) {
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return false;
  out->clear();
  if (v.getType() == XmlRpc::XmlRpcValue::TypeString) {
    const json j = json::parse(static_cast<std::string>(v), nullptr, false);
    if (!j.is_array()) return false;
    for (const json& x : j) {
      if (!x.is_number()) return false;
      out->push_back(x.get<double>());
    }
    return true;
  }
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) return false;
  for (int i = 0; i < v.size(); ++i) {
    if (v[i].getType() == XmlRpc::XmlRpcValue::TypeInt) out->push_back(static_cast<int>(v[i]));
    else if (v[i].getType() == XmlRpc::XmlRpcValue::TypeDouble) out->push_back(static_cast<double>(v[i]));
    else return false;
  }
  return true;
}

}  // namespace

Bridge::Bridge(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh) {
  pnh_.param<std::string>("server", server_, "127.0.0.1:7447");
  pnh_.param<std::string>("token", token_, "");
  pnh_.param<std::string>("planner", planner_, "faep");
  bool sim_time = false;
  nh_.param("/use_sim_time", sim_time, false);
  pnh_.param<std::string>("mode", mode_, sim_time ? "lockstep" : "live");
  pnh_.param<std::string>("compute_time", compute_time_, "zero");
  pnh_.param<std::string>("frame_id", frame_id_, "world");
  pnh_.param("sample_rate_hz", sample_rate_hz_, 20.0);
  pnh_.param("setpoint_rate_hz", setpoint_rate_hz_, 50.0);
  pnh_.param("query_period_s", query_period_s_, 1.0);
  pnh_.param("frustum_range_m", max_range_m_, 4.5);
  pnh_.param("autostart", autostart_, true);
  pnh_.param("max_frames_in_flight", max_frames_in_flight_, 2);
  explore_wanted_ = autostart_;
  pnh_.param<std::string>("depth_topic", depth_topic_, "/pcl_render_node/depth");
  pnh_.param<std::string>("camera_info_topic", info_topic_, "/pcl_render_node/camera_info");
  pnh_.param<std::string>("odom_topic", odom_topic_, "/state_ukf/odom");
  pnh_.param<std::string>("cloud_topic", cloud_topic_, "");
  std::string config_text, config_file;
  pnh_.param<std::string>("config", config_text, "");
  pnh_.param<std::string>("config_file", config_file, "");
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    config_override_ = json::parse(in, nullptr, false);
    if (config_override_.is_discarded()) ROS_FATAL("~config_file %s: not JSON", config_file.c_str());
  } else if (!config_text.empty()) {
    config_override_ = json::parse(config_text, nullptr, false);
    if (config_override_.is_discarded()) ROS_FATAL("~config: not JSON: %s", config_text.c_str());
  }
  if (config_override_.is_discarded()) config_override_ = json::object();
  bool twist_in_world = true;
  pnh_.param("twist_in_world", twist_in_world, true);
  AssemblerOptions ao;
  ao.twist_in_world = twist_in_world;
  assembler_ = FrameAssembler(ao);
  std::vector<double> b2c;
  if (getNumbers(pnh_, "body_to_camera", &b2c)) {  // x y z qw qx qy qz
    if (b2c.size() != 7) {
      ROS_FATAL("~body_to_camera: %zu numbers (expected 7: x y z qw qx qy qz)", b2c.size());
    } else {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::Quaterniond(b2c[3], b2c[4], b2c[5], b2c[6]).normalized().toRotationMatrix();
      T.translation() = Eigen::Vector3d(b2c[0], b2c[1], b2c[2]);
      assembler_.setBodyToCamera(T);
    }
  }
  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
}

bool Bridge::init() {
  std::string host, why;
  uint16_t port = 0;
  if (!client::parseHostPort(server_, &host, &port)) {
    ROS_FATAL("~server: '%s' (expected HOST:PORT)", server_.c_str());
    return false;
  }
  if (!client_.connect(host, port, &why, token_)) {
    ROS_FATAL("faep server %s: %s", server_.c_str(), why.c_str());
    return false;
  }
  // Latched: RViz and late subscribers see the last trajectory, path and map.
  traj_pub_ = nh_.advertise<trajectory_msgs::MultiDOFJointTrajectory>("/planning/trajectory", 10, true);
  path_pub_ = nh_.advertise<nav_msgs::Path>("/planning/path", 10, true);
  pose_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("/planning/setpoint/pose", 10);
  twist_pub_ = nh_.advertise<geometry_msgs::TwistStamped>("/planning/setpoint/twist", 10);
  map_pub_ = nh_.advertise<sensor_msgs::PointCloud2>("/faep/map", 1, true);
  marker_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("/faep/markers", 10, true);
  diag_pub_ = nh_.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  result_pub_ = nh_.advertise<diagnostic_msgs::DiagnosticArray>("/faep/frame_result", 100);
  start_srv_ = pnh_.advertiseService("start", &Bridge::onStart, this);
  stop_srv_ = pnh_.advertiseService("stop", &Bridge::onStop, this);
  const uint32_t q = 1000;  // nothing dropped silently: frames wait here while a plan runs
  image_sub_ = nh_.subscribe(depth_topic_, q, &Bridge::onImage, this, ::ros::TransportHints().tcpNoDelay());
  info_sub_ = nh_.subscribe(info_topic_, q, &Bridge::onCameraInfo, this, ::ros::TransportHints().tcpNoDelay());
  odom_sub_ = nh_.subscribe(odom_topic_, q, &Bridge::onOdometry, this, ::ros::TransportHints().tcpNoDelay());
  if (!cloud_topic_.empty()) cloud_sub_ = nh_.subscribe(cloud_topic_, q, &Bridge::onCloud, this);
  setpoint_timer_ = nh_.createTimer(::ros::Duration(1.0 / std::max(1.0, setpoint_rate_hz_)), &Bridge::onSetpointTimer, this);
  diag_timer_ = nh_.createWallTimer(::ros::WallDuration(1.0), &Bridge::onDiagnosticsTimer, this);
  ROS_INFO("faep_ros_bridge: %s session on %s (planner %s); depth %s, camera_info %s, odometry %s", mode_.c_str(),
           server_.c_str(), planner_.c_str(), depth_topic_.c_str(), info_topic_.c_str(), odom_topic_.c_str());
  return true;
}

void Bridge::reject(const std::string& topic, const InputIssue& issue) {
  ++rejected_[topic + " " + issue.field];
  ROS_WARN("%s: %s: %s (skipped; %d so far)", topic.c_str(), issue.field.c_str(), issue.message.c_str(),
           rejected_[topic + " " + issue.field]);
}

void Bridge::onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg) {
  InputIssue issue;
  if (!assembler_.addCameraInfo(*msg, &issue)) return reject(info_topic_, issue);
  process();
}

void Bridge::onOdometry(const nav_msgs::OdometryConstPtr& msg) {
  InputIssue issue;
  if (!assembler_.addOdometry(*msg, &issue)) return reject(odom_topic_, issue);
  odom_child_frame_ = msg->child_frame_id;
  process();
}

void Bridge::onImage(const sensor_msgs::ImageConstPtr& msg) {
  const double received = wallNow();
  InputIssue issue;
  if (!assembler_.addImage(msg, received, &issue)) return reject(depth_topic_, issue);
  camera_frame_ = msg->header.frame_id;
  process();
}

void Bridge::onCloud(const sensor_msgs::PointCloud2ConstPtr& msg) {
  std::string why;
  if (!ensureSession(&why)) return;
  std::string bytes;
  bytes.reserve(msg->width * msg->height * 12);
  try {
    sensor_msgs::PointCloud2ConstIterator<float> x(*msg, "x"), y(*msg, "y"), z(*msg, "z");
    for (; x != x.end(); ++x, ++y, ++z) {
      if (!std::isfinite(*x) || !std::isfinite(*y) || !std::isfinite(*z)) continue;
      const float p[3] = {*x, *y, *z};
      bytes.append(reinterpret_cast<const char*>(p), 12);
    }
  } catch (const std::exception& e) {
    return reject(cloud_topic_, {"fields", std::string("no float x, y, z fields: ") + e.what()});
  }
  const Eigen::Vector3d last_origin = last_T_W_C_.translation();  // the sensor at its last frame
  json params = {{"session", session_},
                 {"stamp", msg->header.stamp.toSec()},
                 {"origin", {last_origin.x(), last_origin.y(), last_origin.z()}}};
  client::Message reply;
  if (request("frame.points", params, bytes, &reply, nullptr) && reply.isError())
    reject(cloud_topic_, {errorField(reply.msg["error"], "data"), reply.msg["error"].value("message", "")});
}

bool Bridge::ensureBodyToCamera(const std::string& body_frame, const std::string& camera_frame) {
  if (body_frame.empty() || camera_frame.empty()) return false;
  // Polled in wall time: under /use_sim_time a lockstep simulator holds /clock until this frame is
  // answered, so a sim-time timeout would never expire (the tf listener fills the buffer on its own thread).
  std::string err;
  const ::ros::WallTime give_up = ::ros::WallTime::now() + ::ros::WallDuration(tf_waited_ ? 0.0 : 2.0);
  tf_waited_ = true;  // only the first frame waits; later ones check and move on
  bool known = false;
  while (!(known = tf_buffer_->canTransform(body_frame, camera_frame, ::ros::Time(0), &err)) &&
         ::ros::WallTime::now() < give_up && ::ros::ok())
    ::ros::WallDuration(0.01).sleep();
  if (!known) {
    ROS_WARN_THROTTLE(5, "tf %s -> %s not available (%s); set ~body_to_camera when there is no tf", body_frame.c_str(),
                      camera_frame.c_str(), err.c_str());
    return false;
  }
  const auto tf = tf_buffer_->lookupTransform(body_frame, camera_frame, ::ros::Time(0));
  const auto& r = tf.transform.rotation;
  const auto& p = tf.transform.translation;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.x, p.y, p.z);
  assembler_.setBodyToCamera(T);
  ROS_INFO("body_to_camera from tf %s -> %s", body_frame.c_str(), camera_frame.c_str());
  return true;
}

bool Bridge::ensureSession(std::string* why) {
  if (!session_.empty()) return true;
  if (!assembler_.hasCamera() || !assembler_.hasBodyToCamera()) {
    *why = "waiting for CameraInfo and body_to_camera";
    return false;
  }
  std::vector<double> lo, hi;
  if (!(getNumbers(pnh_, "exploration_box_min", &lo) || getNumbers(nh_, "/faep/exploration_box_min", &lo)) ||
      !(getNumbers(pnh_, "exploration_box_max", &hi) || getNumbers(nh_, "/faep/exploration_box_max", &hi)) || lo.size() != 3 ||
      hi.size() != 3) {
    *why = "~exploration_box_min / ~exploration_box_max: 3 numbers each are needed";
    ROS_ERROR_THROTTLE(5, "%s", why->c_str());
    return false;
  }
  json create = {{"planner", planner_},
                 {"mode", mode_},
                 {"exploration_box", {{"min", lo}, {"max", hi}}},
                 {"camera", assembler_.camera()},
                 {"body_to_camera", poseJson(assembler_.bodyToCamera())},
                 {"config", config_override_},
                 {"sample_rate_hz", sample_rate_hz_}};
  if (mode_ == "lockstep") {
    char* end = nullptr;
    const double s = std::strtod(compute_time_.c_str(), &end);
    create["compute_time"] = (end && *end == '\0' && end != compute_time_.c_str()) ? json(s) : json(compute_time_);
  }
  client::Message reply;
  if (!request("session.create", create, "", &reply, nullptr)) return false;
  if (reply.isError()) {
    ROS_FATAL("session.create: %s", reply.msg["error"].dump().c_str());
    *why = reply.msg["error"].value("message", "");
    ::ros::shutdown();
    return false;
  }
  session_ = reply.msg["result"]["session"];
  ROS_INFO("faep session %s created (%s, %s)", session_.c_str(), mode_.c_str(), planner_.c_str());
  if (explore_wanted_) {
    if (request("explore.start", {{"session", session_}}, "", &reply, nullptr) && !reply.isError()) state_ = "exploring";
  }
  return true;
}

void Bridge::process() {
  std::string why;
  // The extrinsic once both frames are known (image and odometry may come in either order).
  if (!assembler_.hasBodyToCamera() && !ensureBodyToCamera(odom_child_frame_, camera_frame_)) return;
  if (!ensureSession(&why)) return;
  const double t0 = wallNow();
  std::vector<ReadyFrame> ready = assembler_.takeReady();
  const double t1 = wallNow();
  for (const ReadyFrame& f : ready) {
    wait_ms_.add(1e3 * (t0 - f.received_wall_s));  // for odometry at its stamp, or behind earlier frames
    take_ms_.add(1e3 * (t1 - t0) / ready.size());  // checks, row packing, pose
    sendFrame(f);
  }
}

std::string Bridge::sendRequest(const std::string& method, const json& params, const std::string& attachment,
                                double* sent_wall_s) {
  const std::string id = "ros-" + std::to_string(next_request_++);
  json msg = {{"id", id}, {"method", method}, {"params", params}};
  if (!attachment.empty()) msg["attachment_bytes"] = attachment.size();
  std::string why, line = msg.dump();
  line += '\n';
  if (!client_.sendRaw(line, &why) || (!attachment.empty() && !client_.sendRaw(attachment, &why))) {
    ROS_FATAL("faep server %s: %s", server_.c_str(), why.c_str());
    ::ros::shutdown();
    return "";
  }
  if (sent_wall_s) *sent_wall_s = wallNow();
  return id;
}

bool Bridge::waitReply(const std::string& id, client::Message* reply) {
  struct Depth {  // nested waits must not send requests of their own (see handleFrameReply)
    int& d;
    explicit Depth(int& x) : d(++x) {}
    ~Depth() { --d; }
  } depth(wait_depth_);
  for (;;) {
    client::Message m;
    std::string why;
    if (!client_.next(&m, &why)) {
      ROS_FATAL("faep server %s: %s", server_.c_str(), why.c_str());
      ::ros::shutdown();
      return false;
    }
    if (m.msg.contains("id") && m.msg["id"] == id) {
      *reply = std::move(m);
      return true;
    }
    const auto inflight = m.msg.contains("id") && m.msg["id"].is_string() ? frames_in_flight_.find(m.msg["id"].get<std::string>())
                                                                         : frames_in_flight_.end();
    if (inflight != frames_in_flight_.end()) {  // an earlier live frame's reply
      const double stamp = inflight->second;
      frames_in_flight_.erase(inflight);
      handleFrameReply(stamp, m);
    } else {
      handleNotification(m);
    }
  }
}

bool Bridge::request(const std::string& method, const json& params, const std::string& attachment,
                     client::Message* reply, double* sent_wall_s) {
  const std::string id = sendRequest(method, params, attachment, sent_wall_s);
  return !id.empty() && waitReply(id, reply);
}

void Bridge::handleNotification(const client::Message& m) {
  const std::string method = m.msg.value("method", "");
  if (method == "trajectory") {
    const json& p = m.msg["params"];
    // Queued by activation: a live server may send the next one before this one is due.
    const double now = ::ros::Time::now().toSec();
    traj_queue_.push(p, now);
    // The server sizes its live delivery time from when trajectories are read (odometry's
    // trajectory_received, on the odometry's clock: ROS time).
    if (mode_ == "live") last_read_ = {{"id", p["id"]}, {"stamp", now}};
    if (p.contains("tour") && !p["samples"].empty()) {  // the tour starts where its trajectory starts
      last_tour_ = p["tour"];
      const json& p0 = p["samples"][0]["p"];
      last_tour_start_ = Eigen::Vector3d(p0[0], p0[1], p0[2]);
    }
    ++trajectories_;
    publishTrajectory(p);
  } else if (method == "status") {
    last_status_ = m.msg["params"];
    if (last_status_.value("state", "") == "finished" && !last_status_["termination"].is_null()) {
      state_ = "finished";
      termination_ = last_status_["termination"];
    }
  } else if (method == "shutdown") {
    ROS_FATAL("faep server is shutting down: %s", member(m.msg, "params").dump().c_str());
    ::ros::shutdown();
  } else if (m.isError()) {
    ROS_WARN("faep server: %s", m.msg["error"].dump().c_str());
  }
}

void Bridge::sendFrame(const ReadyFrame& f) {
  if (state_ == "finished") {
    assembler_.count("frames_after_finish");
    return;
  }
  // One write for the odometry and frame lines, one for the depth rows (from the image message
  // when they need no packing): two system calls and no copy of the image on the way.
  const double send_start = wallNow();
  const std::string id = "ros-" + std::to_string(next_request_++);
  json odom = odometryParams(session_, f.odom);
  if (!last_read_.is_null()) odom["trajectory_received"] = last_read_;
  std::string lines = json({{"method", "odometry"}, {"params", odom}}).dump();
  lines += '\n';
  lines += json({{"id", id}, {"method", "frame.depth"}, {"params", frameParams(session_, f)}, {"attachment_bytes", f.size()}})
               .dump();
  lines += '\n';
  std::string why;
  if (!client_.sendRaw(lines, &why) || !client_.sendRaw(f.data(), f.size(), &why)) {
    ROS_FATAL("faep server %s: %s", server_.c_str(), why.c_str());
    ::ros::shutdown();
    return;
  }
  const double sent = wallNow();
  send_ms_.add(1e3 * (sent - send_start));
  bridge_ms_.add(1e3 * (sent - f.received_wall_s));
  if (mode_ == "live") latency_ms_.add(1e3 * (sent - f.stamp));
  last_T_W_C_ = f.T_W_C;
  ++frames_sent_;
  client::Message reply;
  if (mode_ != "live") {  // lockstep: the reply (and its plan) before anything else
    if (waitReply(id, &reply)) handleFrameReply(f.stamp, reply);
    return;
  }
  // Live: up to max_frames_in_flight_ frames sent before their replies are read, so a frame is
  // not held back while the server fuses the previous one.
  frames_in_flight_[id] = f.stamp;
  while (static_cast<int>(frames_in_flight_.size()) > max_frames_in_flight_) {
    const auto oldest = std::min_element(frames_in_flight_.begin(), frames_in_flight_.end(),
                                         [](const auto& a, const auto& b) { return a.second < b.second; });
    const std::string oldest_id = oldest->first;
    const double stamp = oldest->second;
    frames_in_flight_.erase(oldest);
    if (!waitReply(oldest_id, &reply)) return;
    handleFrameReply(stamp, reply);
  }
}


bool Bridge::onStart(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  explore_wanted_ = true;
  std::string why;
  if (!ensureSession(&why)) {
    res.success = true;
    res.message = "exploration starts once the session exists (" + why + ")";
    return true;
  }
  client::Message reply;
  if (!request("explore.start", {{"session", session_}}, "", &reply, nullptr)) return false;
  res.success = !reply.isError();
  res.message = reply.isError() ? reply.msg["error"].value("message", "") : "exploring";
  if (res.success) state_ = "exploring";
  return true;
}

bool Bridge::onStop(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  explore_wanted_ = false;
  if (session_.empty()) {
    res.success = true;
    res.message = "no session yet";
    return true;
  }
  client::Message reply;
  if (!request("explore.stop", {{"session", session_}}, "", &reply, nullptr)) return false;
  res.success = !reply.isError();
  res.message = reply.isError() ? reply.msg["error"].value("message", "") : "idle";
  if (res.success) state_ = "idle";
  return true;
}

}  // namespace faep::rosbridge

int main(int argc, char** argv) {
  ::ros::init(argc, argv, "faep_ros_bridge");
  ::ros::NodeHandle nh, pnh("~");
  faep::rosbridge::Bridge bridge(nh, pnh);
  if (!bridge.init()) return 1;
  ::ros::spin();
  return 0;
}
