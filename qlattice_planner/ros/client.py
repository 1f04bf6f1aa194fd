"""A small DDS client of the planning node (used by the demo client, the tests and the benchmark).

It publishes ``map`` (transient local, like map_server), ``start_pose``,
``initialpose``, ``goal_pose`` and ``/clock``, records every ``plan``,
``<node>/plan_status`` and ``<node>/lattice_markers`` message with its
arrival time (``time.perf_counter()``), sends ``compute_path_to_pose`` goals
(nav2_msgs) and drives the node's lifecycle services. All waiting is polling
with a timeout on the client's own executor; nothing spins in the background.
"""

from __future__ import annotations

import json
import math
import os
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from . import NODE_NAME
from .conversions import quaternion_from_yaw, time_to_ns

#: Pause after publishing a start pose before a goal (no acknowledgement exists for starts).
START_SETTLE_S = 0.3
#: Depth of the client's status subscription and action services: a burst is never dropped here.
CLIENT_QUEUE_DEPTH = 1000


def ros_environment(env: dict | None = None, domain_id: int | None = None) -> dict:
    """Environment for ROS processes of a test or demo run.

    Sets ``ROS_DOMAIN_ID`` (given, else the inherited one, else random in 1..100)
    and keeps discovery on this host unless the caller chose otherwise.
    """
    env = dict(os.environ if env is None else env)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    elif not env.get("ROS_DOMAIN_ID"):
        env["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 100))
    if "ROS_LOCALHOST_ONLY" not in env:
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


@dataclass
class Received:
    """One message as it arrived (a Path, String or MarkerArray) and its perf_counter time."""

    msg: Any
    t: float


class PlannerClient:
    """Talks to a planning node ``<namespace>/<node_name>`` over DDS."""

    def __init__(self, namespace: str = "", node_name: str = NODE_NAME,
                 client_name: str = "qlattice_planner_client") -> None:
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node(client_name, namespace=namespace or "/", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.node_name = node_name
        self.namespace = namespace.rstrip("/")
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.map_pub = self.node.create_publisher(OccupancyGrid, "map", latched)
        self.start_pub = self.node.create_publisher(PoseStamped, "start_pose", 10)
        self.initialpose_pub = self.node.create_publisher(PoseWithCovarianceStamped, "initialpose", 10)
        self.goal_pub = self.node.create_publisher(PoseStamped, "goal_pose", 10)
        self.paths: list[Received] = []
        self.statuses: list[Received] = []
        self.markers: list[Received] = []
        self.node.create_subscription(Path, "plan", lambda m: self._record(self.paths, m), 10)
        self.node.create_subscription(String, f"{node_name}/plan_status",
                                      lambda m: self._record(self.statuses, m),
                                      QoSProfile(depth=CLIENT_QUEUE_DEPTH,
                                                 reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_subscription(MarkerArray, f"{node_name}/lattice_markers",
                                      lambda m: self._record(self.markers, m), latched)
        self._params: AsyncParameterClient | None = None
        self._action: ActionClient | None = None
        self._through: ActionClient | None = None
        self._lifecycle: dict = {}
        self.clock_pub = self.node.create_publisher(Clock, "/clock", 10)

    @staticmethod
    def _record(store: list, msg) -> None:
        store.append(Received(msg, time.perf_counter()))

    # ------------------------------------------------------------------ waiting

    def spin_until(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not predicate():
            left = end - time.monotonic()
            if left <= 0:
                return False
            self.executor.spin_once(timeout_sec=min(0.05, left))
        return True

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def wait_for_node(self, timeout_s: float = 30.0) -> bool:
        """True once the node's goal, start and map subscriptions and status publisher are matched."""
        def ready() -> bool:
            return (self.goal_pub.get_subscription_count() >= 1
                    and self.start_pub.get_subscription_count() >= 1
                    and self.map_pub.get_subscription_count() >= 1
                    and self.node.count_publishers(self._status_topic()) >= 1)
        return self.spin_until(ready, timeout_s)

    def _status_topic(self) -> str:
        return f"{self.namespace}/{self.node_name}/plan_status"

    # ------------------------------------------------------------------ sending

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def send_map(self, grid: OccupancyGrid, timeout_s: float = 10.0) -> bool:
        """Publish a map; True once the node acknowledged it with a markers message."""
        sent_ns = self.now_ns()
        grid.header.stamp = self.node.get_clock().now().to_msg()
        self.map_pub.publish(grid)

        def acked() -> bool:
            for r in reversed(self.markers):
                ms = r.msg.markers
                if ms and time_to_ns(ms[0].header.stamp) >= sent_ns and \
                        not any(m.ns == "goals" for m in ms):
                    return True
            return False
        return self.spin_until(acked, timeout_s)

    def _pose(self, x: float, y: float, yaw: float, frame_id: str) -> PoseStamped:
        msg = PoseStamped()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        msg.pose.orientation = quaternion_from_yaw(yaw)
        return msg

    def send_start(self, x: float, y: float, yaw: float = 0.0, frame_id: str = "map",
                   settle_s: float = START_SETTLE_S, pose: PoseStamped | None = None,
                   initialpose: bool = False) -> None:
        msg = pose or self._pose(x, y, yaw, frame_id)
        if initialpose:
            cov = PoseWithCovarianceStamped()
            cov.header = msg.header
            cov.pose.pose = msg.pose
            self.initialpose_pub.publish(cov)
        else:
            self.start_pub.publish(msg)
        self.spin_for(settle_s)

    def send_goal(self, x: float, y: float, yaw: float = 0.0, frame_id: str = "map",
                  pose: PoseStamped | None = None) -> float:
        """Publish a goal; returns the perf_counter time of publishing."""
        msg = pose or self._pose(x, y, yaw, frame_id)
        t = time.perf_counter()
        self.goal_pub.publish(msg)
        return t

    def request(self, x: float, y: float, timeout_s: float = 30.0, **goal_kwargs) -> tuple[dict, Path | None]:
        """Send one goal, wait for its status (and its Path when the code is NONE)."""
        n_status, n_path = len(self.statuses), len(self.paths)
        self.send_goal(x, y, **goal_kwargs)
        if not self.spin_until(lambda: len(self.statuses) > n_status, timeout_s):
            raise TimeoutError(f"no status within {timeout_s} s")
        status = json.loads(self.statuses[n_status].msg.data)
        path = None
        if status["error_code"] == "NONE":
            self.spin_until(lambda: len(self.paths) > n_path, 5.0)
            path = self.paths[n_path].msg if len(self.paths) > n_path else None
        return status, path

    # ------------------------------------------------------------------ action

    def action_client(self, through_poses: bool = False) -> ActionClient:
        """The ComputePathToPose (or ComputePathThroughPoses) client, with deep queues."""
        from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
        name = "compute_path_through_poses" if through_poses else "compute_path_to_pose"
        existing = self._through if through_poses else self._action
        if existing is None:
            remote = f"{self.namespace}/{name}" if self.namespace else name
            qos = QoSProfile(depth=CLIENT_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
            existing = ActionClient(self.node, ComputePathThroughPoses if through_poses
                                    else ComputePathToPose, remote, goal_service_qos_profile=qos,
                                    result_service_qos_profile=qos, cancel_service_qos_profile=qos)
            if through_poses:
                self._through = existing
            else:
                self._action = existing
        return existing

    def wait_for_action(self, timeout_s: float = 30.0, through_poses: bool = False) -> bool:
        client = self.action_client(through_poses)
        return self.spin_until(client.server_is_ready, timeout_s)

    def action_goal(self, x: float, y: float, yaw: float = 0.0, frame_id: str = "map",
                    start: tuple[float, float, float] | None = None, planner_id: str = "",
                    goal_pose: PoseStamped | None = None):
        """A ComputePathToPose goal message."""
        from nav2_msgs.action import ComputePathToPose
        goal = ComputePathToPose.Goal()
        goal.goal = goal_pose or self._pose(x, y, yaw, frame_id)
        goal.planner_id = planner_id
        if start is not None:
            goal.start = self._pose(*start, frame_id)
            goal.use_start = True
        return goal

    def send_action_goal(self, x: float, y: float, yaw: float = 0.0, frame_id: str = "map",
                         start: tuple[float, float, float] | None = None,
                         planner_id: str = "", goal_pose: PoseStamped | None = None,
                         timeout_s: float = 10.0):
        """Send a ComputePathToPose goal; returns its goal handle (``accepted`` says whether)."""
        goal = self.action_goal(x, y, yaw, frame_id, start, planner_id, goal_pose)
        future = self.action_client().send_goal_async(goal)
        if not self.spin_until(future.done, timeout_s):
            raise TimeoutError("the action server did not answer the goal")
        return future.result()

    def through_poses_goal(self, goals: list[tuple[float, float, float]], frame_id: str = "map",
                           start: tuple[float, float, float] | None = None,
                           planner_id: str = ""):
        """A ComputePathThroughPoses goal message."""
        from nav2_msgs.action import ComputePathThroughPoses
        goal = ComputePathThroughPoses.Goal()
        goal.goals = [self._pose(*g, frame_id) for g in goals]
        goal.planner_id = planner_id
        if start is not None:
            goal.start = self._pose(*start, frame_id)
            goal.use_start = True
        return goal

    def send_through_poses(self, goals: list[tuple[float, float, float]], frame_id: str = "map",
                           start: tuple[float, float, float] | None = None,
                           planner_id: str = "", timeout_s: float = 10.0):
        """Send a ComputePathThroughPoses goal; returns its goal handle."""
        goal = self.through_poses_goal(goals, frame_id, start, planner_id)
        future = self.action_client(True).send_goal_async(goal)
        if not self.spin_until(future.done, timeout_s):
            raise TimeoutError("the action server did not answer the goal")
        return future.result()

    def action_result(self, handle, timeout_s: float = 30.0):
        """(status, result) of an accepted goal: status is action_msgs' GoalStatus code."""
        future = handle.get_result_async()
        if not self.spin_until(future.done, timeout_s):
            raise TimeoutError(f"no action result within {timeout_s} s")
        res = future.result()
        return res.status, res.result

    def cancel_action(self, handle, timeout_s: float = 10.0):
        future = handle.cancel_goal_async()
        if not self.spin_until(future.done, timeout_s):
            raise TimeoutError("the action server did not answer the cancel request")
        return future.result()

    # ------------------------------------------------------------------ lifecycle

    def _lifecycle_client(self, service: str, srv_type):
        if service not in self._lifecycle:
            remote = f"{self.namespace}/{self.node_name}/{service}" if self.namespace else \
                f"{self.node_name}/{service}"
            self._lifecycle[service] = self.node.create_client(srv_type, remote)
        return self._lifecycle[service]

    def lifecycle_state(self, timeout_s: float = 10.0) -> str:
        """The node's lifecycle state label (``unconfigured``, ``inactive``, ``active``...)."""
        from lifecycle_msgs.srv import GetState
        client = self._lifecycle_client("get_state", GetState)
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise TimeoutError("get_state service not available")
        return self._wait_future(client.call_async(GetState.Request()), timeout_s).current_state.label

    def change_state(self, transition: str | int, timeout_s: float = 150.0) -> bool:
        """Trigger a transition by label (``configure``, ``activate``, ``deactivate``,
        ``cleanup``, ``shutdown``) or by raw id, sent as an id like Nav2's lifecycle
        manager does; True when it succeeded. The default timeout covers a configure,
        which answers once a planning process is warm (tens of seconds on a loaded
        machine; the node's own bound is ``startup_timeout``)."""
        from lifecycle_msgs.msg import Transition
        shutdown = {"unconfigured": Transition.TRANSITION_UNCONFIGURED_SHUTDOWN,
                    "inactive": Transition.TRANSITION_INACTIVE_SHUTDOWN,
                    "active": Transition.TRANSITION_ACTIVE_SHUTDOWN}
        ids = {"configure": Transition.TRANSITION_CONFIGURE,
               "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE,
               "cleanup": Transition.TRANSITION_CLEANUP}
        if transition == "shutdown":
            ids["shutdown"] = shutdown[self.lifecycle_state(timeout_s)]
        future = self.change_state_async(transition if isinstance(transition, int)
                                         else ids[transition], timeout_s)
        return bool(self._wait_future(future, timeout_s).success)

    def change_state_async(self, transition_id: int, timeout_s: float = 30.0):
        """Ask for a transition by id; the future of the ChangeState response."""
        from lifecycle_msgs.srv import ChangeState
        client = self._lifecycle_client("change_state", ChangeState)
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise TimeoutError("change_state service not available")
        request = ChangeState.Request()
        request.transition.id = transition_id
        return client.call_async(request)

    # ------------------------------------------------------------------ clock

    def publish_clock(self, seconds: float) -> None:
        """Publish simulated time on /clock (for nodes with use_sim_time)."""
        sec = int(seconds)
        self.clock_pub.publish(Clock(clock=TimeMsg(sec=sec, nanosec=int((seconds - sec) * 1e9))))

    # ------------------------------------------------------------------ parameters

    def param_client(self) -> AsyncParameterClient:
        if self._params is None:
            remote = f"{self.namespace}/{self.node_name}" if self.namespace else self.node_name
            self._params = AsyncParameterClient(self.node, remote)
        return self._params

    def _wait_future(self, future, timeout_s: float):
        if not self.spin_until(future.done, timeout_s):
            raise TimeoutError("parameter service did not answer")
        return future.result()

    def set_parameters(self, values: dict, timeout_s: float = 30.0) -> list:
        """Set parameters one by one; the SetParametersResult of each."""
        client = self.param_client()
        if not client.wait_for_services(timeout_sec=timeout_s):
            raise TimeoutError("parameter services not available")
        params = [value if isinstance(value, Parameter) else Parameter(name, value=value)
                  for name, value in values.items()]
        return list(self._wait_future(client.set_parameters(params), timeout_s).results)

    def get_parameters(self, names: list[str], timeout_s: float = 30.0) -> dict:
        client = self.param_client()
        if not client.wait_for_services(timeout_sec=timeout_s):
            raise TimeoutError("parameter services not available")
        res = self._wait_future(client.get_parameters(names), timeout_s)
        return {n: Parameter.from_parameter_msg(
            _named(n, v)).value for n, v in zip(names, res.values)}

    def close(self) -> None:
        try:
            for action in (self._action, self._through):
                if action is not None:
                    action.destroy()
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.context)


def _named(name: str, value):
    from rcl_interfaces.msg import Parameter as ParameterMsg
    return ParameterMsg(name=name, value=value)


def cell_center(ix: int, iy: int, resolution: float,
                origin: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """World position of a lattice cell centre (lattice resolution = map resolution)."""
    return origin[0] + (ix + 0.5) * resolution, origin[1] + (iy + 0.5) * resolution


def yaw_of(pose) -> float:
    q = pose.orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
