#!/bin/bash
# The node with a Fast DDS 2.9 peer (Debian's libfastrtps, the DDS of rmw_fastrtps_cpp,
# ROS 2's default RMW): fastdds_frames.py makes N frames as CDR, the C++ peer
# (fastdds_peer.cpp, built by the test) publishes them as ROS 2 topics and types and
# receives the encodings, fastdds_frames.py checks each in f64. Env: KPE, PY, PEER, N.
# Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$PY" "$peers/fastdds_frames.py" make "$N" "$log/frames.bin" || exit 1
# LOSS (default 0): nftables drops that % of UDP on loopback, both ways, throughout.
if [ "${LOSS:-0}" -gt 0 ]; then
  nft add table inet kpe_loss && nft add chain inet kpe_loss in '{ type filter hook input priority 0; }' &&
    nft add rule inet kpe_loss in iifname lo meta l4proto udp numgen random mod 100 lt "$LOSS" counter drop || exit 1
fi
# SNIFF=1: tests/peers/rtps_sniff.py records the RTPS traffic into the log folder.
[ -n "${SNIFF:-}" ] && { python3 "$peers/rtps_sniff.py" "$log/sniff.txt" 60 & sleep 0.5; }
RUST_LOG="${RUST_LOG:-off}" "$KPE" run --ros-args -p qos.input:=reliable -p camera_info_policy:=exact >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PEER" "$log/frames.bin" "$log/encodings.bin" "$N" 10 30 >"$log/peer.out" 2>&1
prc=$?
kill -INT $node
wait $node
nrc=$?
[ "${LOSS:-0}" -gt 0 ] && nft list chain inet kpe_loss in | grep -o 'packets [0-9]*' && nft delete table inet kpe_loss
echo "logs: $log"; cat "$log/peer.out"
grep -h 'kpe_node:' "$log/node.err"
"$PY" "$peers/fastdds_frames.py" check "$N" "$log/encodings.bin"
crc=$?
echo "peer=$prc check=$crc node=$nrc"
[ $prc -eq 0 ] && [ $crc -eq 0 ] && [ $nrc -eq 0 ]
