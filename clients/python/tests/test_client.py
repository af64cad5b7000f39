"""Tests of the Python faep/1 client against a real `faep serve` (FAEP_BIN, default build/bin/faep)."""
import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "..", "examples"))

from faep_client import Client, FaepError  # noqa: E402

FAEP = os.environ.get("FAEP_BIN", os.path.join(HERE, "..", "..", "..", "build", "bin", "faep"))
CAM = {"width": 8, "height": 6, "fx": 4.767, "fy": 5.196, "cx": 4.0, "cy": 3.0}
BOX = ((-4, -4, 0), (4, 4, 2))
POSE_Q = (0.5, -0.5, 0.5, -0.5)  # camera looking along +x from a level body


class ClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.server = subprocess.Popen([FAEP, "serve", "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE,
                                      stderr=subprocess.DEVNULL, text=True)
        line = cls.server.stdout.readline()
        cls.port = int(line.strip().rsplit(":", 1)[1])

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(timeout=20)
        cls.server.stdout.close()
        cls.tmp.cleanup()

    def client(self):
        return Client("127.0.0.1", self.port)

    def test_hello_and_sessions(self):
        with self.client() as c:
            self.assertEqual(c.server_hello["protocol"], "faep/1.1")
            s = c.create_session(BOX, camera=CAM)
            self.assertIn(s.id, [x["session"] for x in c.sessions()])
            s.close()
            self.assertNotIn(s.id, [x["session"] for x in c.sessions()])

    def test_depth_as_bytes_and_base64(self):
        with self.client() as c:
            s = c.create_session(BOX, camera=CAM)
            depth = bytes(8 * 6 * 2)  # all "no return": clears free space up to max range
            r1 = s.send_depth(0.0, (-2.8, -2.7, 1.0), depth, width=8, height=6, orientation=POSE_Q)
            r2 = s.send_depth(0.1, (-2.8, -2.7, 1.0), depth, width=8, height=6, orientation=POSE_Q, use_base64=True)
            self.assertGreater(r1["explored_volume_m3"], 0)
            self.assertGreaterEqual(r2["explored_volume_m3"], r1["explored_volume_m3"])
            bt = s.get_map()
            self.assertTrue(bt.startswith(b"# Octomap OcTree binary file"))
            self.assertIn("clusters", s.frontiers())
            self.assertEqual(s.stats()["frames"], 2)

    def test_numpy_depth(self):
        try:
            import numpy as np
        except ImportError:
            self.skipTest("numpy not installed")
        with self.client() as c:
            s = c.create_session(BOX, camera=CAM)
            r = s.send_depth(0.0, (-2.8, -2.7, 1.0), np.full((6, 8), 1500, dtype=np.uint16), orientation=POSE_Q)
            self.assertGreater(r["explored_volume_m3"], 0)

    def test_typed_errors(self):
        with self.client() as c:
            s = c.create_session(BOX, camera=CAM)
            with self.assertRaises(FaepError) as e:
                s.send_depth(0.0, (0, 0, 1), bytes(10), width=8, height=6)
            self.assertEqual(e.exception.cls, "bad_frame")
            with self.assertRaises(FaepError) as e:
                s.send_depth(0.0, (0, 0, 1), bytes(96), width=8, height=6, orientation=(1, 1, 0, 0))
            self.assertEqual(e.exception.cls, "bad_pose")
            with self.assertRaises(FaepError) as e:
                c.request("frame.depth", {"session": s.id})
            self.assertEqual(e.exception.cls, "invalid_params")
            self.assertEqual(e.exception.data["field"], "params.stamp")
            with self.assertRaises(FaepError) as e:
                c.request("teleport", {})
            self.assertEqual(e.exception.cls, "method_not_found")
            with self.assertRaises(ValueError):  # the client refuses to write NaN
                s.send_odometry(0.0, (math.nan, 0, 1), 0.0, wait=True)
            self.assertEqual(s.send_odometry(0.0, (0, 0, 1), 0.0, wait=True)["stamp"], 0.0)
            # A lockstep session checks trajectory_received's form, then ignores it.
            self.assertEqual(s.send_odometry(0.0, (0, 0, 1), 0.0, wait=True, trajectory_received=(4, 0.0))["stamp"], 0.0)
            with self.assertRaises(FaepError) as e:
                s.send_odometry(0.0, (0, 0, 1), 0.0, wait=True, trajectory_received=(0, 0.0))
            self.assertEqual(e.exception.data["field"], "params.trajectory_received.id")

    def scene_file(self):
        gt = os.path.join(self.tmp.name, "maze.gt")
        if not os.path.exists(gt):
            subprocess.run([FAEP, "scene-export", "--scene", "maze", "--out", gt], check=True, stdout=subprocess.DEVNULL)
        return gt

    def test_example_explores_maze_to_no_frontier(self):
        """examples/explore_maze.py as a user runs it: it ends by itself and says what it did."""
        bt = os.path.join(self.tmp.name, "maze.bt")
        run = subprocess.run([sys.executable, os.path.join(HERE, "..", "examples", "explore_maze.py"), "--connect",
                              "127.0.0.1:%d" % self.port, "--scene-file", self.scene_file(), "--save-map", bt],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=500)
        self.assertEqual(run.returncode, 0, run.stdout)
        last = run.stdout.strip().splitlines()[-1]
        self.assertTrue(last.startswith("no_frontier after "), run.stdout)
        self.assertIn("saved to " + bt, last)
        self.assertIn("t=   0.0 s", run.stdout)  # progress lines
        self.assertGreater(os.path.getsize(bt), 100)

    def test_readme_example_flies_to_no_frontier(self):
        """The ten-line example of clients/python/README.md, as written but for the port and file."""
        with open(os.path.join(HERE, "..", "README.md")) as f:
            readme = f.read()
        code = readme.split("```python\n", 1)[1].split("```", 1)[0]
        self.assertIn('Client("127.0.0.1", 7447)', code)
        code = code.replace('Client("127.0.0.1", 7447)', 'Client("127.0.0.1", %d)' % self.port)
        code = code.replace('"/tmp/maze.gt"', repr(self.scene_file()))
        run = subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             timeout=500, env=dict(os.environ, PYTHONPATH=os.path.join(HERE, "..")))
        self.assertEqual(run.returncode, 0, run.stdout)
        self.assertTrue(run.stdout.startswith("no_frontier after "), run.stdout)


