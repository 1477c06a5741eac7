#!/bin/bash
# A lossy link: nftables drops LOSS % of all UDP datagrams on loopback, both directions
# (every datagram crosses lo's input hook), from before the Cyclone publisher starts, so
# discovery, data and repairs all suffer it. The publisher sends N frames at 4 Hz and stays
# until they are acknowledged; the listener requires every encoding, once, in order, each
# checked in f64 (dds_peer.py listen --frames). Env: KPE, PY, LOSS, N. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
nft add table inet kpe_loss || exit 1
nft add chain inet kpe_loss in '{ type filter hook input priority 0; }' || exit 1
RUST_LOG="${RUST_LOG:-off}" "$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 150 "$PY" "$peers/dds_peer.py" listen "$N" "$N" 120 --frames "$N" >"$log/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
sleep 2
# Discovery announcements to the domain's multicast port (7400 for domain 0) get a rule,
# and so a count, of their own; everything else UDP the second one.
nft add rule inet kpe_loss in iifname lo udp dport 7400 numgen random mod 100 lt "$LOSS" counter drop
nft add rule inet kpe_loss in iifname lo meta l4proto udp numgen random mod 100 lt "$LOSS" counter drop
# The listener subscribes to the inputs too: the publisher waits for both readers.
KPE_PEER_READERS="${KPE_PEER_READERS:-2}" KPE_PEER_ACK_WAIT="${KPE_PEER_ACK_WAIT:-1}" timeout 150 "$PY" "$peers/dds_peer.py" publish "$N" 4 >"$log/pub.out" 2>&1
prc=$?
wait $listen
lrc=$?
counts=$(nft list chain inet kpe_loss in | grep -o 'packets [0-9]*' | grep -o '[0-9]*')
spdp=$(echo "$counts" | sed -n 1p)
dropped=$(echo "$counts" | awk '{s += $1} END {print s}')
nft delete table inet kpe_loss
kill -INT $node
wait $node
nrc=$?
cat "$log/pub.out" "$log/listen.out"
grep -h 'kpe_node:' "$log/node.err"
echo "loss ${LOSS}%: datagrams dropped: $dropped (SPDP multicast: $spdp)"
echo "publisher=$prc listener=$lrc node=$nrc (logs: $log)"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ]
