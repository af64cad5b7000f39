// faep/1 replies -> ROS messages: the `trajectory` notification as MultiDOFJointTrajectory and
// Path, setpoints sampled from it, the octomap of `map.get` as a cloud of occupied voxels, and the
// RViz markers (frontier clusters and viewpoints of `frontiers.get`, the tour of the `trajectory`
// notification, trajectory, camera frustum).
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/PointCloud2.h>
#include <trajectory_msgs/MultiDOFJointTrajectory.h>
#include <visualization_msgs/MarkerArray.h>

#include "faep/ros/trajectory_queue.h"

namespace faep::rosbridge {

using json = nlohmann::json;

// The samples of a `trajectory` notification: header.stamp = start_stamp, one point per sample
// (transform = position + yaw, velocities/accelerations linear + yaw rate about z).
trajectory_msgs::MultiDOFJointTrajectory trajectoryMsg(const json& traj, const std::string& frame_id);
nav_msgs::Path pathMsg(const json& traj, const std::string& frame_id);

// A trajectory's state (sampleTrajectory, trajectory_queue.h) as setpoint messages.
void setpointMsgs(const Setpoint& s, double stamp, const std::string& frame_id, geometry_msgs::PoseStamped* pose,
                  geometry_msgs::TwistStamped* twist);

// Occupied leaves of an OctoMap binary tree (map.get's attachment) as an x, y, z float cloud.
bool occupiedCloud(const std::string& bt, const std::string& frame_id, double stamp, sensor_msgs::PointCloud2* out,
                   std::string* why);

// Frontier clusters (boxes + means), their viewpoints (arrows along yaw), the trajectory (line)
// and the camera frustum at T_W_C (lines, max_range_m deep).
visualization_msgs::MarkerArray frontierMarkers(const json& frontiers, const std::string& frame_id, double stamp);
visualization_msgs::Marker trajectoryMarker(const json& traj, const std::string& frame_id, double stamp);
// The trajectory notification's `tour` (PROTOCOL.md): the global tour from `start` (line strip, ns
// global_tour) and the refined local path (line strip + yaw arrows, ns refined_path); none when a
// part is empty.
std::vector<visualization_msgs::Marker> tourMarkers(const json& tour, const Eigen::Vector3d& start,
                                                    const std::string& frame_id, double stamp);
visualization_msgs::Marker frustumMarker(const json& camera, const Eigen::Isometry3d& T_W_C, double max_range_m,
                                         const std::string& frame_id, double stamp);

}  // namespace faep::rosbridge
