#!/usr/bin/env bash
# The hand-over table: every planner x {lockstep zero, lockstep measured, lockstep measured with a
# busy loop beside, live} on the office scene; prints one CSV row per run from report.json.
# Usage: run.sh BIN_DIR OUT_DIR [TIME_LIMIT_S]
set -euo pipefail
bin=$1; out=$2; limit=${3:-60}
mkdir -p "$out"
planners="classic fuel faep nbvp aeplanner"
row() {  # mode compute dir
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
mode, ct, d = sys.argv[1:]
r = json.load(open(d + "/report.json")); h = r["handover_max"]
print(",".join(str(x) for x in [r["planner"], mode, ct, h["count"], round(h["dp_m"], 5), round(h["dv_mps"], 5),
      round(h["da_mps2"], 4), round(h["dyaw_rad"], 5), round(h["dyaw_rate_radps"], 5), round(r["max_speed_mps"], 3),
      round(r["max_acc_mps2"], 3), round(r["max_yaw_rate_radps"], 3), r["late_plans"], r["replans"], r["collisions"]]))
PY
}
echo "planner,mode,compute_time,handovers,dp_m,dv_mps,da_mps2,dyaw_rad,dyaw_rate_radps,max_speed_mps,max_acc_mps2,max_yaw_rate_radps,late_plans,replans,collisions"
for p in $planners; do
  for ct in zero measured; do
    d=$out/lockstep-$ct-$p
    "$bin/faep" explore --scene office --planner "$p" --seed 1 --compute-time $ct --time-limit-s "$limit" --out "$d" >/dev/null
    row lockstep $ct "$d"
  done
  # Loaded: two explorations and a busy loop beside the measured one.
  ( while :; do :; done ) & busy=$!
  "$bin/faep" explore --scene outdoor --planner faep --seed 2 --compute-time zero --time-limit-s "$limit" --out "$out/load-a-$p" >/dev/null &
  la=$!
  "$bin/faep" explore --scene office --planner fuel --seed 2 --compute-time zero --time-limit-s "$limit" --out "$out/load-b-$p" >/dev/null &
  lb=$!
  d=$out/lockstep-loaded-$p
  "$bin/faep" explore --scene office --planner "$p" --seed 1 --compute-time measured --time-limit-s "$limit" --out "$d" >/dev/null
  kill $busy; wait $la $lb || true
  row lockstep measured-loaded "$d"
done
# Live: a server and the simulated vehicle in real time.
port=$((20000 + RANDOM % 20000))
"$bin/faep" serve --listen 127.0.0.1:$port >/dev/null 2>&1 & srv=$!
sleep 1
for p in $planners; do
  d=$out/live-$p
  "$bin/faep" sim-vehicle --connect 127.0.0.1:$port --mode live --scene office --planner "$p" --seed 1 \
    --compute-time measured --time-limit-s "$limit" --out "$d" >/dev/null
  row live measured "$d"
done
kill $srv; wait $srv 2>/dev/null || true
