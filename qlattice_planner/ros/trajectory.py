"""Autoware ``Trajectory`` out: the timed plan as ``autoware_planning_msgs/msg/Trajectory``.

The node publishes every plan it publishes as ``nav_msgs/Path`` also on ``trajectory_topic``
(default ``planning/scenario_planning/trajectory``, Autoware's planning output; ``""``: off),
made from that same Path message, so it never carries anything the Path does not:

- ``header``: the Path's (its frame, the plan start as stamp);
- per pose a ``TrajectoryPoint`` with the Path's pose and ``time_from_start`` = the pose's stamp
  minus the header stamp (the plan's own times: step x ``step_duration``);
- ``longitudinal_velocity_mps`` of point i: the distance to point i + 1 over the time between
  their stamps (finite differences of the stamped poses), negative when the motion points
  against the pose's heading (reversing); 0 at the last point (the plan ends at the goal) and
  for a wait or a turn in place;
- ``acceleration_mps2`` of point i: the change of the speed's magnitude to point i + 1 over
  that time (Autoware's definition: it does not consider the driving direction); 0 at the last;
- ``heading_rate_rps``: the wrapped heading change to point i + 1 over that time; 0 at the last;
- ``lateral_velocity_mps``, ``front_wheel_angle_rad``, ``rear_wheel_angle_rad``: 0 (the
  lattice's motions have no sideways slip; wheel angles are not planned).

The message type is the bundled ``interfaces/autoware_planning_msgs`` (Autoware's type hash) or
a real Autoware install's; without either the topic is off with one warning. The profile
(:func:`trajectory_profile`) is plain numpy and needs no ROS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

try:
    from autoware_planning_msgs.msg import Trajectory, TrajectoryPoint
except ImportError:  # pragma: no cover - the bundled build is part of setup
    Trajectory = TrajectoryPoint = None

__all__ = ["TrajectoryOut", "TrajectoryProfile", "path_to_trajectory", "trajectory_profile"]


@dataclass(frozen=True)
class TrajectoryProfile:
    """Per pose of a timed plan: its motion to the next pose (finite differences).

    Arrays of one value per pose; the last pose's values are 0 (the plan stops there).
    """

    time_from_start_s: np.ndarray
    longitudinal_velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray
    heading_rate_rps: np.ndarray


def trajectory_profile(xy_m: np.ndarray, yaw_rad: np.ndarray,
                       time_from_start_s: np.ndarray) -> TrajectoryProfile:
    """Velocities, accelerations and heading rates of poses ``xy_m`` (n x 2, metres),
    ``yaw_rad`` (n) stamped ``time_from_start_s`` (n, seconds, non-decreasing).

    A step of zero duration (two poses with one stamp) gets 0 for all rates rather than a
    division by zero.
    """
    n = len(time_from_start_s)
    velocity = np.zeros(n)
    acceleration = np.zeros(n)
    heading_rate = np.zeros(n)
    if n >= 2:
        dt = np.diff(time_from_start_s)
        step = np.diff(xy_m, axis=0)
        timed = dt > 0
        safe_dt = np.where(timed, dt, 1.0)
        along = step[:, 0] * np.cos(yaw_rad[:-1]) + step[:, 1] * np.sin(yaw_rad[:-1])
        speed = np.hypot(step[:, 0], step[:, 1]) / safe_dt
        velocity[:-1] = np.where(timed, np.where(along < 0, -speed, speed), 0.0)
        turn = (np.diff(yaw_rad) + math.pi) % (2 * math.pi) - math.pi
        heading_rate[:-1] = np.where(timed, turn / safe_dt, 0.0)
        magnitude = np.abs(velocity)
        acceleration[:-1] = np.where(timed, np.diff(magnitude) / safe_dt, 0.0)
    return TrajectoryProfile(np.asarray(time_from_start_s, dtype=float), velocity, acceleration,
                             heading_rate)


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _duration(seconds: float):
    from builtin_interfaces.msg import Duration
    ns = round(seconds * 1e9)
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def path_to_trajectory(path):
    """The ``Trajectory`` of a timed ``nav_msgs/Path`` (see the module docstring)."""
    if Trajectory is None:
        raise RuntimeError("autoware_planning_msgs is not importable (run python3 tools/dev.py setup)")
    start_ns = _ns(path.header.stamp)
    poses: Sequence = path.poses
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses], dtype=float).reshape(-1, 2)
    yaw = np.array([_yaw(p.pose.orientation) for p in poses], dtype=float)
    times = np.array([(_ns(p.header.stamp) - start_ns) * 1e-9 for p in poses], dtype=float)
    profile = trajectory_profile(xy, yaw, times)
    msg = Trajectory()
    msg.header = path.header
    msg.points = [TrajectoryPoint(
        time_from_start=_duration(max(0.0, float(profile.time_from_start_s[i]))), pose=p.pose,
        longitudinal_velocity_mps=float(profile.longitudinal_velocity_mps[i]),
        acceleration_mps2=float(profile.acceleration_mps2[i]),
        heading_rate_rps=float(profile.heading_rate_rps[i])) for i, p in enumerate(poses)]
    return msg


class TrajectoryOut:
    """The node's ``trajectory_topic`` publisher: made once with the node's others, fed the
    Path the node publishes (so from the same result, never from stale inputs)."""

    def __init__(self, node, topic: str) -> None:
        """A lifecycle publisher of ``node`` on ``topic``; none for an empty topic, without
        the message type (one warning) or for an invalid topic name (one error line)."""
        self.topic = topic if Trajectory is not None else ""
        self._pub = None
        if topic and Trajectory is None:  # pragma: no cover - the bundled build is part of setup
            node.get_logger().warning(f"trajectory_topic '{topic}': autoware_planning_msgs is not "
                                      "importable; no Trajectory is published")
        if not self.topic:
            return
        try:
            self._pub = node.create_lifecycle_publisher(Trajectory, self.topic, 10)
        except Exception as exc:  # an invalid topic name: said in one line, the node lives on
            reason = (str(exc).strip().splitlines() or [repr(exc)])[0]
            node.get_logger().error(f"trajectory_topic '{topic}' is not a valid topic ({reason}); "
                                    "no Trajectory is published")
            self.topic = ""

    def publish(self, path, publish, path_pub) -> None:
        """Publish ``path`` on ``path_pub``, then its Trajectory, with the node's guarded
        ``publish(pub, msg)``: one call, so the two always carry the same plan."""
        publish(path_pub, path)
        if self._pub is not None:
            publish(self._pub, path_to_trajectory(path))
