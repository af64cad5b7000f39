// faep/1 replies -> ROS messages (ros_output.h).
#include "faep/ros/ros_output.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include <sensor_msgs/point_cloud2_iterator.h>

namespace faep::rosbridge {
namespace {

geometry_msgs::Quaternion yawQuat(double yaw) {
  geometry_msgs::Quaternion q;
  q.w = std::cos(0.5 * yaw);
  q.z = std::sin(0.5 * yaw);
  return q;
}

Eigen::Vector3d vec(const json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }

geometry_msgs::Point point(const Eigen::Vector3d& p) {
  geometry_msgs::Point g;
  g.x = p.x();
  g.y = p.y();
  g.z = p.z();
  return g;
}

visualization_msgs::Marker baseMarker(const std::string& ns, int id, int type, const std::string& frame_id,
                                      double stamp, float r, float g, float b) {
  visualization_msgs::Marker m;
  m.header.frame_id = frame_id;
  m.header.stamp = ::ros::Time(stamp);
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 0.05;
  m.color.r = r;
  m.color.g = g;
  m.color.b = b;
  m.color.a = 1.0;
  return m;
}

}  // namespace

trajectory_msgs::MultiDOFJointTrajectory trajectoryMsg(const json& traj, const std::string& frame_id) {
  trajectory_msgs::MultiDOFJointTrajectory msg;
  const double t0 = traj.at("start_stamp").get<double>();
  msg.header.stamp = ::ros::Time(t0);
  msg.header.frame_id = frame_id;
  msg.joint_names = {"base_link"};
  for (const json& s : traj.at("samples")) {
    trajectory_msgs::MultiDOFJointTrajectoryPoint pt;
    geometry_msgs::Transform tf;
    const Eigen::Vector3d p = vec(s.at("p"));
    tf.translation.x = p.x();
    tf.translation.y = p.y();
    tf.translation.z = p.z();
    tf.rotation = yawQuat(s.at("yaw").get<double>());
    geometry_msgs::Twist v, a;
    const Eigen::Vector3d vv = vec(s.at("v")), aa = vec(s.at("a"));
    v.linear.x = vv.x();
    v.linear.y = vv.y();
    v.linear.z = vv.z();
    v.angular.z = s.at("yaw_rate").get<double>();
    a.linear.x = aa.x();
    a.linear.y = aa.y();
    a.linear.z = aa.z();
    pt.transforms.push_back(tf);
    pt.velocities.push_back(v);
    pt.accelerations.push_back(a);
    pt.time_from_start = ::ros::Duration(s.at("t").get<double>() - t0);
    msg.points.push_back(pt);
  }
  return msg;
}

nav_msgs::Path pathMsg(const json& traj, const std::string& frame_id) {
  nav_msgs::Path path;
  path.header.stamp = ::ros::Time(traj.at("start_stamp").get<double>());
  path.header.frame_id = frame_id;
  for (const json& s : traj.at("samples")) {
    geometry_msgs::PoseStamped ps;
    ps.header.frame_id = frame_id;
    ps.header.stamp = ::ros::Time(s.at("t").get<double>());
    ps.pose.position = point(vec(s.at("p")));
    ps.pose.orientation = yawQuat(s.at("yaw").get<double>());
    path.poses.push_back(ps);
  }
  return path;
}

void setpointMsgs(const Setpoint& s, double stamp, const std::string& frame_id, geometry_msgs::PoseStamped* pose,
                  geometry_msgs::TwistStamped* twist) {
  pose->header.stamp = twist->header.stamp = ::ros::Time(stamp);
  pose->header.frame_id = twist->header.frame_id = frame_id;
  pose->pose.position = point(s.p);
  pose->pose.orientation = yawQuat(s.yaw);
  twist->twist.linear.x = s.v.x();
  twist->twist.linear.y = s.v.y();
  twist->twist.linear.z = s.v.z();
  twist->twist.angular.z = s.yaw_rate;
}

bool occupiedCloud(const std::string& bt, const std::string& frame_id, double stamp, sensor_msgs::PointCloud2* out,
                   std::string* why) {
  std::istringstream in(bt);
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(in)) {
    if (why) *why = "map.get: the attachment is not an OctoMap binary tree";
    return false;
  }
  std::vector<Eigen::Vector3f> pts;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    // A pruned leaf covers several voxels: one point per voxel of the finest resolution.
    const double size = it.getSize(), res = tree.getResolution();
    const int n = std::max(1, static_cast<int>(std::lround(size / res)));
    const octomap::point3d c = it.getCoordinate();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          pts.emplace_back(c.x() - 0.5 * size + (i + 0.5) * res, c.y() - 0.5 * size + (j + 0.5) * res,
                           c.z() - 0.5 * size + (k + 0.5) * res);
  }
  out->header.frame_id = frame_id;
  out->header.stamp = ::ros::Time(stamp);
  sensor_msgs::PointCloud2Modifier mod(*out);
  mod.setPointCloud2FieldsByString(1, "xyz");
  mod.resize(pts.size());
  out->height = 1;
  out->width = pts.size();
  sensor_msgs::PointCloud2Iterator<float> ix(*out, "x"), iy(*out, "y"), iz(*out, "z");
  for (const auto& p : pts) {
    *ix = p.x();
    *iy = p.y();
    *iz = p.z();
    ++ix, ++iy, ++iz;
  }
  return true;
}

