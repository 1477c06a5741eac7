#!/bin/bash
# record killed with SIGKILL mid-stream: the file is readable up to its last complete chunk.
# Env: KPE, PY, OUT. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" record --out "$OUT" --ros-args -p qos.input:=reliable >"$log/rec.out" 2>"$log/rec.err" &
rec=$!
sleep 1
timeout 60 "$PY" "$peers/dds_peer.py" publish 400 100 >"$log/peer.out" &
peer=$!
sleep 3
kill -KILL $rec
wait $rec
echo "record exit $?"
wait $peer
echo "peer exit $?"
cat "$log/peer.out"
