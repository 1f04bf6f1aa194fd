"""Conversions between ROS 2 messages and the ROS-free lattice objects.

Everything here is a plain function of messages and core objects (no node, no
executor), so it is unit-tested without DDS. Conventions:

- OccupancyGrid: row-major ``data[my * width + mx]``; ``origin`` is the pose of
  the outer corner of cell (0, 0). Lattice cells are ``grid.cell_center(ix, iy)
  = origin + (cell + 0.5) * lattice_resolution`` (see ``maps.lattice_builder``).
- A Path holds the planner's poses (the start pose, the primitives' own poses,
  the configuration reached; see :mod:`qlattice_planner.mapplan.geometry`), each
  stamped with the request time plus its planned arrival.
- A request failure is a :class:`RequestError` carrying the status error code.
"""

from __future__ import annotations

import array
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid, Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..maps.model import MapData
from ..maps.moving import MAX_COORDINATE_M
from ..results import ErrorCode, PlanningError

#: A quaternion whose norm is at most this is "zero" and cannot be normalised.
QUATERNION_ZERO_NORM = 1e-6
#: Norm deviation from 1 above which normalising is reported as a warning.
QUATERNION_NORM_TOLERANCE = 1e-3
#: Largest origin yaw (rad) still treated as an unrotated map.
MAP_YAW_TOLERANCE = 1e-6
#: Lattice-point and obstacle markers are left out above this many points (RViz gets slow).
MAX_POINT_MARKERS = 50_000


class RequestError(PlanningError):
    """A planning request fails with a status ``code`` and a message."""


# --------------------------------------------------------------------------- time


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_time(ns: int) -> Time:
    ns = max(0, int(ns))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


# --------------------------------------------------------------------------- maps


def _wire_resolution(value: float) -> float:
    """The resolution a map was made with: OccupancyGrid carries it as float32, so 0.05
    arrives as 0.05000000074505806; the shortest decimal that float32 rounds to the same
    value (0.05) is taken, so a robot radius of 0.05 m is exactly one map cell again and
    a 0.1 m lattice exactly two (the node then builds the same lattice as the command line)."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        return value
    return float(np.format_float_positional(np.float32(value), unique=True, trim="-"))


def occupancy_grid_to_map(msg: OccupancyGrid) -> MapData:
    """MapData from an OccupancyGrid; RequestError INVALID_MAP when malformed.

    Checked: width and height >= 1, ``len(data) == width * height``, values in
    -1..100 (101..127 and -2..-128 are no occupancy, so rejected rather than read as
    occupied), finite resolution > 0, finite origin, the map within +-1e6 m, unrotated
    origin (no tf2 here).
    """
    info = msg.info
    w, h = int(info.width), int(info.height)
    res = _wire_resolution(info.resolution)
    n = len(msg.data)
    if w < 1 or h < 1:
        raise RequestError(ErrorCode.INVALID_MAP, f"map size {w}x{h} is empty")
    if n != w * h:
        raise RequestError(ErrorCode.INVALID_MAP, f"map data has {n} cells, width*height = {w}*{h} = {w * h}")
    if not math.isfinite(res) or res <= 0.0:
        raise RequestError(ErrorCode.INVALID_MAP, f"map resolution must be finite and > 0, got {res}")
    ox, oy = float(info.origin.position.x), float(info.origin.position.y)
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise RequestError(ErrorCode.INVALID_MAP, f"map origin must be finite, got ({ox}, {oy})")
    if max(abs(ox), abs(oy), abs(ox + w * res), abs(oy + h * res)) > MAX_COORDINATE_M:
        raise RequestError(ErrorCode.INVALID_MAP, f"map origin ({ox:.6g}, {oy:.6g}) m with "
                           f"{w}x{h} cells of {res:g} m reaches beyond the planner's range of "
                           f"+-{MAX_COORDINATE_M:g} m")
    q = info.origin.orientation
    comps = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(c) for c in comps):
        raise RequestError(ErrorCode.INVALID_MAP, "map origin orientation is not finite")
    if math.sqrt(sum(c * c for c in comps)) > QUATERNION_ZERO_NORM:  # zero: identity
        yaw = yaw_from_quaternion(normalize_quaternion(*comps)[0])
        if abs(yaw) > MAP_YAW_TOLERANCE or abs(q.x) + abs(q.y) > MAP_YAW_TOLERANCE:
            raise RequestError(ErrorCode.INVALID_MAP, f"rotated map origins are not supported "
                               f"(origin yaw {yaw:.6g} rad)")
    if isinstance(msg.data, array.array):
        data = np.frombuffer(msg.data, dtype=np.int8)
    else:
        data = np.asarray(msg.data, dtype=np.int64).astype(np.int8)
    occupancy = data.reshape(h, w).copy()
    bad = (occupancy < -1) | (occupancy > 100)
    if bad.any():
        ys, xs = np.nonzero(bad)
        raise RequestError(ErrorCode.INVALID_MAP, f"map data has {len(xs)} values outside "
                           f"-1..100 (OccupancyGrid: -1 unknown, 0..100 occupancy), first "
                           f"{int(occupancy[ys[0], xs[0]])} at cell ({int(xs[0])}, {int(ys[0])})")
    return MapData(occupancy=occupancy, resolution_m=res, origin_xy_m=(ox, oy),
                   frame_id=msg.header.frame_id)


def map_to_occupancy_grid(map_data: MapData, stamp_ns: int = 0) -> OccupancyGrid:
    """OccupancyGrid of a MapData (the inverse of :func:`occupancy_grid_to_map`)."""
    msg = OccupancyGrid()
    msg.header = Header(frame_id=map_data.frame_id, stamp=ns_to_time(stamp_ns))
    msg.info.map_load_time = ns_to_time(stamp_ns)
    msg.info.resolution = float(map_data.resolution_m)
    msg.info.width, msg.info.height = map_data.width, map_data.height
    msg.info.origin.position.x, msg.info.origin.position.y = map(float, map_data.origin_xy_m)
    msg.info.origin.orientation.w = 1.0
    msg.data = array.array("b", np.ascontiguousarray(map_data.occupancy, dtype=np.int8).tobytes())
    return msg


def occupied_to_map(occupied: np.ndarray, resolution_m: float,
                    origin_xy_m: tuple[float, float] = (0.0, 0.0),
                    frame_id: str = "map") -> MapData:
    """MapData with 100 in the occupied cells of ``occupied[y, x]`` and 0 elsewhere."""
    occupancy = np.where(np.asarray(occupied, dtype=bool), 100, 0).astype(np.int8)
    return MapData(occupancy=occupancy, resolution_m=float(resolution_m),
                   origin_xy_m=(float(origin_xy_m[0]), float(origin_xy_m[1])), frame_id=frame_id)


# --------------------------------------------------------------------------- poses


def normalize_quaternion(x: float, y: float, z: float, w: float) -> tuple[tuple[float, ...], str]:
    """Unit quaternion and a note ("" when it already was a unit quaternion).

    Raises ValueError, saying why, for non-finite components or a zero quaternion.
    """
    comps = (float(x), float(y), float(z), float(w))
    if not all(math.isfinite(c) for c in comps):
        raise ValueError(f"orientation quaternion has non-finite components {comps}; rejected")
    norm = math.sqrt(sum(c * c for c in comps))
    if norm <= QUATERNION_ZERO_NORM:
        raise ValueError(f"orientation quaternion is zero (norm {norm:.3g}); rejected, "
                         "cannot normalise")
    note = ""
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        note = f"orientation quaternion of norm {norm:.6g} normalised"
    return tuple(c / norm for c in comps), note


def yaw_from_quaternion(q: Sequence[float]) -> float:
    """Yaw (rotation about z) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


