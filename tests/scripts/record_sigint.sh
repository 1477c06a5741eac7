#!/bin/bash
# Cyclone publishes; kpe_node run encodes; kpe_node record writes everything. The node gets
# SIGINT mid-stream: every frame it received must still be encoded and published, and the
# recording (read back by rosbags) must hold each message the peer sent and each encoding.
# Env: KPE, PY, OUT (the .mcap to write). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
. "$(dirname "$0")/wait_for.sh"
log=$(mktemp -d)
"$KPE" record --out "$OUT" --ros-args -p qos.input:=reliable >"$log/rec.out" 2>"$log/rec.err" &
rec=$!
"$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
# An independent count of what the node publishes: frames 0..k-1, once each, checked in f64.
timeout 120 "$PY" "$peers/dds_peer.py" listen 150 150 15 --frames -1 >"$log/listen.out" &
listen=$!
wait_for "the listener" 30 has_line "$log/listen.out" listening
# The publisher waits for its readers (node, recorder, listener) before its first frame, and
# logs each frame it sends; the node gets SIGINT once 75 of the 150 are out.
export KPE_SENT_LOG="$log/sent"
KPE_PEER_READERS=3 timeout 120 "$PY" "$peers/dds_peer.py" publish 150 60 >"$log/peer.out" &
peer=$!
sent() { [ -f "$KPE_SENT_LOG" ] && wc -l <"$KPE_SENT_LOG" || echo 0; }
wait_for "75 frames sent" 60 eval '[ "$(sent)" -ge 75 ]'
echo "SIGINT to the node after $(sent) frames sent"
kill -INT $node
wait $node
nrc=$?
wait $peer
prc=$?
wait $listen
lrc=$?
# The listener has waited out its 15 s on the same topics: the recorder, subscribed like it,
# has had what there was to get.
kill -INT $rec
wait $rec
rrc=$?
cat "$log/node.err" "$log/rec.out" "$log/rec.err" "$log/peer.out" "$log/listen.out"
echo "node=$nrc peer=$prc listen=$lrc record=$rrc"
[ $nrc -eq 0 ] && [ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $rrc -eq 0 ]
