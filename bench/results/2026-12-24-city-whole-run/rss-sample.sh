#!/bin/bash
# rss-sample.sh PID OUT: VmRSS (kB) every 5 s until PID exits
while kill -0 $1 2>/dev/null; do echo "$(date +%s) $(grep VmRSS /proc/$1/status | awk '{print $2}')" >> $2; sleep 5; done
