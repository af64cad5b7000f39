"""Live setpoints follow every trajectory at its activation (clients/ros/README.md, "Which trajectory
is flown"): a stand-in faep/1 server on loopback sends three trajectories at once, A now, B and C
later, so that C arrives while B still waits. The bridge's /planning/setpoint/pose must fly A, then B
from B's activation_stamp, then C from C's (a single pending slot would skip B), and /diagnostics
must count the two hand-overs with the 1 m jumps built into them."""
import json
import os
import socket
import threading
import time
import unittest

import rosharness as h

DEPTH, INFO, ODOM = "/pcl_render_node/depth", "/pcl_render_node/camera_info", "/state_ukf/odom"
W, H = 64, 48
# Activations after the first frame's stamp (s): generous, so that B and C arrive well before B is due.
B_AFTER, C_AFTER = 3.0, 5.0
# The three hover trajectories, 1 m apart in x: which one a setpoint comes from shows in its x.
X = {"A": 0.0, "B": 1.0, "C": 2.0}


def hover(tid, x, activation):
    sample = {"p": [x, 0.0, 1.0], "v": [0, 0, 0], "a": [0, 0, 0], "yaw": 0.0, "yaw_rate": 0.0}
    return {"session": "s1", "id": tid, "start_stamp": activation, "duration_s": 60.0, "activation_stamp": activation,
            "kind": "piecewise", "degree": 0, "knot_span_s": 0.0, "position_control_points": [],
            "yaw_control_points": [], "segments": [], "sample_rate_hz": 1.0 / 60.0,
            "samples": [dict(sample, t=activation), dict(sample, t=activation + 60.0)]}


