"""Start the qlattice_planner node with config/planner.yaml (or ``params_file:=...``).

    ros2 launch qlattice_planner qlattice_planner.launch.py backend:=ideal

Every launch argument's default is the parameter file's own value, so launching with no
arguments runs exactly what ``config/planner.yaml`` says.
"""

import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def planner_default(params_file: str, name: str) -> str:
    """A parameter's default as written in the node's parameter file."""
    with open(params_file, encoding="utf-8") as fh:
        return str(yaml.safe_load(fh)["/**/qlattice_planner"]["ros__parameters"][name])


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory("qlattice_planner"),
                                  "config", "planner.yaml")
    params_file = LaunchConfiguration("params_file")
    backend = LaunchConfiguration("backend")
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="parameter file of the node"),
        DeclareLaunchArgument("backend", default_value=planner_default(default_params, "backend"),
                              description="auto | aer-statevector | aer-mps | emulated-oracle | ideal"),
        Node(
            package="qlattice_planner",
            executable="qlattice_planner_node",
            name="qlattice_planner",
            output="screen",
            parameters=[params_file, {"backend": backend}],
        ),
    ])