@dataclass(frozen=True)
class PlanarPose:
    """A validated pose in the plane: position (m), yaw (rad), frame, and notes."""

    x: float
    y: float
    yaw: float
    frame_id: str
    notes: tuple[str, ...] = ()


def pose_to_planar(pose: Pose, frame_id: str, what: str = "goal") -> PlanarPose:
    """Validate a pose: finite position, normalisable quaternion.

    ``what`` is ``start`` or ``goal``; a non-finite position raises RequestError
    ``START_OUTSIDE_MAP`` / ``GOAL_OUTSIDE_MAP`` (it lies in no cell of the map), an x or
    y beyond :data:`~qlattice_planner.maps.moving.MAX_COORDINATE_M` (1e6 m, where cell
    arithmetic stops being exact and no map reaches) or a zero or non-finite quaternion
    ``INVALID_POSE``, with the reason.
    """
    code = ErrorCode.START_OUTSIDE_MAP if what == "start" else ErrorCode.GOAL_OUTSIDE_MAP
    p = pose.position
    if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
        raise RequestError(code, f"{what} pose rejected: position ({p.x}, {p.y}, {p.z}) is not finite")
    if max(abs(p.x), abs(p.y)) > MAX_COORDINATE_M:
        raise RequestError(ErrorCode.INVALID_POSE, f"{what} pose rejected: position ({p.x:.6g}, "
                           f"{p.y:.6g}) m lies beyond the planner's range of +-{MAX_COORDINATE_M:g}"
                           " m from the map frame's origin")
    q = pose.orientation
    try:
        unit, note = normalize_quaternion(q.x, q.y, q.z, q.w)
    except ValueError as exc:  # its position may be fine: not an OUTSIDE_MAP
        raise RequestError(ErrorCode.INVALID_POSE, f"{what} pose rejected: {exc}") from None
    notes = (f"{what} pose: {note}",) if note else ()
    return PlanarPose(float(p.x), float(p.y), yaw_from_quaternion(unit), frame_id, notes)


# --------------------------------------------------------------------------- markers


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(grid, cells: Iterable[tuple[int, int]], z: float = 0.0) -> list[Point]:
    out = []
    for ix, iy in cells:
        x, y = grid.cell_center(int(ix), int(iy))
        out.append(Point(x=float(x), y=float(y), z=z))
    return out


