#!/bin/bash
# A secured link that goes down for 5 s mid-stream (SROS2, Enforce; governance asking for
# authentication and encryption): a secured Cyclone 0.10 publisher sends 150 frames at
# 10 Hz to the secured node, which takes them reliably, and a secured Cyclone 0.10 listener
# times every encoding against the outage (dds_peer.py arrivals: each checked in f64, none
# twice, in order). What the outage took is repaired after it. Cyclone repairs a protected
# sample in DATA_FRAGs whose payloads it encrypts fragment by fragment (RustDDS patch 12).
# Env: KPE, PY10, DIR. Run inside netns.sh.
set -u
here="$(dirname "$0")"
peers="$here/../peers"
. "$here/cyclone010_uri.sh"
bash "$here/make_keystore.sh" "$DIR/ks" /kpe_encoder /peer_pub /peer_listen || exit 1
export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$DIR/ks"
mono() { "$PY10" -c 'import time; print(time.monotonic())'; }
nft add table inet kpe_down || exit 1
nft add chain inet kpe_down in '{ type filter hook input priority 0; }' || exit 1
"$KPE" run --ros-args -p qos.input:=reliable >"$DIR/node.out" 2>"$DIR/node.err" &
node=$!
CYCLONEDDS_URI="$(cyclone010_uri "$DIR/ks" peer_listen)" timeout 80 "$PY10" "$peers/dds_peer.py" arrivals 35 "$DIR/outage" >"$DIR/listen.out" 2>&1 &
listen=$!
for _ in $(seq 1 300); do grep -q listening "$DIR/listen.out" 2>/dev/null && break; sleep 0.1; done
# The publisher starts once the node's readers have matched (after the handshake).
CYCLONEDDS_URI="$(cyclone010_uri "$DIR/ks" peer_pub)" KPE_PEER_READERS=1 timeout 80 "$PY10" "$peers/dds_peer.py" publish 150 10 >"$DIR/pub.out" 2>&1 &
pub=$!
sleep 8
down=$(mono)
nft add rule inet kpe_down in iifname lo meta l4proto udp counter drop
sleep 5
nft flush chain inet kpe_down in
up=$(mono)
echo "$down $up" >"$DIR/outage"
wait $pub
prc=$?
wait $listen
lrc=$?
kill -INT $node
wait $node
nrc=$?
nft delete table inet kpe_down
cat "$DIR/pub.out" "$DIR/listen.out"
grep -h 'kpe_node:' "$DIR/node.err"
echo "secured: publisher=$prc listener=$lrc node=$nrc"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ]
