"""Bad input to faep_ros_bridge (issue #21): an image with the wrong encoding, a CameraInfo that
disagrees with the image, odometry with a NaN, a frame older than the last one. Each gives a ROS
warning naming the topic and the field, is counted in /diagnostics, and the node keeps running."""
import math
import os
import time
import unittest

import rosharness as h

DEPTH, INFO, ODOM = "/pcl_render_node/depth", "/pcl_render_node/camera_info", "/state_ukf/odom"
W, H = 640, 480


class RosBadInputTest(unittest.TestCase):
    def test_bad_inputs_warn_count_and_keep_running(self):
        ros = h.Ros(sim_time=False)
        try:
            server = ros.serve()
            # Not exploring (~autostart false): frames are integrated, the session never finishes.
            ros.bridge(server, planner="classic", autostart="false", exploration_box_min="[-4,-4,0]",
                       exploration_box_max="[4,4,2]",
                       body_to_camera="[0,0,0,0.5,-0.5,0.5,-0.5]")
            os.environ.update({k: ros.env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME", "ROS_HOME",
                                                        "ROS_LOG_DIR")})
            import rospy
            from diagnostic_msgs.msg import DiagnosticArray
            from nav_msgs.msg import Odometry
            from rosgraph_msgs.msg import Log
            from sensor_msgs.msg import CameraInfo, Image

            rospy.init_node("faep_bad_input_test", anonymous=True, disable_signals=True)
            warnings, diags = [], []
            rospy.Subscriber("/rosout", Log, lambda m: warnings.append(m) if m.level >= Log.WARN else None)
            rospy.Subscriber("/diagnostics", DiagnosticArray,
                             lambda m: diags.extend(s for s in m.status if s.name == "faep_ros_bridge"))
            pub_img = rospy.Publisher(DEPTH, Image, queue_size=10)
            pub_info = rospy.Publisher(INFO, CameraInfo, queue_size=10)
            pub_odom = rospy.Publisher(ODOM, Odometry, queue_size=10)
            ros.wait_for(lambda: pub_img.get_num_connections() > 0 and pub_info.get_num_connections() > 0 and
                         pub_odom.get_num_connections() > 0, 30, "the bridge's subscriptions")

            def info(t, width=W):
                m = CameraInfo()
                m.header.stamp, m.header.frame_id = rospy.Time.from_sec(t), "camera"
                m.width, m.height = width, H
                m.K = [381.3612, 0, 320, 0, 415.6922, 240, 0, 0, 1]
                return m

            def odom(t, x=0.0):
                m = Odometry()
                m.header.stamp, m.header.frame_id, m.child_frame_id = rospy.Time.from_sec(t), "world", "body"
                m.pose.pose.position.x, m.pose.pose.position.z = x, 1.0
                m.pose.pose.orientation.w = 1.0
                return m

            def image(t, encoding="16UC1"):
                m = Image()
                m.header.stamp, m.header.frame_id = rospy.Time.from_sec(t), "camera"
                m.width, m.height, m.encoding = W, H, encoding
                m.step = W * 2
                m.data = bytes([0xd0, 0x07]) * (W * H)  # 2 m everywhere
                return m

            def send(*msgs):
                for pub, m in msgs:
                    pub.publish(m)
                    time.sleep(0.05)
                time.sleep(0.3)

            base = rospy.get_time()
            send((pub_info, info(base + 1)), (pub_odom, odom(base + 1)), (pub_odom, odom(base + 1.1)),
                 (pub_img, image(base + 1.05)))
            send((pub_img, image(base + 1.2, encoding="rgb8")))          # wrong encoding
            send((pub_info, info(base + 1.3, width=320)))                 # CameraInfo disagreeing with the image
            bad = odom(base + 1.4)
            bad.pose.pose.position.y = math.nan
            send((pub_odom, bad))                                         # NaN
            send((pub_img, image(base + 0.5)))                            # older than the last frame
            # Still running: a good frame afterwards is sent to the server.
            send((pub_odom, odom(base + 1.6)), (pub_odom, odom(base + 1.7)), (pub_img, image(base + 1.65)))

            expected = {DEPTH + " encoding", INFO + " width", ODOM + " pose.pose.position", DEPTH + " header.stamp"}

            def counted():
                if not diags:
                    return False
                values = {v.key: v.value for v in diags[-1].values}
                return all(values.get("rejected " + k) == "1" for k in expected) and values.get("frames_sent") == "2"
            try:
                ros.wait_for(counted, 20, "the rejections in /diagnostics")
            except AssertionError as e:
                values = {v.key: v.value for v in diags[-1].values} if diags else {}
                raise AssertionError("%s: %s\n%s" % (e, values, ros.log("faep_ros_bridge")[-3000:]))
            for key in expected:
                topic, field = key.split(" ")
                self.assertTrue(any(w.name.endswith("faep_ros_bridge") and topic in w.msg and field in w.msg
                                    for w in warnings), "no warning naming %s and %s in %s" %
                                (topic, field, [w.msg for w in warnings]))
            self.assertIsNone(ros.proc("faep_ros_bridge").poll(), "the bridge exited")
            rospy.signal_shutdown("done")
        finally:
            ros.stop()


if __name__ == "__main__":
    h.main()
