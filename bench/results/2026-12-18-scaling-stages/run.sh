#!/bin/bash
# usage: run.sh BIN TAG SCENE SEED [TIME_LIMIT] [CFG]  -> /tmp/scale15/runs/TAG-SCENE-sSEED[-tT]
BIN=$1; TAG=$2; SCENE=$3; SEED=$4; TL=$5; CFG=${6:-/tmp/scale15/sparse.json}
OUT=/tmp/scale15/runs/$TAG-$SCENE-s$SEED${TL:+-t$TL}
rm -rf $OUT; mkdir -p $OUT
nice -n 10 /usr/bin/time -v $BIN explore --scene $SCENE --planner faep --seed $SEED --compute-time zero ${TL:+--time-limit-s $TL} --config $CFG --out $OUT > $OUT/stdout 2> $OUT/time.txt
echo "$(date +%T) done $OUT rc=$?"
