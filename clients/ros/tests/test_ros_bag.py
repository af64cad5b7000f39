"""Recorded streams (issue #21): `rosbag record` of the loop's input topics, `rosbag play --clock` of
that bag into a fresh bridge, and `faep replay --bag` (no roscore) give the same trajectories as the
live loop (ids, stamps, control points, samples), compared on the servers' session recordings."""
import os
import subprocess
import time
import unittest

import rosharness as h

SCENE, BOX, SECONDS = "maze", ["-4", "-4", "0", "4", "4", "2"], 6
TOPICS = ["/pcl_render_node/depth", "/pcl_render_node/camera_info", "/state_ukf/odom", "/tf", "/tf_static"]


def wait_stable(path, quiet_s, timeout_s):
    """Waits until the files under path stop growing for quiet_s (the bridge has sent every frame)."""
    def size():
        return sum(os.path.getsize(os.path.join(path, f)) for f in os.listdir(path))
    t0, last, since = time.time(), -1, time.time()
    while time.time() - t0 < timeout_s:
        s = size()
        if s != last:
            last, since = s, time.time()
        elif time.time() - since >= quiet_s:
            return
        time.sleep(0.2)
    raise AssertionError("%s still growing after %d s" % (path, timeout_s))


class RosBagTest(unittest.TestCase):
    def test_bag_replays_to_the_same_trajectories(self):
        ros = h.Ros(sim_time=True)
        try:
            live_rec, play_rec, bag_rec = (os.path.join(ros.tmp, d) for d in ("live", "play", "bag"))
            for d in (live_rec, play_rec, bag_rec):
                os.mkdir(d)
            bag = os.path.join(ros.tmp, "loop.bag")
            recorder = ros.start("record", ["rosbag", "record", "--lz4", "-O", bag] + TOPICS)
            server = ros.serve("serve-live", record=live_rec)
            ros.bridge(server, planner="classic")
            sim = ros.sim(scene=SCENE, time_limit_s=SECONDS, wait_subscribers=2)
            self.assertEqual(h.wait_exit(sim, 300), 0, ros.log("faep_ros_sim"))
            wait_stable(live_rec, 2, 60)
            ros.stop_one(recorder)  # returns once `record` has closed the bag (rosharness.stop_one)
            ros.stop_one(ros.proc("faep_ros_bridge"))
            self.assertTrue(os.path.exists(bag), "no %s (left: %s)\n%s" % (bag, os.listdir(ros.tmp), ros.log("record")))
            live = h.recorded_trajectories(live_rec)
            self.assertGreater(len(live), 2, "the live loop planned too little to compare")

            # rosbag play --clock into a fresh bridge and server.
            server2 = ros.serve("serve-play", record=play_rec)
            ros.bridge(server2, name="bridge_play", planner="classic")
            ros.wait_for(lambda: "/bridge_play" in ros.run(["rosnode", "list"]).stdout, 30, "bridge_play")
            time.sleep(1.0)
            # --wait-for-subscribers: the first frames must not go out before the bridge is connected.
            ros.run(["rosbag", "play", "--clock", "-q", "--wait-for-subscribers", "-d", "1", bag], timeout=300)
            wait_stable(play_rec, 3, 120)
            played = h.recorded_trajectories(play_rec)
        finally:
            ros.stop()

        # faep replay --bag: the bag read directly, no roscore.
        r = subprocess.run([h.FAEP, "replay", "--bag", bag, "--depth-topic", TOPICS[0], "--odom-topic", TOPICS[2],
                            "--info-topic", TOPICS[1], "--exploration-box"] + BOX +
                           ["--planner", "classic", "--record", bag_rec], capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        print(r.stdout.strip())
        replayed = h.recorded_trajectories(bag_rec)
        print("trajectories: live %d, rosbag play %d, faep replay --bag %d" % (len(live), len(played), len(replayed)))
        self.assertEqual(played, live)
        self.assertEqual(replayed, live)


if __name__ == "__main__":
    h.main()
