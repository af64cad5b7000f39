"""A toy vehicle for trying faep/1 without a robot: the ground truth `faep scene-export` writes, a
low-resolution voxel-raycast depth camera and a vehicle that follows trajectory samples (standard
library only; a pure-Python camera, so keep images small: 32 x 24 by default)."""
import json
import math
import struct


class GroundTruth:
    """A scene's voxels from `faep scene-export --out FILE` (header line + one byte per voxel)."""

    def __init__(self, path):
        with open(path, "rb") as f:
            self.header = json.loads(f.readline())
            self.occ = f.read()
        if self.header.get("format") != "faep-groundtruth/1":
            raise ValueError("%s: format %r, expected faep-groundtruth/1" % (path, self.header.get("format")))
        self.nx, self.ny, self.nz = self.header["size"]
        if len(self.occ) != self.nx * self.ny * self.nz:
            raise ValueError("%s: %d voxel bytes, expected %d" % (path, len(self.occ), self.nx * self.ny * self.nz))
        self.res = self.header["resolution_m"]
        self.min = self.header["min"]
        box = self.header["exploration_box"]
        self.exploration_box = (box["min"], box["max"])
        self.start_position = list(self.header["start_position"])
        self.start_yaw = self.header["start_yaw"]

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


def camera_model(width=32, height=24):
    """Intrinsics of a camera with an 80 x 60 degree field of view at width x height pixels."""
    return {"width": width, "height": height, "fx": (width / 2) / math.tan(math.radians(40)),
            "fy": (height / 2) / math.tan(math.radians(30)), "cx": width / 2, "cy": height / 2}


def camera_rotation(yaw):
    """R_W_C (row-major) for a level body with this yaw: optical z = body x, x = -body y, y = -body z."""
    c, s = math.cos(yaw), math.sin(yaw)
    x_c, y_c, z_c = (s, -c, 0.0), (0.0, 0.0, -1.0), (c, s, 0.0)  # the optical axes in world
    return [x_c[0], y_c[0], z_c[0], x_c[1], y_c[1], z_c[1], x_c[2], y_c[2], z_c[2]]


def render_depth(truth, cam, position, R, max_range_m):
    """16UC1 depth (mm, 0 = no return within max_range_m) seen from position with rotation R."""
    w, h = cam["width"], cam["height"]
    out = bytearray(w * h * 2)
    for v in range(h):
        for u in range(w):
            rc = ((u - cam["cx"]) / cam["fx"], (v - cam["cy"]) / cam["fy"], 1.0)
            d = (R[0] * rc[0] + R[1] * rc[1] + R[2] * rc[2],
                 R[3] * rc[0] + R[4] * rc[1] + R[5] * rc[2],
                 R[6] * rc[0] + R[7] * rc[1] + R[8] * rc[2])
            t = truth.raycast(position, d, max_range_m)  # the depth (optical z), since rc.z = 1
            if t is not None and t <= max_range_m:
                struct.pack_into("<H", out, 2 * (v * w + u), min(65535, int(round(t * 1000))))
    return bytes(out)


def sample_at(traj, t):
    """A trajectory notification's state at time t: linear interpolation of its samples, held at the end."""
    s = traj["samples"]
    if t <= s[0]["t"]:
        return s[0]
    for a, b in zip(s, s[1:]):
        if t <= b["t"]:
            k = (t - a["t"]) / max(1e-9, b["t"] - a["t"])

            def lerp(x, y):
                return [x[i] + k * (y[i] - x[i]) for i in range(3)]
            return {"p": lerp(a["p"], b["p"]), "v": lerp(a["v"], b["v"]), "a": lerp(a["a"], b["a"]),
                    "yaw": a["yaw"] + k * (b["yaw"] - a["yaw"]), "yaw_rate": a["yaw_rate"]}
    return dict(s[-1], v=[0, 0, 0], a=[0, 0, 0], yaw_rate=0.0)


class ToyVehicle:
    """Flies the trajectories a lockstep session sends, one camera frame per step() (rate_hz)."""

    def __init__(self, truth, session, cam=None, rate_hz=5.0, max_range_m=4.5):
        self.truth, self.session = truth, session
        self.cam = cam or camera_model()
        self.dt, self.max_range_m = 1.0 / rate_hz, max_range_m
        self.t = 0.0
        self.p, self.yaw = list(truth.start_position), truth.start_yaw
        self.v, self.a, self.yaw_rate = [0, 0, 0], [0, 0, 0], 0.0
        self.current = self.pending = None
        self.trajectories = 0
        self.frames = 0

    def step(self):
        """Moves to the next frame time, sends odometry and a depth frame; returns the frame's reply
        (its "termination" is set when the session has finished: no_frontier, stuck)."""
        if self.frames:
            self.t += self.dt
        if self.pending is not None and self.t >= self.pending["activation_stamp"]:
            self.current, self.pending = self.pending, None
        if self.current is not None:
            s = sample_at(self.current, self.t)
            self.p, self.v, self.a, self.yaw, self.yaw_rate = s["p"], s["v"], s["a"], s["yaw"], s["yaw_rate"]
        self.session.send_odometry(self.t, self.p, self.yaw, self.v, self.a, self.yaw_rate)
        R = camera_rotation(self.yaw)  # the camera sits at the body position
        depth = render_depth(self.truth, self.cam, self.p, R, self.max_range_m)
        reply = self.session.send_depth(self.t, self.p, depth, width=self.cam["width"], height=self.cam["height"],
                                        rotation=R)
        self.frames += 1
        for traj in self.session.trajectories():
            self.pending = traj
            self.trajectories += 1
        return reply
