"""Autoware PredictedObjects -> moving obstacles (ros/predicted.py), without a ROS graph: the
most confident path, every shape type, stale and foreign-frame messages dropped, times from
the request's time."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros
msgs = pytest.importorskip("autoware_perception_msgs.msg")

from geometry_msgs.msg import Point32, Pose  # noqa: E402

from qlattice_planner.ros.predicted import PredictionStore, convert  # noqa: E402

S = 1_000_000_000


def _pose(x, y, yaw=0.0) -> Pose:
    p = Pose()
    p.position.x, p.position.y = float(x), float(y)
    p.orientation.z, p.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return p


def _object(shape_type, dims=(2.0, 1.0), paths=(), footprint=()):
    obj = msgs.PredictedObject()
    obj.shape.type = shape_type
    obj.shape.dimensions.x, obj.shape.dimensions.y = dims
    obj.shape.footprint.points = [Point32(x=float(a), y=float(b)) for a, b in footprint]
    obj.kinematics.initial_pose_with_covariance.pose = _pose(5.0, 5.0, 0.3)
    for conf, poses in paths:
        path = msgs.PredictedPath(confidence=conf)
        path.time_step.nanosec = 500_000_000
        path.path = [_pose(*p) for p in poses]
        obj.kinematics.predicted_paths.append(path)
    return obj


def _message(objects, stamp_s=100.0, frame="map"):
    msg = msgs.PredictedObjects()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp_s), int(round(stamp_s % 1 * 1e9))
    msg.objects = list(objects)
    return msg


def test_most_confident_path_and_every_shape():
    box = _object(msgs.Shape.BOUNDING_BOX, paths=[(0.2, [(0, 0)]), (0.7, [(0, 0), (1, 0), (2, 0)]),
                                                   (0.1, [(9, 9)])])
    disc = _object(msgs.Shape.CYLINDER, dims=(0.8, 0.8))
    poly = _object(msgs.Shape.POLYGON, footprint=[(1, 0), (-1, 1), (-1, -1)])
    bad = _object(msgs.Shape.BOUNDING_BOX, dims=(0.0, 1.0))
    got = convert(_message([box, disc, poly, bad]))
    assert len(got.obstacles) == 3 and len(got.skipped) == 1 and "bounding box" in got.skipped[0]
    b, d, p = got.obstacles
    assert np.allclose(b.poses[:, :2], [[0, 0], [1, 0], [2, 0]]) and b.time_step_s == 0.5
    assert b.footprint.kind == "box" and b.footprint.reach_m == pytest.approx(math.hypot(1, 0.5))
    # no predicted path: it stands at its initial pose
    assert d.footprint.kind == "disc" and d.footprint.radius_m == pytest.approx(0.4)
    assert np.allclose(d.poses, [[5.0, 5.0, 0.3]])
    assert p.footprint.kind == "polygon" and p.footprint.polygon.shape == (3, 2)


def test_snapshot_times_from_the_request_and_staleness():
    store = PredictionStore()
    store.topic = "objects"
    store.on_message(_message([_object(msgs.Shape.BOUNDING_BOX,
                                       paths=[(1.0, [(0, 0), (1, 0), (2, 0)])])], stamp_s=100.0))
    fresh = store.snapshot(int(100.25 * S), 0.5, "map")
    (o,), = [fresh.obstacles]
    assert o.start_time_s == pytest.approx(-0.25) and fresh.age_s == pytest.approx(0.25)
    assert fresh.summary() == {"topic": "objects", "received": 1, "used": 1, "dropped": 0,
                               "age_s": pytest.approx(0.25), "horizon_s": pytest.approx(0.75)}
    # at the request time (0.25 s after the stamp) the object is at x = 0.5 m
    pose, present = o.poses_at(np.array([0.0]))
    assert present[0] and pose[0, 0] == pytest.approx(0.5)
    stale = store.snapshot(int(101.0 * S), 0.5, "map")
    assert stale.obstacles == () and stale.dropped == 1
    assert "predicted_objects_max_age 0.5 s" in stale.notes[-1]
    foreign = store.snapshot(int(100.1 * S), 0.5, "odom")
    assert foreign.obstacles == () and "frame 'map' is not the map frame 'odom'" in foreign.notes[-1]
    store.clear()
    assert store.snapshot(int(100.1 * S), 0.5, "map").summary()["received"] == 0


def _fast(conf=1.0, dx=1e4):
    """A box whose most confident path jumps ``dx`` metres in 0.5 s."""
    return _object(msgs.Shape.BOUNDING_BOX, paths=[(conf, [(0, 0), (dx, 0)])])


def test_unplannable_objects_are_dropped_by_name_and_the_others_kept():
    """Too fast for the lattice, too big, too far, NaN confidence: each dropped with a note
    naming it and why, the good object planned with, nothing raised."""
    good = _object(msgs.Shape.BOUNDING_BOX, paths=[(1.0, [(0, 0), (1, 0)])])
    huge = _object(msgs.Shape.BOUNDING_BOX, dims=(1e30, 1e30))
    far = _object(msgs.Shape.CYLINDER, dims=(1.0, 1.0), paths=[(1.0, [(3e6, 0)])])
    nan = _object(msgs.Shape.BOUNDING_BOX, paths=[(float("nan"), [(0, 0)]), (0.5, [(1, 1)])])
    objects = [good, _fast(), huge, far, nan]
    for i, obj in enumerate(objects):
        obj.object_id.uuid = [i + 1] * 16
    store = PredictionStore()
    store.on_message(_message(objects, stamp_s=100.0))
    got = store.snapshot(int(100.1 * S), 1.0, "map", lattice_resolution_m=0.05, step_duration_s=1.0)
    assert [o.name for o in got.obstacles] == ["object 0 (01010101)"]
    assert got.received == 5 and got.dropped == 4 and len(got.notes) == 4
    notes = "\n".join(got.notes)
    for i, needle in [(1, "samples per 1 s step of the 0.05 m lattice"), (2, "footprint reaching"),
                      (3, "beyond 1e+06 m"), (4, "non-finite confidence")]:
        assert any(f"object {i} (0{i + 1}0{i + 1}" in n and needle in n for n in got.notes), notes
    # without the lattice known yet only the speed is not screened
    early = store.snapshot(int(100.1 * S), 1.0, "map")
    assert len(early.obstacles) == 2 and early.dropped == 3


def test_a_message_from_the_future_or_without_a_frame_is_dropped():
    obj = _object(msgs.Shape.BOUNDING_BOX, paths=[(1.0, [(0, 0), (1, 0), (2, 0)])])
    store = PredictionStore()
    for ahead_s in (10.0, 1e6):
        store.on_message(_message([obj], stamp_s=100.0 + ahead_s))
        got = store.snapshot(100 * S, 1.0, "map", 0.05, 1.0)
        assert got.obstacles == () and got.dropped == 1 and got.horizon_s == 0.0
        assert f"stamped {ahead_s:.3g} s after the request time" in got.notes[-1]
        assert "1 objects dropped" in got.notes[-1]
    store.on_message(_message([obj], stamp_s=100.5))  # within MAX_STAMP_AHEAD_S: clock skew
    skewed = store.snapshot(100 * S, 1.0, "map", 0.05, 1.0)
    assert len(skewed.obstacles) == 1 and skewed.obstacles[0].start_time_s == pytest.approx(0.5)
    store.on_message(_message([obj], stamp_s=100.0, frame=""))
    empty = store.snapshot(100 * S, 1.0, "map", 0.05, 1.0)
    assert empty.obstacles == () and "empty frame_id" in empty.notes[-1]
