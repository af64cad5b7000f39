// ROS bag -> synchronised frames (bag_reader.h).
#include "faep/ros/bag_reader.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2_msgs/TFMessage.h>

namespace faep::rosbridge {

bool readBag(const std::string& path, const BagTopics& topics, FrameAssembler* assembler,
             const std::function<bool(const ReadyFrame&)>& on_frame, BagReadStats* stats, std::string* why) {
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    *why = path + ": " + e.what();
    return false;
  }
  std::vector<std::string> wanted = {topics.depth, topics.odom, "/tf_static"};
  if (!topics.info.empty()) wanted.push_back(topics.info);
  // body -> camera transforms of /tf_static, by (parent, child).
  std::map<std::pair<std::string, std::string>, Eigen::Isometry3d> statics;
  std::string body_frame;
  auto reject = [&](const std::string& topic, const InputIssue& is) { ++stats->rejected[topic + " " + is.field]; };
  bool stop = false;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(wanted));
    for (const rosbag::MessageInstance& m : view) {
      if (stop) break;
      const std::string& topic = m.getTopic();
      InputIssue issue;
      if (topic == "/tf_static") {
        if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
          for (const auto& t : tf->transforms) {
            Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
            const auto& r = t.transform.rotation;
            T.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
            T.translation() = Eigen::Vector3d(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z);
            statics[{t.header.frame_id, t.child_frame_id}] = T;
          }
        }
      } else if (topic == topics.odom) {
        auto o = m.instantiate<nav_msgs::Odometry>();
        if (!o) {
          *why = topic + ": not a nav_msgs/Odometry (" + m.getDataType() + ")";
          return false;
        }
        ++stats->odometry;
        body_frame = o->child_frame_id;
        if (!assembler->addOdometry(*o, &issue)) reject(topic, issue);
      } else if (topic == topics.info) {
        auto c = m.instantiate<sensor_msgs::CameraInfo>();
        if (!c) {
          *why = topic + ": not a sensor_msgs/CameraInfo (" + m.getDataType() + ")";
          return false;
        }
        ++stats->camera_infos;
        if (!assembler->addCameraInfo(*c, &issue)) reject(topic, issue);
      } else if (topic == topics.depth) {
        auto img = m.instantiate<sensor_msgs::Image>();
        if (!img) {
          *why = topic + ": not a sensor_msgs/Image (" + m.getDataType() + ")";
          return false;
        }
        ++stats->images;
        if (!assembler->hasBodyToCamera()) {
          auto it = statics.find({body_frame, img->header.frame_id});
          if (it != statics.end()) assembler->setBodyToCamera(it->second);
        }
        if (!assembler->addImage(img, 0.0, &issue)) reject(topic, issue);
      }
      for (const ReadyFrame& f : assembler->takeReady()) {
        ++stats->frames;
        if (!on_frame(f)) {
          stop = true;
          break;
        }
      }
    }
  } catch (const std::exception& e) {
    *why = path + ": " + e.what();
    return false;
  }
  if (!stop)
    for (const ReadyFrame& f : assembler->flush()) {
      ++stats->frames;
      if (!on_frame(f)) break;
    }
  stats->skipped = assembler->counters();
  if (stats->images == 0) {
    *why = path + ": no message on the depth topic " + topics.depth;
    return false;
  }
  if (stats->odometry == 0) {
    *why = path + ": no message on the odometry topic " + topics.odom;
    return false;
  }
  return true;
}

}  // namespace faep::rosbridge
