"""The node's global costmap from another process: topics, services, clearing, is_path_valid.

Two node processes (``config/planner.yaml`` plus a ``global_costmap`` block written here) in a
random ROS_DOMAIN_ID and namespace: one with a rectangular ``footprint``, one with a
``robot_radius`` equal to that rectangle's circumradius. The test process is the client, with
Nav2's message and service types. What it checks against: the published values through
Nav2's translation table written out here, the costmap core's own cell-by-cell test
(test_costmap.py) for the costs, and the geometry of the test map for path validity.
"""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.slow]
pytest.importorskip("rclpy")
pytest.importorskip("nav2_msgs.srv")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav2_msgs.msg import Costmap as CostmapMsg  # noqa: E402
from nav2_msgs.srv import (  # noqa: E402
    ClearCostmapAroundRobot,
    ClearCostmapExceptRegion,
    ClearEntireCostmap,
    GetCostmap,
    IsPathValid,
)
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from qlattice_planner.demo import stop  # noqa: E402
from qlattice_planner.maps import MapData  # noqa: E402
from qlattice_planner.params import config_dir  # noqa: E402
from qlattice_planner.ros.client import PlannerClient, ros_environment  # noqa: E402
from qlattice_planner.ros.conversions import map_to_occupancy_grid, quaternion_from_yaw  # noqa: E402

READY_TIMEOUT_S = 120.0
RES = 0.05
#: 6 m x 3 m; a wall at x = 3.0..3.05 m with a 0.5 m gap (y = 1.25..1.75 m); unknown patch
#: x = 4.5..5.0 m, y = 0..0.5 m.
WALL_X, GAP = 60, (25, 35)
RECT = "[[0.4, 0.15], [0.4, -0.15], [-0.4, -0.15], [-0.4, 0.15]]"
#: Circumradius of RECT padded by 0.01 m (Nav2's footprint_padding).
CIRCUMRADIUS = math.hypot(0.41, 0.16)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def gap_map() -> MapData:
    occ = np.zeros((60, 120), dtype=np.int8)
    occ[:, WALL_X] = 100
    occ[GAP[0]:GAP[1], WALL_X] = 0
    occ[0:10, 90:100] = -1
    return MapData(occ, RES)


def occupancy_of(cost: int) -> int:
    """Nav2's Costmap2DPublisher table, written out."""
    return {0: 0, 253: 99, 254: 100, 255: -1}.get(cost, 1 + (97 * (cost - 1)) // 251)


def params_file(tmp: Path, costmap: dict, robot_radius: float) -> Path:
    """The costmap block, and a 0.05 m lattice (the map's cells: a 0.1 m lattice leaves the
    gap 0.4 m of whole free cells) with the planners' disc ``robot_radius``; a planning
    timeout no loaded machine reaches (the first plan builds the swept cells, ~1 s of CPU)."""
    path = tmp / "costmap.yaml"
    path.write_text(yaml.safe_dump({"/**/qlattice_planner": {"ros__parameters": {
        "backend": "ideal", "goal_topic": "", "lattice_resolution": RES,
        "robot_radius": robot_radius, "planning_timeout": 60.0, "global_costmap": costmap}}}))
    return path


@contextmanager
def node_process(tmp: Path, costmap: dict, domain: int, robot_radius: float = 0.1):
    namespace = f"/qltcm{os.getpid()}_{random.SystemRandom().randint(0, 1 << 30)}"
    env = ros_environment(domain_id=domain)
    log = tmp / "node.log"
    cmd = [sys.executable, "-m", "qlattice_planner.ros.node", "--ros-args", "-r",
           f"__ns:={namespace}", "--params-file", str(config_dir() / "planner.yaml"),
           "--params-file", str(params_file(tmp, costmap, robot_radius))]
    with open(log, "w") as fh:
        proc = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT)
    try:
        end = time.monotonic() + READY_TIMEOUT_S
        while "ready" not in log.read_text(errors="replace"):
            assert proc.poll() is None and time.monotonic() < end, log.read_text()
            time.sleep(0.2)
        yield namespace, proc, log
    finally:
        rc = stop(proc)
        assert rc in (0, -signal.SIGINT), f"node exit status {rc}\n{log.read_text()}"


