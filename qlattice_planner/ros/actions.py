"""Nav2's planner actions on the node: every goal answered exactly once, at any rate.

``compute_path_to_pose`` (nav2_msgs ComputePathToPose) and
``compute_path_through_poses`` (ComputePathThroughPoses), Jazzy definitions. rclpy's
defaults lose goals in bursts (goal, result and cancel services of depth 10) and
block one executor thread per running goal; here

- the three services get depth :data:`ACTION_QUEUE_DEPTH` (a burst of 1000 goals is
  queued, not dropped by the middleware);
- the action servers are in one mutually exclusive callback group, so goals are
  accepted one after the other **in arrival order**, and the node gives each its
  request id right there (``handle_accepted``): "latest wins" is by arrival;
- a goal is *not* executed until its outcome exists (rclpy's deferred execution):
  the thread that has the outcome starts the goal's execution, whose callback only
  fills the result and sets the terminal state. No executor thread waits for a plan,
  however many goals are in flight. An outcome made inside a cancel callback (a
  queued goal cancelled) is executed once rclpy has moved the goal to CANCELING, so
  it answers CANCELED;
- goals arriving while the node is not active are rejected (as Nav2's servers do);
  the servers live from the first configure to the node's end (destroyed only once
  the executor no longer spins: an action server destroyed while the executor adds
  it to its wait set raised ``RCLError: action server pointer is invalid`` out of
  the spin and killed the node), so goals answered during deactivate still deliver
  their results.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ..results import ErrorCode

try:  # Nav2's interfaces: the real nav2_msgs, or the bundled build (tools/build_interfaces.py)
    from nav2_msgs.action import ComputePathToPose
except ImportError:  # pragma: no cover - topics still work without it
    ComputePathToPose = None
try:
    from nav2_msgs.action import ComputePathThroughPoses
except ImportError:  # pragma: no cover - an older bundled build holds only ComputePathToPose
    ComputePathThroughPoses = None

#: Depth of the goal, result and cancel services of each action (reliable).
ACTION_QUEUE_DEPTH = 1000
#: Action names (relative to the node's namespace, as Nav2's planner_server).
TO_POSE, THROUGH_POSES = "compute_path_to_pose", "compute_path_through_poses"
#: Nav2's error code of ComputePathThroughPoses for "no goals given".
NO_VIAPOINTS_GIVEN = 309


def through_poses_code(code: ErrorCode) -> int:
    """ComputePathThroughPoses' error codes are ComputePathToPose's + 100 (NONE stays 0),
    and it has NO_VIAPOINTS_GIVEN (309) of its own."""
    if code is ErrorCode.NO_VIAPOINTS_GIVEN:
        return NO_VIAPOINTS_GIVEN
    return 0 if code.nav2_code == 0 else code.nav2_code + 100


@dataclass
class Answer:
    """What a goal is answered with (set by the node when its outcome exists)."""

    code: ErrorCode
    message: str
    planning_time_s: float | None
    path: Any = None


class ActionFront:
    """The action servers of the node (see the module docstring).

    ``on_goal(action, goal_handle)`` is called for each accepted goal in arrival
    order and must not block; ``on_cancel(goal_handle)`` for each cancel request
    of a goal not yet answered. The node calls :meth:`answer` once per goal.
    """

    def __init__(self, node, on_goal: Callable[[str, Any], None],
                 on_cancel: Callable[[Any], None]) -> None:
        self._node = node
        self._on_goal = on_goal
        self._on_cancel = on_cancel
        self.group = MutuallyExclusiveCallbackGroup()
        self.active = False
        self._servers: list[ActionServer] = []
        self._lock = threading.Lock()
        self._answers: dict[bytes, Answer] = {}
        self._open: set[bytes] = set()     # accepted, result not yet set
        self._in_cancel = threading.local()   # the goal whose cancel callback runs here

    @property
    def available(self) -> list[str]:
        return [n for n, t in ((TO_POSE, ComputePathToPose),
                               (THROUGH_POSES, ComputePathThroughPoses)) if t is not None]

    def create(self) -> None:
        """The action servers, once (a later configure keeps them)."""
        if self._servers:
            return
        qos = QoSProfile(depth=ACTION_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        for name, action_type in ((TO_POSE, ComputePathToPose),
                                  (THROUGH_POSES, ComputePathThroughPoses)):
            if action_type is None:
                continue
            self._servers.append(ActionServer(
                self._node, action_type, name, self._finish,
                goal_callback=self._accept, cancel_callback=self._cancel,
                handle_accepted_callback=lambda handle, n=name: self._accepted(n, handle),
                callback_group=self.group, goal_service_qos_profile=qos,
                result_service_qos_profile=qos, cancel_service_qos_profile=qos))

    def destroy(self) -> None:
        """Call only when no executor spins the node (its end)."""
        for server in self._servers:
            server.destroy()
        self._servers = []

    # ------------------------------------------------------------------ goals

    def _accept(self, goal) -> GoalResponse:
        if not self.active:
            self._node.get_logger().info("goal rejected: the planner is not active")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _accepted(self, action: str, goal_handle) -> None:
        with self._lock:
            self._open.add(bytes(goal_handle.goal_id.uuid))
        self._on_goal(action, goal_handle)

    def _cancel(self, goal_handle) -> CancelResponse:
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            if key in self._answers or key not in self._open:
                return CancelResponse.REJECT   # answered already
        self._in_cancel.key = key
        try:
            self._on_cancel(goal_handle)
        finally:
            self._in_cancel.key = None
        return CancelResponse.ACCEPT

    def answer(self, goal_handle, answer: Answer) -> None:
        """The goal's answer (any thread): its execution starts now, its result follows."""
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            self._answers[key] = answer
        if getattr(self._in_cancel, "key", None) == key:
            self._node.executor.create_task(self._execute_once_canceling, goal_handle)
        else:
            goal_handle.execute()

    @staticmethod
    async def _execute_once_canceling(goal_handle) -> None:
        """Executed after rclpy has moved the goal to CANCELING (it does so right after the
        cancel callback returns), so that its answer can be CANCELED."""
        for _ in range(10000):
            if goal_handle.is_cancel_requested or not goal_handle.is_active:
                break
            await _Yield()
        goal_handle.execute()

    def _finish(self, goal_handle):
        """The execute callback: the result of the answer, and the terminal state."""
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            answer = self._answers.pop(key)
        through = isinstance(goal_handle.request, ComputePathThroughPoses.Goal) \
            if ComputePathThroughPoses is not None else False
        result = (ComputePathThroughPoses if through else ComputePathToPose).Result()
        fill_result(result, answer, through)
        if answer.code is ErrorCode.NONE:
            goal_handle.succeed()
        elif goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        with self._lock:
            self._open.discard(key)
        return result

    def wait_answered(self, timeout_s: float) -> bool:
        """True once every accepted goal had its result set (results then go out)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self._lock:
                if not self._open:
                    return True
            time.sleep(0.01)
        return False


class _Yield:
    """An awaitable that gives the executor one turn (rclpy resumes the task next loop)."""

    def __await__(self):
        yield


def fill_result(result, answer: Answer, through: bool = False) -> None:
    """A planner action's result: Nav2's code, the precise name first in error_msg."""
    code = answer.code
    result.error_code = through_poses_code(code) if through else code.nav2_code
    result.error_msg = "" if code is ErrorCode.NONE else f"{code.value}: {answer.message}"
    if answer.planning_time_s is not None:
        t = max(0.0, answer.planning_time_s)
        result.planning_time.sec = int(t)
        result.planning_time.nanosec = int((t % 1.0) * 1e9)
    if code is ErrorCode.NONE and answer.path is not None:
        result.path = answer.path
