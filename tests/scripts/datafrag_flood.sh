#!/bin/bash
# Hostile DATA_FRAG: while a Cyclone peer streams frames to the node, forged writers send the
# node first fragments of samples declaring 4 GiB (1000 writers), then 200 MiB (under the
# per-sample limit, so the shared budget is what holds), from the publisher's 10th frame on
# while it streams. The node's peak resident and virtual sizes (VmHWM, VmPeak: reserved but
# untouched memory shows in the latter) are read against idle, its count of refused samples
# from its exit line, and every frame the peer sent must still be encoded and received by a
# listener. Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
# One malloc arena: glibc reserves 64 MiB of address space for each new per-thread arena
# (untouched, PROT_NONE), which showed in VmPeak as +64 MiB in one CI run; the virtual size
# checked here is what the DDS stack reserves, not the allocator's arenas.
MALLOC_ARENA_MAX=1 "$KPE" run --ros-args -p qos.input:=reliable >"$log/node.out" 2>"$log/node.err" &
node=$!
timeout 120 "$PY" "$peers/dds_peer.py" listen 60 60 60 --frames 60 >"$log/listen.out" &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
sleep 2
kb() { awk -v k="$1:" '$1 == k { print $2 }' "/proc/$node/status"; }
idle=$(kb VmRSS)
idle_size=$(kb VmSize)
export KPE_SENT_LOG="$log/sent"
timeout 120 "$PY" "$peers/dds_peer.py" publish 60 6 >"$log/peer.out" &
peer=$!
# The flood starts once frames flow (the publisher has sent 10 of its 60) and must end
# while they still do.
sent() { [ -f "$KPE_SENT_LOG" ] && wc -l <"$KPE_SENT_LOG" || echo 0; }
for _ in $(seq 1 600); do [ "$(sent)" -ge 10 ] && break; sleep 0.05; done
from=$(sent)
"$PY" "$peers/datafrag_flood.py" 1000 4294967295
"$PY" "$peers/datafrag_flood.py" 1000 209715200
"$PY" "$peers/datafrag_flood.py" 100 4294967295 5
echo "flood from frame $from to frame $(sent) of 60"
wait $peer
prc=$?
wait $listen
lrc=$?
peak=$(kb VmHWM)
peak_size=$(kb VmPeak)
kill -INT $node
wait $node
nrc=$?
cat "$log/node.err" "$log/peer.out" "$log/listen.out"
echo "rss idle ${idle} KiB peak ${peak} KiB; size idle ${idle_size} KiB peak ${peak_size} KiB"
echo "node=$nrc peer=$prc listen=$lrc"
[ $nrc -eq 0 ] && [ $prc -eq 0 ] && [ $lrc -eq 0 ]
