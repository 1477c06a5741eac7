#!/bin/bash
# kpe_node run --lifecycle driven by a Cyclone peer through every transition; the node must
# exit 0 by itself after `shutdown`. Env: KPE, PY, LAYOUT (enhanced|cyclone; cyclone also
# sets RMW_IMPLEMENTATION=rmw_cyclonedds_cpp for the node). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
rmw=rmw_fastrtps_cpp
[ "$LAYOUT" = cyclone ] && rmw=rmw_cyclonedds_cpp
RMW_IMPLEMENTATION=$rmw "$KPE" run --lifecycle >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PY" "$peers/lifecycle_peer.py" "$LAYOUT" 12
rc=$?
# After `shutdown` the node ends on its own; a signal here would hide a hang.
for _ in $(seq 50); do kill -0 $node 2>/dev/null || break; sleep 0.1; done
if kill -0 $node 2>/dev/null; then
    echo "node still running 5 s after shutdown"; kill -INT $node; rc=1
fi
wait $node
nrc=$?
echo "peer=$rc node=$nrc"
[ $rc -ne 0 ] && cat "$log/node.err"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
