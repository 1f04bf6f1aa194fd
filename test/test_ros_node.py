"""The planning node as a separate process (its installed executable), over DDS.

One node process per module (``config/planner.yaml`` then ``config/reference.yaml``:
the paper's reference scenario; backend auto runs it gate-level on aer-statevector)
in a random ROS_DOMAIN_ID and a random namespace, so parallel runs on one host do
not hear each other. The test process is the client: topics, the
ComputePathToPose action, parameter and lifecycle services.
"""

from __future__ import annotations

import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.aer, pytest.mark.slow]
pytest.importorskip("rclpy")
pytest.importorskip("nav_msgs.msg")
pytest.importorskip("nav2_msgs.action")

from action_msgs.msg import GoalStatus  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav2_msgs.action import ComputePathToPose  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from qlattice_planner.demo import NODE_EXE, executable, stop  # noqa: E402
from qlattice_planner.maps.lattice_builder import LatticeGrid  # noqa: E402
from qlattice_planner.ros.client import PlannerClient, cell_center, ros_environment, yaw_of  # noqa: E402
from qlattice_planner.ros.conversions import map_to_occupancy_grid, occupied_to_map, time_to_ns  # noqa: E402
from qlattice_planner.scenario import config_dir  # noqa: E402

RES = 0.5
W, H = 4, 8
START, GOAL = (0, 0), (1, 5)
STATUS_KEYS = {"request_id", "interface", "backend", "backend_requested",
               "circuit_qubits", "simulated_qubits", "fidelity", "search_space", "policy",
               "iterations_used", "oracle_calls", "shots", "attempts", "segments",
               "planning_time_s", "error_code", "error_msg", "warnings", "map_version"}
READY_TIMEOUT = 90.0
REFERENCE = [str(config_dir() / "planner.yaml"), str(config_dir() / "reference.yaml")]


def node_cmd(*ros_args: str, params=REFERENCE) -> list[str]:
    cmd = executable(NODE_EXE, "qlattice_planner.ros.node") + ["--ros-args"]
    for p in params:
        cmd += ["--params-file", p]
    return cmd + list(ros_args)


def pid_alive(pid: int | None) -> bool:
    """True while process ``pid`` runs (a zombie does not)."""
    if pid is None:
        return False
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def wait_for(predicate, within_s: float, poll_s: float = 0.1) -> bool:
    """True once ``predicate()`` holds, False after ``within_s`` (a bounded condition wait)."""
    end = time.monotonic() + within_s
    while not predicate():
        if time.monotonic() >= end:
            return False
        time.sleep(poll_s)
    return True


def wait_for_log(log: Path, text: str, proc: subprocess.Popen, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if log.exists() and text in log.read_text(errors="replace"):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.1)
    return False


def reference_map(obstacles=(), width=W, height=H) -> OccupancyGrid:
    occ = np.zeros((height, width), dtype=bool)
    for x, y in obstacles:
        occ[y, x] = True
    return map_to_occupancy_grid(occupied_to_map(occ, RES))


def xy(cell):
    return cell_center(cell[0], cell[1], RES)


def path_cells(path, grid: LatticeGrid):
    return [grid.world_to_cell(p.pose.position.x, p.pose.position.y) for p in path.poses]


class Harness:
    def __init__(self, proc, client, log):
        self.proc, self.client, self.log = proc, client, log

    def alive(self) -> bool:
        return self.proc.poll() is None

    def restore(self):
        """Back to the reference setup (map, start), with a planning process warm (on a busy
        machine a replacement of a stopped one takes tens of seconds)."""
        c = self.client
        assert c.send_map(reference_map()), "map not acknowledged"
        c.send_start(*xy(START))
        self.wait_warm(1)

    def warm_processes(self) -> set[int]:
        """Planning processes that reported ready in the node's log and still live."""
        text = self.log.read_text(errors="replace")
        return {pid for pid in map(int, re.findall(r"planning process (\d+) ready", text))
                if pid_alive(pid)}

    def wait_warm(self, count: int = 2, within_s: float = READY_TIMEOUT) -> set[int]:
        """Wait (bounded) until ``count`` planning processes are warm; their pids."""
        end = time.monotonic() + within_s
        while len(self.warm_processes()) < count and time.monotonic() < end and self.alive():
            self.client.spin_for(0.2)
        warm = self.warm_processes()
        assert len(warm) >= count, f"{len(warm)} of {count} planning processes warm after " \
                                   f"{within_s:g} s\n{self.log.read_text()[-3000:]}"
        return warm

    def set(self, **values) -> None:
        results = self.client.set_parameters(values)
        assert all(r.successful for r in results), [r.reason for r in results]

    def expect_failure(self, code: str, goal=GOAL, needle: str | None = None, **goal_kwargs) -> dict:
        """One goal -> exactly one status with ``code``, no Path; then the node still plans."""
        c = self.client
        n_paths, n_status = len(c.paths), len(c.statuses)
        status, path = c.request(*xy(goal), **goal_kwargs)
        assert status["error_code"] == code, status
        assert set(status) >= STATUS_KEYS, STATUS_KEYS - set(status)
        if needle is not None:
            assert needle in status["error_msg"], status
        c.spin_for(0.3)
        assert len(c.statuses) == n_status + 1, "exactly one status per goal"
        assert len(c.paths) == n_paths, "no Path on failure"
        assert path is None
        assert self.alive()
        return status


