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
