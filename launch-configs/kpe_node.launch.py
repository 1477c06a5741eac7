"""Starts kpe_node for one camera namespace with a parameter file.

    ros2 launch launch-configs/kpe_node.launch.py camera:=front params_file:=launch-configs/params/kitti_cubercnn.yaml

The camera's topics /<camera>/image_raw, /<camera>/camera_info and /<camera>/detections are
remapped onto the node's inputs; the output is /<camera>/kpe/encodings. `kpe_node` must be on
PATH (cargo install --path .) or given with kpe_node:=/path/to/kpe_node.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))


def generate_launch_description():
    camera = LaunchConfiguration("camera")
    params = LaunchConfiguration("params_file")
    node_name = LaunchConfiguration("node_name")
    return LaunchDescription([
        DeclareLaunchArgument("camera", default_value="camera"),
        DeclareLaunchArgument("params_file", default_value=os.path.join(HERE, "params", "default.yaml")),
        DeclareLaunchArgument("node_name", default_value="kpe_encoder"),
        DeclareLaunchArgument("kpe_node", default_value="kpe_node"),
        ExecuteProcess(
            cmd=[
                LaunchConfiguration("kpe_node"), "run", "--ros-args",
                "--params-file", params,
                "-r", ["__node:=", node_name],
                "-r", ["/camera/image_raw:=/", camera, "/image_raw"],
                "-r", ["/camera/camera_info:=/", camera, "/camera_info"],
                "-r", ["/detections:=/", camera, "/detections"],
                "-r", ["/kpe/encodings:=/", camera, "/kpe/encodings"],
            ],
            output="screen",
        ),
    ])
