#!/usr/bin/env python3
"""row.py RUN_DIR TIME_LOG [RSS_SAMPLES]: one markdown row of a city run (report.json, progress.csv,
/usr/bin/time -v output, optional rss-sample.sh output), then its stage line."""
import csv, json, re, sys

run, log = sys.argv[1], sys.argv[2]
r = json.load(open(f"{run}/report.json"))
t = open(log).read()
def tv(key):
    return re.search(re.escape(key) + r": (.*)", t).group(1).strip()
cpu = float(tv("User time (seconds)")) + float(tv("System time (seconds)"))
rss_mb = int(tv("Maximum resident set size (kbytes)")) / 1024
wall = tv("Elapsed (wall clock) time (h:mm:ss or m:ss)")
t95 = "-"
for row in csv.DictReader(open(f"{run}/progress.csv")):
    if float(row["coverage_ratio"]) >= 0.95:
        t95 = f"{float(row['t_s']):.0f}"
        break
s = r["stage_ms"]
def mp(k):
    return f"{s[k]['mean']:.1f} / {s[k]['p95']:.1f}" if k in s else "-"
flight = r["exploration_time_s"]
print(f"| {r['termination']} | {flight:.0f} | {r['coverage_ratio']:.3f} | {t95} | {r['collisions']} | {r['replans']} | "
      f"{r['plan_failures']} | {r['flight_distance_m']:.0f} | {rss_mb:.0f} | {cpu:.0f} | {cpu / flight:.3f} | {wall} | "
      f"{r['realtime_factor']:.1f} | {mp('global')} |")
print("stages (ms mean / p95): " + ", ".join(f"{k} {mp(k)}" for k in
      ["frontier", "viewpoints", "cost_matrix", "cost_matrix.pairs", "tour", "tour.coarse", "refine", "esdf",
       "trajectory", "integrate", "integrate_prepare", "render"]))
if len(sys.argv) > 3:
    samples = [l.split() for l in open(sys.argv[3]) if len(l.split()) == 2]
    kb = [int(v) for _, v in samples]
    peak = max(range(len(kb)), key=lambda i: kb[i])
    print(f"RSS samples every 5 s: {len(kb)}, peak {kb[peak] / 1024:.0f} MB at sample {peak + 1} "
          f"(last {kb[-1] / 1024:.0f} MB)")
