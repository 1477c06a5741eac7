#!/bin/bash
# A secured robot whose link keeps dropping: SROS2 Enforce (authentication and encryption),
# a Cyclone DDS 0.10 peer (Debian's, as ROS 2 Humble ships) publishing 20-box frames at 10 Hz
# into the node and listening to its encodings, on one participant (two Cyclone 0.10
# participants would authenticate each other again after every outage, and Cyclone 0.10.2
# crashes now and then doing so: cyclonedds#1548). CYCLES times (default 10), once frames
# flow, the link goes down for OUTAGE s (default 20, past Cyclone's 10 s lease, so the node
# loses the peer each time) and comes back. Per cycle: how soon after recovery the first
# encoding of a frame sent after it arrived, and the node's resident memory. At the end:
# every encoding arrived once and in order, and every frame sent outside the outages (from
# the first one after each recovery that arrived on) arrived, but for those the node counts
# as replaced in its KEEP_LAST output by the burst of repaired inputs after an outage.
#   benches/secure_outages.sh [CYCLES] [OUTAGE]
# Needs what tests/security.rs provisions (the Cyclone 0.10 venv, nftables); runs in a
# private network namespace, as every DDS test does.
set -eu
root="$(cd "$(dirname "$0")/.." && pwd)"
export KPE="${KPE:-$root/target/release/kpe_node}" PY="${PY:-$root/target/tmp/python-cyclonedds-0.10/bin/python}"
export CYCLES="${1:-10}" OUTAGE="${2:-20}" ROOT="$root" LOG="${DIR:-$(mktemp -d)}"
exec bash "$root/tests/scripts/netns.sh" bash -c '
set -u
here="$ROOT/tests/scripts"
peers="$ROOT/tests/peers"
. "$here/cyclone010_uri.sh"
bash "$here/make_keystore.sh" "$LOG/ks" /kpe_encoder /peer_pub >/dev/null || exit 1
export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$LOG/ks"
mono() { "$PY" -c "import time; print(time.monotonic())"; }
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
# Waits until file $1 has more than $2 lines, or $3 s; false on timeout.
wait_lines() {
  local deadline=$(($(date +%s) + $3))
  while [ "$(lines "$1")" -le "$2" ]; do
    [ "$(date +%s)" -ge "$deadline" ] && return 1
    sleep 0.1
  done
}
# Prints how long after time $1 the first encoding of a frame sent after it arrived; false
# if none has yet.
resumed_after() {
  local f
  f=$(awk -v up="$1" "\$2 >= up { print \$1; exit }" "$LOG/sent")
  [ -n "$f" ] && awk -v f="$f" -v up="$1" "\$1 >= f { print \$2 - up; found = 1; exit } END { exit !found }" "$LOG/arrived"
}
nft add table inet kpe_cycles && nft add chain inet kpe_cycles in "{ type filter hook input priority 0; }" || exit 1
"$KPE" run --ros-args -p qos.input:=reliable >"$LOG/node.out" 2>"$LOG/node.err" &
node=$!
secs=$((CYCLES * (OUTAGE + 30) + 60))
frames=$((secs * 10))
# One Cyclone participant publishes the inputs and listens to the encodings (see
# dds_peer.py publish_and_listen).
CYCLONEDDS_URI="$(cyclone010_uri "$LOG/ks" peer_pub)" KPE_ARRIVED_LOG="$LOG/arrived" KPE_SENT_LOG="$LOG/sent" \
  KPE_PEER_READERS=1 "$PY" "$peers/dds_peer.py" publish_and_listen "$frames" 10 "$secs" "$LOG/outage" >"$LOG/pub.out" 2>&1 &
