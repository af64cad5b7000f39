#!/usr/bin/env python3
"""`faep atsp --time-limit-ms L` on every tests/data/tsplib instance, REPEATS times each, with BUSY
busy loops (`sh -c 'while :; do :; done'`) beside it, stopped by PID at the end. Per instance: the
largest `ms` the command prints (solver wall time) and its overrun over L, the process's CPU time
and involuntary context switches in that run (off-CPU time is what no clock check can shorten).

    measure_atsp.py FAEP_BIN [--limit-ms 50] [--busy 2] [--repeats 20] [--nice N]

--nice N runs faep atsp alone at that niceness (negative: more CPU share than the busy loops).
"""
import argparse
import glob
import json
import os
import subprocess
import time

ap = argparse.ArgumentParser()
ap.add_argument("faep")
ap.add_argument("--limit-ms", type=float, default=50)
ap.add_argument("--busy", type=int, default=2)
ap.add_argument("--repeats", type=int, default=20)
ap.add_argument("--nice", type=int, default=0)
args = ap.parse_args()
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "tests", "data", "tsplib")
busy = [subprocess.Popen(["sh", "-c", "while :; do :; done"]) for _ in range(args.busy)]
try:
    print("| instance | n | limit ms | busy loops | runs | max ms (solver) | max overrun ms | CPU ms of that run "
          "| involuntary switches of that run | median ms |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for path in sorted(glob.glob(os.path.join(data, "*.atsp"))):
        rows = []
        for _ in range(args.repeats):
            prefix = ["nice", "-n", str(args.nice)] if args.nice else []
            p = subprocess.Popen(prefix + [args.faep, "atsp", path, "--time-limit-ms", str(args.limit_ms)], stdout=subprocess.PIPE)
            out = p.stdout.read()
            _, status, ru = os.wait4(p.pid, 0)
            p.stdout.close()
            assert status == 0, out
            j = json.loads(out)
            rows.append((j["ms"], 1000 * (ru.ru_utime + ru.ru_stime), ru.ru_nivcsw, j["n"]))
        worst = max(rows)
        med = sorted(r[0] for r in rows)[len(rows) // 2]
        print("| %s | %d | %g | %d | %d | %.1f | %.1f | %.1f | %d | %.1f |" %
              (os.path.basename(path)[:-5], worst[3], args.limit_ms, args.busy, args.repeats, worst[0],
               worst[0] - args.limit_ms, worst[1], worst[2], med), flush=True)
finally:
    for b in busy:
        b.kill()
        b.wait()
