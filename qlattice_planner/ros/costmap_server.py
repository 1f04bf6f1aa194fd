"""The global costmap the node hosts, as Nav2's planner_server hosts its own.

Names as in Nav2 Jazzy (relative to the node's namespace):

- topics ``global_costmap/costmap`` (nav_msgs/OccupancyGrid, Nav2's translation table) and
  ``global_costmap/costmap_raw`` (nav2_msgs/Costmap), reliable and transient local, depth 1;
- services ``global_costmap/get_costmap`` (GetCostmap), ``global_costmap/
  clear_entirely_global_costmap`` (ClearEntireCostmap, what Nav2's default behaviour tree
  calls in its recovery), ``global_costmap/clear_except_global_costmap``,
  ``global_costmap/clear_around_global_costmap`` and ``is_path_valid`` (IsPathValid).

The costmap is built from the map the node plans on (:meth:`CostmapServer.on_map`, the one
entry point), with the ``global_costmap.*`` parameters of
:data:`~qlattice_planner.params.COSTMAP_PARAMETERS`; the planners then plan on the costmap
(its OccupancyGrid values: >= 99 blocks, 1..98 costs). The planners take the costmap's
footprint (:meth:`CostmapServer.vehicle_options`, :meth:`CostmapServer.grid_parameters`): a
``footprint`` polygon sweeps its cells along every primitive (the lattice grid then not
inflated); without one the disc of ``global_costmap.robot_radius`` (the grid's inflation),
the node-level ``robot_radius`` being its deprecated alias
(:func:`~qlattice_planner.costmap.footprint.planner_disc`). Entities are created once, at the
first configure, and destroyed with the node (never from a transition, which would race the
executor's wait set); the lifecycle publishers publish only while the node is active.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from nav2_msgs.msg import Costmap as CostmapMsg
from nav2_msgs.srv import (
    ClearCostmapAroundRobot,
    ClearCostmapExceptRegion,
    ClearEntireCostmap,
    GetCostmap,
    IsPathValid,
)
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ..costmap import (
    ClearKind,
    Costmap,
    CostmapSettings,
    InflationSettings,
    PathValidity,
    StaticLayerSettings,
    build_costmap,
    check_path,
    costmap_plugins,
    footprint_from_radius,
    footprint_from_string,
)
from ..costmap.footprint import is_footprint_given, planner_disc
from ..mapplan.options import MapPlanOptions
from ..maps.model import MapData
from ..params import COSTMAP_PARAMETERS, CostmapParameters, costmap_parameters, default
from ..server.mapstore import GridParameters
from .conversions import PlanarPose, RequestError, ns_to_time, pose_to_planar
from .startup import descriptor

#: Topic and service names (Nav2's).
COSTMAP_TOPIC = "global_costmap/costmap"
COSTMAP_RAW_TOPIC = "global_costmap/costmap_raw"
GET_COSTMAP = "global_costmap/get_costmap"
IS_PATH_VALID = "is_path_valid"
CLEAR_SERVICES = {kind: f"global_costmap/{kind.value}" for kind in ClearKind}

#: The node-level ``robot_radius``'s default: at it, the deprecated alias defers to the costmap.
_NODE_RADIUS_DEFAULT = float(default("robot_radius"))


def settings_from_values(values: CostmapParameters, frame_id: str) -> CostmapSettings:
    """CostmapSettings of checked ``global_costmap.*`` values; ValueError (one line) if bad."""
    padding = values.footprint_padding
    footprint = (footprint_from_string(values.footprint, padding)
                 if is_footprint_given(values.footprint)
                 else footprint_from_radius(values.robot_radius, padding))
    static = StaticLayerSettings(values.track_unknown_space, values.lethal_cost_threshold,
                                 values.unknown_cost_value, values.trinary_costmap)
    inflation = InflationSettings(values.inflation_radius, values.cost_scaling_factor,
                                  values.inflate_unknown, values.inflate_around_unknown)
    return CostmapSettings(footprint, costmap_plugins(values.plugins), static, inflation,
                           frame_id, values.resolution)


def costmap_message(costmap: Costmap | None, load_ns: int, update_ns: int,
                    frame_id: str) -> CostmapMsg:
    """nav2_msgs/Costmap of the master grid (an empty one, size 0, before any map)."""
    msg = CostmapMsg()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_time(update_ns)
    meta = msg.metadata
    meta.map_load_time, meta.update_time = ns_to_time(load_ns), ns_to_time(update_ns)
    if costmap is None:
        return msg
    meta.resolution = float(costmap.resolution_m)
    meta.size_x, meta.size_y = costmap.size_x, costmap.size_y
    meta.origin.position.x, meta.origin.position.y = map(float, costmap.origin_xy_m)
    meta.origin.orientation.w = 1.0
    msg.data = costmap.costs.tobytes()
    return msg


def occupancy_message(costmap: Costmap, update_ns: int, frame_id: str) -> OccupancyGrid:
    """``global_costmap/costmap``: the costs through Nav2's translation table."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = msg.info.map_load_time = ns_to_time(update_ns)
    msg.info.resolution = float(costmap.resolution_m)
    msg.info.width, msg.info.height = costmap.size_x, costmap.size_y
    msg.info.origin.position.x, msg.info.origin.position.y = map(float, costmap.origin_xy_m)
    msg.info.origin.orientation.w = 1.0
    msg.data = costmap.occupancy().tobytes()
    return msg


