// faep_ros_bridge: ROS topics <-> one faep/1 session of a faep server (through faep::client; the
// planner is never linked in). Parameters, topics and services: clients/ros/README.md. Inputs and
// the session: bridge.cpp; outputs: bridge_outputs.cpp.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "faep/client/client.h"
#include "faep/ros/frame_assembler.h"
#include "faep/ros/trajectory_queue.h"

namespace faep::rosbridge {

// j[key], or null when j is no object or lacks key. A const json's operator[] on a missing key is
// undefined behaviour: on the session's last frame (a plan without trajectory, so without
// `activation_stamp`) it read garbage and crashed the bridge now and then (ros_loop's bridge_timeout).
const json& member(const json& j, const char* key);
// The field a server error names (`error.data.field`), else fallback.
std::string errorField(const json& error, const std::string& fallback);

class Bridge {
 public:
  Bridge(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh);
  // Connects to the server; false (with a ROS error) when it cannot.
  bool init();

 private:
  void onImage(const sensor_msgs::ImageConstPtr& msg);
  void onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg);
  void onOdometry(const nav_msgs::OdometryConstPtr& msg);
  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg);
  bool onStart(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool onStop(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  void onSetpointTimer(const ::ros::TimerEvent&);
  void onDiagnosticsTimer(const ::ros::WallTimerEvent&);

  // A rejected input: a ROS warning naming topic and field, counted in the diagnostics.
  void reject(const std::string& topic, const InputIssue& issue);
  bool ensureBodyToCamera(const std::string& body_frame, const std::string& camera_frame);
  bool ensureSession(std::string* why);
  void process();
  void sendFrame(const ReadyFrame& f);
  // Sends a request (string id) and waits for its reply; notifications meanwhile are handled.
  bool request(const std::string& method, const json& params, const std::string& attachment, client::Message* reply,
               double* sent_wall_s);
  // The two halves of request(); waitReply also handles the replies of live frames in flight.
  std::string sendRequest(const std::string& method, const json& params, const std::string& attachment,
                          double* sent_wall_s);
  bool waitReply(const std::string& id, client::Message* reply);
  // A frame's reply: /faep/frame_result, termination, the periodic queries and diagnostics.
  void handleFrameReply(double stamp, const client::Message& reply);
  void handleNotification(const client::Message& m);
  void publishTrajectory(const json& traj);
  void publishQueries(double stamp);
  void publishDiagnostics(double stamp);

  ::ros::NodeHandle nh_, pnh_;
  client::Client client_;
  std::string server_, token_, planner_, mode_, frame_id_, compute_time_;
  json config_override_ = json::object();
  std::optional<json> box_;
  double sample_rate_hz_ = 20.0, setpoint_rate_hz_ = 50.0, query_period_s_ = 1.0, max_range_m_ = 4.5;
  bool autostart_ = true, explore_wanted_ = false;
  std::string depth_topic_, info_topic_, odom_topic_, cloud_topic_;
  std::string session_;
  std::string state_ = "idle", termination_;
  int64_t next_request_ = 1;
  double last_query_stamp_ = -1e300, last_diag_stamp_ = -1e300;
  json last_reply_ = json::object(), last_plan_ = nullptr, last_status_ = json::object();
  TrajectoryQueue traj_queue_;  // flown and waiting trajectories; the setpoints follow it
  json last_tour_ = nullptr;  // the `tour` of the last trajectory notification that had one
  json last_read_ = nullptr;  // live: odometry's trajectory_received (newest trajectory id, ROS time read)
  Eigen::Vector3d last_tour_start_ = Eigen::Vector3d::Zero();  // where that trajectory starts
  Eigen::Isometry3d last_T_W_C_ = Eigen::Isometry3d::Identity();
  std::string odom_child_frame_, camera_frame_;  // from the messages: tf lookup of body_to_camera
  int frames_sent_ = 0, trajectories_ = 0, max_frames_in_flight_ = 2;
  std::map<std::string, double> frames_in_flight_;  // live: request id -> frame stamp
  int wait_depth_ = 0;
  std::map<std::string, int> rejected_;  // "<topic> <field>" -> count
  struct Latency {
    double sum = 0, max = 0;
    int count = 0;
    void add(double v) { sum += v, max = std::max(max, v), ++count; }
    double mean() const { return count ? sum / count : 0.0; }
  } latency_ms_, bridge_ms_;  // header stamp -> on the socket (live); callback -> on the socket
  Latency wait_ms_, take_ms_, send_ms_;  // bridge_ms_ in parts: callback -> taken, taking, writing

  FrameAssembler assembler_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  bool tf_waited_ = false;  // the camera extrinsic has been awaited once (ensureBodyToCamera)
  ::ros::Subscriber image_sub_, info_sub_, odom_sub_, cloud_sub_;
  ::ros::Publisher traj_pub_, path_pub_, pose_pub_, twist_pub_, map_pub_, marker_pub_, diag_pub_, result_pub_;
  ::ros::ServiceServer start_srv_, stop_srv_;
  ::ros::Timer setpoint_timer_;
  ::ros::WallTimer diag_timer_;
};

}  // namespace faep::rosbridge
