#!/bin/bash
# kpe_node's parameter or lifecycle services called by the Fast DDS 2.9 peer as
# rmw_fastrtps_cpp calls them: each request carries a related sample identity, and each
# reply must name the request's own identity (fastdds_peer_services.hpp). The node runs in
# rmw_fastrtps_cpp's layout. Env: KPE, PY, PEER, WHICH (params|lifecycle). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$PY" "$peers/fastdds_services.py" make "$WHICH" "$log/requests.bin" || exit 1
args=()
[ "$WHICH" = lifecycle ] && args=(--lifecycle)
RMW_IMPLEMENTATION=rmw_fastrtps_cpp "$KPE" run "${args[@]}" >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PEER" services "$log/requests.bin" "$log/replies.bin" 60 >"$log/peer.out" 2>&1
prc=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/peer.out"
"$PY" "$peers/fastdds_services.py" check "$WHICH" "$log/replies.bin"
crc=$?
echo "peer=$prc check=$crc node=$nrc"
[ $prc -ne 0 ] && cat "$log/node.err"
[ $prc -eq 0 ] && [ $crc -eq 0 ] && [ $nrc -eq 0 ]