class ResumeTest(unittest.TestCase):
    """session.resume against a crash-safe server (--state-dir): a connection vanishes, another
    takes its session over and goes on streaming."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.server = subprocess.Popen([FAEP, "serve", "--listen", "127.0.0.1:0", "--state-dir",
                                       os.path.join(cls.tmp.name, "state")],
                                      stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        line = cls.server.stdout.readline()
        cls.port = int(line.strip().rsplit(":", 1)[1])

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(timeout=20)
        cls.server.stdout.close()
        cls.tmp.cleanup()

    def client(self):
        return Client("127.0.0.1", self.port)

    def resume_when_detached(self, client, sid, secret):
        """The server detaches a session once it has seen its connection end, which may come after
        our request: wrong_state until then (bounded by attempts, not asserted on time)."""
        for _ in range(400):
            try:
                return client.resume_session(sid, secret)
            except FaepError as e:
                if e.cls != "wrong_state":
                    raise
                time.sleep(0.025)
        self.fail("session %s was never detached" % sid)

    def test_resume_after_the_connection_vanished(self):
        for mode in ("lockstep", "live"):
            with self.subTest(mode=mode):
                self.resume_after_the_connection_vanished(mode)

    def resume_after_the_connection_vanished(self, mode):
        depth = bytes(8 * 6 * 2)
        with self.client() as a:
            s = a.create_session(BOX, camera=CAM, mode=mode)
            self.assertIsNone(s.resumed)
            first = s.send_depth(0.5, (-2.8, -2.7, 1.0), depth, width=8, height=6, orientation=POSE_Q)
            sid, secret = s.id, s.secret
            self.assertGreaterEqual(len(secret), 32)
        with self.client() as b:
            with self.assertRaises(FaepError) as e:
                b.resume_session(sid, "0" * 32)
            self.assertEqual(e.exception.cls, "session_not_found")
            self.assertNotIn(sid, str(e.exception))
            r = self.resume_when_detached(b, sid, secret)
            self.assertEqual(r.id, sid)
            self.assertIsNone(r.created)
            self.assertTrue(r.resumed["resumed"])
            self.assertEqual(r.resumed["session"], sid)
            self.assertEqual(r.resumed["state"], "idle")
            self.assertEqual(r.resumed["frames"], 1)
            self.assertEqual(r.resumed["last_stamp"], 0.5)
            self.assertEqual(r.resumed["explored_volume_m3"], first["explored_volume_m3"])
            self.assertIn(sid, [x["session"] for x in b.sessions()])
            # The resumed session goes on where it was.
            r.send_depth(0.6, (-2.8, -2.7, 1.0), depth, width=8, height=6, orientation=POSE_Q)
            self.assertEqual(r.stats()["frames"], 2)
            with self.assertRaises(FaepError) as e:
                b.resume_session(sid, secret)
            self.assertEqual(e.exception.cls, "wrong_state")
            self.assertEqual(e.exception.data["field"], "params.session")
            self.assertIn("already this connection's", str(e.exception))
            with self.client() as c:  # faep/1.1: the secret takes it over from b (a lost connection)
                taken = c.resume_session(sid, secret)
                self.assertEqual(taken.resumed["frames"], 2)
                taken.close()

    def test_resume_errors(self):
        with self.client() as c:
            with self.assertRaises(FaepError) as e:
                c.resume_session("s999", "0" * 32)
            self.assertEqual(e.exception.cls, "session_not_found")
            self.assertEqual(e.exception.data["field"], "params.session")
            with self.assertRaises(ValueError) as v:
                c.resume_session(7, "0" * 32)
            self.assertIn("session_id", str(v.exception))
            with self.assertRaises(ValueError):
                c.resume_session("", "0" * 32)
            with self.assertRaises(ValueError) as v:
                c.resume_session("s1", "")
            self.assertIn("secret", str(v.exception))


if __name__ == "__main__":
    unittest.main()