pub=$!
: >"$LOG/outages"
wait_lines "$LOG/arrived" 49 120 || { echo "no frames before the first outage"; exit 1; }
for c in $(seq 1 "$CYCLES"); do
  down=$(mono)
  nft add rule inet kpe_cycles in iifname lo meta l4proto udp drop
  sleep "$OUTAGE"
  nft flush chain inet kpe_cycles in
  up=$(mono)
  echo "$down $up" >>"$LOG/outages"
  echo "$down $up" >"$LOG/outage"
  # Resumed: an encoding of a frame sent after recovery arrived (repairs of older frames
  # may come first).
  deadline=$(($(date +%s) + 90))
  until first=$(resumed_after "$up"); do
    if ! kill -0 $pub 2>/dev/null; then
      wait $pub
      # Seen with Cyclone DDS 0.10.2: a crash in the timer heap of its handshake state machine
      # (cyclonedds#1548) while the two Cyclone peers authenticate each other again.
      echo "cycle $c: the Cyclone publisher died (exit status $?), see $LOG/pub.out"
      kill -INT $node; exit 1
    fi
    if [ "$(date +%s)" -ge "$deadline" ]; then
      echo "cycle $c: frames did not resume within 90 s"
      kill $pub 2>/dev/null; kill -INT $node; exit 1
    fi
    sleep 0.1
  done
  # A few seconds of stream between outages.
  n=$(lines "$LOG/arrived")
  wait_lines "$LOG/arrived" $((n + 30)) 30
  echo "cycle $c: outage ${OUTAGE} s, first new frame ${first} s after recovery, node VmRSS $(grep VmRSS /proc/$node/status | tr -s " " | cut -d" " -f2) KiB" | tee -a "$LOG/cycles"
done
kill $pub 2>/dev/null
wait $pub 2>/dev/null
kill -INT $node
wait $node
nrc=$?
nft delete table inet kpe_cycles
grep -h "kpe_node:" "$LOG/node.err"
"$PY" - "$LOG" <<"EOF"
import re, sys
log = sys.argv[1]
sent = [(int(i), float(t)) for i, t in (l.split() for l in open(f"{log}/sent"))]
arrived = [(int(i), float(t)) for i, t in (l.split() for l in open(f"{log}/arrived"))]
outages = [tuple(map(float, l.split())) for l in open(f"{log}/outages")]
node = open(f"{log}/node.err").read()
replaced = int(re.search(r"(\d+) frames replaced unacknowledged", node).group(1))
got = [i for i, _ in arrived]
assert len(set(got)) == len(got), "an encoding twice"
assert got == sorted(got), "out of order"
# Expected, as dds_peer.py arrivals counts it: every frame sent more than 50 ms before the
# first outage, and after each outage every frame sent from the first one sent after
# recovery that arrived on, until 50 ms before the next outage (or 1 s before the end).
end = sent[-1][1] - 1.0 if sent else 0
expected = [i for i, t in sent if t < outages[0][0] - 0.05]
for k, (_, up) in enumerate(outages):
    nxt = outages[k + 1][0] - 0.05 if k + 1 < len(outages) else end
    window = [i for i, t in sent if up <= t < nxt]
    resumed = next((i for i, t in arrived if t >= up and i in set(window)), None)
    assert resumed is not None, f"nothing sent after outage {k + 1} arrived"
    expected += [i for i in window if i >= resumed]
missing = sorted(set(expected) - set(got))
# The repaired inputs reach the node in a burst after each outage, and its KEEP_LAST output
# may replace a frame before every reader acknowledged it: those it counts.
assert len(missing) <= replaced, f"{len(missing)} frames missing, more than the {replaced} the node replaced: {missing[:20]}"
print(f"{len(sent)} frames sent, {len(got)} encodings arrived, once each, in order; of the {len(expected)} sent outside the outages (from each resumption on) {len(missing)} missing, within the {replaced} the node counted as replaced unacknowledged")
EOF
crc=$?
rss=$(awk "{ print \$(NF-1) }" "$LOG/cycles")
echo "node VmRSS over the cycles (KiB): $(echo $rss | tr "\n" " ")"
echo "node=$nrc check=$crc (logs: $LOG)"
[ $nrc -eq 0 ] && [ $crc -eq 0 ]
'
