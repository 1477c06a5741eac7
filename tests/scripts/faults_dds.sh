#!/bin/bash
# A DDS peer that leaves and returns: the node keeps serving. A listener counts encodings
# while a first publisher sends 40 frames and exits, then a second one sends 40 more.
# Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PY" "$peers/dds_peer.py" listen 80 80 90 --frames 80 >"$log/listen.out" &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
sleep 1
timeout 60 "$PY" "$peers/dds_peer.py" publish 40 40 && echo "first peer left"
sleep 2
timeout 60 "$PY" "$peers/dds_peer.py" publish 40 40 --from 40 && echo "second peer left"
wait $listen
lrc=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/listen.out" "$log/node.err"
echo "listen=$lrc node=$nrc"
[ $lrc -eq 0 ] && [ $nrc -eq 0 ]
