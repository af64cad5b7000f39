#!/usr/bin/env python3
# mdrow.py LABEL DIR: one Markdown row of the README's city table.
import json, re, sys
label, d = sys.argv[1:3]
r = json.load(open(d + "/report.json")); t = open(d + "/time.txt").read()
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
cpu = sum(float(re.search(r"%s time \(seconds\): ([\d.]+)" % k, t).group(1)) for k in ("User", "System"))
st = r["stage_ms"]
mx = max(int(float(l.split(",")[3])) for l in open(d + "/progress.csv").readlines()[1:])
ms = lambda k: "%.1f / %.1f" % (st[k]["mean"], st[k]["p95"])
print("| %s | %.0f | %d (%d) | %d | %.0f | %.4f | %d | %.0f | %.1f | %.0f | %s | %s | %s | %s | %s | %s | %s |" % (
    label, r["exploration_time_s"], st["global"]["count"], st.get("tour.coarse", {}).get("count", 0), mx,
    r["explored_volume_m3"], r["coverage_ratio"], r["collisions"], rss, cpu, r["wall_time_s"], ms("global"),
    ms("cost_matrix"), ms("cost_matrix.pairs"), ms("tour"), ms("frontier"), ms("viewpoints"), ms("esdf")))
