"""What the node executable does before and around its node: ``--help``, the check of
``--params-file`` before rcl reads it, the ROS descriptors and declarations of the
parameters, and a spin loop that survives entities destroyed mid-wait."""

from __future__ import annotations

import functools
import sys
import threading
from collections.abc import Callable
from typing import Any

import rclpy
import yaml
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import InvalidHandle, ParameterException, ParameterUninitializedException
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor
from rclpy.parameter import Parameter

from ..params import Kind, Param, default
from ..server.job import DEFAULT_PLUGIN
from ..server.memory import fixed_mmap_threshold
from .parameters import ALIASES, PARAMETERS, constraints
from .planners import Layout, ParameterState

#: GIL switch interval of the node process (Python's default is 5 ms).
SWITCH_INTERVAL_S = 0.0005


def descriptor(param: Param, alias: str | None = None) -> ParameterDescriptor:
    """The ROS descriptor of a parameter declaration (of its Nav2 alias when given)."""
    description = param.description if alias is None else \
        f"Nav2 name of {param.name}: {param.description}"
    d = ParameterDescriptor(name=alias or param.name, description=description,
                            additional_constraints=constraints(param))
    if param.low is not None and param.high is not None and param.kind is Kind.INT:
        d.integer_range = [IntegerRange(from_value=int(param.low), to_value=int(param.high),
                                        step=0)]
    elif param.low is not None and param.high is not None and param.kind is Kind.FLOAT:
        d.floating_point_range = [FloatingPointRange(from_value=float(param.low),
                                                     to_value=float(param.high), step=0.0)]
    return d


USAGE = """usage: qlattice_planner_node [-h] [--ros-args ...]

The qlattice_planner ROS 2 planning node (Grover search on a state lattice), a lifecycle node.

  actions:    compute_path_to_pose, compute_path_through_poses (nav2_msgs, Jazzy)
  topics in:  map (map_topic; nav_msgs/OccupancyGrid), initialpose, amcl_pose, start_pose,
              goal_pose (goal_topic; off in Nav2 mode)
  topics out: plan (nav_msgs/Path), ~/lattice_markers, ~/plan_status (JSON in std_msgs/String)

Nav2 mode: planner_plugins: ["GridBased"] and the planner parameters under GridBased
(config/nav2_params.yaml); node-level: {node_scope}.

parameters (defaults in config/planner.yaml; Nav2 aliases: {aliases}):
"""


def usage() -> str:
    aliases = ", ".join(f"{a} = {n}" for a, n in ALIASES.items())
    from .planners import NODE_SCOPE
    lines = [USAGE.format(aliases=aliases, node_scope=", ".join(NODE_SCOPE))]
    for name, param in PARAMETERS.items():
        lines.append(f"  {name} = {default(name)!r}: {param.description}")
    lines.append("\nexample: qlattice_planner_node --ros-args --params-file config/planner.yaml "
                 "-p backend:=ideal")
    return "\n".join(lines)


def spin(executor: Executor, context, finished: threading.Event | None = None) -> None:
    """``executor.spin()`` that survives an entity destroyed mid-wait, and returns once
    ``finished`` is set (the node reached ``finalized``).

    A lifecycle transition (deactivate, cleanup) destroys subscriptions on a worker
    thread while the spin thread may be adding their QoS event handlers to the next
    wait set; rclpy then raises InvalidHandle out of ``spin`` (the handler is not
    guarded there as subscriptions are). The next wait set no longer holds the
    destroyed entity, so spinning on is correct.
    """
    while context.ok() and not (finished is not None and finished.is_set()):
        try:
            executor.spin_once(timeout_sec=0.2)
        except InvalidHandle:
            continue


def unreadable_params_file(argv: list[str]) -> str | None:
    """Why a ``--params-file`` given after ``--ros-args`` cannot be used (None when every
    one is a readable YAML file), checked before rcl logs its own multi-line complaint."""
    if "--ros-args" not in argv:
        return None
    ros_args = argv[argv.index("--ros-args") + 1:]
    for flag, value in zip(ros_args, ros_args[1:] + [None]):
        if flag != "--params-file":
            continue
        if value is None:
            return "--params-file needs a file name"
        try:
            with open(value, encoding="utf-8") as fh:
                yaml.safe_load(fh)
        except OSError as exc:
            return f"--params-file {value}: {exc.strerror or exc}"
        except yaml.YAMLError as exc:
            return f"--params-file {value}: not valid YAML: {one_line(exc)}"
    return None


