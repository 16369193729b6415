#!/bin/sh
# Runs taxi_heuristic.awk as a process policy. Debian's awk is mawk, which
# reads a pipe in blocks unless told `-W interactive`; gawk reads lines anyway.
#   rrcf explain --spec configs/taxi-v3.yaml --policy 'exec:sh examples/policies/taxi_heuristic.sh' --state 0,1,2,1
here=$(dirname "$0")
if awk -W version 2>&1 | grep -q mawk; then
    exec awk -W interactive -f "$here/taxi_heuristic.awk"
fi
exec awk -f "$here/taxi_heuristic.awk"
