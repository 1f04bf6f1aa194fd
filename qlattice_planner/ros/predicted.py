"""Autoware ``PredictedObjects`` in: moving obstacles for the spatiotemporal search.

The node subscribes to ``predicted_objects_topic``
(``autoware_perception_msgs/msg/PredictedObjects``; the bundled build or a real Autoware
install). Each object becomes a :class:`~qlattice_planner.maps.moving.MetricObstacle`:

- its **most confident predicted path** (poses every ``time_step``, the first at the
  message's header stamp; ties: the first path); an object without predicted paths stands
  at its initial pose;
- its **shape footprint**: BOUNDING_BOX (dimensions x = length along its yaw, y = width),
  CYLINDER (diameter dimensions.x), POLYGON (``footprint`` in the object's frame).

At a request the latest message is taken as it was received: its times become seconds
from the request time (the plan start, step boundary 0). A message older than
``predicted_objects_max_age`` at the request, stamped more than
:data:`MAX_STAMP_AHEAD_S` after it (a clock fault: its predictions would reach absurdly far),
with an empty frame or in a frame other than the map frame (this node has no tf2), is not
planned with: its objects are dropped and the status says how many and why. So is, one by
one, an object that cannot be planned with: a shape without a footprint, a predicted path
with a time step of 0, a non-finite pose or confidence, or what
:func:`~qlattice_planner.maps.moving.unrasterisable` refuses on the request's lattice (a pose
beyond 1e6 m, a footprint reaching beyond 50 m, a motion too fast to sample within a step);
the plan goes on with the others and a warning names each dropped object and why.
Importing this module does not import rclpy.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from ..maps.moving import Footprint, MetricObstacle, horizon_s, unrasterisable
from ..server.job import MovingInputs
from ..server.mapstore import MapState

try:  # Autoware's interfaces: the real package, or the bundled build (tools/build_interfaces.py)
    from autoware_perception_msgs.msg import PredictedObjects, Shape
except ImportError:  # pragma: no cover - the bundled build is part of setup
    PredictedObjects = Shape = None

#: Seconds a message's stamp may lie after the request time (clock skew between the
#: perception and planning computers); a later stamp is a clock fault and is dropped.
MAX_STAMP_AHEAD_S = 1.0


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _footprint(shape) -> Footprint | str:
    """The object's footprint, or why it has none."""
    d = shape.dimensions
    if shape.type == 0:  # BOUNDING_BOX
        if not (d.x > 0 and d.y > 0 and math.isfinite(d.x) and math.isfinite(d.y)):
            return f"bounding box of dimensions {d.x:g} x {d.y:g}"
        return Footprint.box(float(d.x), float(d.y))
    if shape.type == 1:  # CYLINDER
        if not (d.x > 0 and math.isfinite(d.x)):
            return f"cylinder of diameter {d.x:g}"
        return Footprint.disc(float(d.x) / 2.0)
    if shape.type == 2:  # POLYGON
        points = [(float(p.x), float(p.y)) for p in shape.footprint.points]
        if len(points) < 3 or not all(map(math.isfinite, np.ravel(points))):
            return f"polygon of {len(points)} points"
        return Footprint.from_polygon(points)
    return f"shape type {shape.type}"


def _uuid(obj) -> str:
    return bytes(obj.object_id.uuid).hex()[:8]


@dataclass(frozen=True)
class Received:
    """One PredictedObjects message as converted on receipt (times relative to its stamp)."""

    stamp_ns: int
    frame_id: str
    obstacles: tuple[MetricObstacle, ...]
    skipped: tuple[str, ...]


def convert(msg) -> Received:
    """Every object of a PredictedObjects message (start times relative to its stamp)."""
    obstacles, skipped = [], []
    for i, obj in enumerate(msg.objects):
        name = f"object {i} ({_uuid(obj)})"
        footprint = _footprint(obj.shape)
        if isinstance(footprint, str):
            skipped.append(f"{name}: {footprint}")
            continue
        paths = list(obj.kinematics.predicted_paths)
        if not all(math.isfinite(p.confidence) for p in paths):
            skipped.append(f"{name}: a predicted path has a non-finite confidence "
                           f"{[p.confidence for p in paths]}")
            continue
        best = max(paths, key=lambda p: p.confidence, default=None) if paths else None
        if best is not None and len(best.path) > 0:
            poses = np.array([[p.position.x, p.position.y, _yaw(p.orientation)] for p in best.path])
            step = best.time_step.sec + best.time_step.nanosec * 1e-9
            if len(poses) > 1 and not step > 0:
                skipped.append(f"{name}: predicted path of {len(poses)} poses with time_step 0")
                continue
        else:
            pose = obj.kinematics.initial_pose_with_covariance.pose
            poses = np.array([[pose.position.x, pose.position.y, _yaw(pose.orientation)]])
            step = 0.0
        if not np.isfinite(poses).all():
            skipped.append(f"{name}: predicted path with non-finite poses")
            continue
        obstacles.append(MetricObstacle(name, footprint, poses, 0.0, float(step) or 1.0, None))
    stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
    return Received(stamp, msg.header.frame_id, tuple(obstacles), tuple(skipped))