def one_line(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text.split(", at /")[0] if ", at /" in text else text


def goal_subscriptions(node, goal_topic: str, planner_ids, on_goal, depth: int,
                       callback_group) -> tuple[list, list[str]]:
    """``goal_topic`` plans with the first planner, ``<goal_topic>/<planner_id>`` with each
    planner (e.g. ``goal_pose/LatticeAStar``): the subscriptions and the topics subscribed."""
    from geometry_msgs.msg import PoseStamped
    if not goal_topic:
        return [], []
    subs, topics = [], []
    for topic, pid in [(goal_topic, "")] + [(f"{goal_topic}/{p}", p) for p in planner_ids]:
        try:
            subs.append(node.create_subscription(
                PoseStamped, topic, functools.partial(on_goal, planner_id=pid), depth,
                callback_group=callback_group))
            topics.append(topic)
        except Exception as exc:  # a planner id that is no valid topic name
            node.get_logger().warning(f"no goal topic for planner '{pid}': {one_line(exc)}")
    return subs, topics


def declare_parameters(node) -> ParameterState:
    """Declare the node's parameters: ``planner_plugins`` decides the layout (flat or
    Nav2's), then every parameter of it (an alias defaults to our name's value); the
    validated state (ValueError: bad startup parameters)."""
    node.declare_parameter("planner_plugins", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
        name="planner_plugins", type=ParameterType.PARAMETER_STRING_ARRAY, read_only=True,
        description="Nav2 mode: the planner ids, each with its parameters under its id "
                    "(empty: the flat layout of config/planner.yaml)"))
    try:
        plugins_value = node.get_parameter("planner_plugins").value
    except ParameterUninitializedException:  # not given: the flat layout
        plugins_value = []
    layout = Layout(tuple(plugins_value or ()))
    values: dict[str, object] = {}
    for d in layout.declarations():  # our names first: an alias defaults to its value
        canonical = d.name if d.planner_id is None else f"{d.planner_id}.{d.name}"
        start = values[canonical] if d.alias else layout.default(d.name)
        values[d.ros_name] = node.declare_parameter(
            d.ros_name, start, descriptor(PARAMETERS[d.name], d.ros_name if d.alias else None)
        ).value
    plugins = {pid: node.declare_parameter(f"{pid}.plugin", DEFAULT_PLUGIN, ParameterDescriptor(
        name=f"{pid}.plugin", read_only=True, description=f"planner kind of {pid}")).value
        for pid in layout.planner_ids}
    return ParameterState(layout, values, plugins)


def run_node(make_node: Callable[[], Any], args: list[str] | None = None) -> int:
    """Run the node executable: ``--help``, the ``--params-file`` check, rcl, the node on a
    multi-threaded executor until it is finalized or interrupted; the exit status (2: bad
    arguments or parameters). The node is destroyed once the executor no longer spins."""
    argv = list(sys.argv if args is None else args)
    try:
        user_args = rclpy.utilities.remove_ros_args(argv)[1:]
    except Exception:
        user_args = []
    if "-h" in user_args or "--help" in user_args:
        print(usage())
        return 0
    # Threads hand requests to each other (executor, dispatcher, map store): a short GIL
    # switch interval lets the woken thread run within a fraction of a millisecond
    # instead of up to 5 ms (measured by benchmarks/bench_ros.py).
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    fixed_mmap_threshold()  # a big map's arrays go back to the system when it is replaced
    bad_file = unreadable_params_file(argv)
    if bad_file is not None:
        print(f"qlattice_planner_node: error: {bad_file}", file=sys.stderr)
        return 2
    try:
        rclpy.init(args=args)
    except Exception as exc:  # e.g. a --params-file that rcl cannot parse
        print(f"qlattice_planner_node: error: {one_line(exc)}", file=sys.stderr)
        return 2
    node = None
    rc = 0
    executor = MultiThreadedExecutor(num_threads=8)
    try:
        node = make_node()
        executor.add_node(node)
        spin(executor, node.context, node.finished)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:  # invalid parameters at startup
        print(f"qlattice_planner_node: error: invalid parameters: {exc}", file=sys.stderr)
        rc = 2
    finally:
        if node is not None:
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return rc
