"""``qlattice_planner_node``: the ROS 2 planning node, a Nav2-style lifecycle planner server.

Interfaces (while active):

- action ``compute_path_to_pose`` (nav2_msgs/action/ComputePathToPose, Jazzy);
- topics in: ``map`` (parameter ``map_topic``; nav_msgs/OccupancyGrid, a map_server map
  or a Nav2 costmap), ``initialpose`` and ``start_pose`` (the start), ``goal_pose``
  (plans from the last start);
- topics out: ``plan`` (nav_msgs/Path), ``~/plan_status`` (one JSON object per goal),
  ``~/lattice_markers``.

Lifecycle (rclpy.lifecycle, driven by the standard services or by ``autostart``):
configure validates the parameters and starts the planning process, activate
creates the action server and the subscriptions, deactivate removes them (and
cancels what is planned), cleanup stops the planning process.

Nothing heavy runs on the executor: maps become lattice grids on a map thread
(:class:`~qlattice_planner.server.MapStore`), requests are planned in a separate
process (:class:`~qlattice_planner.server.PlannerWorker`) fed by a dispatcher
thread; the latest request wins and every request gets exactly one status (and
one action result).

    ros2 run qlattice_planner qlattice_planner_node --ros-args --params-file config/planner.yaml
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from ..backends.estimates import memory_limit_mb
from ..mapplan import PlannerKind, Pose2D
from ..params import default
from ..results import ErrorCode
from ..server.dispatcher import Dispatcher, Outcome, Ticket
from ..server.mapstore import GridParameters, MapState, MapStore
from ..server.status import PathSummary, status_document, status_json
from . import NODE_NAME
from .conversions import (
    PlanarPose,
    RequestError,
    lattice_markers,
    occupancy_grid_to_map,
    pose_to_planar,
    poses_to_path,
    with_trajectory,
)
from .parameters import ALIASES, GRID_PARAMETERS, PARAMETERS, Settings, normalize_value
from .startup import descriptor, one_line, spin, unreadable_params_file, usage

try:  # Nav2's interface: the real nav2_msgs, or the bundled build (tools/build_interfaces.py)
    from nav2_msgs.action import ComputePathToPose
except ImportError:  # pragma: no cover - topics still work without it
    ComputePathToPose = None

#: GIL switch interval of the node process (Python's default is 5 ms).
SWITCH_INTERVAL_S = 0.0005
#: Depth of the goal and start subscriptions: a burst of goals is queued, never dropped.
GOAL_QUEUE_DEPTH = 1000
#: Depth of the status publisher (reliable): every status of a burst reaches its readers.
STATUS_QUEUE_DEPTH = 1000


@dataclass
class Request:
    """What the node knew when a goal arrived (the dispatcher ticket's context)."""

    request_id: int
    interface: str               # "topic" or "action"
    goal: PoseStamped
    received_ns: int
    warnings: list
    goal_handle: object = None
    done: threading.Event | None = None
    outcome: Outcome | None = None
    path_msg: Path | None = None


class PlannerNode(LifecycleNode):
    """The planning node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.RLock()
        for name, param in PARAMETERS.items():
            self.declare_parameter(name, default(name), descriptor(param))
        for alias, name in ALIASES.items():
            self.declare_parameter(alias, self.get_parameter(name).value,
                                   descriptor(PARAMETERS[name], alias))
        self._values = self._startup_values()
        self._settings = Settings.from_values(self._values)  # ValueError: bad startup parameters
        self._settings_version = 1
        self._syncing = False
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._next_id = 0
        self._start: PlanarPose | RequestError | None = None
        self._start_frame: str | None = None
        self._maps: MapStore | None = None
        #: (map version, its lattice markers, lattice resolution): built once per map
        self._grid_markers: tuple[int, MarkerArray, float] | None = None
        self._dispatcher: Dispatcher | None = None
        self._inputs: list = []  # our subscriptions (rclpy keeps its own _subscriptions)
        self._action_server: ActionServer | None = None
        self._path_pub = self._status_pub = self._marker_pub = None
        self._group = ReentrantCallbackGroup()
        self._topics = MutuallyExclusiveCallbackGroup()
        if self._settings.autostart:
            self.trigger_configure()
            self.trigger_activate()
        else:
            self.get_logger().info("unconfigured: waiting for the lifecycle manager (autostart "
                                   "is false)")

    # ----------------------------------------------------------------- parameters

    def _startup_values(self) -> dict:
        """Every parameter's value; a Nav2 alias given at start wins over our default,
        and both names given differently is an error."""
        values = {n: normalize_value(self.get_parameter(n).value) for n in PARAMETERS}
        for alias, name in ALIASES.items():
            given = normalize_value(self.get_parameter(alias).value)
            if given != values[name]:
                if values[name] != default(name):
                    raise ValueError(f"{alias} (Nav2's name) and {name} are both given, "
                                     f"differently: {given!r} and {values[name]!r}")
                values[name] = given
                self.set_parameters([Parameter(name, value=given)])
        return values

    def _on_set_parameters(self, params) -> SetParametersResult:
        if self._syncing:
            return SetParametersResult(successful=True)
        with self._lock:
            values = dict(self._values)
            changed = []
            for p in params:
                name = ALIASES.get(p.name, p.name)
                if name in PARAMETERS:  # others (use_sim_time) are rclpy's
                    values[name] = normalize_value(p.value)
                    changed.append(name)
            if not changed:
                return SetParametersResult(successful=True)
            try:
                settings = Settings.from_values(values)
            except Exception as exc:  # ValueError: invalid; anything else: also rejected
                reason = str(exc) if isinstance(exc, ValueError) else repr(exc)
                self.get_logger().warning(f"rejected parameter change {changed}: {reason}")
                return SetParametersResult(successful=False, reason=reason)
            self._values, self._settings = values, settings
            self._settings_version += 1
        self.get_logger().info("parameters set: " + ", ".join(f"{n}={values[n]!r}" for n in changed))
        if any(n in GRID_PARAMETERS for n in changed) and self._maps is not None:
            self._maps.set_params(self._grid_parameters())
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, params) -> None:
        """Keep a Nav2 alias and our name equal (set the twin of what was set)."""
        if self._syncing:
            return
        twins = []
        for p in params:
            name = ALIASES.get(p.name, p.name)
            for alias, canonical in ALIASES.items():
                if canonical == name:
                    twin = canonical if p.name == alias else alias
                    if self.get_parameter(twin).value != p.value:
                        twins.append(Parameter(twin, value=p.value))
        if twins:
            self._syncing = True
            try:
                self.set_parameters(twins)
            finally:
                self._syncing = False

    def _grid_parameters(self) -> GridParameters:
        return GridParameters(*self._settings.grid_parameters)

    def _job_settings(self):
        with self._lock:
            s, version = self._settings, self._settings_version
        return version, s.job_settings(), memory_limit_mb(s.config.max_memory_mb)

    # ----------------------------------------------------------------- lifecycle

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = self.create_lifecycle_publisher(Path, "plan", 10)
        self._status_pub = self.create_lifecycle_publisher(
            String, "~/plan_status", QoSProfile(depth=STATUS_QUEUE_DEPTH,
                                                reliability=ReliabilityPolicy.RELIABLE))
        self._marker_pub = self.create_lifecycle_publisher(MarkerArray, "~/lattice_markers",
                                                           latched)
        self._maps = MapStore(self._on_map_built)
        self._dispatcher = Dispatcher(self._maps, self._job_settings, self._on_outcome)
        self._dispatcher.start()
        threading.Thread(target=self._announce_ready, name="qlattice-ready", daemon=True).start()
        self.get_logger().info(f"configured: backend {self._settings.config.backend}, depth "
                               f"{self._settings.depth}, primitives {self._settings.primitives_path}")
        return TransitionCallbackReturn.SUCCESS

    def _announce_ready(self) -> None:
        dispatcher = self._dispatcher
        if dispatcher is not None and dispatcher.worker.wait_ready():
            info = dispatcher.worker.info
            self.get_logger().info(f"ready: planning process {info.get('pid')} warm "
                                   f"(memory limit {info.get('limit_vm_mb', 0):.0f} MB of address "
                                   "space)")

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        s = self._settings
        map_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._inputs = [
            self.create_subscription(OccupancyGrid, s.map_topic, self._on_map, map_qos,
                                     callback_group=self._topics),
            self.create_subscription(PoseWithCovarianceStamped, "initialpose",
                                     self._on_initialpose, GOAL_QUEUE_DEPTH,
                                     callback_group=self._topics),
            self.create_subscription(PoseStamped, "start_pose", self._on_start_pose,
                                     GOAL_QUEUE_DEPTH, callback_group=self._topics),
            self.create_subscription(PoseStamped, "goal_pose", self._on_goal, GOAL_QUEUE_DEPTH,
                                     callback_group=self._topics),
        ]
        if ComputePathToPose is not None:
            self._action_server = ActionServer(
                self, ComputePathToPose, "compute_path_to_pose", self._execute,
                goal_callback=lambda goal: GoalResponse.ACCEPT,
                cancel_callback=lambda handle: CancelResponse.ACCEPT,
                callback_group=self._group)
        else:
            self.get_logger().warning("nav2_msgs is not available: no compute_path_to_pose action")
        self.get_logger().info(f"active: map on '{s.map_topic}', goals on 'goal_pose' and "
                               "'compute_path_to_pose'")
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._drop_interfaces()
        if self._dispatcher is not None:
            self._dispatcher.cancel_all("the planner was deactivated")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_planning()
        for pub in (self._path_pub, self._status_pub, self._marker_pub):
            if pub is not None:
                self.destroy_lifecycle_publisher(pub)
        self._path_pub = self._status_pub = self._marker_pub = None
        with self._lock:
            self._start = self._start_frame = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._drop_interfaces()
        self._stop_planning()
        return TransitionCallbackReturn.SUCCESS

    def _drop_interfaces(self) -> None:
        for sub in self._inputs:
            self.destroy_subscription(sub)
        self._inputs = []
        if self._action_server is not None:
            self._action_server.destroy()
            self._action_server = None

    def _stop_planning(self) -> None:
        if self._dispatcher is not None:
            self._dispatcher.stop()
            self._dispatcher = None
        if self._maps is not None:
            self._maps.stop()
            self._maps = None
        self._grid_markers = None

    # ----------------------------------------------------------------- map and start

    def _on_map(self, msg: OccupancyGrid) -> None:
        maps = self._maps
        if maps is None:  # a map still in flight while the node is cleaned up
            return
        params = self._grid_parameters()
        try:
            map_data = occupancy_grid_to_map(msg)
        except RequestError as exc:
            maps.set_map(None, params, error=exc.message)
            return
        maps.set_map(map_data, params)

    def _on_map_built(self, state: MapState) -> None:
        """On the map thread: log, and publish the lattice (or clear it for a bad map)."""
        log, s = self.get_logger(), self._settings
        stamp = self.get_clock().now()
        if state.grid is None:
            log.error(f"invalid map: {state.error}; goals fail with INVALID_MAP until a valid "
                      "map arrives")
            clear = Marker(action=Marker.DELETEALL)
            clear.header.frame_id = s.map_frame
            clear.header.stamp = stamp.to_msg()
            self._grid_markers = None
            self._publish(self._marker_pub, MarkerArray(markers=[clear]))
            return
        grid, m = state.grid, state.map_data
        assert m is not None  # a grid is only ever built from a map
        log.info(f"map {m.width}x{m.height} @ {m.resolution_m:g} m -> lattice {grid.width}x"
                 f"{grid.height} @ {grid.lattice_resolution_m:g} m, {int(grid.occupied.sum())} "
                 f"occupied cells, in {1e3 * state.build_time_s:.1f} ms (version {state.version})")
        markers = lattice_markers(grid, s.map_frame, stamp.nanoseconds)
        self._grid_markers = (state.version, markers, grid.lattice_resolution_m)
        self._publish(self._marker_pub, markers)

    def _set_start(self, pose, frame_id: str, topic: str) -> None:
        start: PlanarPose | RequestError
        try:
            planar = pose_to_planar(pose, frame_id, "start")
            for note in planar.notes:
                self.get_logger().warning(note)
            start = planar
        except RequestError as exc:
            start = exc
            self.get_logger().error(f"start from {topic}: {exc.message}")
        with self._lock:
            self._start, self._start_frame = start, frame_id

    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        self._set_start(msg.pose.pose, msg.header.frame_id, "initialpose")

    def _on_start_pose(self, msg: PoseStamped) -> None:
        self._set_start(msg.pose, msg.header.frame_id, "start_pose")

    # ----------------------------------------------------------------- requests

    def _on_goal(self, msg: PoseStamped) -> None:
        with self._lock:
            start, frame = self._start, self._start_frame
        self._request("topic", msg, start, frame)

    def _request(self, interface: str, goal: PoseStamped, start, start_frame,
                 goal_handle=None, refused: RequestError | None = None,
                 planner: PlannerKind = PlannerKind.GROVER) -> Request:
        """Check a request and hand it to the dispatcher; failures are answered at once."""
        with self._lock:
            self._next_id += 1
            request_id = self._next_id
            s = self._settings
        req = Request(request_id, interface, goal, self.get_clock().now().nanoseconds, [],
                      goal_handle)
        if interface == "action":
            req.done = threading.Event()
        received = time.monotonic()
        deadline = received + s.planning_timeout if s.planning_timeout > 0 else None
        ticket = Ticket(request_id, Pose2D(0.0, 0.0), Pose2D(0.0, 0.0), received, deadline, req,
                        planner=planner)
        try:
            if refused is not None:
                raise refused
            start_pose, goal_pose = self._check(req, s, start, start_frame)
        except RequestError as exc:
            self._on_outcome(Outcome(ticket, exc.code, exc.message))
            return req
        ticket.start = Pose2D(start_pose.x, start_pose.y, start_pose.yaw)
        ticket.goal = Pose2D(goal_pose.x, goal_pose.y, goal_pose.yaw)
        dispatcher = self._dispatcher
        if dispatcher is None:  # a goal still in flight while planning stops (shutdown)
            self._on_outcome(Outcome(ticket, ErrorCode.CANCELED, "the planner is shutting down"))
            return req
        dispatcher.submit(ticket)
        return req

    def _check(self, req: Request, s: Settings, start, start_frame):
        """Frames and poses of a request (the map itself is checked by the planner)."""
        goal_frame = req.goal.header.frame_id
        if goal_frame and goal_frame != s.map_frame:
            raise RequestError(ErrorCode.FRAME_MISMATCH, f"goal frame '{goal_frame}' is not the map frame "
                               f"'{s.map_frame}' (no tf2 transform in this node)")
        state = self._maps.current() if self._maps is not None else None
        map_frame = state.map_data.frame_id if state is not None and state.map_data else ""
        if map_frame and map_frame != s.map_frame:
            raise RequestError(ErrorCode.FRAME_MISMATCH, f"map frame '{map_frame}' is not map_frame "
                               f"'{s.map_frame}'")
        if start is None:
            raise RequestError(ErrorCode.START_OUTSIDE_MAP, "no start pose received yet (on 'initialpose' "
                               "or 'start_pose'; this node has no tf2 for the robot's pose)")
        if isinstance(start, RequestError):
            raise start
        if start_frame and start_frame != s.map_frame:
            raise RequestError(ErrorCode.FRAME_MISMATCH, f"start frame '{start_frame}' is not the map "
                               f"frame '{s.map_frame}' (no tf2 transform in this node)")
        if not goal_frame:
            req.warnings.append(f"goal has an empty frame_id; taken as '{s.map_frame}'")
        goal = pose_to_planar(req.goal.pose, goal_frame, "goal")
        req.warnings.extend(start.notes + goal.notes)
        return start, goal

    # ----------------------------------------------------------------- the action

    def _execute(self, goal_handle):
        """ComputePathToPose: plan like a topic goal, answer one result."""
        goal = goal_handle.request
        s = self._settings
        result = ComputePathToPose.Result()
        refused = None
        planner = PlannerKind.GROVER
        if goal.planner_id and s.astar_planner_id and goal.planner_id == s.astar_planner_id:
            planner = PlannerKind.LATTICE_ASTAR
        elif goal.planner_id and s.planner_id and goal.planner_id != s.planner_id:
            others = f", '{s.astar_planner_id}' (lattice A*)" if s.astar_planner_id else ""
            refused = RequestError(ErrorCode.INVALID_PLANNER, f"planner_id '{goal.planner_id}' is not "
                                   f"this planner's '{s.planner_id}'{others} (or empty)")
        if goal.use_start:
            start: PlanarPose | RequestError | None
            try:
                start = pose_to_planar(goal.start.pose, goal.start.header.frame_id, "start")
            except RequestError as exc:
                start = exc
            start_frame = goal.start.header.frame_id
        else:
            with self._lock:
                start, start_frame = self._start, self._start_frame
        req = self._request("action", goal.goal, start, start_frame, goal_handle, refused, planner)
        done = req.done
        assert done is not None  # _request gives every action request its event
        while not done.wait(0.02):
            if goal_handle.is_cancel_requested and self._dispatcher is not None:
                self._dispatcher.cancel(req.request_id, "canceled by the action client")
            if not rclpy.ok(context=self.context):
                break
        outcome = req.outcome
        code = outcome.code if outcome is not None else ErrorCode.CANCELED
        message = outcome.message if outcome is not None else "the node is shutting down"
        fill_action_result(result, code, message,
                           None if outcome is None or outcome.result is None
                           else outcome.result.planning_time_s, req.path_msg)
        if code is ErrorCode.NONE:
            goal_handle.succeed()
        elif code is ErrorCode.CANCELED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result

    # ----------------------------------------------------------------- outcomes

    def _on_outcome(self, outcome: Outcome) -> None:
        """Every request ends here exactly once: status, Path, markers, action result."""
        req = outcome.ticket.context
        s = self._settings
        result = outcome.result
        path, summary = None, None
        poses = None if result is None else result.path
        if outcome.code is ErrorCode.NONE and poses:
            speed = sum(s.primitives.speeds_mps) / len(s.primitives.speeds_mps)
            path = poses_to_path(poses, s.map_frame, req.received_ns, speed)
            summary = PathSummary(len(path.poses), poses[0], poses[-1],
                                  _stamp_s(path.poses[-1].header.stamp) - req.received_ns * 1e-9)
        status = status_document(outcome, req.interface, _stamp_s(req.goal.header.stamp),
                                 s.config.backend, s.config.policy.value, req.warnings, summary)
        req.path_msg = path
        req.outcome = outcome
        if req.done is not None:  # the action result first: its client waits on nothing else
            req.done.set()
        if path is not None:
            self._publish(self._path_pub, path)
            cached = self._grid_markers
            if cached is not None and cached[0] == outcome.map_version:
                self._publish(self._marker_pub, with_trajectory(cached[1], path, cached[2]))
            else:  # the map thread has not published this version's markers yet
                state = self._maps.current() if self._maps is not None else None
                if state is not None and state.grid is not None:
                    self._publish(self._marker_pub, lattice_markers(
                        state.grid, s.map_frame, req.received_ns, path=path))
        self._publish_status(outcome, status, path)

    def _publish(self, pub, msg) -> None:
        try:
            if pub is not None:
                pub.publish(msg)
        except Exception as exc:  # e.g. the context shut down while publishing
            if rclpy.ok(context=self.context):
                self.get_logger().error(f"publishing failed: {exc!r}")

    def _publish_status(self, outcome: Outcome, status: dict, path: Path | None) -> None:
        log, rid, code = self.get_logger(), outcome.ticket.request_id, outcome.code
        if code is ErrorCode.NONE:
            ms = 1e3 * (outcome.finished - outcome.ticket.received)
            log.info(f"request {rid}: path of {len(path.poses) if path else 0} poses, {ms:.1f} ms")
        elif code is ErrorCode.CANCELED:
            log.info(f"request {rid}: CANCELED ({outcome.message})")
        else:
            log.warning(f"request {rid}: {code.value}: {outcome.message}")
        self._publish(self._status_pub, String(data=status_json(status)))

    # ----------------------------------------------------------------- shutdown

    def destroy_node(self) -> None:
        self._drop_interfaces()
        self._stop_planning()
        super().destroy_node()


def fill_action_result(result, code: ErrorCode, message: str, planning_time_s: float | None,
                       path: Path | None) -> None:
    """A ComputePathToPose result: Nav2's code, the precise name first in error_msg."""
    result.error_code = code.nav2_code
    result.error_msg = "" if code is ErrorCode.NONE else f"{code.value}: {message}"
    if planning_time_s is not None:
        result.planning_time.sec = int(planning_time_s)
        result.planning_time.nanosec = int((planning_time_s % 1.0) * 1e9)
    if code is ErrorCode.NONE and path is not None:
        result.path = path


def _stamp_s(stamp) -> float:
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def main(args=None) -> int:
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
        node = PlannerNode()
        executor.add_node(node)
        spin(executor, node.context)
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


if __name__ == "__main__":
    raise SystemExit(main())