@contextmanager
def node_process(tmp_path_factory, *ros_args, params=REFERENCE, ready="ready",
                 node_name="qlattice_planner"):
    log = tmp_path_factory.mktemp("ros") / "node.log"
    domain = random.SystemRandom().randint(1, 100)
    namespace = f"/qlt{os.getpid()}_{random.SystemRandom().randint(0, 1 << 30)}"
    env = ros_environment(domain_id=domain)
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    with open(log, "w") as fh:
        proc = subprocess.Popen(node_cmd("-r", f"__ns:={namespace}", *ros_args, params=params),
                                env=env, stdout=fh, stderr=subprocess.STDOUT)
    client = None
    try:
        assert wait_for_log(log, ready, proc, READY_TIMEOUT), log.read_text()
        client = PlannerClient(namespace, node_name=node_name, client_name="qlattice_planner_test")
        yield Harness(proc, client, log)
    finally:
        if client is not None:
            client.close()
        rc = stop(proc)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        assert rc in (0, -signal.SIGINT), f"node exit status {rc}\n{log.read_text()}"


@contextmanager
def ready_node(tmp_path_factory):
    """A node on the reference parameters, its topics and action server matched and the
    reference map restored (the module fixture of this file and of test_ros_server.py)."""
    with node_process(tmp_path_factory) as h:
        assert h.client.wait_for_node(30.0), "node topics not matched"
        assert h.client.wait_for_action(30.0), "action server not matched"
        h.restore()
        yield h


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    with ready_node(tmp_path_factory) as h:
        yield h


def _goal_pose(x, y, frame="map", q=(0.0, 0.0, 0.0, 1.0)) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, \
        msg.pose.orientation.w = q
    return msg


# --------------------------------------------------------------------------- topics


def test_reference_map_start_goal_gives_the_path(node):
    status, path = node.client.request(*xy(GOAL))
    assert status["error_code"] == "NONE", status
    assert set(status) >= STATUS_KEYS
    assert status["backend"] == "aer-statevector" and status["backend_requested"] == "auto"
    assert status["circuit_qubits"] == status["simulated_qubits"] == 13
    assert "qubits" not in status   # no duplicate of circuit_qubits
    assert status["fidelity"] == "gate-level" and status["segments"] == 1
    assert status["search_space"] == 512 and status["policy"] == "bbht"
    assert status["shots"] == status["attempts"]
    assert status["oracle_calls"] == sum(status["iterations_used"])
    assert path is not None and path.header.frame_id == "map"
    assert len(path.poses) == status["num_poses"]
    # the first pose is the start pose itself, the last lies in the goal cell
    first = path.poses[0].pose
    assert (first.position.x, first.position.y) == pytest.approx(xy(START))
    assert yaw_of(first) == pytest.approx(0.0)
    grid = LatticeGrid(np.zeros((H, W), dtype=bool), RES)
    cells = path_cells(path, grid)
    assert None not in cells and cells[-1] == GOAL
    stamps = [time_to_ns(p.header.stamp) for p in path.poses]
    assert all(a <= b for a, b in zip(stamps, stamps[1:]))
    assert stamps[-1] > time_to_ns(path.header.stamp)
    for p in path.poses:
        q = p.pose.orientation
        assert math.hypot(q.x, q.y, q.z, q.w) == pytest.approx(1.0)
    node.client.spin_until(lambda: any(m.ns == "trajectory" for r in node.client.markers[-1:]
                                       for m in r.msg.markers), 5.0)
    names = {m.ns for m in node.client.markers[-1].msg.markers}
    assert {"lattice_points", "obstacles", "trajectory"} <= names