def _marker(header: Header, ns: str, mtype: int, scale: float, color: ColorRGBA) -> Marker:
    m = Marker(header=header, ns=ns, id=0, type=mtype, action=Marker.ADD, color=color)
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = scale
    return m


def trajectory_marker(path: Path, resolution_m: float, header: Header | None = None,
                      first: Point | None = None) -> Marker:
    """The ``trajectory`` LINE_STRIP through a Path's poses (``first`` before them)."""
    tm = _marker(header or path.header, "trajectory", Marker.LINE_STRIP, 0.1 * resolution_m,
                 _color(0.1, 0.4, 1.0, 1.0))
    tm.points = ([first] if first is not None else []) + [
        Point(x=p.pose.position.x, y=p.pose.position.y, z=0.05) for p in path.poses]
    return tm


def with_trajectory(markers: MarkerArray, path: Path, resolution_m: float) -> MarkerArray:
    """Lattice markers built once per map plus a plan's trajectory (no rebuild per plan)."""
    return MarkerArray(markers=list(markers.markers) + [trajectory_marker(path, resolution_m)])


def lattice_markers(grid, frame_id: str, stamp_ns: int = 0,
                    goals: Sequence[tuple[int, int]] = (),
                    path: Path | None = None,
                    start: tuple[int, int] | None = None,
                    window: tuple[int, int, int, int] | None = None) -> MarkerArray:
    """MarkerArray: lattice points, C_obs cells, goal set, trajectory (and planning window).

    Namespaces ``lattice_points``, ``obstacles``, ``goals``, ``trajectory``,
    ``window``; the first marker is DELETEALL so stale ones disappear.
    ``goals``/``start`` are cells of ``grid``; ``window`` is (ox, oy, w, h) in cells.
    """
    header = Header(frame_id=frame_id, stamp=ns_to_time(stamp_ns))
    res = float(grid.lattice_resolution_m)
    h, w = grid.occupied.shape
    markers = [Marker(header=header, action=Marker.DELETEALL)]

    def marker(ns: str, mtype: int, scale: float, color: ColorRGBA) -> Marker:
        return _marker(header, ns, mtype, scale, color)

    if w * h <= MAX_POINT_MARKERS:
        pts = marker("lattice_points", Marker.SPHERE_LIST, 0.15 * res, _color(0.3, 0.3, 0.3, 0.8))
        ys, xs = np.nonzero(np.ones((h, w), dtype=bool))
        pts.points = _points(grid, zip(xs, ys))
        markers.append(pts)
    ys, xs = np.nonzero(grid.occupied)
    if len(xs) <= MAX_POINT_MARKERS:
        obs = marker("obstacles", Marker.CUBE_LIST, res, _color(0.1, 0.1, 0.1, 0.9))
        obs.scale.z = 0.1 * res
        obs.points = _points(grid, zip(xs, ys))
        markers.append(obs)
    if goals:
        gm = marker("goals", Marker.CUBE_LIST, 0.8 * res, _color(0.9, 0.2, 0.2, 0.6))
        gm.scale.z = 0.05 * res
        gm.points = _points(grid, goals, 0.01)
        markers.append(gm)
    if path is not None and path.poses:
        markers.append(trajectory_marker(path, res, header,
                                         _points(grid, [start], 0.05)[0] if start is not None else None))
    if window is not None:
        ox, oy, ww, wh = window
        x0, y0 = grid.origin_xy_m
        wm = marker("window", Marker.LINE_STRIP, 0.05 * res, _color(1.0, 0.6, 0.0, 1.0))
        corners = [(ox, oy), (ox + ww, oy), (ox + ww, oy + wh), (ox, oy + wh), (ox, oy)]
        wm.points = [Point(x=x0 + cx * res, y=y0 + cy * res, z=0.02) for cx, cy in corners]
        markers.append(wm)
    return MarkerArray(markers=markers)


def poses_to_path(poses: Sequence[Sequence[float]], frame_id: str, stamp_ns: int,
                  speed_mps: float = 1.0, times_s: Sequence[float] | None = None) -> Path:
    """nav_msgs/Path of planned poses ``[x, y, yaw]`` (metres, radians, map frame).

    Each pose is stamped with its planned time: the plan start ``stamp_ns`` plus
    ``times_s`` (the plan's own times: step x step_duration, intermediate poses
    interpolated), or without them the distance driven so far at ``speed_mps``
    (a turn in place takes no time then).
    """
    path = Path()
    path.header = Header(frame_id=frame_id, stamp=ns_to_time(stamp_ns))
    travelled = 0.0
    previous = None
    for i, (x, y, yaw) in enumerate(poses):
        if previous is not None:
            travelled += math.hypot(x - previous[0], y - previous[1])
        previous = (x, y)
        offset_s = times_s[i] if times_s is not None else travelled / speed_mps
        ps = PoseStamped()
        ps.header = Header(frame_id=frame_id, stamp=ns_to_time(stamp_ns + round(offset_s * 1e9)))
        ps.pose = Pose(position=Point(x=float(x), y=float(y), z=0.0),
                       orientation=quaternion_from_yaw(float(yaw)))
        path.poses.append(ps)
    return path
