#!/usr/bin/env python3
# cmp.py A B: compares two report.json files ignoring the wall-clock fields; prints the differences.
import json, sys
a, b = (json.load(open(p + "/report.json")) for p in sys.argv[1:3])
skip = {"stage_ms", "wall_time_s", "realtime_factor", "budget_overruns"}
diff = [k for k in sorted(set(a) | set(b)) if k not in skip and a.get(k) != b.get(k)]
sa, sb = a.get("stage_ms", {}), b.get("stage_ms", {})
counts = [k for k in sorted(set(sa) | set(sb)) if sa.get(k, {}).get("count") != sb.get(k, {}).get("count")]
print(sys.argv[1], "vs", sys.argv[2], "IDENTICAL" if not diff and not counts else "DIFF", diff, "stage counts differ:", counts,
      "tour.coarse plans:", sb.get("tour.coarse", {}).get("count", 0))