def test_path_avoids_obstacles_and_initialpose_sets_the_start(node):
    c = node.client
    obstacles = [(0, 2), (1, 3)]
    try:
        assert c.send_map(reference_map(obstacles))
        c.send_start(*xy(START), initialpose=True)
        status, path = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE", status
        occ = np.zeros((H, W), dtype=bool)
        for x, y in obstacles:
            occ[y, x] = True
        cells = path_cells(path, LatticeGrid(occ, RES))
        assert cells[-1] == GOAL
        assert all(not occ[y, x] for x, y in cells)
    finally:
        node.restore()


def _bad_map(kind: str) -> OccupancyGrid:
    msg = reference_map()
    if kind == "length":
        msg.data = msg.data[:-3]
    elif kind == "resolution":
        msg.info.resolution = 0.0
    elif kind == "nan":
        msg.info.resolution = float("nan")
    return msg


@pytest.mark.parametrize("kind", ["length", "resolution", "nan"])
def test_invalid_map(node, kind):
    try:
        assert node.client.send_map(_bad_map(kind))   # acknowledged by cleared markers
        node.expect_failure("INVALID_MAP", needle="rejected")
    finally:
        node.restore()
    assert node.client.request(*xy(GOAL))[0]["error_code"] == "NONE"


def test_goal_failures_then_the_node_still_plans(node):
    node.expect_failure("GOAL_OUTSIDE_MAP", goal=(10, 0), needle="outside")
    node.expect_failure("GOAL_OUTSIDE_MAP", pose=_goal_pose(float("nan"), 1.0), needle="not finite")
    node.expect_failure("INVALID_POSE", pose=_goal_pose(0.7, 2.7, q=(0, 0, 0, 0)),
                        needle="zero")
    node.expect_failure("FRAME_MISMATCH", pose=_goal_pose(*xy(GOAL), frame="odom"), needle="odom")
    # an unnormalised quaternion is normalised, with a warning in the status
    status, path = node.client.request(0.0, 0.0, pose=_goal_pose(*xy(GOAL), q=(0, 0, 0, 3.0)))
    assert status["error_code"] == "NONE" and any("normalised" in w for w in status["warnings"])
    assert path is not None
    # the lattice has no headings: the goal's yaw cannot be honoured, and the status says so
    assert any("goal yaw" in w for w in status["warnings"])


def test_unreachable_goal_is_no_valid_path(node):
    """y = 0 is left by every primitive: no primitive sequence reaches (2, 0); the exact
    lattice cost-to-go (classical reachability check, reported) says so before any
    Grover search runs."""
    try:
        node.set(backend="aer-compiled", planning_timeout=60.0)
        status = node.expect_failure("NO_VALID_PATH", goal=(2, 0))
        assert "reachability check" in status["error_msg"], status
        assert not status["circuit_qubits"]
    finally:
        node.set(backend="auto", planning_timeout=5.0)


def test_oversized_requests_are_refused_fast_and_the_node_goes_on(node):
    """Issue 7: depth 8 (a 39-qubit circuit, over max_qubits) on aer-compiled (the old name of
    emulated-oracle, still accepted) answers
    QUBIT_BUDGET; 100000 iterations are exact and instant on aer-compiled and refused from
    the estimate on aer-statevector (TIMEOUT, "refused before running": no simulation ran),
    and the node plans the next goal (answer times: benchmarks/bench_refusals.py)."""
    cases = [(dict(backend="aer-compiled", depth=8), "QUBIT_BUDGET", "more than max_qubits"),
             (dict(backend="aer-compiled", iteration_policy="fixed", iterations=100000),
              "NONE", None),
             (dict(backend="aer-statevector", iteration_policy="fixed", iterations=100000),
              "TIMEOUT", "refused before running")]
    try:
        for values, code, needle in cases:
            node.set(**values)
            if code == "NONE":
                status, path = node.client.request(*xy(GOAL))
                assert status["error_code"] == "NONE" and path is not None, status
            else:
                status = node.expect_failure(code, needle=needle)
                assert status["simulated_iterations"] == 0, status
            node.set(backend="auto", depth=3, iteration_policy="bbht", iterations=1)
    finally:
        node.set(backend="auto", depth=3, iteration_policy="bbht", iterations=1)
    assert node.client.request(*xy(GOAL))[0]["error_code"] == "NONE"


def test_start_failures(node):
    c = node.client
    try:
        c.send_start(-1.0, 0.25)
        node.expect_failure("START_OUTSIDE_MAP", needle="outside")
        c.send_start(float("inf"), 0.25)
        node.expect_failure("START_OUTSIDE_MAP", needle="not finite")
        c.send_start(*xy(START), frame_id="odom")
        node.expect_failure("FRAME_MISMATCH", needle="start frame")
    finally:
        node.restore()


