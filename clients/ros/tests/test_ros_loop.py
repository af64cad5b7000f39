"""The whole ROS loop (issue #21): roscore + faep_ros_sim + faep_ros_bridge + faep serve explores the
office in lockstep (/use_sim_time, faster than real time) to no_frontier, coverage >= 0.95, no
collision, and its exploration time is within 5 % of `faep explore` on the same scene and planner."""
import json
import os
import subprocess
import tempfile
import unittest

import rosharness as h

SCENE = os.environ.get("FAEP_ROS_SCENE", "office")
PLANNER = os.environ.get("FAEP_ROS_PLANNER", "faep")


class RosLoopTest(unittest.TestCase):
    def test_office_explored_like_faep_explore(self):
        out = tempfile.mkdtemp(prefix="faep-explore-")
        subprocess.run([h.FAEP, "explore", "--scene", SCENE, "--planner", PLANNER, "--seed", "1",
                        "--compute-time", "zero", "--out", out], check=True, capture_output=True, timeout=1200)
        with open(os.path.join(out, "report.json")) as f:
            ref = json.load(f)
        ros = h.Ros(sim_time=True)
        try:
            server = ros.serve()
            # Samples at the camera rate fall on the frame stamps, so the simulator (which flies a
            # Hermite curve through them) renders from the planned poses, as `faep explore` does.
            ros.bridge(server, planner=PLANNER, sample_rate_hz=30.0)
            report = os.path.join(ros.tmp, "report.json")
            sim = ros.sim(scene=SCENE, report=report, time_limit_s=600)
            self.assertEqual(h.wait_exit(sim, 1500), 0, ros.log("faep_ros_sim"))
            with open(report) as f:
                got = json.load(f)
        finally:
            ros.stop()
        print("faep explore: %s after %.1f s, coverage %.3f; ROS loop: %s after %.1f s, coverage %.3f, %d "
              "collisions, wall %.0f s" % (ref["termination"], ref["exploration_time_s"], ref["coverage_ratio"],
                                           got["termination"], got["exploration_time_s"], got["coverage_ratio"],
                                           got["collisions"], got["wall_time_s"]))
        self.assertEqual(got["termination"], "no_frontier")
        self.assertGreaterEqual(got["coverage_ratio"], 0.95)
        self.assertEqual(got["collisions"], 0)
        self.assertLessEqual(abs(got["exploration_time_s"] - ref["exploration_time_s"]),
                             0.05 * ref["exploration_time_s"])


if __name__ == "__main__":
    h.main()
