#!/bin/bash
# kpe_node run <-> a Cyclone DDS peer: parameters, 40 frames against f64, diagnostics.
# Env: KPE (kpe_node binary), PY (python with the peers). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PY" "$peers/dds_peer.py" check 40
rc=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/node.err"
echo "peer=$rc node=$nrc"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