@pytest.mark.parametrize("cell, code", [(START, "START_OCCUPIED"), (GOAL, "GOAL_OCCUPIED")])
def test_occupied_start_or_goal(node, cell, code):
    try:
        assert node.client.send_map(reference_map([cell]))
        node.expect_failure(code, needle="occupied")
    finally:
        node.restore()
    assert node.client.request(*xy(GOAL))[0]["error_code"] == "NONE"


# --------------------------------------------------------------------------- the action


def test_action_plans_the_reference(node):
    c = node.client
    n_status = len(c.statuses)
    handle = c.send_action_goal(*xy(GOAL), planner_id="GridBased")
    assert handle.accepted
    status, result = c.action_result(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert result.error_code == ComputePathToPose.Result.NONE and result.error_msg == ""
    grid = LatticeGrid(np.zeros((H, W), dtype=bool), RES)
    assert path_cells(result.path, grid)[-1] == GOAL
    first = result.path.poses[0].pose.position
    assert (first.x, first.y) == pytest.approx(xy(START))      # use_start false: the topic start
    assert result.planning_time.sec + result.planning_time.nanosec * 1e-9 > 0
    c.spin_until(lambda: len(c.statuses) > n_status, 5.0)
    assert json.loads(c.statuses[n_status].msg.data)["interface"] == "action"
    # use_start: the goal's own start pose
    handle = c.send_action_goal(*xy((1, 6)), start=(*xy((1, 1)), 0.0))
    status, result = c.action_result(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    first = result.path.poses[0].pose.position
    assert (first.x, first.y) == pytest.approx(xy((1, 1)))
    assert path_cells(result.path, grid)[-1] == (1, 6)


def test_action_second_planner_id_plans_with_the_lattice_astar(node):
    """Nav2 style A/B: planner_id LatticeAStar (FLAT_EXTRA_PLANNERS) plans the same request
    with the classical lattice A*; its status says so and counts no oracle call."""
    c = node.client
    n_status = len(c.statuses)
    handle = c.send_action_goal(*xy(GOAL), planner_id="LatticeAStar")
    status, result = c.action_result(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    grid = LatticeGrid(np.zeros((H, W), dtype=bool), RES)
    assert path_cells(result.path, grid)[-1] == GOAL

    def new_docs(planner: str) -> list[dict]:
        docs = [json.loads(m.msg.data) for m in c.statuses[n_status:]]
        return [d for d in docs if d.get("planner") == planner]

    assert c.spin_until(lambda: bool(new_docs("lattice-astar")), 5.0)
    doc = new_docs("lattice-astar")[-1]
    assert doc["oracle_calls"] == 0 and doc["expansions"] > 0 and doc["error_code"] == "NONE"
    handle = c.send_action_goal(*xy(GOAL), planner_id="GridBased")
    c.action_result(handle)
    assert c.spin_until(lambda: bool(new_docs("grover-segments")), 5.0)
    assert new_docs("grover-segments")[-1]["grover_searches"] > 0   # t = 0 may need no call


@pytest.mark.parametrize("goal_kwargs, code, needle", [
    (dict(planner_id="SmacLattice"), ComputePathToPose.Result.INVALID_PLANNER, "INVALID_PLANNER"),
    (dict(goal_pose=_goal_pose(99.0, 1.0)), ComputePathToPose.Result.GOAL_OUTSIDE_MAP, "outside"),
    (dict(goal_pose=_goal_pose(*xy(GOAL), frame="odom")), ComputePathToPose.Result.TF_ERROR,
     "FRAME_MISMATCH"),
    (dict(start=(-5.0, 0.0, 0.0)), ComputePathToPose.Result.START_OUTSIDE_MAP, "outside"),
])
def test_action_failure_codes(node, goal_kwargs, code, needle):
    c = node.client
    handle = c.send_action_goal(*xy(GOAL), **goal_kwargs)
    status, result = c.action_result(handle)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == code and needle in result.error_msg, result.error_msg
    assert len(result.path.poses) == 0


#: A request that takes seconds whatever the seed: a 4 x 1000 corridor whose goal 995 cells
#: away takes at least 111 segments (no primitive moves more than 3 cells, depth 3), each
#: at least one gate-level Grover search on aer-statevector (about 165 segments, 2.9 s at
#: load 3; 200 cells took 2.4 s before plain_block kept its pass manager, 0.55 s since).
CORRIDOR_H = 1000
CORRIDOR_GOAL = (1, CORRIDOR_H - 5)
SLOW = dict(backend="aer-statevector", depth=3, goal_tolerance=0.0)


def corridor_map(obstacles=()) -> OccupancyGrid:
    return reference_map(obstacles, height=CORRIDOR_H)


def test_action_cancel_and_preemption(node):
    """A slow gate-level request (the corridor): cancelled by the client -> CANCELED within
    the cancel grace; preempted by a newer goal -> aborted with the reason; the newer one
    succeeds."""
    c = node.client
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        handle = c.send_action_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.5)
        c.cancel_action(handle)
        status, result = c.action_result(handle)  # within 30 s, not the plan's 60 s limit
        assert status == GoalStatus.STATUS_CANCELED, result.error_msg
        assert "CANCELED" in result.error_msg
        first = c.send_action_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.5)
        second = c.send_action_goal(*xy((1, 5)))
        status, result = c.action_result(first)
        assert status == GoalStatus.STATUS_ABORTED and "superseded" in result.error_msg
        status, result = c.action_result(second, timeout_s=60.0)
        assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()


# --------------------------------------------------------------------------- the worker


def test_timeout_stops_a_long_gate_level_attempt_and_the_node_goes_on(node):
    """The corridor with planning_timeout 1 s: TIMEOUT answered within the limit + 0.25 s
    (the planning process's own time; the client's round trip adds DDS), the message
    names the limit and where the time went; the next request is planned at once by the
    warm spare."""
    c = node.client
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=1.0, **SLOW)
        status = node.expect_failure("TIMEOUT", goal=CORRIDOR_GOAL)
        assert status["planning_time_s"] <= 1.0 + 0.25, status
        assert "planning_timeout 1 s reached" in status["error_msg"], status
        assert "planning" in status["error_msg"] and "queued" in status["error_msg"]
        status, _ = c.request(*xy((1, 5)), timeout_s=30.0)
        assert status["error_code"] == "NONE", status
        assert status["planning_time_s"] <= 1.0 + 0.25, status
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()
    status, path = c.request(*xy(GOAL), timeout_s=60.0)
    assert status["error_code"] == "NONE", status


