"""Start the qlattice_planner node as a lifecycle node, with config/planner.yaml (or ``params_file:=...``).

    ros2 launch qlattice_planner qlattice_planner.launch.py backend:=ideal
    ros2 launch qlattice_planner qlattice_planner.launch.py node_name:=planner_server \\
        params_file:=<share>/config/nav2_params.yaml autostart:=false namespace:=robot1

Arguments: ``namespace``, ``node_name`` (``planner_server`` in a Nav2 bringup),
``use_sim_time``, ``autostart``, ``params_file``, ``log_level``, ``backend``. The
defaults of node parameters (``autostart``, ``backend``) are the parameter file's
own values, so launching with no arguments runs exactly what ``config/planner.yaml``
says. The node is a ``launch_ros`` LifecycleNode: its transitions show in the launch
log, and ``nav2_lifecycle_manager`` (or ``autostart``) drives it. ``backend`` is a
planner parameter: in Nav2 mode (``planner_plugins`` in the file) give it under the
planner id in the file instead.
"""

import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode
from launch_ros.parameter_descriptions import ParameterValue


def planner_default(params_file: str, name: str) -> str:
    """A parameter's default as written in the node's parameter file."""
    with open(params_file, encoding="utf-8") as fh:
        value = yaml.safe_load(fh)["/**/qlattice_planner"]["ros__parameters"][name]
    return str(value).lower() if isinstance(value, bool) else str(value)


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory("qlattice_planner"),
                                  "config", "planner.yaml")
    arg = LaunchConfiguration
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="", description="namespace of the node"),
        DeclareLaunchArgument("node_name", default_value="qlattice_planner",
                              description="node name (planner_server to replace Nav2's)"),
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="parameter file of the node (config/nav2_params.yaml "
                                          "for Nav2's planner_server shape)"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="use the /clock topic (simulation time)"),
        DeclareLaunchArgument("autostart",
                              default_value=planner_default(default_params, "autostart"),
                              description="configure and activate at start (false: the "
                                          "lifecycle manager does)"),
        DeclareLaunchArgument("log_level", default_value="info",
                              description="log level: debug, info, warn, error"),
        DeclareLaunchArgument("backend", default_value=planner_default(default_params, "backend"),
                              description="auto | aer-statevector | aer-mps | emulated-oracle | ideal"),
        LifecycleNode(
            package="qlattice_planner",
            executable="qlattice_planner_node",
            name=arg("node_name"),
            namespace=arg("namespace"),
            output="screen",
            parameters=[arg("params_file"),
                        {"use_sim_time": ParameterValue(arg("use_sim_time"), value_type=bool),
                         "autostart": ParameterValue(arg("autostart"), value_type=bool),
                         "backend": arg("backend")}],
            arguments=["--ros-args", "--log-level", arg("log_level")],
        ),
    ])