class Client:
    """PlannerClient plus the costmap's topics and services."""

    def __init__(self, namespace: str) -> None:
        self.base = PlannerClient(namespace, client_name="costmap_test")
        node = self.base.node
        self.ns = namespace
        self.grids: list = []
        self.raws: list = []
        node.create_subscription(OccupancyGrid, "global_costmap/costmap", self.grids.append,
                                 LATCHED)
        node.create_subscription(CostmapMsg, "global_costmap/costmap_raw", self.raws.append,
                                 LATCHED)
        self.services = {
            "get": node.create_client(GetCostmap, "global_costmap/get_costmap"),
            "valid": node.create_client(IsPathValid, "is_path_valid"),
            "entirely": node.create_client(ClearEntireCostmap,
                                           "global_costmap/clear_entirely_global_costmap"),
            "except": node.create_client(ClearCostmapExceptRegion,
                                         "global_costmap/clear_except_global_costmap"),
            "around": node.create_client(ClearCostmapAroundRobot,
                                         "global_costmap/clear_around_global_costmap")}

    def call(self, name: str, request, timeout_s: float = 15.0):
        client = self.services[name]
        assert self.base.spin_until(client.service_is_ready, 30.0), f"{name} not available"
        future = client.call_async(request)
        assert self.base.spin_until(future.done, timeout_s), f"{name} not answered"
        return future.result()

    def is_valid(self, poses, frame: str = "map"):
        request = IsPathValid.Request()
        request.path.header.frame_id = frame
        for x, y, yaw in poses:
            p = PoseStamped()
            p.header.frame_id = frame
            p.pose.position.x, p.pose.position.y = x, y
            p.pose.orientation = quaternion_from_yaw(yaw)
            request.path.poses.append(p)
        return self.call("valid", request)

    def close(self) -> None:
        self.base.close()


def straight(y: float, yaw: float = 0.0, x0: float = 0.6, n: int = 90):
    return [(x0 + 0.05 * i, y, yaw) for i in range(n)]


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    """(client of the rectangle node, client of the disc node), each with the map received."""
    domain = random.SystemRandom().randint(1, 100)
    saved = {k: os.environ.get(k) for k in ros_environment(domain_id=domain)}
    os.environ.update(ros_environment(domain_id=domain))
    common = {"track_unknown_space": True, "inflation_layer": {
        "inflation_radius": 0.3, "cost_scaling_factor": 3.0}}
    rect = dict(common, footprint=RECT)
    disc = dict(common, robot_radius=CIRCUMRADIUS)
    clients = []
    try:
        with node_process(tmp_path_factory.mktemp("rect"), rect, domain) as (ns_rect, *_), \
                node_process(tmp_path_factory.mktemp("disc"), disc, domain,
                             CIRCUMRADIUS) as (ns_disc, *_):
            for ns in (ns_rect, ns_disc):
                c = Client(ns)
                clients.append(c)
                assert c.base.send_map(map_to_occupancy_grid(gap_map())), "map not received"
                assert c.base.spin_until(lambda c=c: c.grids and c.raws, 30.0), "no costmap"
            yield clients[0], clients[1]
    finally:
        for c in clients:
            c.close()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def test_topics_carry_the_costmap_in_nav2s_shapes(nodes):
    rect, _ = nodes
    grid, raw = rect.grids[-1], rect.raws[-1]
    costs = np.frombuffer(bytes(raw.data), dtype=np.uint8).reshape(60, 120)
    meta = raw.metadata
    assert (meta.size_x, meta.size_y) == (120, 60) and meta.resolution == pytest.approx(RES)
    assert raw.header.frame_id == grid.header.frame_id == "map"
    assert (grid.info.width, grid.info.height) == (120, 60)
    # the wall is lethal, the unknown patch unknown, the gap's middle free of lethal cost
    assert (costs[:GAP[0], WALL_X] == 254).all() and (costs[GAP[1]:, WALL_X] == 254).all()
    assert (costs[0:10, 90:100] == 255).all() and costs[30, WALL_X] < 253
    # inflation: 253 within the inscribed radius (0.16 m: 3 cells), decaying to 0 beyond 0.3 m
    assert costs[50, WALL_X + 3] == 253 and 0 < costs[50, WALL_X + 5] < 253
    assert costs[50, WALL_X + 7] == 0
    table = np.array([occupancy_of(c) for c in range(256)], dtype=np.int8)
    assert (np.asarray(grid.data, dtype=np.int8).reshape(60, 120) == table[costs]).all()
    answer = rect.call("get", GetCostmap.Request())
    assert bytes(answer.map.data) == bytes(raw.data)
    assert (answer.map.metadata.size_x, answer.map.metadata.size_y) == (120, 60)


def test_clearing_services_answer_and_re_derive_from_the_static_map(nodes):
    rect, _ = nodes
    before = rect.raws[-1]
    n = len(rect.raws)
    assert rect.call("entirely", ClearEntireCostmap.Request()) is not None
    assert rect.base.spin_until(lambda: len(rect.raws) > n, 10.0), "no costmap after the clear"
    after = rect.raws[-1]
    assert bytes(after.data) == bytes(before.data)
    stamp = (after.metadata.update_time.sec, after.metadata.update_time.nanosec)
    assert stamp > (before.metadata.update_time.sec, before.metadata.update_time.nanosec)
    for name, kind in (("except", ClearCostmapExceptRegion), ("around", ClearCostmapAroundRobot)):
        request = kind.Request()
        request.reset_distance = 1.0
        assert rect.call(name, request) is not None
    answer = rect.call("get", GetCostmap.Request())
    assert bytes(answer.map.data) == bytes(before.data)