class CostmapServer:
    """The node's global costmap: parameters, topics and services (see the module docstring).

    Parameters
    ----------
    node : rclpy LifecycleNode
    robot_pose : callable
        The robot's last known pose (a PlanarPose; anything else: unknown): IsPathValid starts
        at the path pose closest to it, as Nav2's does.
    allow_unknown : callable
        Whether unknown cells are allowed on a path (the node's ``allow_unknown``).
    """

    def __init__(self, node, robot_pose: Callable[[], object],
                 allow_unknown: Callable[[], bool]) -> None:
        self._node = node
        self._robot_pose = robot_pose
        self._allow_unknown = allow_unknown
        declared = {}
        for name, param in COSTMAP_PARAMETERS.items():
            d: ParameterDescriptor = descriptor(param)
            d.read_only = True
            declared[name] = node.declare_parameter(name, param.default, d).value
        values = costmap_parameters(declared)   # ValueError: bad parameters
        frame = node.get_parameter("map_frame").value
        self.settings = settings_from_values(values, frame)
        self._costmap_radius_m = float(values.robot_radius)
        self._noted_radius: float | None = None
        if self.polygon_m:
            node.get_logger().info(f"planners check global_costmap.footprint "
                                   f"({len(self.polygon_m)} points), not robot_radius")
        self._frequency_hz = float(values.publish_frequency)
        self._lock = threading.Lock()
        self._static: MapData | None = None
        self._costmap: Costmap | None = None
        self._load_ns = self._update_ns = 0
        self._dirty = False
        self._entities: list = []
        self._grid_pub: Any = None
        self._raw_pub: Any = None
        self._timer: Any = None
        #: False while the node's own map input is ``global_costmap/costmap`` (a standalone
        #: costmap owns that topic): publishing there would feed the node its own output.
        self.publish_grid = True

    # ----------------------------------------------------------------- the planners' robot

    @property
    def polygon_m(self) -> tuple[tuple[float, float], ...]:
        """The footprint polygon the planners check (padded), () for the disc case."""
        footprint = self.settings.footprint
        return () if footprint.is_disc else footprint.points_m

    def vehicle_options(self, options: MapPlanOptions) -> MapPlanOptions:
        """A planner's options with the costmap's robot: its footprint polygon, or the disc
        of :meth:`disc_radius_m` (the radius moving obstacles are rasterised with)."""
        if not self.polygon_m:
            return replace(options, robot_radius_m=self.disc_radius_m(options.robot_radius_m))
        return replace(options, footprint_m=self.polygon_m, robot_radius_m=0.0)

    def grid_parameters(self, params: GridParameters) -> GridParameters:
        """The lattice grid's parameters with its inflation radius: the disc of
        :meth:`disc_radius_m`, 0 with a polygon (its primitives carry it)."""
        if self.polygon_m:
            return replace(params, robot_radius_m=0.0)
        return replace(params, robot_radius_m=self.disc_radius_m(params.robot_radius_m))

    def disc_radius_m(self, node_radius_m: float) -> float:
        """The planners' disc: ``global_costmap.robot_radius``, or the deprecated node-level
        ``robot_radius`` where it is set to something else (warned once per value)."""
        disc = planner_disc(self._costmap_radius_m, node_radius_m, _NODE_RADIUS_DEFAULT)
        if disc.note and self._noted_radius != node_radius_m:
            self._noted_radius = node_radius_m
            self._node.get_logger().warning(disc.note)
        return disc.radius_m

    # ----------------------------------------------------------------- entities

    def create(self) -> None:
        """Publishers, services and the publishing timer, once (the first configure)."""
        if self._grid_pub is not None:
            return
        node = self._node
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._grid_pub = node.create_lifecycle_publisher(OccupancyGrid, COSTMAP_TOPIC, latched)
        self._raw_pub = node.create_lifecycle_publisher(CostmapMsg, COSTMAP_RAW_TOPIC, latched)
        group = MutuallyExclusiveCallbackGroup()
        service = node.create_service
        self._entities = [
            service(GetCostmap, GET_COSTMAP, self._on_get_costmap, callback_group=group),
            service(IsPathValid, IS_PATH_VALID, self._on_is_path_valid, callback_group=group),
            service(ClearEntireCostmap, CLEAR_SERVICES[ClearKind.ENTIRELY],
                    lambda req, resp: self._on_clear(ClearKind.ENTIRELY, resp),
                    callback_group=group),
            service(ClearCostmapExceptRegion, CLEAR_SERVICES[ClearKind.EXCEPT_REGION],
                    lambda req, resp: self._on_clear(ClearKind.EXCEPT_REGION, resp,
                                                     req.reset_distance), callback_group=group),
            service(ClearCostmapAroundRobot, CLEAR_SERVICES[ClearKind.AROUND_ROBOT],
                    lambda req, resp: self._on_clear(ClearKind.AROUND_ROBOT, resp,
                                                     req.reset_distance), callback_group=group)]
        if self._frequency_hz > 0:
            self._timer = node.create_timer(1.0 / self._frequency_hz, self._publish_if_changed,
                                            callback_group=group)
        node.get_logger().info(
            f"global costmap: {self.settings.footprint.describe()} (inscribed "
            f"{self.settings.footprint.inscribed_radius_m:.3f} m), plugins "
            f"{', '.join(self.settings.plugins)}, inflation_radius "
            f"{self.settings.inflation.inflation_radius_m:g} m")

    def destroy(self) -> None:
        """Services and timer (with the node, after the executor stopped spinning)."""
        for srv in self._entities:
            self._node.destroy_service(srv)
        self._entities = []
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None

    # ----------------------------------------------------------------- the map

    def on_map(self, map_data: MapData) -> MapData:
        """A new static map: the costmap built from it (published, served), and returned."""
        t0 = time.perf_counter()
        costmap = build_costmap(map_data, self.settings)
        now = self._node.get_clock().now().nanoseconds
        with self._lock:
            changed = not costmap.same_grid(self._costmap)
            self._static, self._costmap = map_data, costmap
            self._load_ns = now
            if changed:
                self._update_ns, self._dirty = now, True
        self._node.get_logger().info(
            f"global costmap {costmap.size_x}x{costmap.size_y} at {costmap.resolution_m:g} m "
            f"built in {1e3 * (time.perf_counter() - t0):.1f} ms"
            + (" (the map was a costmap: read back, not inflated again)"
               if costmap.from_costmap else "") + ("" if changed else ", unchanged"))
        if self._timer is None and changed:
            self._publish_if_changed()
        return costmap.as_map_data()

    def current(self) -> Costmap | None:
        with self._lock:
            return self._costmap

    def _publish_if_changed(self) -> None:
        with self._lock:
            costmap, dirty, update_ns, load_ns = (self._costmap, self._dirty, self._update_ns,
                                                  self._load_ns)
            self._dirty = False
        if not dirty or costmap is None:
            return
        frame = self.settings.global_frame
        try:
            if self.publish_grid:
                self._grid_pub.publish(occupancy_message(costmap, update_ns, frame))
            self._raw_pub.publish(costmap_message(costmap, load_ns, update_ns, frame))
        except Exception as exc:  # e.g. the context shut down while publishing
            self._node.get_logger().error(f"global costmap: publishing failed: {exc!r}")

    # ----------------------------------------------------------------- services

    def _on_get_costmap(self, request, response):
        with self._lock:
            costmap, load_ns, update_ns = self._costmap, self._load_ns, self._update_ns
        if costmap is None:
            self._node.get_logger().warning("get_costmap: no map received yet; answering an "
                                            "empty costmap (size 0)")
        response.map = costmap_message(costmap, load_ns, update_ns, self.settings.global_frame)
        return response

    def _on_clear(self, kind: ClearKind, response, reset_distance: float | None = None):
        """Nav2 resets clearable layers only; static and inflation are not: re-derive."""
        with self._lock:
            static = self._static
        if static is None:
            self._node.get_logger().info(f"{kind.value}: no map yet, nothing to clear")
            return response
        rebuilt = build_costmap(static, self.settings)
        now = self._node.get_clock().now().nanoseconds
        with self._lock:
            self._costmap, self._update_ns, self._dirty = rebuilt, now, True
        where = "" if reset_distance is None else f" (reset_distance {reset_distance:g} m)"
        self._node.get_logger().info(
            f"{kind.value}{where}: costmap re-derived from the static map (the static and "
            "inflation layers are not clearable)")
        if self._timer is None:
            self._publish_if_changed()
        return response

    def _on_is_path_valid(self, request, response):
        answer = self.check(request.path)
        response.is_valid = answer.is_valid
        response.invalid_pose_indices = list(answer.invalid_pose_indices)
        if not answer.is_valid:
            self._node.get_logger().info(f"is_path_valid: invalid: {answer.reason}")
        return response

    def check(self, path) -> PathValidity:
        """IsPathValid of a nav_msgs/Path on the current costmap (see costmap.validity)."""
        costmap = self.current()
        frame = self.settings.global_frame
        if costmap is None:
            return PathValidity(False, tuple(range(len(path.poses))), 0,
                                "no costmap yet (no map received)")
        if path.header.frame_id and path.header.frame_id != frame:
            return PathValidity(False, tuple(range(len(path.poses))), 0,
                                f"path frame '{path.header.frame_id}' is not the costmap's "
                                f"'{frame}' (no tf2 transform in this node)")
        poses = []
        for i, stamped in enumerate(path.poses):
            try:
                p = pose_to_planar(stamped.pose, stamped.header.frame_id, f"path pose {i}")
            except RequestError as exc:
                return PathValidity(False, (i,), 0, exc.message)
            poses.append((p.x, p.y, p.yaw))
        robot = self._robot_pose()
        robot_xy = (robot.x, robot.y) if isinstance(robot, PlanarPose) else None
        return check_path(costmap, poses, self.settings.footprint, self._allow_unknown(),
                          robot_xy)
