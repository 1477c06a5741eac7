#!/bin/bash
# kpe_node run with use_sim_time: diagnostics say when no /clock came yet, then follow a
# Cyclone peer's /clock (ten times wall speed from 1000 s). Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run --ros-args -p use_sim_time:=true >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 90 "$PY" "$peers/dds_peer.py" simtime 6
rc=$?
kill -INT $node
wait $node
nrc=$?
echo "peer=$rc node=$nrc"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
