#!/bin/bash
# SROS2 with a peer that is not RustDDS: Cyclone DDS 0.10 from Debian (its security plugins),
# driven by dds_peer.py on the 0.10 Python binding ($PY10). All secured from one keystore
# (Enforce; governance asking for authentication and encryption): a Cyclone publisher sends
# 20 frames to the node; a Cyclone listener receives the encodings, each checked in f64; a
# secured kpe_node record keeps everything. Then, on the same domain, an unsecured Cyclone
# participant and one whose certificate comes from another CA: the node encodes none of
# their detections and they receive nothing. A sniffer on loopback looks for a marker the
# secured publisher puts in every detection (and the unsecured one, as a control). Env: KPE,
# PY10, PY (for the sniffer), DIR. Run inside netns.sh.
set -u
here="$(dirname "$0")"
peers="$here/../peers"
. "$here/wait_for.sh"
bash "$here/make_keystore.sh" "$DIR/ks" /kpe_encoder /kpe_record /peer_pub /peer_listen || exit 1
bash "$here/make_keystore.sh" "$DIR/rogue" /peer_pub /peer_listen || exit 1
. "$here/cyclone010_uri.sh"
export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$DIR/ks"
"$KPE" record --out "$DIR/rec.mcap" --ros-args -p qos.input:=reliable >"$DIR/rec.out" 2>"$DIR/rec.err" &
rec=$!
"$KPE" run --ros-args -p qos.input:=reliable >"$DIR/node.out" 2>"$DIR/node.err" &
node=$!
# The listener says "listening" once the node's diagnostics reach it (secured matching).
KPE_PEER_WAIT_NODE=1 CYCLONEDDS_URI="$(cyclone010_uri "$DIR/ks" peer_listen)" timeout 150 "$PY10" "$peers/dds_peer.py" listen 20 20 60 --frames 20 >"$DIR/listen.out" 2>&1 &
listen=$!
wait_for "the secured listener" 90 has_line "$DIR/listen.out" listening
# The publisher starts once the node, the recorder and the listener have matched its writers
# (with security, that is after each handshake; it once took longer than 5 s under load).
marker="kpe-plaintext-marker-$$"
"$PY" "$peers/rtps_sniff.py" "$DIR/sniff.txt" 120 "$marker" >"$DIR/sniff.out" &
sniff=$!
KPE_MARKER="$marker" KPE_PEER_READERS=3 CYCLONEDDS_URI="$(cyclone010_uri "$DIR/ks" peer_pub)" timeout 90 "$PY10" "$peers/dds_peer.py" publish 20 4 >"$DIR/pub.out" 2>&1
prc=$?
wait $listen
lrc=$?
kill -TERM $sniff; wait $sniff
echo "secured $(cat "$DIR/sniff.out")"
echo "secured: publisher=$prc listener=$lrc"
cat "$DIR/pub.out" "$DIR/listen.out"
# Outsiders: detections from frame 100 on, so any encoding of theirs would be seen.
for who in unsecured rogue; do
  if [ $who = unsecured ]; then u="<CycloneDDS/>"; else u="$(cyclone010_uri "$DIR/rogue" peer_listen)"; fi
  CYCLONEDDS_URI="$u" timeout 60 "$PY10" "$peers/dds_peer.py" listen 1 1 12 >"$DIR/$who.listen" 2>&1 &
  l=$!
  wait_for "the $who listener" 30 has_line "$DIR/$who.listen" listening
  if [ $who = rogue ]; then u="$(cyclone010_uri "$DIR/rogue" peer_pub)"; fi
  "$PY" "$peers/rtps_sniff.py" "$DIR/sniff.$who.txt" 60 "$marker" >"$DIR/sniff.$who.out" &
  sniff=$!
  KPE_MARKER="$marker" CYCLONEDDS_URI="$u" timeout 30 "$PY10" "$peers/dds_peer.py" publish 10 4 --from 100 >"$DIR/$who.pub" 2>&1
  wait $l
  kill -TERM $sniff; wait $sniff
  echo "$who $(cat "$DIR/sniff.$who.out")"
  echo "$who: $(grep -m1 "^received " "$DIR/$who.listen")"
done
# Nothing more is expected: the outsiders' listeners waited 12 s for an encoding of theirs.
kill -INT $node
wait $node
nrc=$?
# The node lingered 500 ms for delivery before it exited: the recorder has its last frames.
kill -INT $rec
wait $rec
rrc=$?
grep -h "kpe_node:" "$DIR/node.out" "$DIR/node.err"; cat "$DIR/rec.out"
echo "node=$nrc record=$rrc"
[ $prc -eq 0 ] && [ $lrc -eq 0 ] && [ $nrc -eq 0 ] && [ $rrc -eq 0 ]
