#!/usr/bin/python3
"""Checks PROTOCOL.md against itself and against the server, from the page alone.

  check_page.py --trajectories PROTOCOL.md    every `trajectory` example: its `samples` equal the curve
                                              its control points (bspline) or coefficients (piecewise)
                                              define, as the page defines them
  check_page.py --errors PROTOCOL.md FAEP_BIN every error example of the page: the request or
                                              notification just above it, sent to a `faep serve`
                                              started here, gives that error's class and data.field
                                              (and data.method / data.stamp for notifications)

Exit status 0 when everything matches; the mismatches are listed otherwise.
"""
import json
import math
import re
import socket
import subprocess
import sys
import time

EXAMPLE = re.compile(r"<!-- schema: (?:invalid )?(\S+) -->\s*```json\n(.*?)\n```", re.S)


def examples(path):
    with open(path) as f:
        return [(m.group(1), json.loads(m.group(2))) for m in EXAMPLE.finditer(f.read())]


# -- trajectories ------------------------------------------------------------------------------
def basis(i, p, knots, u):
    """Cox-de Boor: the B-spline basis N_{i,p}(u) (half-open spans)."""
    if p == 0:
        return 1.0 if knots[i] <= u < knots[i + 1] else 0.0
    a = 0.0 if knots[i + p] == knots[i] else (u - knots[i]) / (knots[i + p] - knots[i]) * basis(i, p - 1, knots, u)
    b = 0.0
    if knots[i + p + 1] != knots[i + 1]:
        b = (knots[i + p + 1] - u) / (knots[i + p + 1] - knots[i + 1]) * basis(i + 1, p - 1, knots, u)
    return a + b


def bspline(ctrl, p, dt, u, order=0):
    """The page's uniform B-spline: knots u_i = (i - p) dt, defined on [0, (N - p) dt]; the
    derivative of order k is the degree p - k spline of the differenced control points / dt."""
    pts = [list(c) if isinstance(c, list) else [c] for c in ctrl]
    for _ in range(order):
        pts = [[(b - a) / dt for a, b in zip(pts[i], pts[i + 1])] for i in range(len(pts) - 1)]
        p -= 1
    n = len(pts)
    end = (n - p) * dt
    u = min(max(u, 0.0), end * (1 - 1e-12))  # the last span is closed at its end
    knots = [(i - p) * dt for i in range(n + p + 1)]
    out = [0.0] * len(pts[0])
    for i in range(n):
        w = basis(i, p, knots, u)
        for k in range(len(out)):
            out[k] += w * pts[i][k]
    return out


def poly(coeffs, t, order):
    """c0 + c1 t + c2 t^2 + c3 t^3 and its derivatives."""
    if order == 0:
        return sum(c * t ** k for k, c in enumerate(coeffs))
    if order == 1:
        return sum(k * c * t ** (k - 1) for k, c in enumerate(coeffs) if k >= 1)
    return sum(k * (k - 1) * c * t ** (k - 2) for k, c in enumerate(coeffs) if k >= 2)


def evaluate(tp, t):
    """(p, v, a, yaw, yaw_rate) at absolute time t, holding after the end as the page says."""
    local = t - tp["start_stamp"]
    if tp["kind"] == "bspline":
        p, dt = tp["degree"], tp["knot_span_s"]
        q = tp["position_control_points"]
        end = (len(q) - p) * dt
        pos = bspline(q, p, dt, local)
        moving = local <= end + 1e-9  # the curve is closed at its end; past it the vehicle holds
        vel = bspline(q, p, dt, local, 1) if moving else [0.0, 0.0, 0.0]
        acc = bspline(q, p, dt, local, 2) if moving else [0.0, 0.0, 0.0]
        yq, yp, ydt = tp["yaw_control_points"], tp["yaw_degree"], tp["yaw_knot_span_s"]
        yaw = bspline(yq, yp, ydt, local)[0]
        yaw_rate = bspline(yq, yp, ydt, local, 1)[0] if local <= (len(yq) - yp) * ydt + 1e-9 else 0.0
        return pos, vel, acc, yaw, yaw_rate
    t0 = 0.0
    segs = tp["segments"]
    for k, s in enumerate(segs):
        if local <= t0 + s["duration_s"] or k == len(segs) - 1:
            x = min(local - t0, s["duration_s"])
            held = local - t0 > s["duration_s"]
            c = s["position_coeffs"]
            pos = [poly(c[a], x, 0) for a in range(3)]
            vel = [0.0 if held else poly(c[a], x, 1) for a in range(3)]
            acc = [0.0 if held else poly(c[a], x, 2) for a in range(3)]
            return pos, vel, acc, poly(s["yaw_coeffs"], x, 0), 0.0 if held else poly(s["yaw_coeffs"], x, 1)
        t0 += s["duration_s"]
    raise ValueError("no segments")


