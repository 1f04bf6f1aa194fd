"""``qlattice_planner_node``: the ROS 2 planning node, a Nav2-style lifecycle planner server.

Interfaces (while active):

- actions ``compute_path_to_pose`` and ``compute_path_through_poses`` (nav2_msgs,
  Jazzy; :mod:`.actions`: every goal answered exactly once, at any rate);
- topics in: ``map`` (parameter ``map_topic``; nav_msgs/OccupancyGrid, a map_server map
  or a Nav2 costmap), ``initialpose``, ``amcl_pose`` and ``start_pose`` (the start),
  ``goal_topic`` (``goal_pose``; plans from the last start with the first planner,
  ``<goal_topic>/<planner_id>`` with that one; off in Nav2 mode);
- topics out: ``plan`` (nav_msgs/Path), ``trajectory_topic`` (Autoware Trajectory,
  :mod:`qlattice_planner.ros.trajectory`), ``~/plan_status`` (JSON), ``~/lattice_markers``.

Lifecycle (rclpy.lifecycle, driven by the standard services or by ``autostart``):
configure starts the planning processes and succeeds only once one is warm (FAILURE
with one line after ``startup_timeout``): **active means ready**; activate (also only
with a warm process) opens the actions and the subscriptions; deactivate answers
every goal in flight (action result and status) before it closes them; cleanup and
shutdown stop the planning processes; after shutdown the process exits. The action
servers and publishers are made once and destroyed only with the node, after the
executor stopped: no transition destroys an entity the executor may be adding to
its wait set. A transition the current state does not have is answered
``success: false`` and the node lives on (:mod:`.lifecycle`).

Nothing heavy runs on the executor: maps become lattice grids on a map thread
(:class:`~qlattice_planner.server.mapstore.MapStore`), requests are planned in separate
processes (:class:`~qlattice_planner.server.PlannerWorker`) fed by a dispatcher
thread; the latest request (by arrival) wins and every request gets exactly one
status (and one action result).

    ros2 run qlattice_planner qlattice_planner_node --ros-args --params-file config/planner.yaml
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from ..backends.estimates import memory_limit_mb
from ..mapplan import Pose2D
from ..maps.map_server import MapError
from ..maps.model import MapData
from ..results import ErrorCode
from ..server.dispatcher import Dispatcher, Outcome
from ..server.job import PlannerKind
from ..server.mapstore import GridParameters, MapStore
from ..server.request import Interface, MovingInputs, PlannerSettings, PlanRequest, RequestHead
from ..server.status import PathSummary, StatusDocument, status_document, status_json
from ..server.worker import PlannerWorker
from . import NODE_NAME
from .actions import THROUGH_POSES, ActionFront, Answer
from .conversions import PlanarPose, RequestError, occupancy_grid_to_map, pose_to_planar, poses_to_path
from .costmap_server import COSTMAP_TOPIC, CostmapServer
from .lifecycle import guard_change_state
from .markers import MapMarkers
from .parameters import PARAMETERS, Settings
from .planners import ParameterState
from .predicted import PredictionStore, lattice_resolution_bound
from .startup import declare_parameters, goal_subscriptions, run_node
from .trajectory import TrajectoryOut

__all__ = ["PARAMETERS", "PlannerNode", "Settings", "main"]

#: Depth of the goal and start subscriptions: a burst of goals is queued, never dropped.
GOAL_QUEUE_DEPTH = 1000
#: Depth of the status publisher (reliable): every status of a burst reaches its readers.
STATUS_QUEUE_DEPTH = 1000
#: Seconds a transition waits for the goals in flight to be answered.
DRAIN_TIMEOUT_S = 5.0
#: Seconds for the last result responses to go out before the action servers are destroyed.
RESULT_GRACE_S = 0.2


@dataclass
class Request:
    """What the node knew when a goal arrived, kept by the node until its outcome: how to
    answer it (the action goal handle) and what its status says beside the outcome."""

    request_id: int
    interface: Interface
    goal: PoseStamped
    received_ns: int
    settings: Settings
    warnings: list = field(default_factory=list)
    goal_handle: Any = None
    moving: MovingInputs = MovingInputs()
    outcome: Outcome | None = None


class PlannerNode(LifecycleNode):
    """The planning node (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.RLock()
        self._syncing = False
        self._params = declare_parameters(self)  # ValueError: bad startup parameters
        self._sync_ros_values(self._params)
        if self._params.layout.nav2:
            self.get_logger().info(f"Nav2 mode: planners {', '.join(self._params.planners)}")
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._next_id = 0
        self._start: PlanarPose | RequestError | None = None
        self._start_frame: str | None = None
        self._maps: MapStore | None = None
        self._markers = MapMarkers()
        self._predictions = PredictionStore()
        self._dispatcher: Dispatcher | None = None
        self._inputs: list = []  # our subscriptions (rclpy keeps its own _subscriptions)
        self._path_pub = self._status_pub = self._marker_pub = None
        self._topics = MutuallyExclusiveCallbackGroup()
        self._front = ActionFront(self, self._on_action_goal, self._on_action_cancel)
        self._costmap = CostmapServer(self, lambda: self._start, lambda: self._settings
                                      .allow_unknown)  # ValueError: bad global_costmap parameters
        self._requests: dict[bytes, Request] = {}   # action goals not answered, by goal id
        self._records: dict[int, Request] = {}      # every request not answered, by id
        self.finished = threading.Event()   # set after shutdown: main() returns
        guard_change_state(self)
        if self._params.first.settings.autostart:
            self._autostart()
        else:
            self.get_logger().info("unconfigured: waiting for the lifecycle manager (autostart "
                                   "is false)")

    def _autostart(self) -> None:
        """configure, then activate once it succeeded; an interrupt (SIGINT) while a
        planning process warms up ends the start quietly (rcl can then no longer publish
        the transition: its context is shut down) and the executable exits."""
        try:
            if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
                self.trigger_activate()
        except _rclpy.RCLError:
            if rclpy.ok(context=self.context):
                raise
            self.get_logger().info("interrupted while starting")

    # ----------------------------------------------------------------- parameters

    def _sync_ros_values(self, state: ParameterState) -> None:
        """Our names and their Nav2 twins hold the resolved values."""
        updates = []
        for d in state.layout.declarations():
            source = state.node if d.planner_id is None else state.own[d.planner_id]
            if self.get_parameter(d.ros_name).value != source[d.name]:
                updates.append(Parameter(d.ros_name, value=source[d.name]))
        if updates:
            self._syncing = True
            try:
                self.set_parameters(updates)
            finally:
                self._syncing = False

    def _on_set_parameters(self, params) -> SetParametersResult:
        if self._syncing:
            return SetParametersResult(successful=True)
        changes = {p.name: p.value for p in params if self._params.declared(p.name) is not None}
        if not changes:
            return SetParametersResult(successful=True)
        maps = self._maps
        # the gate before our lock: the dispatcher takes them in that order
        with (maps.gate if maps is not None else threading.RLock()), self._lock:
            try:
                names, grid = self._params.change(changes)
            except Exception as exc:  # ValueError: invalid; anything else: also rejected
                reason = str(exc) if isinstance(exc, ValueError) else repr(exc)
                self.get_logger().warning(f"rejected parameter change {list(changes)}: {reason}")
                return SetParametersResult(successful=False, reason=reason)
            if grid and maps is not None:
                maps.set_params(self._grid_parameters())
            if self._dispatcher is not None:
                self._dispatcher.set_settings(self._planner_settings())
        self.get_logger().info("parameters set: " + ", ".join(f"{n}={changes[n]!r}" for n in names))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, params) -> None:
        """Keep a Nav2 alias and our name equal (set the twins of what was set)."""
        if self._syncing:
            return
        twins = []
        for p in params:
            d = self._params.declared(p.name)
            if d is not None:
                twins += [Parameter(t, value=p.value) for t in self._params.layout.twins(d)
                          if self.get_parameter(t).value != p.value]
        if twins:
            self._syncing = True
            try:
                self.set_parameters(twins)
            finally:
                self._syncing = False

    @property
    def _settings(self) -> Settings:
        """The node-level settings (the first planner's view of them)."""
        return self._params.first.settings

    def _grid_parameters(self) -> GridParameters:
        return self._costmap.grid_parameters(GridParameters(*self._settings.grid_parameters))

    def _planner_settings(self) -> dict[str, PlannerSettings]:
        """What the dispatcher plans each planner id with (pushed to it on every change)."""
        with self._lock:
            planners = dict(self._params.planners)
        return {pid: PlannerSettings(p.version, self._costmap.vehicle_options(p.settings.job_settings()),
                                     p.settings.planning_timeout or None,
                                     memory_limit_mb(p.settings.config.max_memory_mb))
                for pid, p in planners.items()}

    # ----------------------------------------------------------------- lifecycle

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start the map store, the dispatcher and the planning processes; SUCCESS only once
        a planning process is warm (active means ready), FAILURE after ``startup_timeout``."""
        self._create_publishers()
        self._maps = MapStore(self._on_map_built)
        s = self._settings
        worker = PlannerWorker(memory_limit_mb(s.config.max_memory_mb),
                               on_event=lambda line: self.get_logger().info(line))
        self._dispatcher = Dispatcher(self._maps, self._planner_settings(), self._on_outcome,
                                      worker)
        self._dispatcher.start()
        if not self._wait_ready("configure"):
            self._stop_planning("the planner failed to configure")
            return TransitionCallbackReturn.FAILURE
        self._front.create()
        self._costmap.publish_grid = s.map_topic.lstrip("/") != COSTMAP_TOPIC
        self._costmap.create()
        frequency = s.expected_planner_frequency
        if frequency <= 0:  # Nav2 planner_server's warning, word for word
            self.get_logger().warning(
                f"The expected planner frequency parameter is {frequency:.4f} Hz. The value "
                "should to be greater than 0.0 to turn on duration overrrun warning messages")
        self.get_logger().info(f"configured: planners {', '.join(self._params.planners)}, "
                               f"backend {s.config.backend}, depth {s.depth}, primitives "
                               f"{s.primitives_path}")
        return TransitionCallbackReturn.SUCCESS

    def _create_publishers(self) -> None:
        """The publishers, once for the node's life (destroying entities while the executor
        builds its wait set is the race that killed the node; lifecycle publishers publish
        only while active anyway)."""
        if self._path_pub is not None:
            return
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = self.create_lifecycle_publisher(Path, "plan", 10)
        self._status_pub = self.create_lifecycle_publisher(
            String, "~/plan_status", QoSProfile(depth=STATUS_QUEUE_DEPTH,
                                                reliability=ReliabilityPolicy.RELIABLE))
        self._marker_pub = self.create_lifecycle_publisher(MarkerArray, "~/lattice_markers",
                                                           latched)
        self._trajectory = TrajectoryOut(self, self._settings.trajectory_topic)

    def _wait_ready(self, transition: str) -> bool:
        """True once a planning process is warm (logged); False, logged in one line, after
        ``startup_timeout``."""
        dispatcher = self._dispatcher
        if dispatcher is None:
            return False
        timeout_s = self._settings.startup_timeout
        t0 = time.monotonic()
        worker = dispatcher.worker
        if not worker.wait_ready(timeout_s, abort=lambda: not rclpy.ok(context=self.context)):
            self.get_logger().error(
                f"{transition} failed: no planning process was warm within startup_timeout "
                f"{timeout_s:g} s ({worker.census()})")
            return False
        info = worker.info
        self.get_logger().info(
            f"ready: planning processes {worker.pids} warm after "
            f"{time.monotonic() - t0:.1f} s (forkserver {worker.forkserver_pid()}; memory "
            f"limit {info.get('limit_vm_mb', 0):.0f} MB of address space each)")
        return True

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Open the subscriptions and the actions; SUCCESS only with a warm planning process."""
        s = self._settings
        if not self._wait_ready("activate"):
            return TransitionCallbackReturn.FAILURE
        map_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        sub = self.create_subscription
        self._inputs = [
            sub(OccupancyGrid, s.map_topic, self._on_map, map_qos, callback_group=self._topics),
            sub(PoseWithCovarianceStamped, "initialpose", self._on_initialpose, GOAL_QUEUE_DEPTH,
                callback_group=self._topics),
            sub(PoseWithCovarianceStamped, "amcl_pose", self._on_initialpose, map_qos,
                callback_group=self._topics),
            sub(PoseStamped, "start_pose", self._on_start_pose, GOAL_QUEUE_DEPTH,
                callback_group=self._topics)]
        self._inputs += self._predictions.subscribe(self, s.predicted_objects_topic,
                                                    self._topics)
        subs, goal_topics = goal_subscriptions(self, s.goal_topic, self._params.planners,
                                               self._on_goal, GOAL_QUEUE_DEPTH, self._topics)
        self._inputs += subs
        self._front.active = True
        self.get_logger().info(f"active: map on '{s.map_topic}', goals on "
                               + ", ".join(f"'{n}'" for n in goal_topics + self._front.available))
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._front.active = False
        self._drop_inputs()
        self._drain("the planner was deactivated")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop_planning("the planner was cleaned up")
        with self._lock:
            self._start = self._start_frame = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._front.active = False
        self._drop_inputs()
        self._stop_planning("the planner is shutting down")
        self.finished.set()
        return TransitionCallbackReturn.SUCCESS

    def _drop_inputs(self) -> None:
        for sub in self._inputs:
            self.destroy_subscription(sub)
        self._inputs = []

    def _drain(self, reason: str) -> None:
        """Answer every goal in flight (status and action result) and wait for it."""
        if self._dispatcher is not None and not self._dispatcher.drain(reason, DRAIN_TIMEOUT_S):
            self.get_logger().error("goals in flight not answered within "
                                    f"{DRAIN_TIMEOUT_S:g} s")
        if not rclpy.ok(context=self.context):
            return   # the executor no longer runs: no result can go out (SIGINT)
        if not self._front.wait_answered(DRAIN_TIMEOUT_S):
            self.get_logger().error("action results not sent within "
                                    f"{DRAIN_TIMEOUT_S:g} s")

    def _stop_planning(self, reason: str) -> None:
        self._drain(reason)
        if rclpy.ok(context=self.context) and self._dispatcher is not None:
            time.sleep(RESULT_GRACE_S)  # the last result responses go out from the executor
        if self._dispatcher is not None:
            self._dispatcher.stop()
            self._dispatcher = None
        if self._maps is not None:
            self._maps.stop()
            self._maps = None
        self._markers.clear()

    # ----------------------------------------------------------------- map and start

    def _on_map(self, msg: OccupancyGrid) -> None:
        """A new map version at once; converted and built on the map store's thread, so a
        goal arriving meanwhile waits for it (never "no map received yet")."""
        maps = self._maps
        if maps is None:  # a map still in flight while the node is cleaned up
            return
        maps.set_map(lambda: self._hosted_costmap(_map_of(msg)), self._grid_parameters())

    def _hosted_costmap(self, map_data: MapData) -> MapData:
        """Build the hosted global costmap from a new map (published and served to Nav2's
        clients) and return the map itself, which the planners plan on as before."""
        self._costmap.on_map(map_data)
        return map_data

    def _on_map_built(self, state) -> None:
        """On the map thread: log, and publish the lattice (or clear it for a bad map)."""
        self._markers.on_map(state, self, self._settings.map_frame, self._marker_pub)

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
        self._set_start(msg.pose.pose, msg.header.frame_id, "initialpose / amcl_pose")

    def _on_start_pose(self, msg: PoseStamped) -> None:
        self._set_start(msg.pose, msg.header.frame_id, "start_pose")

    # ----------------------------------------------------------------- requests

    def _on_goal(self, msg: PoseStamped, planner_id: str = "") -> None:
        with self._lock:
            start, frame = self._start, self._start_frame
        self._request(Interface.TOPIC, [msg], start, frame, planner_id=planner_id)

    def _on_action_goal(self, action: str, goal_handle) -> None:
        """An accepted action goal (arrival order, on the actions' callback group)."""
        goal = goal_handle.request
        goals = list(goal.goals) if action == THROUGH_POSES else [goal.goal]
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
        interface = Interface.THROUGH_POSES if action == THROUGH_POSES else Interface.ACTION
        req = self._request(interface, goals, start, start_frame, goal_handle, goal.planner_id)
        with self._lock:  # for a cancel request; an answered goal needs none
            if req.outcome is None:
                self._requests[bytes(goal_handle.goal_id.uuid)] = req

    def _on_action_cancel(self, goal_handle) -> None:
        req = self._requests.get(bytes(goal_handle.goal_id.uuid))
        if req is not None and self._dispatcher is not None:
            self._dispatcher.cancel(req.request_id, "canceled by the action client")

    def _request(self, interface: Interface, goals: list[PoseStamped], start, start_frame,
                 goal_handle=None, planner_id: str = "") -> Request:
        """Check a request and hand it to the dispatcher as one complete
        :class:`~qlattice_planner.server.request.PlanRequest`; failures are answered at once."""
        with self._lock:
            self._next_id += 1
            request_id = self._next_id
            params = self._params
        received = time.monotonic()
        req = Request(request_id, interface, goals[-1] if goals else PoseStamped(),
                      self.get_clock().now().nanoseconds, params.first.settings,
                      goal_handle=goal_handle)
        with self._lock:
            self._records[request_id] = req
        head = RequestHead(request_id, interface, planner_id, PlannerKind.GROVER, received)
        try:
            try:
                planner = params.planner_for(planner_id)
            except ValueError as exc:
                raise RequestError(ErrorCode.INVALID_PLANNER, str(exc)) from None
            s = req.settings = planner.settings
            head = RequestHead(request_id, interface, planner.planner_id, planner.kind, received)
            if not goals:
                raise RequestError(ErrorCode.NO_VIAPOINTS_GIVEN, "no goals given")
            start_pose, planar = self._check(req, s, goals, start, start_frame)
        except RequestError as exc:
            self._on_outcome(Outcome(head, exc.code, exc.message))
            return req
        req.moving = self._predictions.snapshot(
            req.received_ns, s.predicted_objects_max_age, s.map_frame,
            lattice_resolution_bound(self._maps.current() if self._maps else None,
                                     s.lattice_resolution), s.options.step_duration_s)
        req.warnings.extend(req.moving.notes)
        poses = [Pose2D(g.x, g.y, g.yaw) for g in planar]
        request = PlanRequest(head, Pose2D(start_pose.x, start_pose.y, start_pose.yaw),
                              poses[-1], tuple(poses[:-1]), req.moving)
        dispatcher = self._dispatcher
        if dispatcher is None:  # a goal still in flight while planning stops (shutdown)
            self._on_outcome(Outcome(head, ErrorCode.CANCELED, "the planner is shutting down"))
            return req
        dispatcher.submit(request)
        return req

    def _check(self, req: Request, s: Settings, goals: list[PoseStamped], start, start_frame):
        """Frames and poses of a request (the map itself is checked by the planner)."""
        for goal in goals:
            frame = goal.header.frame_id
            if frame and frame != s.map_frame:
                raise RequestError(ErrorCode.FRAME_MISMATCH, f"goal frame '{frame}' is not the "
                                   f"map frame '{s.map_frame}' (no tf2 transform in this node)")
        state = self._maps.current() if self._maps is not None else None
        map_frame = state.map_data.frame_id if state is not None and state.map_data else ""
        if map_frame and map_frame != s.map_frame:
            raise RequestError(ErrorCode.FRAME_MISMATCH, f"map frame '{map_frame}' is not "
                               f"map_frame '{s.map_frame}'")
        if start is None:
            raise RequestError(ErrorCode.START_OUTSIDE_MAP, "no start pose received yet (on "
                               "'initialpose', 'amcl_pose' or 'start_pose'; this node has no tf2 "
                               "for the robot's pose)")
        if isinstance(start, RequestError):
            raise start
        if start_frame and start_frame != s.map_frame:
            raise RequestError(ErrorCode.FRAME_MISMATCH, f"start frame '{start_frame}' is not the "
                               f"map frame '{s.map_frame}' (no tf2 transform in this node)")
        planar = []
        for i, goal in enumerate(goals):
            what = "goal" if len(goals) == 1 else f"goal {i + 1}"
            if not goal.header.frame_id:
                req.warnings.append(f"{what} has an empty frame_id; taken as '{s.map_frame}'")
            planar.append(pose_to_planar(goal.pose, goal.header.frame_id, what))
        req.warnings.extend(list(start.notes) + [n for g in planar for n in g.notes])
        return start, planar

    # ----------------------------------------------------------------- outcomes

    def _on_outcome(self, outcome: Outcome) -> None:
        """Every request ends here exactly once: action result, status, Path, markers."""
        with self._lock:
            req = self._records.pop(outcome.head.request_id, None)
        if req is None:  # pragma: no cover - every request is recorded before it is handed on
            self.get_logger().error(f"request {outcome.head.request_id}: an outcome without "
                                    "a request")
            return
        s = req.settings
        poses = None if outcome.result is None else outcome.result.path
        path, summary = None, None
        if outcome.code is ErrorCode.NONE and poses:
            speed = sum(s.primitives.speeds_mps) / len(s.primitives.speeds_mps)
            path = poses_to_path(poses, s.map_frame, req.received_ns, speed,
                                 outcome.result.path_times if outcome.result else None)
            summary = PathSummary(len(path.poses), poses[0], poses[-1],
                                  _stamp_s(path.poses[-1].header.stamp) - req.received_ns * 1e-9)
        status = status_document(outcome, req.interface.value, _stamp_s(req.goal.header.stamp),
                                 s.config.backend, s.config.policy.value, req.warnings, summary,
                                 req.moving.summary())
        req.outcome = outcome
        if req.goal_handle is not None:  # the action result first: its client waits on nothing else
            with self._lock:
                self._requests.pop(bytes(req.goal_handle.goal_id.uuid), None)
            self._front.answer(req.goal_handle, Answer(
                outcome.code, outcome.message,
                outcome.finished - outcome.head.received, path))
            self._warn_rate(outcome, s)
        if path is not None:
            self._trajectory.publish(path, self._publish, self._path_pub)  # Path, then Trajectory
            self._markers.on_path(outcome.map_version, path, self._maps, s.map_frame,
                                  req.received_ns, self._marker_pub, self)
        self._publish_status(outcome, status, path)

    def _warn_rate(self, outcome: Outcome, s: Settings) -> None:
        frequency = s.expected_planner_frequency
        took = outcome.finished - outcome.head.received
        if frequency > 0 and outcome.result is not None and took > 1.0 / frequency:
            self.get_logger().warning(  # Nav2 planner_server's warning, word for word
                f"Planner loop missed its desired rate of {frequency:.4f} Hz. Current loop "
                f"rate is {1.0 / took:.4f} Hz")

    def _publish(self, pub, msg) -> None:
        try:
            if pub is not None:
                pub.publish(msg)
        except Exception as exc:  # e.g. the context shut down while publishing
            if rclpy.ok(context=self.context):
                self.get_logger().error(f"publishing failed: {exc!r}")

    def _publish_status(self, outcome: Outcome, status: StatusDocument, path: Path | None) -> None:
        log, rid, code = self.get_logger(), outcome.head.request_id, outcome.code
        if code is ErrorCode.NONE:
            ms = 1e3 * (outcome.finished - outcome.head.received)
            log.info(f"request {rid}: path of {len(path.poses) if path else 0} poses, {ms:.1f} ms")
        elif code is ErrorCode.CANCELED:
            log.info(f"request {rid}: CANCELED ({outcome.message})")
        else:
            log.warning(f"request {rid}: {code.value}: {outcome.message}")
        self._publish(self._status_pub, String(data=status_json(status)))

    # ----------------------------------------------------------------- shutdown

    def destroy_node(self) -> None:
        """After the executor stopped spinning: the action servers go with the node."""
        self._front.active = False
        self._drop_inputs()
        self._stop_planning("the planner is shutting down")
        self._front.destroy()
        self._costmap.destroy()
        super().destroy_node()


def _map_of(msg: OccupancyGrid) -> MapData:
    """The map of a message; MapError (the store's rejection) naming what is wrong."""
    try:
        return occupancy_grid_to_map(msg)
    except RequestError as exc:
        raise MapError(exc.message) from None


def _stamp_s(stamp) -> float:
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def main(args=None) -> int:
    """The ``qlattice_planner_node`` executable (see :func:`.startup.run_node`)."""
    return run_node(PlannerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
