"""Interface of the ROS nodes (issue #21, clients/ros/README.md): rostopic sees every published topic
with its documented type and a message on it, the start/stop services are std_srvs/Trigger, and
RViz started under Xvfb with clients/ros/rviz/faep.rviz subscribes to the marker, path and map topics."""
import os
import shutil
import subprocess
import time
import unittest

import rosharness as h

# The README's topic table: topic -> type.
PUBLISHED = {
    "/clock": "rosgraph_msgs/Clock",
    "/pcl_render_node/depth": "sensor_msgs/Image",
    "/pcl_render_node/camera_info": "sensor_msgs/CameraInfo",
    "/state_ukf/odom": "nav_msgs/Odometry",
    "/tf": "tf2_msgs/TFMessage",
    "/tf_static": "tf2_msgs/TFMessage",
    "/planning/trajectory": "trajectory_msgs/MultiDOFJointTrajectory",
    "/planning/path": "nav_msgs/Path",
    "/planning/setpoint/pose": "geometry_msgs/PoseStamped",
    "/planning/setpoint/twist": "geometry_msgs/TwistStamped",
    "/faep/map": "sensor_msgs/PointCloud2",
    "/faep/markers": "visualization_msgs/MarkerArray",
    "/diagnostics": "diagnostic_msgs/DiagnosticArray",
    "/faep/frame_result": "diagnostic_msgs/DiagnosticArray",
}
RVIZ_TOPICS = ["/faep/markers", "/planning/path", "/faep/map"]


class RosTopicsTest(unittest.TestCase):
    def test_topics_services_and_rviz(self):
        ros = h.Ros(sim_time=True)
        try:
            server = ros.serve()
            ros.bridge(server, planner="classic", query_period_s=0.5)
            # The office lasts long enough for rostopic to look at every topic while it is explored.
            sim = ros.sim(scene="office", time_limit_s=600)
            ros.wait_for(lambda: "/faep/frame_result" in ros.run(["rostopic", "list"]).stdout, 60, "frame results")
            listed = ros.run(["rostopic", "list"]).stdout.split()
            for topic, typ in PUBLISHED.items():
                self.assertIn(topic, listed)
                self.assertEqual(ros.run(["rostopic", "type", topic]).stdout.strip(), typ, topic)
                # A message really flows (map and markers are published once someone subscribes).
                r = ros.run(["rostopic", "echo", "-n", "1", "--noarr", topic], timeout=60, check=False)
                self.assertEqual(r.returncode, 0, "%s: no message\n%s" % (topic, r.stderr))
            for srv in ("/faep_ros_bridge/start", "/faep_ros_bridge/stop"):
                self.assertEqual(ros.run(["rosservice", "type", srv]).stdout.strip(), "std_srvs/Trigger")
            self.assertIsNone(sim.poll(), "the simulator ended early: " + ros.log("faep_ros_sim")[-2000:])

            if shutil.which("rviz") and shutil.which("Xvfb"):
                display = ":%d" % (90 + os.getpid() % 100)
                ros.start("xvfb", ["Xvfb", display, "-screen", "0", "1280x720x24", "-nolisten", "tcp"])
                time.sleep(1.0)
                ros.env["DISPLAY"] = display
                ros.env["LIBGL_ALWAYS_SOFTWARE"] = "1"
                ros.start("rviz", ["rviz", "-d", os.path.join(h.SRC, "rviz", "faep.rviz")])

                def rviz_subscribes():
                    return all("/rviz" in ros.run(["rostopic", "info", t]).stdout.split("Subscribers:")[1]
                               for t in RVIZ_TOPICS)
                ros.wait_for(rviz_subscribes, 120, "rviz subscriptions to " + ", ".join(RVIZ_TOPICS))
            else:
                print("rviz or Xvfb not installed: the RViz part is skipped")
        finally:
            ros.stop()


if __name__ == "__main__":
    h.main()