def test_memory_limit_of_the_planning_process(node, tmp_path):
    """A map whose whole-map plan needs far more memory than max_memory_mb allows: the
    planning process hits its limit (or the estimate refuses first): QUBIT_BUDGET, and
    the node plans the next goal."""
    c = node.client
    side = 2400  # 5.8 M lattice cells: the cost-to-go alone needs hundreds of MB
    try:
        assert c.send_map(reference_map(width=side, height=side), timeout_s=30.0)
        node.set(max_memory_mb=64, planning_timeout=60.0)
        status, _ = c.request(*cell_center(side - 2, side - 2, RES), timeout_s=90.0)
        assert status["error_code"] == "QUBIT_BUDGET", status
        assert "memory" in status["error_msg"]
    finally:
        node.set(max_memory_mb=0, planning_timeout=5.0)
        node.restore()
    assert c.request(*xy(GOAL), timeout_s=60.0)[0]["error_code"] == "NONE"


def test_burst_of_50_goals_on_a_gate_level_backend(node):
    c = node.client
    try:
        node.set(backend="aer-statevector")
        n_status, n_paths = len(c.statuses), len(c.paths)
        goals = [GOAL, (0, 3)] * 25
        goals[-1] = (2, 4)
        for g in goals:
            c.send_goal(*xy(g))
        assert c.spin_until(lambda: len(c.statuses) >= n_status + len(goals), 90.0)
        c.spin_for(0.5)
        statuses = [json.loads(r.msg.data) for r in c.statuses[n_status:]]
        assert len(statuses) == len(goals), "every goal answered exactly once"
        ids = sorted(s["request_id"] for s in statuses)
        assert ids == list(range(ids[0], ids[0] + len(goals)))
        last = max(statuses, key=lambda s: s["request_id"])
        assert last["error_code"] == "NONE", last
        codes = [s["error_code"] for s in statuses]
        assert set(codes) <= {"NONE", "CANCELED"} and codes.count("CANCELED") >= 25
        new_paths = c.paths[n_paths:]
        assert len(new_paths) == codes.count("NONE")
        grid = LatticeGrid(np.zeros((H, W), dtype=bool), RES)
        assert path_cells(new_paths[-1].msg, grid)[-1] == (2, 4)
    finally:
        node.set(backend="auto")
    assert node.alive()


