#!/bin/sh
# `faep atsp --time-limit-ms L` on every tests/data/tsplib instance, REPEATS times each, quiet or with
# BUSY busy loops beside it (stopped by PID at the end). One row per instance: max of the `ms` the
# command prints and of the process wall time, and their overrun over L (README.md has the rows).
# Usage: measure-atsp.sh FAEP_BIN [LIMIT_MS=50] [BUSY=2] [REPEATS=20]
set -eu
FAEP=$1
LIMIT=${2:-50}
BUSY=${3:-2}
REPEATS=${4:-20}
DATA=$(dirname "$0")/../../../tests/data/tsplib
pids=""
i=0
while [ "$i" -lt "$BUSY" ]; do
  sh -c 'while :; do :; done' &
  pids="$pids $!"
  i=$((i + 1))
done
trap 'for p in $pids; do kill "$p" 2>/dev/null || true; done' EXIT
echo "| instance | n | limit ms | busy loops | runs | max ms (solver) | max overrun ms (solver) | max ms (process wall) |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for f in "$DATA"/*.atsp; do
  max_ms=0
  max_wall=0
  n=0
  r=0
  while [ "$r" -lt "$REPEATS" ]; do
    t0=$(date +%s%N)
    out=$("$FAEP" atsp "$f" --time-limit-ms "$LIMIT")
    t1=$(date +%s%N)
    n=$(echo "$out" | sed 's/.*"n": \([0-9]*\).*/\1/')
    ms=$(echo "$out" | sed 's/.*"ms": \([0-9.]*\).*/\1/')
    wall=$(( (t1 - t0) / 1000 ))
    max_ms=$(echo "$ms $max_ms" | awk '{print ($1 > $2) ? $1 : $2}')
    max_wall=$(echo "$wall $max_wall" | awk '{w = $1 / 1000; print (w > $2) ? w : $2}')
    r=$((r + 1))
  done
  over=$(echo "$max_ms $LIMIT" | awk '{printf "%.3f", $1 - $2}')
  echo "| $(basename "$f" .atsp) | $n | $LIMIT | $BUSY | $REPEATS | $max_ms | $over | $max_wall |"
done
