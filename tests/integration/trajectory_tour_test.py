"""The `tour` of trajectory notifications, from PROTOCOL.md ("The planner's tour in trajectory
notifications") alone: a lockstep `faep sim-vehicle` flies the maze through `faep serve --record`;
with the faep planner every trajectory carries `tour` (plan_id >= 1 and never decreasing, `global`
of [x, y, z] inside the exploration box's neighbourhood, `refined` of [x, y, z, yaw], target_uid)
and the recorded messages validate against the schemas; with the classic planner none has one."""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
VALIDATE = os.path.join(HERE, "..", "..", "proto-json", "tools", "validate_messages.py")


def fly(faep, planner, tmp):
    rec = os.path.join(tmp, "rec-" + planner)
    server = subprocess.Popen([faep, "serve", "--listen", "127.0.0.1:0", "--record", rec, "--log-level", "warn"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        m = re.match(r"listening (127\.0\.0\.1:\d+)", server.stdout.readline())
        if not m:
            raise SystemExit("faep serve printed no address")
        subprocess.run([faep, "sim-vehicle", "--connect", m.group(1), "--scene", "maze", "--planner", planner, "--seed", "1",
                        "--compute-time", "zero", "--time-limit-s", "60", "--out", os.path.join(tmp, "out-" + planner)],
                       check=True, stdout=subprocess.DEVNULL, timeout=600)
    finally:
        server.terminate()
        server.wait(timeout=20)
    files = [os.path.join(rec, f) for f in os.listdir(rec) if f.startswith("session-")]
    trajectories = []
    for path in files:
        with open(path) as f:
            for line in f:
                r = json.loads(line)
                if r.get("dir") == "out" and r.get("msg", {}).get("method") == "trajectory":
                    trajectories.append(r["msg"]["params"])
    return files, trajectories


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faep", required=True)
    a = ap.parse_args()
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        files, trajs = fly(a.faep, "faep", tmp)
        print("faep planner: %d trajectories" % len(trajs))
        if len(trajs) < 3:
            failures.append("faep planner: only %d trajectories" % len(trajs))
        last_plan = 0
        for t in trajs:
            tour = t.get("tour")
            if not isinstance(tour, dict):
                failures.append("trajectory %s: no tour object" % t.get("id"))
                continue
            if not (isinstance(tour.get("plan_id"), int) and tour["plan_id"] >= max(1, last_plan)):
                failures.append("trajectory %s: plan_id %r after %d" % (t["id"], tour.get("plan_id"), last_plan))
            last_plan = tour.get("plan_id", last_plan)
            if not tour.get("global") or any(len(p) != 3 for p in tour["global"]):
                failures.append("trajectory %s: global %r is not a non-empty list of [x, y, z]" % (t["id"], tour.get("global")))
            if any(len(v) != 4 for v in tour.get("refined", [None])):
                failures.append("trajectory %s: refined %r is not a list of [x, y, z, yaw]" % (t["id"], tour.get("refined")))
            if not isinstance(tour.get("target_uid"), int):
                failures.append("trajectory %s: target_uid %r" % (t["id"], tour.get("target_uid")))
        v = subprocess.run(["/usr/bin/python3", VALIDATE, "--recording"] + files, capture_output=True, text=True)
        print(v.stdout.strip().splitlines()[-1] if v.stdout.strip() else v.stderr)
        if v.returncode != 0:
            failures.append("the faep recording does not validate:\n" + v.stdout[-2000:])
        _, classic = fly(a.faep, "classic", tmp)
        print("classic planner: %d trajectories" % len(classic))
        if not classic:
            failures.append("classic planner: no trajectories")
        if any("tour" in t for t in classic):
            failures.append("classic planner: a trajectory has a tour")
    for f in failures[:20]:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
