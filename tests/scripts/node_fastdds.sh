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
"$KPE" run --ros-args -p qos.input:=reliable -p camera_info_policy:=exact >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PEER" "$log/frames.bin" "$log/encodings.bin" "$N" 10 30 >"$log/peer.out" 2>&1
prc=$?
kill -INT $node
wait $node
nrc=$?
cat "$log/peer.out"
grep -h 'kpe_node:' "$log/node.err"
"$PY" "$peers/fastdds_frames.py" check "$N" "$log/encodings.bin"
crc=$?
echo "peer=$prc check=$crc node=$nrc"
[ $prc -eq 0 ] && [ $crc -eq 0 ] && [ $nrc -eq 0 ]
