#!/bin/bash
# SROS2 end to end, every participant RustDDS and secured (Enforce, one enclave each, the
# governance asking for authentication and encryption): `replay --publish ros2
# --publish-inputs` -> `run` -> `record`. The recording must hold an encoding of every
# calibrated frame (checked by check_replay.py in f64). Env: KPE, PY, DIR. Run inside netns.sh.
set -u
here="$(dirname "$0")"
peers="$here/../peers"
bash "$here/make_keystore.sh" "$DIR/ks" /kpe_encoder /kpe_replay /kpe_record || exit 1
"$PY" "$peers/make_inputs.py" "$DIR/in.mcap" >/dev/null || exit 1
export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$DIR/ks"
# exact: a frame pairs with the camera info of its own stamp (over DDS the detections can
# arrive first; the default, latest, would pair them with the previous one).
params=(-p mode:=both -p dense.height:=3 -p dense.width:=4 -p qos.input:=reliable -p camera_info_policy:=exact)
"$KPE" record --out "$DIR/rec.mcap" --ros-args "${params[@]}" >"$DIR/rec.out" 2>"$DIR/rec.err" &
rec=$!
"$KPE" run --ros-args "${params[@]}" >"$DIR/node.out" 2>"$DIR/node.err" &
node=$!
# The replay's own encodings go elsewhere, so the recording's /kpe/encodings are the node's.
ROS_SECURITY_ENCLAVE_OVERRIDE=/kpe_replay "$KPE" replay "$DIR/in.mcap" --out "$DIR/replayed.mcap" \
  --publish ros2 --publish-inputs --rate 4 --delay 8 \
  --ros-args "${params[@]}" -r /kpe/encodings:=/kpe/replayed >"$DIR/replay.out" 2>"$DIR/replay.err"
prc=$?
sleep 2
kill -INT $node
wait $node
nrc=$?
sleep 1
kill -INT $rec
wait $rec
rrc=$?
cat "$DIR/replay.out" "$DIR/replay.err" "$DIR/node.err" "$DIR/rec.out" "$DIR/rec.err"
echo "replay=$prc node=$nrc record=$rrc"
[ $prc -eq 0 ] && [ $nrc -eq 0 ] && [ $rrc -eq 0 ] || exit 1
"$PY" "$peers/check_replay.py" "$DIR/in.mcap" "$DIR/rec.mcap" 4 3 4
