#!/bin/bash
# record killed with SIGKILL mid-stream: the file is readable up to its last complete chunk.
# Env: KPE, PY, OUT. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
. "$(dirname "$0")/wait_for.sh"
log=$(mktemp -d)
"$KPE" record --out "$OUT" --ros-args -p qos.input:=reliable >"$log/rec.out" 2>"$log/rec.err" &
rec=$!
# The publisher starts once the recorder's readers have matched, and logs each frame; the
# recorder is killed once 200 of the 400 are out and its file has grown past its first chunk.
export KPE_SENT_LOG="$log/sent"
timeout 60 "$PY" "$peers/dds_peer.py" publish 400 100 >"$log/peer.out" &
peer=$!
sent() { [ -f "$KPE_SENT_LOG" ] && wc -l <"$KPE_SENT_LOG" || echo 0; }
size() { stat -c %s "$OUT" 2>/dev/null || echo 0; }
wait_for "200 frames sent and a first chunk written" 60 eval '[ "$(sent)" -ge 200 ] && [ "$(size)" -gt 65536 ]'
echo "SIGKILL to the recorder after $(sent) frames sent, its file at $(size) bytes"
kill -KILL $rec
wait $rec
echo "record exit $?"
wait $peer
echo "peer exit $?"
cat "$log/peer.out"
