#!/bin/bash
# The node between two peers on Debian's Cyclone DDS 0.10 (ROS 2 Humble's RMW), unsecured:
# a publisher sends 30 frames, a listener checks every encoding in f64. Env: KPE, PY10.
# Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 90 "$PY10" "$peers/dds_peer.py" listen 30 30 60 --frames 30 >"$log/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
# Once the node's and the listener's readers have matched.
KPE_PEER_READERS=2 timeout 60 "$PY10" "$peers/dds_peer.py" publish 30 10 >"$log/pub.out" 2>&1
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
