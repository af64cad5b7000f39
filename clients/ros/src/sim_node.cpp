// faep_ros_sim: faep's simulator (scene, depth camera, vehicle) as a ROS node. It publishes /clock,
// depth, CameraInfo, odometry and tf and flies the trajectory (or setpoint) topic; in lockstep it
// waits for the bridge's /faep/frame_result of each frame before the next one, so a run is
// deterministic and faster than real time. Writes a report (termination, coverage, collisions).
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nlohmann/json.hpp>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <trajectory_msgs/MultiDOFJointTrajectory.h>

#include "faep/proto/config_json.h"
#include "faep/sim/depth_renderer.h"
#include "faep/sim/vehicle.h"

namespace {

using nlohmann::json;
using namespace faep;

geometry_msgs::Quaternion quat(const Eigen::Quaterniond& q) {
  geometry_msgs::Quaternion g;
  g.w = q.w(), g.x = q.x(), g.y = q.y(), g.z = q.z();
  return g;
}

double yawOfMsg(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// The sampled trajectory as cubic Hermite segments (position + velocity, yaw + yaw rate per sample).
std::shared_ptr<const planner::Trajectory> fromSamples(const trajectory_msgs::MultiDOFJointTrajectory& msg, double offset) {
  auto traj = std::make_shared<planner::PiecewiseTrajectory>(msg.header.stamp.toSec() - offset);
  double prev_yaw = 0.0;
  std::vector<double> yaws;
  for (size_t i = 0; i < msg.points.size(); ++i) {
    double y = yawOfMsg(msg.points[i].transforms.at(0).rotation);
    if (i > 0) y = prev_yaw + std::remainder(y - prev_yaw, 2 * M_PI);  // unwrapped
    yaws.push_back(prev_yaw = y);
  }
  auto pv = [&](size_t i, Vec3* p, Vec3* v) {
    const auto& pt = msg.points[i];
    *p = Vec3(pt.transforms[0].translation.x, pt.transforms[0].translation.y, pt.transforms[0].translation.z);
    *v = Vec3(pt.velocities[0].linear.x, pt.velocities[0].linear.y, pt.velocities[0].linear.z);
  };
  for (size_t i = 0; i + 1 < msg.points.size(); ++i) {
    const double h = (msg.points[i + 1].time_from_start - msg.points[i].time_from_start).toSec();
    if (!(h > 0)) continue;
    Vec3 p0, v0, p1, v1;
    pv(i, &p0, &v0);
    pv(i + 1, &p1, &v1);
    planner::PiecewiseTrajectory::Segment s;
    s.duration_s = h;
    s.pos_coeffs.col(0) = p0;
    s.pos_coeffs.col(1) = v0;
    s.pos_coeffs.col(2) = (3 * (p1 - p0) / h - 2 * v0 - v1) / h;
    s.pos_coeffs.col(3) = (2 * (p0 - p1) / h + v0 + v1) / (h * h);
    const double y0 = yaws[i], y1 = yaws[i + 1];
    const double w0 = msg.points[i].velocities[0].angular.z, w1 = msg.points[i + 1].velocities[0].angular.z;
    s.yaw_coeffs << y0, w0, (3 * (y1 - y0) / h - 2 * w0 - w1) / h, (2 * (y0 - y1) / h + w0 + w1) / (h * h);
    traj->addSegment(s);
  }
  if (traj->segments().empty() && !msg.points.empty()) {  // one sample: hold it
    Vec3 p, v;
    pv(0, &p, &v);
    traj->addTurn(p, yaws[0], yaws[0], 1e-3);
  }
  return traj;
}

struct FrameResult {
  bool got = false;
  int64_t trajectory_id = -1;
  double activation = 0.0;
  std::string termination;
};

}  // namespace

int main(int argc, char** argv) {
  ::ros::init(argc, argv, "faep_ros_sim");
  ::ros::NodeHandle nh, pnh("~");
  std::string scene_name, config_path, report_path, follow, world, body, camera_frame;
  std::string depth_topic, info_topic, odom_topic, traj_topic, setpoint_topic, result_topic;
  int seed = 1;
  double time_limit_s = 600, result_timeout_s = 30;
  bool lockstep = true;
  int wait_subscribers = 1;
  pnh.param<std::string>("scene", scene_name, "office");
  pnh.param("seed", seed, 1);
  pnh.param<std::string>("config", config_path, "");
  pnh.param<std::string>("report", report_path, "");
  pnh.param("time_limit_s", time_limit_s, 600.0);
  pnh.param("lockstep", lockstep, true);
  pnh.param("result_timeout_s", result_timeout_s, 30.0);
  pnh.param("wait_subscribers", wait_subscribers, 1);  // per sensor topic before the first frame (a recorder too)
  pnh.param<std::string>("follow", follow, "trajectory");
  pnh.param<std::string>("world_frame", world, "world");
  pnh.param<std::string>("body_frame", body, "body");
  pnh.param<std::string>("camera_frame", camera_frame, "camera");
  pnh.param<std::string>("depth_topic", depth_topic, "/pcl_render_node/depth");
  pnh.param<std::string>("camera_info_topic", info_topic, "/pcl_render_node/camera_info");
  pnh.param<std::string>("odom_topic", odom_topic, "/state_ukf/odom");
  pnh.param<std::string>("trajectory_topic", traj_topic, "/planning/trajectory");
  pnh.param<std::string>("setpoint_topic", setpoint_topic, "/planning/setpoint/pose");
  pnh.param<std::string>("frame_result_topic", result_topic, "/faep/frame_result");
  bool sim_time = false;
  nh.param("/use_sim_time", sim_time, false);
  if (lockstep && !sim_time) {
    ROS_FATAL("faep_ros_sim: ~lockstep needs /use_sim_time true (the simulator drives /clock)");
    return 1;
  }

  sim::RunConfig config;
  std::string why;
  if (!config_path.empty() && !proto::applyConfigFile(config_path, &config, &why)) {
    ROS_FATAL("~config: %s", why.c_str());
    return 1;
  }
  sim::SceneOptions so;
  so.resolution_m = config.map.resolution_m;
  so.seed = seed;
  sim::Scene scene;
  if (!sim::loadScene(scene_name, so, &scene, &why)) {
    ROS_FATAL("~scene: %s", why.c_str());
    return 1;
  }
  const Box3& box = scene.exploration_box;
  nh.setParam("/faep/exploration_box_min", std::vector<double>{box.min_m.x(), box.min_m.y(), box.min_m.z()});
  nh.setParam("/faep/exploration_box_max", std::vector<double>{box.max_m.x(), box.max_m.y(), box.max_m.z()});

  auto clock_pub = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
  auto depth_pub = nh.advertise<sensor_msgs::Image>(depth_topic, 10);
  auto info_pub = nh.advertise<sensor_msgs::CameraInfo>(info_topic, 10);
  auto odom_pub = nh.advertise<nav_msgs::Odometry>(odom_topic, 10);
  tf2_ros::TransformBroadcaster tf_pub;
  tf2_ros::StaticTransformBroadcaster static_tf;

  const double dt = 1.0 / config.sim.camera_rate_hz;
  double offset = lockstep ? 0.0 : ::ros::WallTime::now().toSec();  // stamps = offset + sim time (set again at the start)
  sim::RunReport report;
  sim::SimulatedVehicle vehicle(scene.truth, config.sim, scene.start_position_W, scene.start_yaw_rad, dt, &report);
  FrameResult result;
  int trajectories_received = 0, trajectories_used = 0;
  trajectory_msgs::MultiDOFJointTrajectory last_traj;
  auto traj_sub = nh.subscribe<trajectory_msgs::MultiDOFJointTrajectory>(
      traj_topic, 100, [&](const trajectory_msgs::MultiDOFJointTrajectory::ConstPtr& m) {
        last_traj = *m;
        ++trajectories_received;
        if (!lockstep && follow == "trajectory") {
          vehicle.setPending(fromSamples(*m, offset), m->header.stamp.toSec() - offset);
          ++report.replans;
        }
      });
  ::ros::Subscriber sp_sub;
  if (follow == "setpoint") {
    sp_sub = nh.subscribe<geometry_msgs::PoseStamped>(setpoint_topic, 100, [&](const geometry_msgs::PoseStamped::ConstPtr& m) {
      auto hold = std::make_shared<planner::PiecewiseTrajectory>(m->header.stamp.toSec() - offset);
      const double yaw = yawOfMsg(m->pose.orientation);
      hold->addTurn(Vec3(m->pose.position.x, m->pose.position.y, m->pose.position.z), yaw, yaw, 1e-3);
      vehicle.setPending(hold, m->header.stamp.toSec() - offset);
    });
  }
  auto result_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      result_topic, 100, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        result = FrameResult{};
        result.got = true;
        for (const auto& st : m->status)
          for (const auto& v : st.values) {
            if (v.key == "trajectory_id") result.trajectory_id = std::stoll(v.value);
            if (v.key == "activation_stamp" && !v.value.empty()) result.activation = std::stod(v.value) - offset;
            if (v.key == "termination") result.termination = v.value;
          }
      });

  // The vehicle's own map of the same frames: coverage needs the ground truth only the simulator has.
  map::OccupancyMap mirror(config.map, scene.exploration_box);
  std::vector<Vec3i> observable;
  for (const Vec3& p : sim::observableVoxels(scene, config.sim.vehicle_radius_m + config.map.inflation_m))
    observable.push_back(mirror.worldToIndex(p));
  sim::DepthRendererConfig rc;
  rc.camera = config.sim.camera;
  rc.max_range_m = config.sensing.max_range_m;
  sim::DepthRenderer renderer(scene.truth, rc);
  const Pose T_B_C = sensing::defaultBodyToCamera();
  {
    geometry_msgs::TransformStamped s;
    s.header.stamp = ::ros::Time(offset > 0 ? offset : 0.0);
    s.header.frame_id = body;
    s.child_frame_id = camera_frame;
    s.transform.translation.x = T_B_C.translation().x();
    s.transform.translation.y = T_B_C.translation().y();
    s.transform.translation.z = T_B_C.translation().z();
    s.transform.rotation = quat(Eigen::Quaterniond(T_B_C.rotation()));
    static_tf.sendTransform(s);
  }
  // Subscribers need a moment to connect before the first frame (publishers are not latched).
  const auto wait_start = ::ros::WallTime::now();
  const uint32_t n_subs = std::max(1, wait_subscribers);
  while (::ros::ok() && (depth_pub.getNumSubscribers() < n_subs || odom_pub.getNumSubscribers() < n_subs ||
                         info_pub.getNumSubscribers() < n_subs || (lockstep && result_sub.getNumPublishers() == 0))) {
    if ((::ros::WallTime::now() - wait_start).toSec() > 60) {
      ROS_FATAL("faep_ros_sim: nobody subscribed to %s / %s / %s within 60 s", depth_topic.c_str(), odom_topic.c_str(),
                info_topic.c_str());
      return 1;
    }
    rosgraph_msgs::Clock c;
    clock_pub.publish(c);
    ::ros::WallDuration(0.05).sleep();
    ::ros::spinOnce();
  }
  ::ros::WallDuration(0.5).sleep();

  report.termination = "time_limit";
  double t = 0.0;
  const auto wall0 = std::chrono::steady_clock::now();
  if (!lockstep) offset = ::ros::WallTime::now().toSec();
  for (int step = 0; ::ros::ok(); ++step) {
    t = step * dt;
    if (t > time_limit_s) {
      t = time_limit_s;
      break;
    }
    ::ros::spinOnce();
    vehicle.advance(t);
    const planner::VehicleState& s = vehicle.state();
    const ::ros::Time stamp(offset + t);
    const Pose T_W_C = sensing::cameraPoseFromBody(s.p_W, s.yaw_rad, T_B_C);
    const sensing::DepthImage depth = renderer.render(T_W_C, config.sensing.pixel_skip);
    // Live: rendered ahead, published at its stamp (so stamp -> server measures the transport).
    if (!lockstep)
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(t)));
    if (lockstep) {
      rosgraph_msgs::Clock c;
      c.clock = stamp;
      clock_pub.publish(c);
    }
    const Eigen::Quaterniond q(Eigen::AngleAxisd(s.yaw_rad, Vec3::UnitZ()));
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = stamp;
    tf.header.frame_id = world;
    tf.child_frame_id = body;
    tf.transform.translation.x = s.p_W.x(), tf.transform.translation.y = s.p_W.y(), tf.transform.translation.z = s.p_W.z();
    tf.transform.rotation = quat(q);
    tf_pub.sendTransform(tf);
    nav_msgs::Odometry odom;
    odom.header.stamp = stamp;
    odom.header.frame_id = world;
    odom.child_frame_id = body;
    odom.pose.pose.position.x = s.p_W.x(), odom.pose.pose.position.y = s.p_W.y(), odom.pose.pose.position.z = s.p_W.z();
    odom.pose.pose.orientation = quat(q);
    odom.twist.twist.linear.x = s.v_W.x(), odom.twist.twist.linear.y = s.v_W.y(), odom.twist.twist.linear.z = s.v_W.z();
    odom.twist.twist.angular.z = s.yaw_rate_radps;  // world frame, as FUEL's simulator
    odom_pub.publish(odom);

    sensor_msgs::CameraInfo info;
    info.header.stamp = stamp;
    info.header.frame_id = camera_frame;
    info.width = config.sim.camera.width_px;
    info.height = config.sim.camera.height_px;
    info.distortion_model = "plumb_bob";
    info.D = {0, 0, 0, 0, 0};
    info.K = {config.sim.camera.fx_px, 0, config.sim.camera.cx_px, 0, config.sim.camera.fy_px, config.sim.camera.cy_px, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {config.sim.camera.fx_px, 0, config.sim.camera.cx_px, 0, 0, config.sim.camera.fy_px, config.sim.camera.cy_px, 0, 0, 0, 1, 0};
    info_pub.publish(info);
    sensor_msgs::Image img;
    img.header = info.header;
    img.width = depth.width_px;
    img.height = depth.height_px;
    img.encoding = depth.encoding == sensing::DepthEncoding::k16UC1 ? "16UC1" : "32FC1";
    img.is_bigendian = 0;
    img.step = depth.width_px * depth.bytesPerPixel();
    img.data = depth.data;
    result.got = false;
    depth_pub.publish(img);
    mirror.integrateDepth(depth, config.sim.camera, T_W_C, config.sensing);
    ++report.frames_integrated;
    if (!lockstep) continue;

    // Lockstep: the bridge's result for this frame, and the trajectory it names.
    const auto w0 = ::ros::WallTime::now();
    auto* queue = ::ros::getGlobalCallbackQueue();  // blocks until a callback comes (no polling)
    while (::ros::ok() && !result.got && (::ros::WallTime::now() - w0).toSec() < result_timeout_s)
      queue->callAvailable(::ros::WallDuration(0.01));
    if (!result.got) {
      ROS_ERROR("faep_ros_sim: no %s for the frame at %.3f s within %.0f s", result_topic.c_str(), t, result_timeout_s);
      report.termination = "bridge_timeout";
      break;
    }
    if (result.trajectory_id >= 0) {
      ++trajectories_used;
      while (::ros::ok() && trajectories_received < trajectories_used && (::ros::WallTime::now() - w0).toSec() < result_timeout_s)
        queue->callAvailable(::ros::WallDuration(0.01));
      if (trajectories_received < trajectories_used) {
        ROS_ERROR("faep_ros_sim: trajectory %lld never arrived on %s", static_cast<long long>(result.trajectory_id), traj_topic.c_str());
        report.termination = "bridge_timeout";
        break;
      }
      if (follow == "trajectory") {
        vehicle.setPending(fromSamples(last_traj, offset), result.activation);
        ++report.replans;
      }
    }
    if (!result.termination.empty()) {
      report.termination = result.termination;
      break;
    }
  }
  vehicle.finish(t);
  size_t known = 0;
  for (const Vec3i& idx : observable) known += mirror.isKnown(idx) ? 1 : 0;
  const double coverage = observable.empty() ? 0.0 : static_cast<double>(known) / observable.size();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  json out = {{"scene", scene.name},           {"termination", report.termination},
              {"exploration_time_s", t},       {"coverage_ratio", coverage},
              {"collisions", report.collisions}, {"flight_distance_m", report.flight_distance_m},
              {"frames", report.frames_integrated}, {"replans", report.replans},
              {"wall_time_s", wall_s},
              // The trajectory topic's hand-overs where the vehicle switched (from the hover, first).
              {"handover_max", proto::handoverMaxToJson(report.handover_max)},
              {"late_arrivals", report.late_arrivals}};
  ROS_INFO("faep_ros_sim: %s", out.dump().c_str());
  if (!report_path.empty()) std::ofstream(report_path) << out.dump(2) << "\n";
  return 0;
}