class StandInServer(threading.Thread):
    """Just enough faep/1 for the bridge: hello, session.create, explore.start, frame.depth replies;
    before the first frame's reply it pushes trajectories A, B and C. Loopback, one connection."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(1)
        self.sock.settimeout(60)
        self.address = "127.0.0.1:%d" % self.sock.getsockname()[1]
        self.activations = {}  # name -> activation_stamp
        self.frames = 0
        self.error = None

    def run(self):
        try:
            conn, _ = self.sock.accept()
            with conn:
                conn.settimeout(60)
                self.serve(conn.makefile("rb"), conn)
        except Exception as e:  # reported by the test
            self.error = e
        finally:
            self.sock.close()

    def serve(self, rfile, conn):
        def send(msg):
            conn.sendall((json.dumps(msg) + "\n").encode())

        send({"method": "hello", "params": {"protocol": "faep/1.1", "server": "stand-in"}})
        for line in rfile:
            msg = json.loads(line)
            if msg.get("attachment_bytes"):
                rfile.read(msg["attachment_bytes"])
            method, params = msg.get("method"), msg.get("params", {})
            if "id" not in msg:
                continue  # odometry
            if method == "session.create":
                send({"id": msg["id"], "result": {"session": "s1"}})
            elif method == "frame.depth":
                stamp = params["stamp"]
                if self.frames == 0:
                    self.activations = {"A": stamp, "B": stamp + B_AFTER, "C": stamp + C_AFTER}
                    for tid, name in enumerate("ABC", start=1):
                        send({"method": "trajectory", "params": hover(tid, X[name], self.activations[name])})
                self.frames += 1
                send({"id": msg["id"], "result": {"stamp": stamp, "explored_volume_m3": 0.0, "frontier_count": 1,
                                                  "plan": None, "termination": None}})
            elif method in ("hello", "explore.start", "explore.stop"):
                send({"id": msg["id"], "result": {}})
            else:
                send({"id": msg["id"], "error": {"code": -32601, "class": "method_not_found", "message": method}})


class RosSetpointsTest(unittest.TestCase):
    def test_live_setpoints_fly_each_trajectory_from_its_activation(self):
        server = StandInServer()
        server.start()
        ros = h.Ros(sim_time=False)
        try:
            ros.bridge(server.address, exploration_box_min="[-4,-4,0]", exploration_box_max="[4,4,2]",
                       body_to_camera="[0,0,0,0.5,-0.5,0.5,-0.5]")
            os.environ.update({k: ros.env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME", "ROS_HOME",
                                                        "ROS_LOG_DIR")})
            import rospy
            from diagnostic_msgs.msg import DiagnosticArray
            from geometry_msgs.msg import PoseStamped
            from nav_msgs.msg import Odometry
            from sensor_msgs.msg import CameraInfo, Image

            rospy.init_node("faep_setpoints_test", anonymous=True, disable_signals=True)
            setpoints, diags = [], []
            rospy.Subscriber("/planning/setpoint/pose", PoseStamped,
                             lambda m: setpoints.append((m.header.stamp.to_sec(), m.pose.position.x)))
            rospy.Subscriber("/diagnostics", DiagnosticArray,
                             lambda m: diags.extend(s for s in m.status if s.name == "faep_ros_bridge"))
            pubs = [rospy.Publisher(t, c, queue_size=10) for t, c in ((INFO, CameraInfo), (ODOM, Odometry),
                                                                        (DEPTH, Image))]
            ros.wait_for(lambda: all(p.get_num_connections() > 0 for p in pubs), 30, "the bridge's subscriptions")
            info, odom, image = CameraInfo(), Odometry(), Image()
            info.header.frame_id = image.header.frame_id = "camera"
            info.width, info.height = image.width, image.height = W, H
            info.K = [40.0, 0, 32, 0, 40.0, 24, 0, 0, 1]
            odom.header.frame_id, odom.child_frame_id = "world", "body"
            odom.pose.pose.position.z, odom.pose.pose.orientation.w = 1.0, 1.0
            image.encoding, image.step, image.data = "16UC1", W * 2, bytes([0xd0, 0x07]) * (W * H)
            # Frames at 10 Hz (wall-time stamps) until a setpoint of C's has come, at most 300 of them.
            for _ in range(300):
                stamp = rospy.Time.now()
                info.header.stamp = odom.header.stamp = image.header.stamp = stamp
                for p, m in zip(pubs, (info, odom, image)):
                    p.publish(m)
                time.sleep(0.1)
                if server.activations and any(t >= server.activations["C"] + 0.5 for t, _ in setpoints):
                    break
            n = len(diags)
            ros.wait_for(lambda: len(diags) > n, 10, "the bridge's /diagnostics")
            values = {v.key: v.value for v in diags[-1].values}
            rospy.signal_shutdown("done")
        finally:
            ros.stop()
            server.join(10)
        self.assertIsNone(server.error, "stand-in server: %s" % server.error)
        act = server.activations
        self.assertEqual(sorted(act), ["A", "B", "C"], "the bridge sent no frame")
        log = "setpoints (stamp - A's activation, x): %s" % [(round(t - act["A"], 2), x) for t, x in setpoints]
        # The trajectories arrived with the first frame's reply, long before B was due.
        self.assertEqual(values.get("handover_late"), "0", values)

        def flown(t):  # the trajectory the protocol says is flown at t
            return "C" if t >= act["C"] else "B" if t >= act["B"] else "A"
        seen = {flown(t) for t, _ in setpoints}
        self.assertEqual(seen, {"A", "B", "C"}, log)
        for t, x in setpoints:
            self.assertAlmostEqual(x, X[flown(t)], delta=1e-6, msg="setpoint at %.3f: %s" % (t, log))
        # Two hand-overs, each a 1 m jump (the stand-in's trajectories are deliberately apart).
        self.assertEqual(values.get("handover_max.count"), "2", values)
        self.assertAlmostEqual(float(values["handover_max.dp_m"]), 1.0, delta=1e-9)
        self.assertEqual(values.get("handover_superseded"), "0", values)


if __name__ == "__main__":
    h.main()
