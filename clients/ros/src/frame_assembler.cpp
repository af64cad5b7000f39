// Checks and stamp synchronisation of ROS depth / CameraInfo / odometry input (frame_assembler.h).
#include "faep/ros/frame_assembler.h"

#include <cmath>
#include <cstring>
#include <sstream>

namespace faep::rosbridge {
namespace {

bool finite3(double a, double b, double c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

std::string num(double v) {
  std::ostringstream s;
  s.precision(15);
  s << v;
  return s.str();
}

bool fail(InputIssue* issue, const std::string& field, const std::string& message) {
  if (issue) *issue = {field, message};
  return false;
}

}  // namespace

double yawOf(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

OdomSample interpolateOdom(const OdomSample& a, const OdomSample& b, double t) {
  if (t <= a.stamp || b.stamp <= a.stamp) return a;
  if (t >= b.stamp) return b;
  const double s = (t - a.stamp) / (b.stamp - a.stamp);
  OdomSample o;
  o.stamp = t;
  o.p_W = a.p_W + s * (b.p_W - a.p_W);
  o.v_W = a.v_W + s * (b.v_W - a.v_W);
  o.q_W_B = a.q_W_B.slerp(s, b.q_W_B);
  o.yaw_rad = yawOf(o.q_W_B);
  o.yaw_rate_radps = a.yaw_rate_radps + s * (b.yaw_rate_radps - a.yaw_rate_radps);
  return o;
}

bool cameraFromInfo(const sensor_msgs::CameraInfo& info, json* camera, InputIssue* issue) {
  const auto& K = info.K;
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(K[i])) return fail(issue, "K[" + std::to_string(i) + "]", "not finite (" + num(K[i]) + ")");
  if (info.width == 0 || info.height == 0)
    return fail(issue, "width", "image size " + std::to_string(info.width) + " x " + std::to_string(info.height) +
                                    " (expected both > 0)");
  if (!(K[0] > 0) || !(K[4] > 0))
    return fail(issue, "K", "fx = " + num(K[0]) + ", fy = " + num(K[4]) + " (expected both > 0)");
  if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
    return fail(issue, "K", "not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  *camera = {{"width", info.width}, {"height", info.height}, {"fx", K[0]},
             {"fy", K[4]},          {"cx", K[2]},             {"cy", K[5]}};
  return true;
}

bool odomFromMsg(const nav_msgs::Odometry& m, bool twist_in_world, OdomSample* out, InputIssue* issue) {
  const auto& p = m.pose.pose.position;
  const auto& q = m.pose.pose.orientation;
  const auto& v = m.twist.twist.linear;
  const auto& w = m.twist.twist.angular;
  if (!finite3(p.x, p.y, p.z)) return fail(issue, "pose.pose.position", "not finite (" + num(p.x) + ", " + num(p.y) + ", " + num(p.z) + ")");
  if (!finite3(q.x, q.y, q.z) || !std::isfinite(q.w)) return fail(issue, "pose.pose.orientation", "not finite");
  const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (std::fabs(norm - 1.0) > 1e-3) return fail(issue, "pose.pose.orientation", "quaternion norm " + num(norm) + " (expected 1)");
  if (!finite3(v.x, v.y, v.z)) return fail(issue, "twist.twist.linear", "not finite (" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + ")");
  if (!finite3(w.x, w.y, w.z)) return fail(issue, "twist.twist.angular", "not finite");
  out->stamp = m.header.stamp.toSec();
  out->p_W = {p.x, p.y, p.z};
  out->q_W_B = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized();
  const Eigen::Vector3d v_in(v.x, v.y, v.z), w_in(w.x, w.y, w.z);
  out->v_W = twist_in_world ? v_in : Eigen::Vector3d(out->q_W_B * v_in);
  out->yaw_rate_radps = twist_in_world ? w_in.z() : (out->q_W_B * w_in).z();
  out->yaw_rad = yawOf(out->q_W_B);
  return true;
}

bool packDepthImage(const sensor_msgs::Image& img, const json& camera, std::string* bytes, InputIssue* issue) {
  size_t bpp = 0;
  if (img.encoding == "16UC1" || img.encoding == "mono16") bpp = 2;
  else if (img.encoding == "32FC1") bpp = 4;
  else return fail(issue, "encoding", "'" + img.encoding + "' (expected 16UC1 in mm or 32FC1 in m)");
  const int w = camera.at("width"), h = camera.at("height");
  if (static_cast<int>(img.width) != w || static_cast<int>(img.height) != h)
    return fail(issue, "width", std::to_string(img.width) + " x " + std::to_string(img.height) +
                                    " disagrees with the CameraInfo's " + std::to_string(w) + " x " + std::to_string(h));
  if (img.is_bigendian) return fail(issue, "is_bigendian", "1 (expected little-endian data)");
  const size_t row = img.width * bpp;
  if (img.step < row) return fail(issue, "step", std::to_string(img.step) + " < width x " + std::to_string(bpp));
  if (img.data.size() < static_cast<size_t>(img.step) * img.height)
    return fail(issue, "data", std::to_string(img.data.size()) + " bytes (expected step x height = " +
                                   std::to_string(static_cast<size_t>(img.step) * img.height) + ")");
  bytes->resize(row * img.height);
  if (img.step == row) {
    std::memcpy(bytes->data(), img.data.data(), bytes->size());
  } else {
    for (size_t r = 0; r < img.height; ++r) std::memcpy(bytes->data() + r * row, img.data.data() + r * img.step, row);
  }
  return true;
}

json poseJson(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.rotation();
  const Eigen::Vector3d t = T.translation();
  json rot = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) rot.push_back(R(r, c));
  return {{"position", {t.x(), t.y(), t.z()}}, {"rotation", rot}};
}

json odometryParams(const std::string& session, const OdomSample& s) {
  return {{"session", session},
          {"stamp", s.stamp},
          {"position", {s.p_W.x(), s.p_W.y(), s.p_W.z()}},
          {"velocity", {s.v_W.x(), s.v_W.y(), s.v_W.z()}},
          {"yaw", s.yaw_rad},
          {"yaw_rate", s.yaw_rate_radps}};
}

json frameParams(const std::string& session, const ReadyFrame& f) {
  return {{"session", session}, {"stamp", f.stamp},  {"pose", poseJson(f.T_W_C)},
          {"encoding", f.encoding}, {"width", f.width}, {"height", f.height}};
}

bool FrameAssembler::addCameraInfo(const sensor_msgs::CameraInfo& info, InputIssue* issue) {
  json cam;
  if (!cameraFromInfo(info, &cam, issue)) return false;
  if (camera_.is_null()) {
    camera_ = cam;
    return true;
  }
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (std::fabs(cam[key].get<double>() - camera_[key].get<double>()) > 1e-9) {
      const std::string field = std::string(key) == "width" || std::string(key) == "height"
                                    ? std::string(key)
                                    : std::string("K (") + key + ")";
      return fail(issue, field, cam[key].dump() + " disagrees with the session camera's " + camera_[key].dump());
    }
  }
  return true;
}

