// Reads depth, CameraInfo, odometry and /tf_static from a ROS bag (librosbag_storage, no roscore)
// through a FrameAssembler, so `faep replay --bag` sends what faep_ros_bridge would.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "faep/ros/frame_assembler.h"

namespace faep::rosbridge {

struct BagTopics {
  std::string depth;
  std::string odom;
  std::string info;  // empty: the camera comes from the caller (setCamera)
};

struct BagReadStats {
  int images = 0, odometry = 0, camera_infos = 0, frames = 0;
  std::map<std::string, int> rejected;  // "<topic> <field>" -> count
  std::map<std::string, int> skipped;   // the assembler's counters
};

// Iterates the bag in its message order; on_frame gets each frame once it is synchronised (false
// from it stops). A body -> camera transform found in /tf_static (parent = the odometry's
// child_frame_id, child = the image's frame_id) is used unless the assembler already has one.
// False with why when the bag cannot be read or has no message on the depth or odometry topic.
bool readBag(const std::string& path, const BagTopics& topics, FrameAssembler* assembler,
             const std::function<bool(const ReadyFrame&)>& on_frame, BagReadStats* stats, std::string* why);

}  // namespace faep::rosbridge
