#!/bin/bash
# kpe_node run's parameter services called in one RMW's wire layout. Env: KPE, PY, LAYOUT
# (enhanced|cyclone; cyclone also sets RMW_IMPLEMENTATION=rmw_cyclonedds_cpp for the node),
# N (the number of parameters). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
rmw=rmw_fastrtps_cpp
[ "$LAYOUT" = cyclone ] && rmw=rmw_cyclonedds_cpp
RMW_IMPLEMENTATION=$rmw "$KPE" run >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 60 "$PY" "$peers/param_peer.py" "$LAYOUT" "$N"
rc=$?
kill -INT $node
wait $node
nrc=$?
echo "peer=$rc node=$nrc"
[ $rc -ne 0 ] && cat "$log/node.err"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
