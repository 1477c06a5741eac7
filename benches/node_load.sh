#!/bin/bash
# The node under load: the highest frame rate one kpe_node sustains without losing a frame,
# with BOXES boxes a frame (sparse plus dense 16 x 16, L = 4) from a Cyclone DDS peer over
# loopback, and the latency p50/p99 at half that rate; the same for `kpe_bench relay`
# answering with a reply of the same size built once (decode + publish, no encoding), in the
# same run; the peer reads only each reply's stamp (the node tests check content), so its
# own decoding is not the limit. Runs in a private network namespace with loopback alone.
#
#   benches/node_load.sh [BOXES] [SECS]   (defaults 100 and 3; after cargo build --release
#                                          and one cargo test run, which makes the Python venv)
#
# A rate "holds" when every frame sent got its reply and the p99 latency stayed under
# P99_MAX_US (default 200 000: a backlog that grows through the run fails it, even when it
# drains in the 3 s the peer waits at the end). The search doubles from 5 Hz until a
# rate fails, then bisects four times. The peer is Python: "sent_at" in each line is the rate
# it really sent at, and when it falls short of the asked rate the peer, not the node, is the
# limit (the relay's figure shows where that is).
#
# Then DDS's own pace on this machine, in the same run: two Cyclone DDS processes (`ddsperf`
# from Debian's cyclonedds-tools, installed if missing) moving samples of the node's reply
# size, reliable, keep-all, as fast as the publisher can (the median of the subscriber's
# per-second counts after the first second), and their round trip at the node's half rate
# (ping-pong: that size both ways, so more than a kpe_node round trip carries). The last line
# is the node's sustained rate over Cyclone's.
set -eu
root="$(cd "$(dirname "$0")/.." && pwd)"
command -v ddsperf >/dev/null || apt-get install -y -qq cyclonedds-tools >/dev/null
export KPE="${KPE:-$root/target/release/kpe_node}" BENCH="${BENCH:-$root/target/release/kpe_bench}"
export PY="${PY:-$root/target/tmp/python-peers/bin/python}" BOXES="${1:-100}" SECS="${2:-3}"
export PEER="$root/tests/peers/dds_peer.py" P99_MAX_US="${P99_MAX_US:-200000}" ROOT="$root"
exec bash "$root/tests/scripts/netns.sh" bash -c '
set -eu
holds() {  # topic rate -> 0 when every frame came back; prints the peer line
  line=$("$PY" "$PEER" load "$1" "$BOXES" "$2" "$SECS")
  echo "  $line" >&2
  set -- $line
  [ "$8" = "${10}" ] && [[ ${14} =~ ^[0-9]+$ ]] && [ "${14}" -le "$P99_MAX_US" ]
}
search() {  # topic -> highest rate that holds
  local good=0 bad r=5
  while holds "$1" $r; do good=$r; r=$((r * 2)); [ $r -gt 5000 ] && break; done
  bad=$r
  for _ in 1 2 3 4; do
    [ $((bad - good)) -le 1 ] && break
    mid=$(((good + bad) / 2))
    if holds "$1" $mid; then good=$mid; else bad=$mid; fi
  done
  echo $good
}
measure() {  # name topic command... : one process at a time, so the two never share the cores
  local name=$1 topic=$2; shift 2
  "$@" >/dev/null 2>&1 &
  local pid=$!
  sleep 1
  max=$(search $topic)
  half=$((max / 2)); [ $half -lt 1 ] && half=1
  set -- $("$PY" "$PEER" load $topic "$BOXES" $half 5)
  echo "$name: sustains $max Hz with $BOXES boxes; at $half Hz latency p50 ${12} us, p99 ${14} us (sent $8, got ${10}; the peer sent at ${16} Hz; replies of ${18} bytes)"
  kill -INT $pid; wait $pid || true
  [ "$name" = kpe_node ] && node_max=$max node_bytes=${18}
  return 0
}
measure kpe_node /kpe/encodings "$KPE" run --ros-args -p qos.input:=reliable -p mode:=both -p dense.height:=16 -p dense.width:=16
measure relay /relay/detections "$BENCH" relay --rois "$BOXES" --dense 16 16
half=$((node_max / 2)); [ $half -lt 1 ] && half=1
bash "$ROOT/benches/cyclone_pace.sh" "$node_bytes" $half "$SECS" "$node_max"
'
