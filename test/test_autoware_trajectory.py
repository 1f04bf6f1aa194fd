"""Autoware ``Trajectory`` out (ros/trajectory.py): the profile against motions whose speeds
are known by construction, the message against the Path it is made from, and the node's
topic from a separate process.

The profile is checked on random plans built from motions a test defines (forward and reverse
chords of arcs, turns in place, waits, each with its own duration): its velocities, heading
rates and accelerations must be the motions' own (chord / duration, signed by the direction,
turn / duration, change of |v| / duration). Across processes, the planning node publishes a
Trajectory beside each Path; this process subscribes to both and checks the poses are the
Path's, time_from_start the Path's stamps, the velocities the distances over the times between
stamps (computed here), and that a refused goal publishes neither.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.ros
pytest.importorskip("autoware_planning_msgs.msg")

from qlattice_planner.ros.conversions import poses_to_path, time_to_ns  # noqa: E402
from qlattice_planner.ros.trajectory import (  # noqa: E402
    TrajectoryOut,
    path_to_trajectory,
    trajectory_profile,
)

#: One motion: kind, chord length (m), turn (rad), duration (s).
motions = st.tuples(st.sampled_from(["forward", "reverse", "turn", "wait"]),
                    st.floats(0.05, 3.0), st.floats(-2.5, 2.5), st.floats(0.1, 4.0))


def _plan(start_yaw: float, steps):
    """Poses, times and the true per-step signed speed, heading rate of ``steps``."""
    x, y, yaw, t = 0.0, 0.0, start_yaw, 0.0
    poses, times, speeds, rates = [(x, y, yaw)], [t], [], []
    for kind, length, turn, dt in steps:
        if kind in ("forward", "reverse"):
            # the chord of an arc turning by `turn` leaves at half the turn from the heading
            direction = yaw + turn / 2 + (math.pi if kind == "reverse" else 0.0)
            x, y = x + length * math.cos(direction), y + length * math.sin(direction)
            speeds.append(length / dt if kind == "forward" else -length / dt)
        else:
            speeds.append(0.0)
        if kind == "wait":
            turn = 0.0
        yaw = yaw + turn
        rates.append(turn / dt)
        t += dt
        poses.append((x, y, math.atan2(math.sin(yaw), math.cos(yaw))))
        times.append(t)
    return np.array(poses), np.array(times), speeds, rates


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(-math.pi, math.pi), st.lists(motions, min_size=0, max_size=12))
def test_profile_is_the_motions_own(start_yaw, steps):
    poses, times, speeds, rates = _plan(start_yaw, steps)
    got = trajectory_profile(poses[:, :2], poses[:, 2], times)
    n = len(times)
    assert got.longitudinal_velocity_mps.shape == (n,) and np.array_equal(got.time_from_start_s, times)
    assert np.allclose(got.longitudinal_velocity_mps[:-1], speeds, atol=1e-9)
    assert np.allclose(got.heading_rate_rps[:-1], rates, atol=1e-9)
    magnitude = [abs(v) for v in speeds] + [0.0]
    expected_acceleration = [(magnitude[i + 1] - magnitude[i]) / steps[i][3] for i in range(n - 1)]
    assert np.allclose(got.acceleration_mps2[:-1], expected_acceleration, atol=1e-9)
    assert got.longitudinal_velocity_mps[-1] == got.acceleration_mps2[-1] == 0.0
    assert got.heading_rate_rps[-1] == 0.0


def test_two_poses_with_one_stamp_get_no_division_by_zero():
    got = trajectory_profile(np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros(2), np.array([2.0, 2.0]))
    assert np.all(got.longitudinal_velocity_mps == 0) and np.all(np.isfinite(got.acceleration_mps2))


def test_message_carries_the_paths_poses_frame_and_stamps():
    poses = [(0.25, 0.25, 0.0), (0.25, 1.25, math.pi / 2), (0.75, 2.75, 1.2), (0.75, 2.75, 1.2)]
    start_ns = 1_700_000_000_123_456_789
    path = poses_to_path(poses, "map", start_ns, times_s=[0.0, 1.0, 2.5, 3.5])
    msg = path_to_trajectory(path)
    assert msg.header.frame_id == "map" and time_to_ns(msg.header.stamp) == start_ns
    assert [p.pose for p in msg.points] == [p.pose for p in path.poses]
    assert [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points] \
        == [time_to_ns(p.header.stamp) - start_ns for p in path.poses]
    v = [p.longitudinal_velocity_mps for p in msg.points]
    assert v == pytest.approx([1.0, math.hypot(0.5, 1.5) / 1.5, 0.0, 0.0], rel=1e-6)
    assert all(p.lateral_velocity_mps == p.front_wheel_angle_rad == 0.0 for p in msg.points)


class _FakeNode:
    """Records what TrajectoryOut asks of a node; refuses topic names with a space (as rcl)."""

    def __init__(self):
        self.created, self.errors = [], []

    def create_lifecycle_publisher(self, msg_type, topic, depth):
        if " " in topic:
            raise ValueError(f"Invalid topic name: '{topic}'\n  details")
        self.created.append((msg_type.__name__, topic, depth))
        return object()

    def get_logger(self):
        return self

    def error(self, line):
        self.errors.append(line)


def test_an_empty_topic_makes_no_publisher_and_publishes_nothing():
    node = _FakeNode()
    off = TrajectoryOut(node, "")
    sent = []
    path = poses_to_path([(0, 0, 0), (1, 0, 0)], "map", 0)
    off.publish(path, lambda pub, msg: sent.append((pub, msg)), "path publisher")
    assert node.created == [] and sent == [("path publisher", path)] and off.topic == ""
    on = TrajectoryOut(node, "planning/scenario_planning/trajectory")
    on.publish(path, lambda pub, msg: sent.append((pub, msg)), "path publisher")
    assert node.created == [("Trajectory", "planning/scenario_planning/trajectory", 10)]
    assert sent[1] == ("path publisher", path) and len(sent) == 3
    assert [p.pose for p in sent[2][1].points] == [p.pose for p in path.poses]
    bad = TrajectoryOut(node, "not a topic")
    assert bad.topic == "" and len(node.created) == 1 and len(node.errors) == 1
    assert "trajectory_topic 'not a topic'" in node.errors[0] and "\n" not in node.errors[0]


# --------------------------------------------------------------------------- across processes


@pytest.mark.aer
@pytest.mark.slow
def test_the_node_publishes_the_trajectory_of_each_path(tmp_path_factory):
    pytest.importorskip("rclpy")
    from test_ros_node import GOAL, node_process, xy

    from qlattice_planner.ros.trajectory import Trajectory

    with node_process(tmp_path_factory) as h:
        c = h.client
        received = []
        c.node.create_subscription(Trajectory, "planning/scenario_planning/trajectory",
                                   received.append, 10)
        assert h.client.wait_for_node(30.0), "node topics not matched"
        assert c.spin_until(lambda: c.node.count_publishers(
            f"{c.namespace}/planning/scenario_planning/trajectory") == 1, 30.0)
        h.restore()
        status, path = c.request(*xy(GOAL), timeout_s=120.0)
        assert status["error_code"] == "NONE", status
        assert c.spin_until(lambda: len(received) == 1, 10.0), "no Trajectory"
        msg = received[0]
        assert msg.header == path.header and len(msg.points) == len(path.poses) >= 2
        assert [p.pose for p in msg.points] == [p.pose for p in path.poses]
        origin = time_to_ns(path.header.stamp)
        offsets = [time_to_ns(p.header.stamp) - origin for p in path.poses]
        got = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points]
        assert got == offsets and all(a < b for a, b in zip(got, got[1:]))
        for i, (a, b) in enumerate(zip(path.poses, path.poses[1:])):
            distance = math.hypot(b.pose.position.x - a.pose.position.x,
                                  b.pose.position.y - a.pose.position.y)
            dt = (offsets[i + 1] - offsets[i]) * 1e-9
            assert abs(msg.points[i].longitudinal_velocity_mps) == pytest.approx(distance / dt,
                                                                                 rel=1e-5, abs=1e-6)
        assert msg.points[-1].longitudinal_velocity_mps == 0.0
        # a goal outside the map: a status, neither a Path nor a Trajectory
        n_paths = len(c.paths)
        refused, _ = c.request(1e3, 1e3, timeout_s=60.0)
        c.spin_for(0.5)
        assert refused["error_code"] != "NONE" and len(c.paths) == n_paths and len(received) == 1