def _unusable_message(latest: Received, age_s: float, max_age_s: float, map_frame: str) -> str:
    """Why a whole message is not planned with ("" when it is)."""
    if not latest.frame_id:
        return "PredictedObjects with an empty frame_id (its frame is unknown)"
    if latest.frame_id != map_frame:
        return (f"PredictedObjects frame '{latest.frame_id}' is not the map frame "
                f"'{map_frame}' (no tf2 in this node)")
    if age_s > max_age_s:
        return (f"PredictedObjects {age_s:.2f} s old, more than predicted_objects_max_age "
                f"{max_age_s:g} s")
    if -age_s > MAX_STAMP_AHEAD_S:
        return (f"PredictedObjects stamped {-age_s:.3g} s after the request time, more than "
                f"{MAX_STAMP_AHEAD_S:g} s ahead (a clock fault)")
    return ""


def lattice_resolution_bound(state: MapState | None, lattice_resolution_m: float) -> float | None:
    """The lattice resolution (m) a request on map ``state`` plans on: its grid's once built,
    else the larger of ``lattice_resolution_m`` and the map's; None without a map and with
    ``lattice_resolution_m`` 0 (the map's)."""
    if state is not None and state.grid is not None:
        return float(state.grid.lattice_resolution_m)
    if state is not None and state.map_data is not None:
        return max(float(lattice_resolution_m), float(state.map_data.resolution_m))
    return float(lattice_resolution_m) if lattice_resolution_m > 0 else None


class PredictionStore:
    """The latest PredictedObjects received, and the snapshot a request plans with."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: Received | None = None
        self.topic = ""

    def on_message(self, msg) -> None:
        received = convert(msg)
        with self._lock:
            self._latest = received

    def clear(self) -> None:
        with self._lock:
            self._latest = None

    def snapshot(self, plan_start_ns: int, max_age_s: float, map_frame: str,
                 lattice_resolution_m: float | None = None,
                 step_duration_s: float | None = None) -> MovingInputs:
        """What a request at ``plan_start_ns`` plans with (see the module docstring).

        ``lattice_resolution_m`` (the request's lattice, or a lower bound of it) and
        ``step_duration_s`` screen each object for what rasterising can take; without them
        only its poses and footprint are screened."""
        with self._lock:
            latest = self._latest
        if latest is None:
            return MovingInputs(topic=self.topic)
        age = (plan_start_ns - latest.stamp_ns) * 1e-9
        count = len(latest.obstacles) + len(latest.skipped)
        notes = list(latest.skipped)
        why = _unusable_message(latest, age, max_age_s, map_frame)
        if why:
            notes.append(f"{why}: {count} objects dropped")
            return MovingInputs(topic=self.topic, received=count, dropped=count, age_s=age,
                                notes=tuple(notes))
        shift = -age  # the message's stamp in seconds from the plan start
        kept = []
        for o in latest.obstacles:
            reason = unrasterisable(o, lattice_resolution_m, step_duration_s)
            if reason:
                notes.append(f"{o.name} dropped: {reason}")
                continue
            kept.append(MetricObstacle(o.name, o.footprint, o.poses, shift, o.time_step_s, None))
        obstacles = tuple(kept)
        return MovingInputs(obstacles, topic=self.topic, received=count,
                            dropped=count - len(obstacles), age_s=age,
                            horizon_s=horizon_s(obstacles), notes=tuple(notes))

    def subscribe(self, node, topic: str, callback_group) -> list:
        """The subscription to ``topic`` (a list of one), or none when the topic is empty or
        the message type does not import (logged)."""
        self.topic = topic
        if not topic:
            return []
        if PredictedObjects is None:  # pragma: no cover - the bundled build is part of setup
            node.get_logger().warning(f"predicted_objects_topic '{topic}': autoware_perception_"
                                      "msgs is not importable; planning without moving obstacles")
            self.topic = ""
            return []
        return [node.create_subscription(PredictedObjects, topic, self.on_message, 10,
                                         callback_group=callback_group)]