bool FrameAssembler::addOdometry(const nav_msgs::Odometry& m, InputIssue* issue) {
  OdomSample s;
  if (!odomFromMsg(m, options_.twist_in_world, &s, issue)) return false;
  if (!odom_.empty() && s.stamp <= odom_.back().stamp) {
    if (s.stamp == odom_.back().stamp) return true;  // a repeat: nothing new
    return fail(issue, "header.stamp", num(s.stamp) + " is older than the last odometry's " + num(odom_.back().stamp));
  }
  odom_.push_back(s);
  // Keep what waiting frames, and frames still on their way (images arrive after odometry of the
  // same stamp), may need: one sample before the oldest frame that can still come; bounded in count.
  const double keep_from = pending_.empty() ? last_frame_stamp_ : pending_.front().stamp;
  while (odom_.size() > 2 && (odom_[1].stamp <= keep_from || odom_.size() > options_.max_odometry_samples)) {
    if (odom_[1].stamp > keep_from) ++counters_["odometry_dropped_unused"];
    odom_.pop_front();
  }
  return true;
}

bool FrameAssembler::addImage(const sensor_msgs::ImageConstPtr& msg, double received_wall_s, InputIssue* issue) {
  const sensor_msgs::Image& img = *msg;
  if (img.encoding != "16UC1" && img.encoding != "mono16" && img.encoding != "32FC1")
    return fail(issue, "encoding", "'" + img.encoding + "' (expected 16UC1 in mm or 32FC1 in m)");
  const double stamp = img.header.stamp.toSec();
  if (stamp <= last_frame_stamp_)
    return fail(issue, "header.stamp", num(stamp) + " is not newer than the last frame's " + num(last_frame_stamp_));
  if (!camera_.is_null()) {
    if (static_cast<int>(img.width) != camera_["width"].get<int>() || static_cast<int>(img.height) != camera_["height"].get<int>())
      return fail(issue, "width", std::to_string(img.width) + " x " + std::to_string(img.height) +
                                      " disagrees with the CameraInfo's " + camera_["width"].dump() + " x " +
                                      camera_["height"].dump());
  }
  last_frame_stamp_ = stamp;
  pending_.push_back({msg, stamp, received_wall_s});
  return true;
}