def check_trajectories(path):
    failures = checked = 0
    for ref, msg in examples(path):
        if not ref.startswith("trajectory.json") or msg.get("method") != "trajectory":
            continue
        tp = msg["params"]
        for smp in tp["samples"]:
            pos, vel, acc, yaw, yaw_rate = evaluate(tp, smp["t"])
            got = {"p": pos, "v": vel, "a": acc, "yaw": [yaw], "yaw_rate": [yaw_rate]}
            for key, want in got.items():
                page = smp[key] if isinstance(smp[key], list) else [smp[key]]
                for w, g in zip(want, page):
                    checked += 1
                    if abs(w - g) > 1e-6:
                        failures += 1
                        print("trajectory %s sample t=%s: %s on the page %s, from its control points %s"
                              % (tp["id"], smp["t"], key, page, [round(x, 9) for x in want]))
    print("%d sample values checked, %d mismatches" % (checked, failures))
    return failures == 0 and checked > 0


# -- errors ------------------------------------------------------------------------------------
class Conn:
    def __init__(self, port):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=10)
        self.buf = b""
        self.read()  # the greeting
        self.next_id = 1000

    def send(self, msg):
        self.sock.sendall((json.dumps(msg) + "\n").encode())

    def read(self):
        while b"\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise RuntimeError("connection closed")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def until(self, pred, limit=200):
        for _ in range(limit):
            m = self.read()
            if pred(m):
                return m
        raise RuntimeError("no matching message in %d" % limit)

    def call(self, method, params):
        self.next_id += 1
        i = self.next_id
        self.send({"id": i, "method": method, "params": params})
        return self.until(lambda m: m.get("id") == i)


def substitute(obj, sid):
    """The page's session "s1" is this server's session."""
    if isinstance(obj, dict):
        return {k: (sid if k == "session" and v == "s1" else substitute(v, sid)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [substitute(v, sid) for v in obj]
    return obj


def check_errors(path, faep_bin):
    srv = subprocess.Popen([faep_bin, "serve", "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE,
                           stderr=subprocess.DEVNULL, text=True)
    failures = checked = 0
    try:
        port = int(srv.stdout.readline().strip().rsplit(":", 1)[1])  # "listening 127.0.0.1:PORT"
        c = Conn(port)
        c.call("hello", {"protocol": "faep/1.1"})
        created = c.call("session.create", {"exploration_box": {"min": [-4, -4, 0], "max": [4, 4, 2]}})
        sid = created["result"]["session"]
        # The session has accepted stamp 3.2 (the page's odometry example) before the examples run.
        c.call("odometry", {"session": sid, "stamp": 3.2, "position": [-2.8, -2.7, 1.0], "yaw": 0.3})
        prev = None
        for ref, msg in examples(path):
            if ref == "error.json" and prev is not None and prev.get("method") not in (None, "hello"):
                sent = substitute(prev, sid)
                sent.pop("attachment_bytes", None)
                if "id" in sent:
                    c.send(sent)
                    got = c.until(lambda m: m.get("id") == sent["id"])
                else:
                    c.send(sent)
                    try:  # a notification has no reply: its error comes, or nothing does
                        got = c.until(lambda m: "error" in m and m.get("id") is None)
                    except (OSError, RuntimeError) as e:
                        got = {"nothing": str(e)}
                checked += 1
                want, have = msg["error"], got.get("error", {})
                keys = ["field"] + (["method", "stamp"] if "id" not in sent else [])
                bad = [k for k in keys if want.get("data", {}).get(k) != have.get("data", {}).get(k)]
                if want["class"] != have.get("class") or bad:
                    failures += 1
                    print("page: %s\n  answers %s\n  server: %s" % (json.dumps(prev), json.dumps(want), json.dumps(got)))
            prev = msg
    finally:
        srv.terminate()
        try:
            srv.wait(timeout=10)
        except subprocess.TimeoutExpired:
            srv.kill()
    print("%d error examples sent, %d mismatches" % (checked, failures))
    return failures == 0 and checked > 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--trajectories":
        sys.exit(0 if check_trajectories(sys.argv[2]) else 1)
    if len(sys.argv) == 4 and sys.argv[1] == "--errors":
        sys.exit(0 if check_errors(sys.argv[2], sys.argv[3]) else 1)
    sys.exit(__doc__)
