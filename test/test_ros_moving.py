"""The node among moving obstacles, across processes: Autoware PredictedObjects in, a timed
Path out (issue 17).

A publisher process (``helpers_predicted_publisher.py``) sends a car crossing the vehicle's
route as ``autoware_perception_msgs/msg/PredictedObjects`` (its most confident predicted path,
a bounding box), the planning node runs as its own process, and this process asks for a plan
and checks the answer with the independent reference of ``helpers_metric``: the vehicle's
centre, moving along the Path between its stamps, stays more than ``robot_radius`` away from
the car's box at every moment (the car's motion taken from the publisher's definition, not
from the node); the stamps increase; the status says how many moving obstacles were used and
how far ahead they reach. Stale predictions are dropped and said so; so are objects that
cannot be planned with (too fast, too big) and messages stamped in the future, while the plan
goes on; a goal at (1e308, -1e308) is refused as INVALID_POSE.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.aer, pytest.mark.slow]
pytest.importorskip("rclpy")
pytest.importorskip("autoware_perception_msgs.msg")

from helpers_metric import clearance  # noqa: E402
from test_ros_node import RES, node_process, xy  # noqa: E402

from qlattice_planner.ros.conversions import time_to_ns  # noqa: E402

PUBLISHER = Path(__file__).resolve().parent / "helpers_predicted_publisher.py"
ROBOT_RADIUS = 0.15
STEP_S = 1.0
START, GOAL = (0, 0), (1, 5)
#: A car 1 m x 0.4 m crossing row 3 (y = 1.75 m) at 2 m/s, its centre at x = -2.2 m at t0:
#: over columns 0-1 (x 0..1 m) during about 0.85-1.85 s after t0, just when the static plan
#: (codes [4, 3], (0,0) -> (0,2) -> (1,5), one step each) crosses row 3.
CAR = {"x": -2.2, "y": 1.75, "vx": 2.0, "vy": 0.0, "length": 1.0, "width": 0.4}
#: The static plan's poses (t, x, y) from the plan start: it would meet the car.
STATIC_PLAN = [(0.0, 0.25, 0.25), (1.0, 0.25, 1.25), (2.0, 0.75, 2.75)]


def _publisher(topic: str, spec: dict, log: Path) -> subprocess.Popen:
    with open(log, "w") as fh:
        return subprocess.Popen([sys.executable, str(PUBLISHER), topic, json.dumps(spec)],
                                env=dict(os.environ), stdout=fh, stderr=subprocess.STDOUT)


def _stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def moving_node(tmp_path_factory):
    with node_process(tmp_path_factory, "-p", "predicted_objects_topic:=objects",
                      "-p", f"robot_radius:={ROBOT_RADIUS}", "-p", f"step_duration:={STEP_S}",
                      "-p", "predicted_objects_max_age:=1.0", "-p", "planning_timeout:=60.0",
                      "-p", "max_segments:=12") as h:
        assert h.client.wait_for_node(30.0), "node topics not matched"
        h.restore()
        yield h


def test_a_crossing_car_is_waited_for_or_avoided_never_met(moving_node, tmp_path):
    c = moving_node.client
    topic = c.namespace + "/objects"
    t0 = c.now_ns() + 15_000_000_000   # room for discovery on a loaded machine (below)
    spec = {"t0_ns": t0, "rate_hz": 10, "horizon_s": 8.0, "time_step_s": 0.5, "cars": [CAR]}
    pub = _publisher(topic, spec, tmp_path / "publisher.log")
    try:
        deadline = time.monotonic() + 30
        while "ready" not in (tmp_path / "publisher.log").read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert pub.poll() is None, (tmp_path / "publisher.log").read_text()
        c.spin_for(1.0)
        # discovery can lag the publisher's "ready" on a loaded machine: probe (plans thrown
        # away) until the node has received the objects, before t0
        while c.now_ns() < t0 - 2_000_000_000:
            probe, _ = c.request(*xy(GOAL), timeout_s=120.0)
            if probe["moving_obstacles"]["received"] > 0:
                break
            c.spin_for(1.0)
        while c.now_ns() < t0:  # plan from t0 on: the car is on its way to the crossing
            c.spin_for(0.02)
        status, path = c.request(*xy(GOAL), timeout_s=120.0)
    finally:
        _stop(pub)
    assert status["error_code"] == "NONE", status
    moving = status["moving_obstacles"]
    assert moving["used"] == 1 and moving["dropped"] == 0, moving
    assert moving["horizon_s"] == pytest.approx(8.0, abs=0.3) and 0 <= moving["age_s"] < 1.0
    stamps = [time_to_ns(p.header.stamp) for p in path.poses]
    assert all(a <= b for a, b in zip(stamps, stamps[1:])) and stamps[-1] > stamps[0]
    origin = time_to_ns(path.header.stamp)
    timed = [((s - origin) * 1e-9, p.pose.position.x, p.pose.position.y)
             for s, p in zip(stamps, path.poses)]
    # the car as the publisher defines it, in seconds from the plan's start (the Path's stamp)
    since = (origin - t0) * 1e-9
    entry = {"shape": "box", "size": [CAR["length"], CAR["width"]], "yaw_rad": 0.0,
             "position": [CAR["x"] + CAR["vx"] * since, CAR["y"] + CAR["vy"] * since],
             "velocity": [CAR["vx"], CAR["vy"]], "start_time_s": 0.0}
    best, when = clearance([entry], timed, samples_per_s=400)
    assert best > ROBOT_RADIUS, (best, when, timed)
    # the car was in the way of the static plan (so this one waited or went around)
    assert clearance([entry], STATIC_PLAN, samples_per_s=400)[0] < ROBOT_RADIUS
    print("timed plan (t, x, y):", [tuple(round(v, 2) for v in p) for p in timed])
    assert path.poses[-1].pose.position.y == pytest.approx(xy(GOAL)[1], abs=RES)


def test_stale_predictions_are_dropped_and_said_so(moving_node, tmp_path):
    c = moving_node.client
    topic = c.namespace + "/objects"
    spec = {"t0_ns": c.now_ns(), "rate_hz": 0.2, "horizon_s": 4.0, "time_step_s": 0.5,
            "cars": [CAR]}
    pub = _publisher(topic, spec, tmp_path / "publisher.log")
    try:
        deadline = time.monotonic() + 30
        while "ready" not in (tmp_path / "publisher.log").read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        c.spin_for(2.5)  # the one message is now older than predicted_objects_max_age (1 s)
        status, path = c.request(*xy(GOAL), timeout_s=120.0)
    finally:
        _stop(pub)
    moving = status["moving_obstacles"]
    assert moving["used"] == 0 and moving["dropped"] == 1 and moving["age_s"] > 1.0, moving
    assert any("predicted_objects_max_age" in w for w in status["warnings"]), status["warnings"]


def _with_publisher(c, spec: dict, log: Path, within_s: float = 60.0) -> tuple[dict, object]:
    """The answer to a goal once the node has the publisher's predictions (goals are repeated
    until a status counts its cars: discovery takes its time on a busy machine)."""
    pub = _publisher(c.namespace + "/objects", spec, log)
    try:
        deadline = time.monotonic() + within_s
        while "ready" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert pub.poll() is None, log.read_text()
        while True:
            status, path = c.request(*xy(GOAL), timeout_s=120.0)
            if status["moving_obstacles"]["received"] == len(spec["cars"]) \
                    or time.monotonic() > deadline:
                return status, path
            c.spin_for(0.5)
    finally:
        _stop(pub)


def test_unplannable_predictions_are_dropped_with_a_warning_and_the_plan_goes_on(moving_node,
                                                                                tmp_path):
    """A car at 1e5 m/s (800000 samples per step; one at 1e10 m/s once failed the whole
    request) and a 1e30 m box are dropped by name, the plan succeeds; a message stamped 10 s ahead is dropped
    whole (once planned with: horizon 1e6 s)."""
    c = moving_node.client
    far_car = dict(CAR, y=50.0)  # nowhere near the route: the plan itself is the static one
    fast = dict(far_car, vx=1e5)
    huge = dict(far_car, length=1e30, width=1e30)
    spec = {"t0_ns": c.now_ns(), "rate_hz": 10, "horizon_s": 4.0, "time_step_s": 0.5,
            "cars": [far_car, fast, huge]}
    status, path = _with_publisher(c, spec, tmp_path / "publisher.log")
    assert status["error_code"] == "NONE" and path is not None, status
    moving = status["moving_obstacles"]
    assert moving["received"] == 3 and moving["used"] == 1 and moving["dropped"] == 2, moving
    warnings = "\n".join(status["warnings"])
    assert "(02020202" in warnings and "samples per" in warnings, warnings
    assert "(03030303" in warnings and "footprint reaching" in warnings, warnings
    ahead = dict(spec, stamp_ahead_s=10.0, cars=[far_car])
    status, path = _with_publisher(c, ahead, tmp_path / "publisher_ahead.log")
    assert status["error_code"] == "NONE" and path is not None, status
    assert status["moving_obstacles"]["used"] == 0 and status["moving_obstacles"]["dropped"] == 1
    assert any("after the request time" in w for w in status["warnings"]), status["warnings"]


def test_an_absurd_goal_is_an_invalid_pose_not_an_internal_error(moving_node):
    c = moving_node.client
    status, path = c.request(1e308, -1e308, timeout_s=120.0)
    assert status["error_code"] == "INVALID_POSE" and path is None, status
    assert "beyond the planner's range" in status["error_msg"], status
