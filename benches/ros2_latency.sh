#!/bin/bash
# ROS 2 latency: detections published by a Cyclone DDS peer -> encodings received back, for
# 20 boxes sparse, against the same round trip through `kpe_bench relay` (decode, re-encode,
# publish; no KPE), measured in the same run, alternately. Runs in a private network
# namespace with loopback alone.
#
#   benches/ros2_latency.sh [N]     (after cargo build --release and one cargo test run, which makes the Python venv)
set -eu
root="$(cd "$(dirname "$0")/.." && pwd)"
export KPE="${KPE:-$root/target/release/kpe_node}" BENCH="${BENCH:-$root/target/release/kpe_bench}" PY="${PY:-$root/target/tmp/python-peers/bin/python}" N="${1:-500}"
exec bash "$root/tests/scripts/netns.sh" bash -c '
set -eu
peer="'"$root"'/tests/peers/dds_peer.py"
"$KPE" run --ros-args -p qos.input:=reliable >/dev/null 2>&1 &
node=$!
"$BENCH" relay >/dev/null 2>&1 &
relay=$!
sleep 1
for round in 1 2 3; do
  "$PY" "$peer" latency "$N" /kpe/encodings
  "$PY" "$peer" latency "$N" /relay/detections
done | tee /tmp/kpe_latency.$$
kill -INT $node $relay; wait
"$PY" - /tmp/kpe_latency.$$ <<"PY"
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
kpe = [(float(r[2]), float(r[4])) for r in rows if r[0] == "/kpe/encodings"]
rel = [(float(r[2]), float(r[4])) for r in rows if r[0] == "/relay/detections"]
added = [k[0] - r[0] for k, r in zip(kpe, rel)]
print("per round, p50 added by kpe_node (us):", " ".join(f"{a:.1f}" for a in added))
print(f"kpe_node adds {statistics.median(added):.1f} us at p50 (median of rounds; target <= 100)")
print(f"p99: kpe_node {statistics.median(k[1] for k in kpe):.1f} us, relay {statistics.median(r[1] for r in rel):.1f} us")
PY
rm -f /tmp/kpe_latency.$$
'
