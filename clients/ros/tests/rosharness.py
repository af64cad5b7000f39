"""Shared set-up of the ROS tests: a loopback roscore on a free port, faep serve, the nodes; every
process started here is stopped by its PID. Skips (exit 77) when the ROS build is absent."""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

SKIP = 77
BIN = os.environ.get("FAEP_BIN_DIR", "")
FAEP = os.path.join(BIN, "faep")
BRIDGE = os.path.join(BIN, "faep_ros_bridge")
SIM = os.path.join(BIN, "faep_ros_sim")
SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def ros_available():
    """Why the ROS tests cannot run, or '' when they can."""
    if not (os.path.exists(BRIDGE) and os.path.exists(SIM)):
        return "faep was built without ROS (scripts/install-deps --ros, then rebuild)"
    for tool in ("roscore", "rosparam", "rostopic", "rosbag"):
        if not any(os.access(os.path.join(d, tool), os.X_OK) for d in os.environ.get("PATH", "").split(":")):
            return tool + " not installed (scripts/install-deps --ros)"
    return ""


def main():
    why = ros_available()
    if why:
        print("SKIPPED: " + why)
        sys.exit(SKIP)
    unittest.main(verbosity=2)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Ros:
    """roscore + the processes of one test, on loopback; stop() ends them by PID, newest first."""

    def __init__(self, sim_time=True):
        self.port = free_port()
        self.tmp = tempfile.mkdtemp(prefix="faep-ros-")
        self.env = dict(os.environ)
        self.env.update({"ROS_MASTER_URI": "http://127.0.0.1:%d" % self.port, "ROS_IP": "127.0.0.1",
                         "ROS_HOSTNAME": "127.0.0.1", "ROS_HOME": self.tmp, "ROS_LOG_DIR": self.tmp,
                         "ROSCONSOLE_STDOUT_LINE_BUFFERED": "1"})
        self.env.pop("ROS_NAMESPACE", None)
        self.procs = []
        self.start("roscore", ["roscore", "-p", str(self.port)])
        self.wait_for(lambda: subprocess.run(["rosparam", "list"], env=self.env, capture_output=True,
                                             timeout=10).returncode == 0, 30, "roscore")
        self.run(["rosparam", "set", "/use_sim_time", "true" if sim_time else "false"])

    def start(self, name, cmd):
        with open(os.path.join(self.tmp, name + ".log"), "w") as out:
            p = subprocess.Popen(cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append((name, p))
        return p

    def log(self, name):
        with open(os.path.join(self.tmp, name + ".log")) as f:
            return f.read()

    def run(self, cmd, timeout=60, check=True):
        r = subprocess.run(cmd, env=self.env, capture_output=True, text=True, timeout=timeout)
        if check and r.returncode != 0:
            raise AssertionError("%s: exit %d\n%s%s" % (" ".join(cmd), r.returncode, r.stdout, r.stderr))
        return r

    def serve(self, name="serve", record=None):
        """faep serve on a free loopback port; returns HOST:PORT."""
        port = free_port()
        cmd = [FAEP, "serve", "--listen", "127.0.0.1:%d" % port]
        if record:
            cmd += ["--record", record]
        self.start(name, cmd)
        self.wait_for(lambda: _connects(port), 30, "faep serve")
        return "127.0.0.1:%d" % port

    def bridge(self, server, name="faep_ros_bridge", **params):
        args = [BRIDGE, "__name:=" + name, "_server:=" + server]
        for k, v in params.items():
            args.append("_%s:=%s" % (k, v))
        return self.start(name, args)

    def sim(self, name="faep_ros_sim", **params):
        args = [SIM, "__name:=" + name]
        for k, v in params.items():
            args.append("_%s:=%s" % (k, v))
        return self.start(name, args)

    @staticmethod
    def wait_for(pred, timeout_s, what):
        t0 = time.time()
        while time.time() - t0 < timeout_s:
            try:
                if pred():
                    return
            except Exception:
                pass
            time.sleep(0.2)
        raise AssertionError("%s not ready within %d s" % (what, timeout_s))

    def proc(self, name):
        return next(p for n, p in self.procs if n == name)

    @staticmethod
    def stop_one(p):
        """SIGINT (rosbag record closes its bag), SIGKILL after 15 s; by the process group we started.
        Returns once the whole group has ended: `rosbag record` is a Python wrapper that exits on
        SIGINT while its `record` child is still closing (renaming) the bag."""
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGINT)
                p.wait(timeout=15)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(timeout=10)
        deadline = time.time() + 15
        while group_members(p.pid) and time.time() < deadline:
            time.sleep(0.1)
        if group_members(p.pid):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def stop(self):
        for _, p in reversed(self.procs):
            self.stop_one(p)
        self.procs = []


def group_members(pgid):
    """PIDs of the live (not zombie) processes in process group pgid (from /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % d) as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) ": state ppid pgrp ...
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(d))
    return out


def _connects(port):
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def recorded_trajectories(record_dir):
    """The `trajectory` notifications of the one session recorded in record_dir (faep serve --record)."""
    files = [f for f in os.listdir(record_dir) if f.startswith("session-")]
    assert len(files) == 1, "expected one session recording in %s, found %s" % (record_dir, files)
    out = []
    with open(os.path.join(record_dir, files[0])) as f:
        for line in f:
            rec = json.loads(line)
            msg = rec.get("msg", {})
            if rec.get("dir") == "out" and msg.get("method") == "trajectory":
                params = dict(msg["params"])
                params.pop("session", None)
                out.append(params)
    return out


def wait_exit(p, timeout_s):
    try:
        return p.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise AssertionError("process %d still running after %d s" % (p.pid, timeout_s))
