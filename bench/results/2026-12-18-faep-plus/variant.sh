#!/bin/bash
# variant.sh BIN TAG CONFIG [scenes...]: the nine runs of a variant (office/outdoor s1-3, file scenes once)
BIN=$1; TAG=$2; CFG=$3; shift 3
RUNS=${@:-"office:1 office:2 office:3 outdoor:1 outdoor:2 outdoor:3 complex_office:1 pillar:1 duplex_office:1"}
mkdir -p /tmp/p15/$TAG
for r in $RUNS; do
  sc=${r%%:*}; s=${r##*:}
  case $sc in office|outdoor) scene=$sc;; *) scene=/work/shared/scenes/$sc.json;; esac
  out=/tmp/p15/$TAG/$sc-s$s
  [ -f $out/report.json ] && continue
  nice -n 8 $BIN explore --scene $scene --planner faep --seed $s --compute-time zero ${CFG:+--config $CFG} --out $out > $out.log 2>&1
done
python3 /tmp/p15/summ.py /tmp/p15/$TAG
