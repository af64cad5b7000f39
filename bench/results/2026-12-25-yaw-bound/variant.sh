#!/bin/bash
# variant.sh BIN TAG CONFIG [runs...]
BIN=$1; TAG=$2; CFG=$3; shift 3
RUNS=${@:-"office:1 office:2 office:3 outdoor:1 outdoor:2 outdoor:3 complex_office:1 pillar:1 duplex_office:1"}
mkdir -p /tmp/s18/v/$TAG
for r in $RUNS; do
  sc=${r%%:*}; s=${r##*:}
  case $sc in office|outdoor) scene=$sc;; *) scene=${SCENES:-../shared/scenes}/$sc.json;; esac
  out=/tmp/s18/v/$TAG/$sc-s$s
  [ -f $out/report.json ] && continue
  $BIN explore --scene $scene --planner faep --seed $s --compute-time zero ${CFG:+--config $CFG} --out $out > $out.log 2>&1
done
python3 "$(dirname "$0")/../2026-12-18-faep-plus/summ.py" /tmp/s18/v/$TAG