def test_the_default_bt_clear_entire_costmap_call_is_answered(nodes):
    """Nav2's ClearEntireCostmap BT node calls ``global_costmap/clear_entirely_global_costmap``
    (type nav2_msgs/srv/ClearEntireCostmap, an empty std_msgs/Empty request)."""
    rect, _ = nodes
    names = dict(rect.base.node.get_service_names_and_types())
    name = f"{rect.ns}/global_costmap/clear_entirely_global_costmap"
    assert names.get(name) == ["nav2_msgs/srv/ClearEntireCostmap"], sorted(names)
    assert names.get(f"{rect.ns}/is_path_valid") == ["nav2_msgs/srv/IsPathValid"]
    assert rect.call("entirely", ClearEntireCostmap.Request(), timeout_s=30.0) is not None


def test_rectangle_passes_the_gap_its_circumscribed_disc_does_not(nodes):
    rect, disc = nodes
    through_gap = straight(1.5)
    assert rect.is_valid(through_gap).is_valid
    answer = disc.is_valid(through_gap)
    assert not answer.is_valid
    xs = [through_gap[i][0] for i in answer.invalid_pose_indices]
    assert xs and min(xs) > 3.0 - CIRCUMRADIUS - 0.06 and max(xs) < 3.05 + CIRCUMRADIUS + 0.06
    # turned across the gap the rectangle (0.82 m long) touches the wall
    assert not rect.is_valid(straight(1.5, math.pi / 2)).is_valid


@pytest.mark.parametrize("planner_id", ["GridBased", "LatticeAStar"])
def test_both_planners_take_the_rectangle_through_the_gap_the_disc_cannot(nodes, planner_id):
    """The planners check the costmap's footprint: the rectangle node plans through the gap
    and its own is_path_valid (the costmap's footprint check) accepts every pose; the disc
    node (robot_radius = the rectangle's circumradius) finds no path."""
    from nav2_msgs.action import ComputePathToPose
    rect, disc = nodes
    start, goal = (1.025, 1.525, 0.0), (5.025, 1.525, 0.0)
    handle = rect.base.send_action_goal(*goal, start=start, planner_id=planner_id)
    assert handle.accepted
    _, result = rect.base.action_result(handle, timeout_s=120.0)
    assert result.error_code == ComputePathToPose.Result.NONE, result.error_msg
    poses = [(p.pose.position.x, p.pose.position.y,
              2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w))
             for p in result.path.poses]
    assert any(3.0 <= x <= 3.05 for x, _, _ in poses)
    answer = rect.is_valid(poses)
    assert answer.is_valid, list(answer.invalid_pose_indices)
    handle = disc.base.send_action_goal(*goal, start=start, planner_id=planner_id)
    assert handle.accepted
    _, result = disc.base.action_result(handle, timeout_s=120.0)
    assert result.error_code != ComputePathToPose.Result.NONE


def test_is_path_valid_on_valid_invalid_and_unknown_paths(nodes):
    rect, _ = nodes
    wall = rect.is_valid(straight(0.75))
    assert not wall.is_valid
    indices = list(wall.invalid_pose_indices)
    xs = [straight(0.75)[i][0] for i in indices]
    # the rectangle (0.41 m half length, padded) touches x = 3.0..3.05 from 2.59 to 3.46 m
    assert indices == list(range(indices[0], indices[-1] + 1))
    assert min(xs) == pytest.approx(2.6, abs=0.06) and max(xs) == pytest.approx(3.45, abs=0.06)
    free = rect.is_valid(straight(2.5, x0=0.6, n=40))
    assert free.is_valid and list(free.invalid_pose_indices) == []
    unknown = [(3.8 + 0.05 * i, 0.25, 0.0) for i in range(30)]
    assert not rect.is_valid(unknown).is_valid    # allow_unknown is false
    results = rect.base.set_parameters({"allow_unknown": True})
    assert all(r.successful for r in results), [r.reason for r in results]
    try:
        assert rect.is_valid(unknown).is_valid
    finally:
        rect.base.set_parameters({"allow_unknown": False})
    assert not rect.is_valid([]).is_valid          # Nav2: an empty path is invalid
    assert not rect.is_valid(straight(2.5, n=5), frame="odom").is_valid