def test_map_replaced_mid_plan_is_never_used(node):
    """A slow plan on the open corridor (seconds whatever the seed); a new map blocking
    column 0 above the start arrives meanwhile: the result of the old map is dropped,
    the request is planned again on the new map, and its Path avoids the new obstacles."""
    c = node.client
    blocked = [(0, y) for y in range(1, 60)]
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        n_status, n_paths = len(c.statuses), len(c.paths)
        c.send_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.5)
        assert len(c.statuses) == n_status, "the corridor plan must still be running"
        c.map_pub.publish(corridor_map(blocked))
        assert c.spin_until(lambda: len(c.statuses) > n_status, 120.0)
        status = json.loads(c.statuses[n_status].msg.data)
        assert status["error_code"] in ("NONE", "CANCELED"), status
        assert status["replans"] >= 1, status
        if status["error_code"] == "NONE":
            c.spin_until(lambda: len(c.paths) > n_paths, 5.0)
            occ = np.zeros((CORRIDOR_H, W), dtype=bool)
            for x, y in blocked:
                occ[y, x] = True
            cells = path_cells(c.paths[n_paths].msg, LatticeGrid(occ, RES))
            assert all(not occ[y, x] for x, y in cells), cells
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()


def test_parameter_calls_are_answered_while_a_plan_runs(node):
    """The executor never waits for the planner: three parameter calls are answered while a
    slow gate-level plan (the corridor) is still running - no status has come yet - and the
    plan is then cancelled (its answer times: benchmarks/bench_ros.py)."""
    c = node.client
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        n_status = len(c.statuses)
        handle = c.send_action_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.5)
        assert len(c.statuses) == n_status, "the corridor plan must still be running"
        for value in (2.0, 3.0, 1.0):  # a parameter no plan depends on: no re-plan
            assert c.set_parameters({"expected_planner_frequency": value})[0].successful
        assert len(c.statuses) == n_status, "a parameter call waited for the plan"
        c.cancel_action(handle)
        status, result = c.action_result(handle, timeout_s=60.0)
        assert status == GoalStatus.STATUS_CANCELED, result.error_msg
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0, expected_planner_frequency=1.0)
        node.restore()


# --------------------------------------------------------------------------- parameters


def test_parameter_changes_at_run_time(node, tmp_path):
    c = node.client
    try:
        r = c.set_parameters({"depth": 2})[0]
        assert r.successful, r.reason
        assert c.get_parameters(["depth"]) == {"depth": 2}
        status, path = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE" and status["search_space"] == 64
        bad_file = tmp_path / "bad.yaml"
        bad_file.write_text("classes: [low, high]\nprimitives: {low: [{dx: 1}]}\n")
        for values, needle in [
            (dict(backend="nope"), "backend"),
            (dict(depth=0), "depth"),
            (dict(shots=0), "shots"),
            (dict(iteration_policy="sometimes"), "iteration_policy"),
            (dict(primitives_file="/nonexistent/prims.yaml"), "cannot read"),
            (dict(primitives_file=str(bad_file)), str(bad_file)),
            (dict(start_class="medium"), "start_class"),
            (dict(depth="three"), ""),   # wrong type
            (dict(lattice_filepath="/nonexistent/prims.yaml"), "cannot read"),  # Nav2 alias
            (dict(noise_model="readout:7"), "noise_model: noise term 'readout:7'"),
            (dict(noise_model="device:nosuch"), "unknown device 'nosuch'"),
        ]:
            (name, value), = values.items()
            before = c.get_parameters([name])
            r = c.set_parameters(values)[0]
            assert not r.successful, values
            assert needle in r.reason, (values, r.reason)
            assert c.get_parameters([name]) == before
        r = c.set_parameters({"schedule": Parameter("schedule", Parameter.Type.INTEGER_ARRAY,
                                                    [])})[0]
        assert r.successful   # empty is valid while the policy is not 'schedule'
        r = c.set_parameters({"iteration_policy": "schedule"})[0]
        assert not r.successful and "schedule" in r.reason
        node.set(schedule=Parameter("schedule", Parameter.Type.INTEGER_ARRAY, [1, 2, 4]),
                 iteration_policy="schedule")
        status, _ = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE" and status["policy"] == "schedule"
        node.set(noise_model="depolarizing:0.0001,0.001", iteration_policy="bbht")
        status, path = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE" and status["backend"] == "aer-statevector"
        assert status["fidelity"] == "gate-level" and path is not None
        node.set(noise_model="", backend="ideal")
        status, path = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE" and status["backend"] == "ideal"
        assert status["fidelity"] == "emulated" and path is not None
    finally:
        node.set(depth=3, iteration_policy="bbht", backend="auto", noise_model="")
    assert node.alive()


