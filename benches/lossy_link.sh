#!/bin/bash
# Frames delivered over a lossy loopback, RUNS times at LOSS %: tests/scripts/lossy_link.sh
# (node between two Cyclone 11 peers, 24 frames, nftables dropping LOSS % of UDP both ways)
# inside the private namespace. Prints one line per run and the total. Not in CI (minutes).
# usage: benches/lossy_link.sh RUNS LOSS [before]   ("before": the publisher leaves 0.5 s
# after its last frame and writes once any reader matched, as the test peer did before
# issue 18, instead of waiting for acknowledgements and for the node's readers)
set -u
cd "$(dirname "$0")/.."
runs=$1 loss=$2
[ "${3:-}" = before ] && export KPE_PEER_ACK_WAIT=0 KPE_PEER_READERS=1
export KPE="${KPE:-target/release/kpe_node}" PY="${PY:-target/tmp/python-peers/bin/python}"
total=0
for i in $(seq 1 "$runs"); do
  out=$(LOSS=$loss N=24 timeout 200 bash tests/scripts/netns.sh bash tests/scripts/lossy_link.sh 2>&1)
  got=$(echo "$out" | grep -o 'arrived [0-9]* encodings, [0-9]* distinct' | grep -o '[0-9]* distinct' | grep -o '[0-9]*' | head -1)
  node=$(echo "$out" | grep -o 'kpe_node: [0-9]* frames in' | grep -o '[0-9]*' | head -1)
  echo "run $i: ${got:-0} of 24 frames delivered (node received ${node:-0}); $(echo "$out" | grep -o 'datagrams dropped: [0-9]* (SPDP multicast: [0-9]*)')"
  total=$((total + ${got:-0}))
done
echo "loss $loss%${3:+ ($3)}: $total of $((24 * runs)) frames delivered over $runs runs"
