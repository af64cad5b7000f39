"""The whole ROS loop (issue #21): roscore + faep_ros_sim + faep_ros_bridge + faep serve explores the
office in lockstep (/use_sim_time, faster than real time) to no_frontier, coverage >= 0.95, no
collision, and its exploration time is within 5 % of `faep explore` on the same scene and planner;
every hand-over obeys #20's continuity bounds, as the bridge's setpoint stream switched (its
/diagnostics) and as the simulator flew the trajectory topic (its report)."""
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
            diag = bridge_diagnostics(ros)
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
        # Hand-overs (#21: "Hand-overs obey #10's continuity bounds"), as the bridge's setpoints
        # switched from one queued trajectory to the next, and as faep_ros_sim's vehicle flew them.
        bridge = {k[len("handover_max."):]: float(v) for k, v in diag.items() if k.startswith("handover_max.")}
        print("bridge setpoint hand-overs: %s, late %s, superseded %s, trajectories %s (waiting %s); "
              "simulator: %s, late %d; faep explore: %s" % (
                  bridge, diag["handover_late"], diag["handover_superseded"], diag["trajectories"],
                  diag["trajectories_waiting"], got["handover_max"], got["late_arrivals"], ref.get("handover_max")))
        self.assertGreater(bridge["count"], 10)
        # Lockstep: every trajectory comes with its frame's reply, before its activation.
        self.assertEqual(int(diag["handover_late"]), 0)
        # Each trajectory was flown, superseded or is still waiting; the first is no hand-over.
        self.assertEqual(int(bridge["count"]), int(diag["trajectories"]) - 1 - int(diag["handover_superseded"]) -
                         int(diag["trajectories_waiting"]))
        self.assertGreater(got["handover_max"]["count"], 10)
        self.assertEqual(got["late_arrivals"], 0)
        for key, bound in BOUNDS.items():
            self.assertLessEqual(bridge[key], bound, "bridge " + key)
            self.assertLessEqual(got["handover_max"][key], bound, "faep_ros_sim " + key)


# PROTOCOL.md's hand-over bounds (`trajectory`, #20): position, velocity, acceleration, yaw, yaw rate.
BOUNDS = {"dp_m": 0.01, "dv_mps": 0.05, "da_mps2": 0.5, "dyaw_rad": 0.02, "dyaw_rate_radps": 0.05}


def bridge_diagnostics(ros):
    """key -> value of the bridge's next /diagnostics message (its wall timer publishes once a second)."""
    text = ros.run(["rostopic", "echo", "-n", "1", "/diagnostics"], timeout=60).stdout
    out, key = {}, None
    for line in text.splitlines():
        line = line.strip().lstrip("- ")
        if line.startswith("key:"):
            key = line[4:].strip().strip('"\'')
        elif line.startswith("value:") and key is not None:
            out[key] = line[6:].strip().strip('"\'')
            key = None
    assert "handover_max.count" in out, "no handover_max.* on /diagnostics:\n" + text
    return out


if __name__ == "__main__":
    h.main()
