#!/bin/bash
# Two Zenoh routers linked to each other (A on 7447, the node's default; B on 7448, which
# connects to A), kpe_node on A over rmw_zenoh's protocol, and the Zenoh peer on B.
# Env: KPE, PY, DEFS, MODE (frames | record | bad | lifecycle | outage | replay). Run inside
# netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
start_router() { "$PY" "$peers/zenoh_peer.py" router "$@" >>"$log/routers.out" 2>&1 & }
start_router tcp/127.0.0.1:7447
ra=$!
start_router tcp/127.0.0.1:7448 tcp/127.0.0.1:7447
rb=$!
export RMW_IMPLEMENTATION=rmw_zenoh_cpp ZENOH_ROUTER_CHECK_ATTEMPTS=5
if [ "$MODE" = replay ]; then
  # replay --publish ros2 on Zenoh, once the listener has subscribed.
  "$KPE" synth --out "$log/in.mcap" --frames 30 >/dev/null || exit 1
  timeout 120 "$PY" "$peers/zenoh_peer.py" listen tcp/127.0.0.1:7448 "$DEFS" 30 "$log/ready" &
  peer=$!
  for _ in $(seq 1 300); do [ -e "$log/ready" ] && break; sleep 0.1; done
  "$KPE" replay "$log/in.mcap" --out "$log/out.mcap" --publish ros2 --rate 5 --delay 2 >"$log/node.out" 2>"$log/node.err"
  nrc=$?
  wait $peer
  rc=$?
  kill -KILL $ra $rb 2>/dev/null
  wait $ra $rb 2>/dev/null
  echo "peer=$rc replay=$nrc"
  cat "$log/node.out" "$log/node.err"
  [ $rc -eq 0 ] && [ $nrc -eq 0 ]
  exit
fi
node_args=(run)
[ "$MODE" = lifecycle ] && node_args+=(--lifecycle)
"$KPE" "${node_args[@]}" >"$log/node.out" 2>"$log/node.err" &
node=$!
if [ "$MODE" = record ]; then
  "$KPE" record --out "$log/rec.mcap" >"$log/rec.out" 2>"$log/rec.err" &
  rec=$!
fi
peer_args=("$MODE" tcp/127.0.0.1:7448 "$DEFS")
case "$MODE" in
  frames) peer_args+=(30) ;;
  record) peer_args=(frames tcp/127.0.0.1:7448 "$DEFS" 30 2) ;;
  outage) peer_args+=("$log/marks") ;;
esac
timeout 120 "$PY" "$peers/zenoh_peer.py" "${peer_args[@]}" &
peer=$!
if [ "$MODE" = outage ]; then
  # Frames flow for 3 s, router A is gone for 5 s, then 4 s more after it is back.
  sleep 3
  kill -KILL $ra; wait $ra 2>/dev/null
  echo "router A down" >&2
  sleep 5
  start_router tcp/127.0.0.1:7447
  ra=$!
  echo "up $(date +%s.%N)" >"$log/marks"
  sleep 4
  echo stop >"$log/marks"
fi
wait $peer
rc=$?
kill -INT $node
wait $node
nrc=$?
if [ "$MODE" = record ]; then
  # The node's last encodings reach the recorder before it stops: its SIGINT comes after the
  # node has exited (the node lingers 500 ms for delivery).
  kill -INT $rec
  wait $rec || nrc=$?
  cat "$log/rec.err"
  "$PY" "$peers/check_record.py" "$log/rec.mcap" || rc=1
fi
kill -KILL $ra $rb 2>/dev/null
wait $ra $rb 2>/dev/null
echo "peer=$rc node=$nrc"
cat "$log/node.err"
[ $rc -ne 0 ] && cat "$log/routers.out"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
