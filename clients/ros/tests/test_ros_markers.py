"""The bridge's MarkerArray (clients/ros/README.md, "publishes"): with the faep planner flying the
maze through faep_ros_sim, /faep/markers carries the global tour (ns global_tour) and the local
refined path (ns refined_path) besides the frontier clusters, viewpoints, trajectory and frustum."""
import time
import unittest

import rosharness as h

NAMESPACES = ["frontier_clusters", "viewpoints", "trajectory", "camera_frustum", "global_tour", "refined_path"]


class RosMarkersTest(unittest.TestCase):
    def test_markers_include_the_tour(self):
        ros = h.Ros(sim_time=True)
        try:
            server = ros.serve()
            ros.bridge(server, planner="faep", query_period_s=0.5)
            ros.sim(scene="maze", time_limit_s=600)
            seen = set()
            deadline = time.time() + 180
            while time.time() < deadline and not set(NAMESPACES) <= seen:
                # Subscribing makes the bridge publish markers at ~query_period_s (stamp time).
                r = ros.run(["rostopic", "echo", "-n", "3", "/faep/markers"], timeout=60, check=False)
                for ns in NAMESPACES:
                    if 'ns: "%s"' % ns in r.stdout:
                        seen.add(ns)
            self.assertEqual(sorted(set(NAMESPACES) - seen), [], "marker namespaces never seen on /faep/markers")
        finally:
            ros.stop()


if __name__ == "__main__":
    h.main()
