#!/bin/bash
# A link that goes down mid-stream for OUTAGE s (default 5): nftables drops all UDP on
# loopback, then nothing. A Cyclone publisher sends FRAMES frames (default 150) at 10 Hz from
# before the outage to after it and logs when it sent each; the listener (dds_peer.py
# arrivals: each encoding checked in f64, none twice, in order) times every encoding against
# the outage and checks that every frame sent outside it arrived.
# - Plain: the node keeps its default best-effort inputs (sensor_data, as camera drivers
#   publish), so what was sent during the outage is lost, and counted. An outage longer than
#   the Cyclone peers' 10 s lease makes the node lose both participants, so frames resume
#   only once it has discovered them again.
# - SECURE=1: SROS2, Enforce, governance asking for authentication and encryption; the peers
#   are Cyclone 0.10 (PY is their Python) and the node takes its inputs reliably, so what the
#   outage took is repaired after it. Cyclone repairs a protected sample in DATA_FRAGs whose
#   payloads it encrypts fragment by fragment (RustDDS patch 0009). An outage past the
#   Cyclone peers' lease makes the node park their sessions (RustDDS patch 0013): they come
#   back with the keys they had, or, when their lease for the node expired too, they begin a
#   new handshake and the node authenticates them again.
# - RECORD=1: a second kpe_node process, `record` (its own enclave when secured), records
#   the node's encodings through the same outage; it must hold every encoding the listener
#   took from its own first recorded frame on (record_covers.py, run with PEERS_PY, a Python
#   with mcap-ros2-support).
# - WARM_UP=1: the publisher sends warm-up frames (stamped before the stream, not counted in
#   it) until the listener has taken an encoding, then the stream: a secured listener can
#   see the node's encodings writer before that writer has matched it, and the stream's
#   first frames would then not be owed to it. The node's frame counts include them.
# Env: KPE, PY; SECURE, OUTAGE, FRAMES, RECORD, WARM_UP, OUTPUT_DEPTH, PEERS_PY, DIR (logs and
# keystore; a new folder if unset).
# Run inside netns.sh.
set -u
here="$(dirname "$0")"
peers="$here/../peers"
. "$here/wait_for.sh"
log=${DIR:-$(mktemp -d)}
secure=${SECURE:-0} record=${RECORD:-0} warm=${WARM_UP:-0}
outage=${OUTAGE:-5} frames=${FRAMES:-150}
node_args=(run)
if [ "$secure" = 1 ]; then
    . "$here/cyclone010_uri.sh"
    bash "$here/make_keystore.sh" "$log/ks" /kpe_encoder /peer_pub /peer_listen /kpe_record || exit 1
    export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$log/ks"
    node_args=(run --ros-args -p qos.input:=reliable)
fi
# OUTPUT_DEPTH: the node's output history (qos.output_depth, default 30), and the recorder's
# subscription history (qos.input_depth). Reliable inputs bring the outage's frames in a
# burst after it; a history shorter than that burst replaces frames before slower
# subscribers have them (the node counts those it replaced unacknowledged).
if [ -n "${OUTPUT_DEPTH:-}" ]; then
    [ "$secure" = 1 ] || node_args+=(--ros-args)
    node_args+=(-p "qos.output_depth:=$OUTPUT_DEPTH")
fi
# Runs a peer's command, in its enclave when secured.
peer() {
    local enclave=$1
    shift
    if [ "$secure" = 1 ]; then
        CYCLONEDDS_URI="$(cyclone010_uri "$log/ks" "$enclave")" "$@"
    else
        "$@"
    fi
}
mono() { "$PY" -c 'import time; print(time.monotonic())'; }
nft add table inet kpe_down || exit 1
nft add chain inet kpe_down in '{ type filter hook input priority 0; }' || exit 1
"$KPE" "${node_args[@]}" >"$log/node.out" 2>"$log/node.err" &
node=$!
if [ "$record" = 1 ]; then
    rec_args=(record --out "$log/rec.mcap" --ros-args -p qos.input:=reliable)
    # The burst after the outage reaches the recorder too: its subscriptions keep as many.
    [ -n "${OUTPUT_DEPTH:-}" ] && rec_args+=(-p "qos.input_depth:=$OUTPUT_DEPTH")
    ROS_SECURITY_ENCLAVE_OVERRIDE=/kpe_record "$KPE" "${rec_args[@]}" >"$log/rec.out" 2>"$log/rec.err" &
    rec=$!
fi
# Secured peers spend a few seconds on the handshakes before the first frame.
listen_s=$((frames / 10 + 13 + 7 * secure + 10 * warm))
export KPE_SENT_LOG="$log/sent"
peer peer_listen env KPE_ARRIVED_LOG="$log/arrived" timeout $((listen_s + 45)) "$PY" "$peers/dds_peer.py" arrivals $listen_s "$log/outage" >"$log/listen.out" 2>&1 &
listen=$!
# The listener says "listening" once the node's encodings writer matched it.
for _ in $(seq 1 600); do grep -q listening "$log/listen.out" 2>/dev/null && break; sleep 0.1; done
grep -q listening "$log/listen.out" || { echo "the listener never matched the node's encodings writer"; cat "$log/listen.out"; kill -INT $node ${rec:-} 2>/dev/null; exit 1; }
# The publisher starts once the node's readers have matched (after any handshake).
warm_up=()
[ "$warm" = 1 ] && warm_up=(KPE_WARM_UP="$log/arrived")
peer peer_pub env KPE_PEER_READERS=1 "${warm_up[@]}" timeout $((listen_s + 45)) "$PY" "$peers/dds_peer.py" publish "$frames" 10 >"$log/pub.out" 2>&1 &
pub=$!
# The link goes down once 75 frames are out (7.5 s of the stream, after any handshake).
sent() { [ -f "$KPE_SENT_LOG" ] && wc -l <"$KPE_SENT_LOG" || echo 0; }
wait_for "75 frames sent" 90 eval '[ "$(sent)" -ge 75 ]'
down=$(mono)
nft add rule inet kpe_down in iifname lo meta l4proto udp counter drop
sleep "$outage"
nft flush chain inet kpe_down in
up=$(mono)
echo "$down $up" >"$log/outage"
wait $pub
prc=$?
wait $listen
lrc=$?
kill -INT $node
wait $node
nrc=$?
rrc=0
if [ "$record" = 1 ]; then
    kill -INT $rec
    wait $rec
    rrc=$?
    [ $rrc -eq 0 ] && { "${PEERS_PY:-$PY}" "$peers/record_covers.py" "$log/rec.mcap" "$log/arrived" || rrc=1; }
fi
nft delete table inet kpe_down
cat "$log/pub.out" "$log/listen.out"
grep -h 'kpe_node:' "$log/node.err"
echo "secure=$secure: publisher=$prc listener=$lrc node=$nrc record=$rrc (logs: $log)"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ] && [ $rrc -eq 0 ]
