#!/bin/bash
# A subscriber that reads slower than the node publishes (dds_peer.py slow: one encoding
# a second from a reader that holds five, so it stops acknowledging) next to a listener
# that requires every frame, once, in order, checked in f64. A Cyclone publisher sends
# 150 frames at 30 Hz. The node must not wait for the slow one: the listener gets all 150,
# the node publishes all 150, and what the slow one never got is counted. Env: KPE, PY;
# NODE_ARGS (more --ros-args for the node) and LISTEN (the listener's arguments, default
# every frame checked). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
# shellcheck disable=SC2086
"$KPE" run --ros-args -p qos.input:=reliable ${NODE_ARGS:-} >"$log/node.out" 2>"$log/node.err" &
node=$!
# The publisher logs when it sent each frame; the listener times each against it, and the
# slow one counts what it never read.
export KPE_SENT_LOG="$log/sent"
timeout 60 "$PY" "$peers/dds_peer.py" slow 20 >"$log/slow.out" 2>&1 &
slow=$!
timeout 60 "$PY" "$peers/dds_peer.py" listen ${LISTEN:-150 150 40 --frames 150} >"$log/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && grep -q listening "$log/slow.out" 2>/dev/null && break; sleep 0.1; done
sleep 2
KPE_PEER_READERS=2 timeout 60 "$PY" "$peers/dds_peer.py" publish 150 30 >"$log/pub.out" 2>&1
prc=$?
wait $listen
lrc=$?
wait $slow
src=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/pub.out" "$log/listen.out" "$log/slow.out"
grep -h 'kpe_node:' "$log/node.err"
echo "publisher=$prc listener=$lrc slow=$src node=$nrc (logs: $log)"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $src -eq 0 ] && [ $nrc -eq 0 ]
