#!/bin/bash
# Cyclone publishes; kpe_node run encodes; kpe_node record writes everything. The node gets
# SIGINT mid-stream: every frame it received must still be encoded and published, and the
# recording (read back by rosbags) must hold each message the peer sent and each encoding.
# Env: KPE, PY, OUT (the .mcap to write). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" record --out "$OUT" --ros-args -p qos.input:=reliable >"$log/rec.out" 2>"$log/rec.err" &
rec=$!
"$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
# An independent count of what the node publishes: frames 0..k-1, once each, checked in f64.
timeout 120 "$PY" "$peers/dds_peer.py" listen 150 150 15 --frames -1 >"$log/listen.out" &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
sleep 1
timeout 120 "$PY" "$peers/dds_peer.py" publish 150 60 >"$log/peer.out" &
peer=$!
sleep 2.5
kill -INT $node
wait $node
nrc=$?
wait $peer
prc=$?
wait $listen
lrc=$?
sleep 1
kill -INT $rec
wait $rec
rrc=$?
cat "$log/node.err" "$log/rec.out" "$log/rec.err" "$log/peer.out" "$log/listen.out"
echo "node=$nrc peer=$prc listen=$lrc record=$rrc"
[ $nrc -eq 0 ] && [ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $rrc -eq 0 ]
