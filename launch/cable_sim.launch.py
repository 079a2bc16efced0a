"""Launch cable-sim-node with the shipped parameters.

::

    ros2 launch cable_sim cable_sim.launch.py scene:=/path/to/scene.toml \
        params_file:=/path/to/params.yaml

``scene`` defaults to the installed paper scene, ``params_file`` to the installed
``config/cable_sim.yaml``; remap the inputs as usual, e.g. by pushing a namespace.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """The node with ``params_file`` and ``scene`` (launch arguments)."""
    share = get_package_share_directory("cable_sim")
    return LaunchDescription([
        DeclareLaunchArgument("scene", default_value=os.path.join(
            share, "scenes", "paper_robot.toml"), description="scene file (TOML)"),
        DeclareLaunchArgument("params_file", default_value=os.path.join(
            share, "config", "cable_sim.yaml"), description="node parameters (YAML)"),
        Node(package="cable_sim", executable="cable-sim-node", name="cable_sim",
             output="screen",
             parameters=[LaunchConfiguration("params_file"),
                         {"scene": LaunchConfiguration("scene")}]),
    ])
