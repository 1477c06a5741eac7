"""The NYU / ZoeDepth configuration: two kpe_node instances, one per dense grid (12x16 and
24x32), each reading its section of params/nyu_zoedepth.yaml by node name.

    ros2 launch launch-configs/nyu_zoedepth.launch.py
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
PARAMS = os.path.join(HERE, "params", "nyu_zoedepth.yaml")


def generate_launch_description():
    exe = LaunchConfiguration("kpe_node")
    nodes = [
        ExecuteProcess(cmd=[exe, "run", "--ros-args", "--params-file", PARAMS, "-r", f"__node:={name}"], output="screen")
        for name in ("kpe_encoder_12x16", "kpe_encoder_24x32")
    ]
    return LaunchDescription([DeclareLaunchArgument("kpe_node", default_value="kpe_node"), *nodes])
