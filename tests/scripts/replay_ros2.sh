#!/bin/bash
# replay --publish both --publish-inputs: a Cyclone peer receives every encoding and every
# input message, and a shared-memory consumer (the Python example's, via check_shm.py) every
# frame, checked in f64. Env: KPE, PY, DIR (scratch folder). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
svc="kpe_test/replay_ros2/$$"
"$KPE" synth --out "$DIR/in.mcap" --frames 30 >/dev/null || exit 1
# The listener's clock runs from "listening" through the shared-memory consumer's start (up to
# 30 s under load), the 20 s delay and 6 s of playback, so it allows 150 s; it leaves as soon
# as everything has arrived.
timeout 200 "$PY" "$peers/dds_peer.py" listen 30 30 150 --inputs >"$DIR/peer.out" &
peer=$!
# Publishers start once the listener's readers exist (Python starts slowly under load).
for _ in $(seq 1 300); do grep -q listening "$DIR/peer.out" 2>/dev/null && break; sleep 0.1; done
timeout 120 "$PY" "$peers/check_shm.py" "$DIR/in.mcap" "$svc" 4 2 2 30 >"$DIR/shm.out" &
shm=$!
# The shared-memory subscriber says "ready" once it holds the service.
for _ in $(seq 1 300); do grep -q ready "$DIR/shm.out" 2>/dev/null && break; sleep 0.1; done
# --delay 20: with 2 s, the first camera info missed the listener in about half the runs, and
# once with 4 s while the other test binaries loaded both cores (discovery between the
# replay's new participant and Cyclone took longer; see issue 18); with 8 s one clean-clone
# CI run of 2026-12-16 lost one detection of 30 (volatile writers owe a reader that matched
# late nothing). The listener now says which detections it got.
"$KPE" replay "$DIR/in.mcap" --out "$DIR/out.mcap" --publish both --publish-inputs --rate 5 --delay 20 \
  --ros-args -p iceoryx2.service:="$svc" -p iceoryx2.buffer_size:=64 \
  -p mode:=both -p dense.height:=2 -p dense.width:=2
rrc=$?
wait $peer
prc=$?
wait $shm
src=$?
cat "$DIR/peer.out" "$DIR/shm.out"
echo "replay=$rrc peer=$prc shm=$src"
[ $rrc -eq 0 ] && [ $prc -eq 0 ] && [ $src -eq 0 ]