def test_nav2_parameter_names_are_aliases(node):
    c = node.client
    try:
        node.set(tolerance=0.6)
        assert c.get_parameters(["goal_tolerance", "tolerance"]) == {"goal_tolerance": 0.6,
                                                                     "tolerance": 0.6}
        node.set(max_planning_time=7.0)
        assert c.get_parameters(["planning_timeout"]) == {"planning_timeout": 7.0}
        node.set(planning_timeout=5.0)
        assert c.get_parameters(["max_planning_time"]) == {"max_planning_time": 5.0}
        # 0.6 m around the goal at 0.5 m cells: the goal cell's neighbours are goal cells too
        status, path = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE"
        assert status["final_position_error_m"] <= 0.6 + 1e-9
    finally:
        node.set(goal_tolerance=0.0, planning_timeout=5.0)


def test_map_parameters_rebuild_the_lattice_of_the_current_map(node):
    c = node.client
    try:
        msg = reference_map()
        data = list(msg.data)
        data[5 * W + 1] = 50          # goal cell at 50 %: free at threshold 65
        msg.data = data
        assert c.send_map(msg)
        assert c.request(*xy(GOAL))[0]["error_code"] == "NONE"
        node.set(occupied_threshold=40)
        c.spin_for(0.3)
        node.expect_failure("GOAL_OCCUPIED")
        node.set(occupied_threshold=65)
        # a lattice coarser than the map is applied to the current map
        node.set(lattice_resolution=1.0)
        c.spin_for(0.3)
        status, path = c.request(*xy(GOAL))      # (0.75, 2.75) m is lattice cell (0, 2) at 1 m
        assert status["error_code"] in ("NONE", "NO_VALID_PATH"), status
        assert status["map_version"] >= 3
    finally:
        node.set(lattice_resolution=0.0, occupied_threshold=65)
        node.restore()


def test_costmap_topic_and_costs(tmp_path_factory):
    """A Nav2 global costmap on global_costmap/costmap: 100 lethal, 99 inscribed, lower
    values are costs; with cost_weight the segment executes the cheapest measured solution,
    which goes around the expensive column (without costs the straight column is shortest)."""
    with node_process(tmp_path_factory, "-p", "map_topic:=global_costmap/costmap",
                      "-p", "occupied_threshold:=99", "-p", "cost_weight:=20.0",
                      "-p", "backend:=ideal", "-p", "iteration_policy:=optimal") as h:
        c = h.client
        costmap = reference_map()
        costmap_pub = c.node.create_publisher(OccupancyGrid, "global_costmap/costmap",
                                              c.map_pub.qos_profile)
        data = [0] * (W * H)
        for y in range(1, 5):
            data[y * W + 0] = 90   # expensive, but below the lethal threshold
        costmap.data = data
        assert c.spin_until(lambda: costmap_pub.get_subscription_count() >= 1, 30.0)
        costmap.header.stamp = c.node.get_clock().now().to_msg()
        costmap_pub.publish(costmap)
        c.spin_until(lambda: len(c.markers) >= 1, 10.0)
        c.send_start(*xy(START))
        status, path = c.request(*xy((0, 6)), timeout_s=60.0)
        assert status["error_code"] == "NONE", status
        cells = path_cells(path, LatticeGrid(np.zeros((H, W), dtype=bool), RES))
        assert all(x != 0 for x, y in cells if 1 <= y <= 4), cells


# --------------------------------------------------------------------------- lifecycle, time


def test_lifecycle_driven_from_another_process(tmp_path_factory):
    with node_process(tmp_path_factory, "-p", "autostart:=false", "-p", "backend:=ideal",
                      ready="waiting for the lifecycle manager") as h:
        c = h.client
        assert c.lifecycle_state() == "unconfigured"
        assert c.change_state("configure") and c.lifecycle_state() == "inactive"
        assert c.change_state("activate") and c.lifecycle_state() == "active"
        assert c.wait_for_node(30.0) and c.wait_for_action(30.0)
        h.restore()  # with a warm planning process: active is not ready yet on a busy machine
        status, path = c.request(*xy(GOAL), timeout_s=60.0)
        assert status["error_code"] == "NONE", status
        assert c.change_state("deactivate") and c.lifecycle_state() == "inactive"
        n_status = len(c.statuses)
        c.send_goal(*xy(GOAL))     # no subscription while inactive: nothing is planned
        c.spin_for(1.0)
        assert len(c.statuses) == n_status
        assert c.change_state("cleanup") and c.lifecycle_state() == "unconfigured"
        assert c.change_state("configure") and c.change_state("activate")
        assert c.wait_for_node(30.0)
        h.restore()
        assert c.request(*xy(GOAL), timeout_s=60.0)[0]["error_code"] == "NONE"
        assert c.change_state("shutdown") and c.lifecycle_state() == "finalized"


