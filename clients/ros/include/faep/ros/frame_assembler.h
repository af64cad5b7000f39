// ROS input -> faep/1 messages: checks depth images, CameraInfo and odometry (naming the field that
// is wrong), synchronises frames with odometry by stamp and builds the `odometry` and `frame.depth`
// params. Shared by faep_ros_bridge (live topics) and `faep replay --bag` (a bag read directly).
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

namespace faep::rosbridge {

using json = nlohmann::json;

// A rejected input: the message field that was wrong and why.
struct InputIssue {
  std::string field;
  std::string message;
};

struct OdomSample {
  double stamp = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_W_B = Eigen::Quaterniond::Identity();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

// A frame ready for the server: its odometry (interpolated to the frame stamp) and camera pose.
struct ReadyFrame {
  double stamp = 0.0;
  OdomSample odom;
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  std::string encoding;  // 16UC1 or 32FC1
  int width = 0;
  int height = 0;
  // The depth rows, tightly packed, little endian: the image's own buffer when its rows have no
  // padding (no copy), else `bytes`.
  sensor_msgs::ImageConstPtr image;
  std::string bytes;
  const char* data() const { return image ? reinterpret_cast<const char*>(image->data.data()) : bytes.data(); }
  size_t size() const { return image ? static_cast<size_t>(image->step) * image->height : bytes.size(); }
  double received_wall_s = 0.0;  // when the image arrived (latency measures)
};

struct AssemblerOptions {
  // nav_msgs/Odometry twist in the world frame (FUEL's simulator) instead of child_frame_id (REP 105).
  bool twist_in_world = true;
  // Frames waiting for odometry beyond this many are released with the newest odometry (counted).
  size_t max_pending_frames = 30;
  // Odometry kept for frames still to come (10 s at 200 Hz); the oldest beyond it is dropped (counted).
  size_t max_odometry_samples = 2000;
};

// Yaw of a body quaternion (rotation about world z of the body x axis).
double yawOf(const Eigen::Quaterniond& q);
// Odometry at t between a (before) and b (after): position, velocity, yaw rate linear, attitude slerp.
OdomSample interpolateOdom(const OdomSample& a, const OdomSample& b, double t);
// CameraInfo -> the faep/1 `camera` object; false when K is not a pinhole matrix.
bool cameraFromInfo(const sensor_msgs::CameraInfo& info, json* camera, InputIssue* issue);
// Odometry message -> sample in world; false on a non-finite or non-unit field.
bool odomFromMsg(const nav_msgs::Odometry& m, bool twist_in_world, OdomSample* out, InputIssue* issue);
// Checks an image against the session camera (encoding, size, step, data length) and packs it.
bool packDepthImage(const sensor_msgs::Image& img, const json& camera, std::string* bytes, InputIssue* issue);

json odometryParams(const std::string& session, const OdomSample& s);
json frameParams(const std::string& session, const ReadyFrame& f);
json poseJson(const Eigen::Isometry3d& T);

class FrameAssembler {
 public:
  explicit FrameAssembler(AssemblerOptions options = {}) : options_(options) {}

  void setBodyToCamera(const Eigen::Isometry3d& T_B_C) { T_B_C_ = T_B_C; }
  bool hasBodyToCamera() const { return T_B_C_.has_value(); }
  const Eigen::Isometry3d& bodyToCamera() const { return *T_B_C_; }

  // The first CameraInfo fixes the camera; a later one that disagrees is rejected.
  bool addCameraInfo(const sensor_msgs::CameraInfo& info, InputIssue* issue);
  // Rejects non-finite values and a stamp older than the last odometry.
  bool addOdometry(const nav_msgs::Odometry& m, InputIssue* issue);
  // Rejects a wrong encoding, a size other than the camera's, a stamp older than the last frame.
  bool addImage(const sensor_msgs::ImageConstPtr& img, double received_wall_s, InputIssue* issue);

  // Frames covered by odometry (or over the pending bound), in stamp order.
  std::vector<ReadyFrame> takeReady();
  // End of a stream: the frames still waiting go out with the newest odometry (counted).
  std::vector<ReadyFrame> flush();

  // The camera when no CameraInfo comes (a bag without one): the faep/1 `camera` object.
  void setCamera(const json& camera) { camera_ = camera; }
  bool hasCamera() const { return !camera_.is_null(); }
  const json& camera() const { return camera_; }
  size_t pendingFrames() const { return pending_.size(); }
  // Why inputs were skipped or approximated ("<topic kind>.<field>" -> count).
  const std::map<std::string, int>& counters() const { return counters_; }
  void count(const std::string& key) { ++counters_[key]; }

 private:
  struct Pending {
    sensor_msgs::ImageConstPtr img;  // shared, not copied
    double stamp;
    double received_wall_s;
  };
  bool release(const Pending& p, bool force, std::vector<ReadyFrame>* out);

  AssemblerOptions options_;
  std::optional<Eigen::Isometry3d> T_B_C_;
  json camera_;
  std::deque<OdomSample> odom_;  // increasing stamps
  std::deque<Pending> pending_;  // increasing stamps
  double last_frame_stamp_ = -1e300;
  std::map<std::string, int> counters_;
};

}  // namespace faep::rosbridge