bool FrameAssembler::release(const Pending& p, bool force, std::vector<ReadyFrame>* out) {
  if (odom_.empty() || camera_.is_null() || !T_B_C_) return false;
  OdomSample o;
  if (odom_.back().stamp < p.stamp) {
    if (!force) return false;
    o = odom_.back();  // beyond the newest odometry: hold it (counted)
    ++counters_["frames_with_held_odometry"];
  } else {
    size_t i = 0;
    while (i + 1 < odom_.size() && odom_[i + 1].stamp <= p.stamp) ++i;
    if (odom_[i].stamp == p.stamp || i + 1 >= odom_.size()) {
      o = odom_[i];
      if (odom_[i].stamp > p.stamp) ++counters_["frames_before_first_odometry"];
    } else if (odom_[i].stamp > p.stamp) {
      o = odom_[i];
      ++counters_["frames_before_first_odometry"];
    } else {
      o = interpolateOdom(odom_[i], odom_[i + 1], p.stamp);
    }
  }
  o.stamp = p.stamp;
  ReadyFrame f;
  InputIssue issue;
  const size_t bpp = p.img->encoding == "32FC1" ? 4 : 2;
  if (p.img->step == p.img->width * bpp && !p.img->is_bigendian &&
      static_cast<int>(p.img->width) == camera_["width"].get<int>() &&
      static_cast<int>(p.img->height) == camera_["height"].get<int>() &&
      p.img->data.size() == static_cast<size_t>(p.img->step) * p.img->height) {
    f.image = p.img;  // rows already packed: sent from the message's buffer
  } else if (!packDepthImage(*p.img, camera_, &f.bytes, &issue)) {
    ++counters_["image." + issue.field];
    return true;  // consumed (the caller warned when the image arrived when it could)
  }
  f.stamp = p.stamp;
  f.odom = o;
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
  T_W_B.linear() = o.q_W_B.toRotationMatrix();
  T_W_B.translation() = o.p_W;
  f.T_W_C = T_W_B * *T_B_C_;
  f.encoding = p.img->encoding == "32FC1" ? "32FC1" : "16UC1";
  f.width = p.img->width;
  f.height = p.img->height;
  f.received_wall_s = p.received_wall_s;
  out->push_back(std::move(f));
  return true;
}

std::vector<ReadyFrame> FrameAssembler::takeReady() {
  std::vector<ReadyFrame> out;
  while (!pending_.empty()) {
    const bool force = pending_.size() > options_.max_pending_frames;
    if (!release(pending_.front(), force, &out)) {
      if (force) {  // no camera / odometry / extrinsic yet: the oldest frame cannot ever be sent
        ++counters_["frames_dropped_waiting"];
        pending_.pop_front();
        continue;
      }
      break;
    }
    pending_.pop_front();
  }
  return out;
}

std::vector<ReadyFrame> FrameAssembler::flush() {
  std::vector<ReadyFrame> out;
  while (!pending_.empty()) {
    if (!release(pending_.front(), true, &out)) ++counters_["frames_dropped_waiting"];
    pending_.pop_front();
  }
  return out;
}

}  // namespace faep::rosbridge
