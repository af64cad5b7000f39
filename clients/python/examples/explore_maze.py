#!/usr/bin/env python3
"""Explores a scene through a faep/1 server with a small simulated depth camera, in lockstep.

The ground truth comes from `faep scene-export --scene maze --out maze.gt`; the camera is a
pure-Python voxel raycaster at low resolution (default 32 x 24), so this runs with the standard
library only. The vehicle follows each trajectory's samples (linear interpolation), which is what a
client that does not evaluate B-splines does.

    faep serve --listen 127.0.0.1:7447 &
    faep scene-export --scene maze --out /tmp/maze.gt
    python3 examples/explore_maze.py --connect 127.0.0.1:7447 --scene-file /tmp/maze.gt
"""
import argparse
import json
import math
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from faep_client import Client  # noqa: E402


class Truth:
    def __init__(self, path):
        with open(path, "rb") as f:
            self.header = json.loads(f.readline())
            self.occ = f.read()
        self.nx, self.ny, self.nz = self.header["size"]
        self.res = self.header["resolution_m"]
        self.min = self.header["min"]

    def occupied(self, i, j, k):
        if i < 0 or j < 0 or k < 0 or i >= self.nx or j >= self.ny or k >= self.nz:
            return False
        return self.occ[i + self.nx * (j + self.ny * k)] != 0

    def raycast(self, o, d, max_t):
        """Amanatides-Woo: smallest t (o + t d) entering an occupied voxel, or None."""
        res = self.res
        p = [(o[a] - self.min[a]) / res for a in range(3)]
        idx = [int(math.floor(p[a])) for a in range(3)]
        step, t_max, t_delta = [0, 0, 0], [math.inf] * 3, [math.inf] * 3
        for a in range(3):
            if d[a] > 0:
                step[a] = 1
                t_max[a] = (idx[a] + 1 - p[a]) * res / d[a]
                t_delta[a] = res / d[a]
            elif d[a] < 0:
                step[a] = -1
                t_max[a] = (p[a] - idx[a]) * res / -d[a]
                t_delta[a] = res / -d[a]
        t = 0.0
        while t <= max_t:
            if self.occupied(idx[0], idx[1], idx[2]):
                return t
            a = 0 if t_max[0] < t_max[1] else 1
            if t_max[2] < t_max[a]:
                a = 2
            t = t_max[a]
            idx[a] += step[a]
            t_max[a] += t_delta[a]
        return None


def camera_rotation(yaw):
    """R_W_C for a body with yaw (no roll/pitch); optical z = body x, x = -body y, y = -body z."""
    c, s = math.cos(yaw), math.sin(yaw)
    # columns: optical x, y, z expressed in world
    x_c = (s, -c, 0.0)
    y_c = (0.0, 0.0, -1.0)
    z_c = (c, s, 0.0)
    return [x_c[0], y_c[0], z_c[0], x_c[1], y_c[1], z_c[1], x_c[2], y_c[2], z_c[2]]


def render(truth, cam, position, R, max_range):
    w, h = cam["width"], cam["height"]
    out = bytearray(w * h * 2)
    for v in range(h):
        for u in range(w):
            rc = ((u - cam["cx"]) / cam["fx"], (v - cam["cy"]) / cam["fy"], 1.0)
            d = (R[0] * rc[0] + R[1] * rc[1] + R[2] * rc[2],
                 R[3] * rc[0] + R[4] * rc[1] + R[5] * rc[2],
                 R[6] * rc[0] + R[7] * rc[1] + R[8] * rc[2])
            t = truth.raycast(position, d, max_range)  # t is the depth (optical z) since rc.z = 1
            if t is not None and t <= max_range:
                struct.pack_into("<H", out, 2 * (v * w + u), min(65535, int(round(t * 1000))))
    return bytes(out)


def sample_at(traj, t):
    """Linear interpolation of a trajectory's samples (clamped)."""
    s = traj["samples"]
    if t <= s[0]["t"]:
        return s[0]
    for a, b in zip(s, s[1:]):
        if t <= b["t"]:
            k = (t - a["t"]) / max(1e-9, b["t"] - a["t"])
            lerp = lambda x, y: [x[i] + k * (y[i] - x[i]) for i in range(3)]  # noqa: E731
            return {"p": lerp(a["p"], b["p"]), "v": lerp(a["v"], b["v"]), "a": lerp(a["a"], b["a"]),
                    "yaw": a["yaw"] + k * (b["yaw"] - a["yaw"]), "yaw_rate": a["yaw_rate"]}
    return dict(s[-1], v=[0, 0, 0], a=[0, 0, 0], yaw_rate=0.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="127.0.0.1:7447")
    ap.add_argument("--scene-file", required=True, help="output of faep scene-export")
    ap.add_argument("--planner", default="classic")
    ap.add_argument("--time-limit-s", type=float, default=20.0)
    ap.add_argument("--rate-hz", type=float, default=5.0, help="camera frame rate")
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--height", type=int, default=24)
    ap.add_argument("--save-map", help="write the final map (.bt) here")
    args = ap.parse_args(argv)

    truth = Truth(args.scene_file)
    box = truth.header["exploration_box"]
    w, h = args.width, args.height
    cam = {"width": w, "height": h, "fx": (w / 2) / math.tan(math.radians(40)), "fy": (h / 2) / math.tan(math.radians(30)),
           "cx": w / 2, "cy": h / 2}
    host, port = args.connect.rsplit(":", 1)
    max_range = 4.5
    with Client(host, int(port)) as client:
        print("server:", client.server_hello["version"], client.server_hello["capabilities"])
        session = client.create_session((box["min"], box["max"]), camera=cam, planner=args.planner,
                                        config={"sensing": {"pixel_skip": 1}})
        session.start()
        p = list(truth.header["start_position"])
        yaw = truth.header["start_yaw"]
        v, a, yaw_rate = [0, 0, 0], [0, 0, 0], 0.0
        current = pending = None
        t, dt, reply = 0.0, 1.0 / args.rate_hz, None
        trajectories = 0
        while t <= args.time_limit_s:
            if pending is not None and t >= pending["activation_stamp"]:
                current, pending = pending, None
            if current is not None:
                s = sample_at(current, t)
                p, v, a, yaw, yaw_rate = s["p"], s["v"], s["a"], s["yaw"], s["yaw_rate"]
            session.send_odometry(t, p, yaw, v, a, yaw_rate)
            R = camera_rotation(yaw)
            # camera at the body position (the default extrinsic has no offset)
            depth = render(truth, cam, p, R, max_range)
            reply = session.send_depth(t, p, depth, width=w, height=h, rotation=R)
            for traj in session.trajectories():
                pending = traj
                trajectories += 1
            if reply["termination"]:
                break
            t += dt
        stats = session.stats()
        bt = session.get_map()
        if args.save_map:
            with open(args.save_map, "wb") as f:
                f.write(bt)
        print("t=%.1f s  trajectories=%d  explored=%.1f m3  frontiers=%d  termination=%s  map=%d bytes" %
              (t, trajectories, stats["explored_volume_m3"], stats["frontier_count"], reply["termination"], len(bt)))
        session.close()
    return 0 if trajectories > 0 and stats["explored_volume_m3"] > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
