#!/usr/bin/env python3
# row.py DIR...: one line per run: flight, termination, coverage, explored, collisions, RSS, CPU, wall, stages.
import json, re, sys
keys = ["global", "cost_matrix", "cost_matrix.pairs", "tour", "tour.coarse", "frontier", "viewpoints", "refine", "esdf"]
for d in sys.argv[1:]:
    r = json.load(open(d + "/report.json")); t = open(d + "/time.txt").read()
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
    cpu = sum(float(re.search(r"%s time \(seconds\): ([\d.]+)" % k, t).group(1)) for k in ("User", "System"))
    st = r["stage_ms"]
    s = " ".join("%s=%.1f/%.1f" % (k, st[k]["mean"], st[k]["p95"]) if k in st else "%s=-" % k for k in keys)
    mx = 0
    for line in open(d + "/progress.csv").readlines()[1:]:
        mx = max(mx, int(float(line.split(",")[3])))
    print("%s flight=%.1f %s cov=%.4f expl=%.0f coll=%d fails=%d rss=%.0f cpu=%.1f wall=%.0f maxcl=%d plans=%d %s" % (
        d.split("/")[-1], r["exploration_time_s"], r["termination"], r["coverage_ratio"], r["explored_volume_m3"],
        r["collisions"], r["plan_failures"], rss, cpu, r["wall_time_s"], mx, st["global"]["count"], s))
