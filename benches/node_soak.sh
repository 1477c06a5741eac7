#!/bin/bash
# The ROS 2 node soaked: a Cyclone DDS peer publishes 20-box frames at 30 Hz for SECONDS
# (default 600) in a private network namespace; a second peer counts the encodings. Prints
# the node's resident memory every 30 s and its final counts.
#   benches/node_soak.sh [SECONDS]
set -eu
root="$(cd "$(dirname "$0")/.." && pwd)"
export KPE="${KPE:-$root/target/release/kpe_node}" PY="${PY:-$root/target/tmp/python-peers/bin/python}" SECS="${1:-600}"
exec bash "$root/tests/scripts/netns.sh" bash -c '
set -u
peer="'"$root"'/tests/peers/dds_peer.py"
n=$((SECS * 30))
"$KPE" run --ros-args -p qos.input:=reliable >/dev/null 2>/tmp/kpe_soak_node.$$ &
node=$!
sleep 1
"$PY" "$peer" listen "$n" "$n" $((SECS + 120)) >/tmp/kpe_soak_listen.$$ &
listen=$!
sleep 1
"$PY" "$peer" publish "$n" 30 >/dev/null &
pub=$!
t=0
while kill -0 $pub 2>/dev/null; do
  echo "t=${t}s node VmRSS $(grep VmRSS /proc/$node/status | tr -s " " | cut -d" " -f2) KiB"
  sleep 30; t=$((t + 30))
done
wait $listen
kill -INT $node; wait $node
cat /tmp/kpe_soak_listen.$$ /tmp/kpe_soak_node.$$
rm -f /tmp/kpe_soak_listen.$$ /tmp/kpe_soak_node.$$
'
