#!/bin/bash
# replay --publish ros2 --clock 20 at real time: a Cyclone subscriber receives /clock at
# about 20 Hz of wall time, at log times from the log's first to its last.
# Env: KPE, PY, DIR (scratch folder). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
. "$(dirname "$0")/wait_for.sh"
rm -f "$DIR/replay.done"
"$KPE" synth --out "$DIR/in.mcap" --frames 40 >/dev/null || exit 1
timeout 90 "$PY" "$peers/dds_peer.py" clock 60 "$DIR/in.mcap" "$DIR/replay.done" >"$DIR/peer.out" &
peer=$!
wait_for "the clock listener" 30 has_line "$DIR/peer.out" listening
# 40 frames at 10 Hz: 3.9 s of log time at --rate 1, after 8 s for discovery (see replay_ros2.sh).
"$KPE" replay "$DIR/in.mcap" --out "$DIR/out.mcap" --publish ros2 --rate 1 --delay 8 --clock 20
rrc=$?
touch "$DIR/replay.done"
wait $peer
prc=$?
cat "$DIR/peer.out"
echo "replay=$rrc peer=$prc"
[ $rrc -eq 0 ] && [ $prc -eq 0 ]
