#!/bin/bash
# Forged DATA_FRAGs against a secured node (governance with RTPS protection): addressed to its
# subscriptions, they come from no authenticated participant and are dropped before any
# reader sees them, so not one reaches the fragment assembler. RUST_LOG=rustdds=warn shows
# both: RustDDS's line for each dropped message, and the patch's line for each refused
# fragmented sample (there must be none). Env: KPE, PY, DIR. Run inside netns.sh.
set -u
here="$(dirname "$0")"
bash "$here/make_keystore.sh" "$DIR/ks" /kpe_encoder || exit 1
ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$DIR/ks" \
  RUST_LOG=${RUST_LOG:-rustdds=warn} "$KPE" run >"$DIR/node.out" 2>"$DIR/node.err" &
node=$!
sleep 3
"$PY" "$here/../peers/datafrag_flood.py" 100 4294967295 1 user
sleep 1
kill -INT $node
wait $node
nrc=$?
echo "dropped unprotected: $(grep -c -E 'unprotected message containing a writer submessage|No reader with unprotected submessages' "$DIR/node.err")"
echo "refused fragmented: $(grep -c 'Refused a fragmented sample' "$DIR/node.err")"
grep -h 'kpe_node:' "$DIR/node.err"
echo "node=$nrc"
[ $nrc -eq 0 ]