def test_use_sim_time_stamps_paths_with_the_simulated_clock(tmp_path_factory):
    with node_process(tmp_path_factory, "-p", "use_sim_time:=true", "-p", "backend:=ideal") as h:
        c = h.client
        assert c.wait_for_node(30.0)
        sim_t = 1234.5
        assert c.spin_until(lambda: c.clock_pub.get_subscription_count() >= 1, 30.0)
        for _ in range(10):
            c.publish_clock(sim_t)
            c.spin_for(0.1)
        n_markers = len(c.markers)   # markers carry sim time: acknowledge the map by count
        c.map_pub.publish(reference_map())
        assert c.spin_until(lambda: len(c.markers) > n_markers, 10.0)
        assert time_to_ns(c.markers[-1].msg.markers[0].header.stamp) * 1e-9 == \
            pytest.approx(sim_t, abs=1.0)
        c.send_start(*xy(START))
        c.publish_clock(sim_t)
        c.spin_for(0.2)
        status, path = c.request(*xy(GOAL), timeout_s=60.0)
        assert status["error_code"] == "NONE", status
        assert time_to_ns(path.header.stamp) * 1e-9 == pytest.approx(sim_t, abs=1.0)


# --------------------------------------------------------------------------- the executable


def test_installed_executable_starts_and_stops(tmp_path):
    """The pip console script: --help, bad parameters and a bad --params-file are one line,
    then a real start ("ready") and a clean SIGINT stop."""
    exe = executable(NODE_EXE, "qlattice_planner.ros.node")
    out = subprocess.run(exe + ["--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "planning_timeout" in out.stdout and "tolerance" in out.stdout
    env = ros_environment(domain_id=random.SystemRandom().randint(1, 100))
    bad = subprocess.run(exe + ["--ros-args", "-p", "backend:=nope"], capture_output=True,
                         text=True, timeout=60, env=env)
    assert bad.returncode == 2 and "backend 'nope'" in bad.stderr
    missing = subprocess.run(exe + ["--ros-args", "--params-file", "/nonexistent.yaml"],
                             capture_output=True, text=True, timeout=60, env=env)
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1, missing.stderr
    assert "--params-file /nonexistent.yaml: No such file" in missing.stderr
    assert "Traceback" not in missing.stderr
    log = tmp_path / "node.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen(exe + ["--ros-args", "-p", "backend:=ideal", "-r",
                                       f"__ns:=/qlt_exe{os.getpid()}"],
                                env=env, stdout=fh, stderr=subprocess.STDOUT)
    try:
        assert wait_for_log(log, "ready", proc, READY_TIMEOUT), log.read_text()
    finally:
        rc = stop(proc)
    assert rc == 0, log.read_text()
    assert Path(exe[0]).name == NODE_EXE or exe[1:3] == ["-m", "qlattice_planner.ros.node"]
    if Path(exe[0]).name != NODE_EXE:
        pytest.skip(f"console script not installed next to {sys.executable}; ran python -m")


def test_real_map_with_the_default_heading_lattice(tmp_path_factory):
    """A real map (lse_arena, map_server yaml + pgm, 0.05 m) with the default parameters
    (Nav2 diff lattice, 0.1 m lattice, depth 4): the Path starts at the start pose, ends
    within the goal tolerance with the goal heading class, and stays in free space."""
    from qlattice_planner.maps.lattice_builder import map_to_occupied
    from qlattice_planner.maps.map_server import load_map_yaml
    data = load_map_yaml(Path(__file__).parent / "data" / "maps" / "lse_arena" / "lse_arena.yaml")
    with node_process(tmp_path_factory, "-p", "robot_radius:=0.05", "-p", "seed:=1",
                      "-p", "planning_timeout:=30.0", params=REFERENCE[:1]) as h:
        c = h.client
        assert c.wait_for_node(30.0)
        assert c.send_map(map_to_occupancy_grid(data), timeout_s=30.0)
        c.send_start(0.5, 0.5, 0.0)
        status, path = c.request(3.4, 2.4, yaw=1.57, timeout_s=60.0)
        assert status["error_code"] == "NONE", status
        first, last = path.poses[0].pose, path.poses[-1].pose
        assert (first.position.x, first.position.y) == pytest.approx((0.5, 0.5))
        assert math.hypot(last.position.x - 3.4, last.position.y - 2.4) <= 0.25 + 1e-6
        assert abs(math.remainder(yaw_of(last) - 1.57, 2 * math.pi)) < math.radians(30)
        grid = map_to_occupied(data, 0.05, robot_radius_m=0.05)
        for p in path.poses:
            cell = grid.world_to_cell(p.pose.position.x, p.pose.position.y)
            assert cell is not None and not grid.occupied[cell[1], cell[0]]
        assert status["segments"] >= 1 and status["circuit_qubits"] >= 20
