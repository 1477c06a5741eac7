#!/bin/bash
# DDS's own pace on this machine, for benches/node_load.sh (which runs it in its private
# network namespace): two Cyclone DDS processes (`ddsperf`) moving samples of BYTES bytes,
# reliable, keep-all, as fast as the publisher can (the median of the subscriber's per-second
# counts after the first second); then their ping-pong round trip at RATE Hz (BYTES both
# ways). With NODE_HZ, also that rate over Cyclone's.
#   benches/cyclone_pace.sh BYTES RATE SECS [NODE_HZ]
set -eu
bytes=$1 rate=$2 secs=$3 node=${4:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ddsperf -D $((secs + 3)) sub >"$out/sub" 2>&1 &
sub=$!
ddsperf -D $((secs + 2)) pub size "$bytes" >"$out/pub" 2>&1
wait $sub || true
# "[pid] T  size S total N lost L delta D ...": the counts of the whole seconds from T = 2 on.
cyclone=$(awk '$3 == "size" && $5 == "total" && $2 >= 2 { print $10 }' "$out/sub" | sed '$d' |
  sort -n | awk '{ v[NR] = $1 } END { print (NR ? v[int((NR + 1) / 2)] : 0) }')
ddsperf -D $((secs + 3)) pong >/dev/null 2>&1 &
pong=$!
ddsperf -D $((secs + 2)) ping "${rate}Hz" size "$bytes" >"$out/ping" 2>&1
wait $pong || true
# "[pid] T vm:P size S mean M min M 50% X 90% Y 99% Z ...": the median 50% and the worst 99%.
rtt=$(awk '$4 == "size" && $2 >= 2 { gsub("us", ""); print $11, $15 }' "$out/ping" | sort -n |
  awk '{ p50[NR] = $1; if ($2 > p99) p99 = $2 }
       END { if (NR) printf "%.0f %.0f", p50[int((NR + 1) / 2)], p99; else print "? ?" }')
set -- $rtt
echo "cyclone ddsperf: $cyclone samples/s of $bytes bytes; round trip at $rate Hz p50 $1 us, p99 $2 us"
if [ -n "$node" ] && [ "$cyclone" -gt 0 ]; then
  awk -v n="$node" -v c="$cyclone" \
    'BEGIN { printf "kpe_node / cyclone: %.2f (%d Hz over %d samples/s)\n", n / c, n, c }'
fi
