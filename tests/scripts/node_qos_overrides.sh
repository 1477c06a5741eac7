#!/bin/bash
# kpe_node run with rclcpp QoS overrides in a parameter file, against a Cyclone peer whose
# camera info is latched before the node starts. Env: KPE, PY. Run inside netns.sh.
set -u
peers="$(dirname "$0")/../peers"
log=$(mktemp -d)
cat >"$log/params.yaml" <<'YAML'
/**:
  ros__parameters:
    qos_overrides:
      /camera/camera_info:
        subscription:
          reliability: reliable
          durability: transient_local
YAML
mkfifo "$log/ready"
timeout 120 "$PY" "$peers/qos_override_peer.py" "$log/ready" 10 &
peer=$!
# The node starts once the latched sample is written: the peer says so through the FIFO
# (read returns at its line, or at end of file if the peer died first).
read -r _ <"$log/ready"
"$KPE" run --params-file "$log/params.yaml" >"$log/node.out" 2>"$log/node.err" &
node=$!
wait $peer
rc=$?
kill -INT $node
wait $node
nrc=$?
echo "peer=$rc node=$nrc"
[ $rc -ne 0 ] && cat "$log/node.err"
[ $rc -eq 0 ] && [ $nrc -eq 0 ]
