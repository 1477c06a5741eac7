#!/bin/bash
# Each frame's camera info 50 ms after its detections, with camera_info_policy exact: the
# node must send each frame when its camera info completes it, the last one included
# (not when the next detections arrive). A Cyclone publisher sends 5 frames at 2 Hz; the
# listener requires all 5, once, in order, checked in f64. Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run --ros-args -p qos.input:=reliable -p camera_info_policy:=exact >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 60 "$PY" "$peers/dds_peer.py" listen 5 5 20 --frames 5 >"$log/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
KPE_PEER_ORDER=detections-first KPE_PEER_READERS=2 timeout 60 "$PY" "$peers/dds_peer.py" publish 5 2 >"$log/pub.out" 2>&1
prc=$?
wait $listen
lrc=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/pub.out" "$log/listen.out"
grep -h 'kpe_node:' "$log/node.err"
echo "publisher=$prc listener=$lrc node=$nrc"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ]