visualization_msgs::MarkerArray frontierMarkers(const json& frontiers, const std::string& frame_id, double stamp) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.action = visualization_msgs::Marker::DELETEALL;
  clear.header.frame_id = frame_id;
  arr.markers.push_back(clear);
  int id = 0;
  auto boxes = baseMarker("frontier_clusters", id++, visualization_msgs::Marker::LINE_LIST, frame_id, stamp, 1.0f, 0.5f, 0.0f);
  auto means = baseMarker("frontier_means", id++, visualization_msgs::Marker::SPHERE_LIST, frame_id, stamp, 1.0f, 0.2f, 0.0f);
  means.scale.x = means.scale.y = means.scale.z = 0.2;
  auto views = baseMarker("viewpoints", id++, visualization_msgs::Marker::LINE_LIST, frame_id, stamp, 0.1f, 0.4f, 1.0f);
  for (const json& c : frontiers.value("clusters", json::array())) {
    const Eigen::Vector3d lo = vec(c.at("box").at("min")), hi = vec(c.at("box").at("max"));
    for (int e = 0; e < 12; ++e) {  // the 12 edges of the box
      const int axis = e / 4, a = (e & 1), b = (e & 2) >> 1;
      Eigen::Vector3d p0, p1;
      for (int d = 0, k = 0; d < 3; ++d) {
        if (d == axis) {
          p0[d] = lo[d];
          p1[d] = hi[d];
        } else {
          const int bit = (k++ == 0) ? a : b;
          p0[d] = p1[d] = bit ? hi[d] : lo[d];
        }
      }
      boxes.points.push_back(point(p0));
      boxes.points.push_back(point(p1));
    }
    means.points.push_back(point(vec(c.at("mean"))));
    for (const json& v : c.value("viewpoints", json::array())) {
      const Eigen::Vector3d p = vec(v.at("position"));
      const double yaw = v.at("yaw").get<double>();
      views.points.push_back(point(p));
      views.points.push_back(point(p + 0.5 * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0)));
    }
  }
  for (auto* m : {&boxes, &means, &views})
    if (!m->points.empty()) arr.markers.push_back(*m);
  return arr;
}

visualization_msgs::Marker trajectoryMarker(const json& traj, const std::string& frame_id, double stamp) {
  auto m = baseMarker("trajectory", 100, visualization_msgs::Marker::LINE_STRIP, frame_id, stamp, 0.0f, 0.9f, 0.2f);
  m.scale.x = 0.08;
  for (const json& s : traj.at("samples")) m.points.push_back(point(vec(s.at("p"))));
  return m;
}

std::vector<visualization_msgs::Marker> tourMarkers(const json& tour, const Eigen::Vector3d& start,
                                                    const std::string& frame_id, double stamp) {
  std::vector<visualization_msgs::Marker> out;
  auto global = baseMarker("global_tour", 102, visualization_msgs::Marker::LINE_STRIP, frame_id, stamp, 1.0f, 0.55f, 0.0f);
  global.points.push_back(point(start));
  for (const json& p : tour.value("global", json::array())) global.points.push_back(point(vec(p)));
  if (global.points.size() > 1) out.push_back(global);
  auto refined = baseMarker("refined_path", 103, visualization_msgs::Marker::LINE_STRIP, frame_id, stamp, 0.8f, 0.0f, 0.8f);
  refined.scale.x = 0.06;
  auto yaws = baseMarker("refined_path", 104, visualization_msgs::Marker::LINE_LIST, frame_id, stamp, 0.8f, 0.0f, 0.8f);
  refined.points.push_back(point(start));
  for (const json& v : tour.value("refined", json::array())) {
    const Eigen::Vector3d p(v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>());
    const double yaw = v.at(3).get<double>();
    refined.points.push_back(point(p));
    yaws.points.push_back(point(p));
    yaws.points.push_back(point(p + 0.4 * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0)));
  }
  if (refined.points.size() > 1) {
    out.push_back(refined);
    out.push_back(yaws);
  }
  return out;
}

visualization_msgs::Marker frustumMarker(const json& camera, const Eigen::Isometry3d& T_W_C, double max_range_m,
                                         const std::string& frame_id, double stamp) {
  auto m = baseMarker("camera_frustum", 101, visualization_msgs::Marker::LINE_LIST, frame_id, stamp, 0.9f, 0.9f, 0.9f);
  const double w = camera.at("width"), h = camera.at("height"), fx = camera.at("fx"), fy = camera.at("fy"),
               cx = camera.at("cx"), cy = camera.at("cy");
  const Eigen::Vector3d o = T_W_C.translation();
  Eigen::Vector3d c[4];
  const double us[4] = {0, w, w, 0}, vs[4] = {0, 0, h, h};
  for (int i = 0; i < 4; ++i) c[i] = T_W_C * (max_range_m * Eigen::Vector3d((us[i] - cx) / fx, (vs[i] - cy) / fy, 1.0));
  for (int i = 0; i < 4; ++i) {
    m.points.push_back(point(o));
    m.points.push_back(point(c[i]));
    m.points.push_back(point(c[i]));
    m.points.push_back(point(c[(i + 1) % 4]));
  }
  return m;
}

}  // namespace faep::rosbridge
