#!/bin/bash
# kpe_node record takes image_transport's compressed topic: a Cyclone peer publishes JPEG and
# PNG images, the recorder writes them. Env: KPE, PY, OUT (the .mcap), SENT (a folder for the
# peer's CDR). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" record --out "$OUT" --ros-args -p qos.input:=reliable >"$log/rec.out" 2>"$log/rec.err" &
rec=$!
# The peer waits for the recorder's subscription and for its acknowledgements.
timeout 90 "$PY" "$peers/compressed_record_peer.py" send "$SENT" 6
prc=$?
kill -INT $rec
wait $rec
rrc=$?
cat "$log/rec.out" "$log/rec.err"
echo "peer=$prc record=$rrc"
[ $prc -eq 0 ] && [ $rrc -eq 0 ]
