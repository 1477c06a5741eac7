#!/bin/bash
# kpe_node run on DDS, and a Cyclone peer reading its endpoints' USER_DATA. Env: KPE, PY,
# TOPICS (the DDS topic names to read). Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
"$KPE" run >"$log/node.out" 2>"$log/node.err" &
node=$!
# shellcheck disable=SC2086 # TOPICS is a list
timeout 60 "$PY" "$peers/typehash_dds_peer.py" $TOPICS
rc=$?
kill -INT $node
wait $node
[ $rc -ne 0 ] && cat "$log/node.err"
exit $rc
