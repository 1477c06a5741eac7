#!/bin/bash
# A link that goes down mid-stream for OUTAGE s (default 5): nftables drops all UDP on
# loopback, then nothing. The node keeps its default best-effort inputs (sensor_data, as
# camera drivers publish): what was sent during the outage is lost, and counted. A Cyclone
# publisher sends FRAMES frames (default 150) at 10 Hz from before the outage to after it;
# the listener (dds_peer.py arrivals) times every encoding against the outage. An outage
# longer than the Cyclone peers' 10 s lease makes the node lose both participants, so
# frames resume only once it has discovered them again. Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
mono() { "$PY" -c 'import time; print(time.monotonic())'; }
nft add table inet kpe_down || exit 1
nft add chain inet kpe_down in '{ type filter hook input priority 0; }' || exit 1
"$KPE" run >"$log/node.out" 2>"$log/node.err" &
node=$!
outage=${OUTAGE:-5} frames=${FRAMES:-150}
listen_s=$((frames / 10 + 13))
timeout $((listen_s + 30)) "$PY" "$peers/dds_peer.py" arrivals $listen_s "$log/outage" >"$log/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
KPE_PEER_READERS=1 timeout $((listen_s + 30)) "$PY" "$peers/dds_peer.py" publish "$frames" 10 >"$log/pub.out" 2>&1 &
pub=$!
sleep 8
down=$(mono)
nft add rule inet kpe_down in iifname lo meta l4proto udp counter drop
sleep "$outage"
nft flush chain inet kpe_down in
up=$(mono)
echo "$down $up" >"$log/outage"
wait $pub
prc=$?
wait $listen
lrc=$?
kill -INT $node
wait $node
nrc=$?
nft delete table inet kpe_down
cat "$log/pub.out" "$log/listen.out"
grep -h 'kpe_node:' "$log/node.err"
echo "publisher=$prc listener=$lrc node=$nrc (logs: $log)"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ]
