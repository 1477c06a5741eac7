<!-- Starts kpe_node for one camera namespace with a parameter file:
     ros2 launch launch-configs/kpe_node.launch.xml camera:=front params_file:=/abs/path/arctic_egocentric.yaml
     The camera's image_raw, camera_info and detections are remapped onto the node's inputs;
     the output is /<camera>/kpe/encodings. kpe_node must be on PATH (see the README). -->
<launch>
  <arg name="camera" default="camera"/>
  <arg name="params_file" default="$(dirname)/params/default.yaml"/>
  <arg name="node_name" default="kpe_encoder"/>
  <arg name="kpe_node" default="kpe_node"/>
  <executable output="screen"
    cmd="$(var kpe_node) run --ros-args --params-file $(var params_file) -r __node:=$(var node_name) -r /camera/image_raw:=/$(var camera)/image_raw -r /camera/camera_info:=/$(var camera)/camera_info -r /detections:=/$(var camera)/detections -r /kpe/encodings:=/$(var camera)/kpe/encodings"/>
</launch>
