#!/bin/bash
# replay --publish both --publish-inputs: a Cyclone peer receives every encoding and every
# input message. Env: KPE, PY, DIR (scratch folder). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
"$KPE" synth --out "$DIR/in.mcap" --frames 30 >/dev/null || exit 1
timeout 90 "$PY" "$peers/dds_peer.py" listen 30 30 60 >"$DIR/peer.out" &
peer=$!
"$KPE" replay "$DIR/in.mcap" --out "$DIR/out.mcap" --publish both --publish-inputs --rate 5 --delay 2 \
  --ros-args -p iceoryx2.service:="kpe_test/replay_ros2/$$"
rrc=$?
wait $peer
prc=$?
cat "$DIR/peer.out"
echo "replay=$rrc peer=$prc"
[ $rrc -eq 0 ] && [ $prc -eq 0 ]
