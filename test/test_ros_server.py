"""The planner server in a real stack: separate-process DDS tests of issue 14.

Bursts of action goals, invalid lifecycle transitions, transitions with goals in flight,
the planning processes after a timeout and after ``kill -9``, goals right after
``set_parameters``, and the node in Nav2's planner_server shape. Each node is its own
process (the installed executable) in a random ROS_DOMAIN_ID and namespace.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.aer, pytest.mark.slow]
pytest.importorskip("rclpy")
pytest.importorskip("nav2_msgs.action")

from action_msgs.msg import GoalStatus  # noqa: E402
from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose  # noqa: E402
from test_ros_node import (  # noqa: E402
    CORRIDOR_GOAL,
    GOAL,
    REFERENCE,
    RES,
    SLOW,
    START,
    H,
    W,
    corridor_map,
    node_process,
    path_cells,
    pid_alive,
    ready_node,
    reference_map,
    wait_for,
    wait_for_log,
    xy,
)

from benchmarks.ros_stack import descendants  # noqa: E402
from qlattice_planner.maps.lattice_builder import LatticeGrid  # noqa: E402
from qlattice_planner.ros.burst import send_burst  # noqa: E402

BURST = 200


def _worker_pids(log: Path) -> tuple[list[int], int | None]:
    """Planning process and forkserver pids from the node's "ready" line."""
    for line in log.read_text().splitlines():
        if "ready: planning processes" in line:
            pids = [int(p) for p in line.split("planning processes [")[1].split("]")[0].split(",")]
            fork = line.split("forkserver ")[1].split(";")[0]
            return pids, (int(fork) if fork.isdigit() else None)
    return [], None


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    with ready_node(tmp_path_factory) as h:
        yield h


# --------------------------------------------------------------------------- bursts


@pytest.mark.parametrize("backend", ["aer-statevector", "aer-mps"])
def test_200_back_to_back_action_goals_are_all_answered_and_the_newest_planned(node, backend):
    """200 ComputePathToPose goals sent without waiting: 200 accepted goals, 200 results;
    the goal sent last (arrival order) SUCCEEDED, every other ABORTED 'superseded' - or
    SUCCEEDED, when its plan was done before the next goal arrived (a plan of this map
    takes tens of ms, and a burst's goals are not always closer together than that)."""
    c = node.client
    try:
        node.set(backend=backend, planning_timeout=120.0)
        burst = send_burst(c, *xy(GOAL), BURST, answer_wait_s=60.0, result_wait_s=180.0)
        assert burst.answered == BURST, f"{burst.answered} of {BURST} goals answered"
        assert burst.accepted == BURST
        assert burst.complete, f"{burst.finished} of {BURST} results"
        statuses, results = burst.statuses, [r.result for r in burst.results if r is not None]
        assert statuses[-1] == GoalStatus.STATUS_SUCCEEDED, results[-1].error_msg
        done_first = [i for i, s in enumerate(statuses[:-1]) if s == GoalStatus.STATUS_SUCCEEDED]
        superseded = [i for i, s in enumerate(statuses[:-1]) if s == GoalStatus.STATUS_ABORTED]
        assert sorted(done_first + superseded) == list(range(BURST - 1)), statuses
        assert all("superseded" in results[i].error_msg for i in superseded)
        assert all(results[i].error_code == ComputePathToPose.Result.NONE for i in done_first)
        assert len(superseded) >= 1        # the burst did overtake plans
        assert results[-1].error_code == ComputePathToPose.Result.NONE
    finally:
        node.set(backend="auto", planning_timeout=5.0)
    assert node.alive()


# --------------------------------------------------------------------------- lifecycle


@pytest.mark.parametrize("seed", [1, 2])
def test_random_transition_sequences_with_goals_at_50_hz_on_both_actions(tmp_path_factory,
                                                                         seed):
    """Random deactivate / cleanup / configure / activate sequences while goals arrive at
    50 Hz on ComputePathToPose and ComputePathThroughPoses (the crash this guards against:
    an action server destroyed while the executor added it to its wait set): every
    transition succeeds, every goal is answered (rejected while not active, else its
    result), the node lives and plans the next goal."""
    from qlattice_planner.ros.storm import lifecycle_storm
    with node_process(tmp_path_factory, "-p", "backend:=ideal") as h:
        c = h.client
        assert c.wait_for_node(30.0) and c.wait_for_action(30.0)
        assert c.wait_for_action(30.0, through_poses=True)
        assert c.send_map(reference_map())
        c.send_start(*xy(START))
        report = lifecycle_storm(c, 3, xy(GOAL), [(*xy(GOAL), 0.0)], seed=seed)
        assert h.alive(), h.log.read_text()[-3000:]
        assert not report.failed_transitions, report
        assert report.all_answered, (report, h.log.read_text()[-3000:])
        assert report.accepted > 0 and report.rejected > 0, report
        assert c.wait_for_node(30.0)
        assert c.send_map(reference_map())
        c.send_start(*xy(START))
        status, _ = c.request(*xy(GOAL), timeout_s=60.0)
        assert status["error_code"] == "NONE", status
        assert "RCLError" not in h.log.read_text()


def test_invalid_transitions_are_answered_false_and_the_node_lives(node):
    from lifecycle_msgs.msg import Transition
    c = node.client
    assert c.lifecycle_state() == "active"
    for transition in (Transition.TRANSITION_ACTIVATE, Transition.TRANSITION_CLEANUP,
                       Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_INACTIVE_SHUTDOWN,
                       Transition.TRANSITION_UNCONFIGURED_SHUTDOWN, 99):
        assert c.change_state(transition) is False, transition
        assert node.alive() and c.lifecycle_state() == "active"
    assert "answered success: false" in node.log.read_text()
    status, _ = c.request(*xy(GOAL))
    assert status["error_code"] == "NONE", status


def _goal_in_flight(c):
    """A slow action goal and a slow topic goal (the second supersedes the first)."""
    assert c.send_map(corridor_map())
    c.set_parameters({"planning_timeout": 60.0, **SLOW})
    n_status = len(c.statuses)
    handle = c.send_action_goal(*xy(CORRIDOR_GOAL))
    assert handle.accepted
    result = handle.get_result_async()
    c.spin_for(0.5)
    assert len(c.statuses) == n_status, "the corridor plan must still be running"
    return handle, result, n_status


@pytest.mark.parametrize("transition", ["deactivate", "shutdown"])
def test_transitions_answer_the_goal_in_flight(tmp_path_factory, transition):
    """deactivate / shutdown with a goal in flight: the transition succeeds, the goal gets
    its action result and its status first; shutdown ends the process and its planning
    processes; after deactivate new goals are rejected and cleanup leaves no planning
    process; configured and activated again, a topic goal in flight at deactivate gets its
    status. (cleanup itself starts from inactive, where no goal can be in flight.)"""
    with node_process(tmp_path_factory, "-p", "backend:=aer-statevector",
                      "-p", "expected_planner_frequency:=0.0") as h:
        c = h.client
        assert c.wait_for_node(30.0) and c.wait_for_action(30.0)
        assert "The expected planner frequency parameter is 0.0000 Hz" in h.log.read_text()
        c.send_start(*xy(START))
        workers, forkserver = _worker_pids(h.log)
        assert len(workers) == 2 and all(pid_alive(p) for p in workers), h.log.read_text()
        handle, result, n_status = _goal_in_flight(c)
        below = descendants(h.proc.pid)
        assert set(workers) | {forkserver} <= below
        assert c.change_state(transition)  # answered within its 30 s (the drain bounds it)
        assert c.spin_until(result.done, 10.0), "no action result"
        answer = result.result()
        assert answer.status == GoalStatus.STATUS_ABORTED, answer.result.error_msg
        assert "CANCELED" in answer.result.error_msg
        assert c.spin_until(lambda: len(c.statuses) > n_status, 5.0), "no status"
        status = json.loads(c.statuses[n_status].msg.data)
        assert status["error_code"] == "CANCELED" and status["interface"] == "action"
        if transition == "shutdown":
            h.proc.wait(timeout=60.0)
            assert h.proc.returncode == 0, h.log.read_text()
            # its planning processes end with it (reaped by the init process: give it time)
            assert wait_for(lambda: not any(pid_alive(p) for p in below), 30.0), \
                [p for p in below if pid_alive(p)]
            return
        assert c.lifecycle_state() == "inactive"
        rejected = c.send_action_goal(*xy(GOAL))
        assert not rejected.accepted
        assert c.change_state("cleanup") and c.lifecycle_state() == "unconfigured"
        assert forkserver is not None and wait_for(lambda: not descendants(forkserver), 30.0), \
            "no planning process is left (the idle forkserver stays for the next configure)"
        # a topic goal in flight at deactivate gets its status too
        assert c.change_state("configure") and c.change_state("activate")
        assert c.wait_for_node(30.0)
        h.wait_warm(1)  # the goal must be planning, not waiting for a process, at deactivate
        assert c.send_map(corridor_map())
        c.send_start(*xy(START))
        c.set_parameters({"planning_timeout": 60.0, **SLOW})
        n_status = len(c.statuses)
        c.send_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.8)
        assert len(c.statuses) == n_status, "the corridor plan must still be running"
        assert c.change_state("deactivate")
        assert c.spin_until(lambda: len(c.statuses) > n_status, 30.0), "no status for the topic goal"
        status = json.loads(c.statuses[n_status].msg.data)
        assert status["error_code"] == "CANCELED" and status["interface"] == "topic"
        assert "deactivated" in status["error_msg"]


# --------------------------------------------------------------------------- the planning processes


def test_a_request_after_a_timeout_is_planned_by_the_same_warm_processes(node):
    """After a TIMEOUT (the corridor, 1 s), 5 requests sent at once one after the other,
    each answered within its own limit (1 s + 0.25 s); three times. The timed-out plan
    stops inside its planning process (its stop token), so no process is killed or
    started: the same two pids plan every request. The follow-ups plan on the emulator,
    so that the check is the planning process's availability, not the simulator's speed
    under load."""
    c = node.client
    pids: set[int] = set()
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=1.0, **SLOW)
        for _ in range(3):
            node.set(backend="aer-statevector")
            status = node.expect_failure("TIMEOUT", goal=CORRIDOR_GOAL)
            assert status["planning_time_s"] <= 1.25, status
            pids.add(status["worker_pid"])
            node.set(backend="ideal")
            for _ in range(5):
                status, _ = c.request(*xy((1, 5)), timeout_s=30.0)
                assert status["error_code"] == "NONE", status
                assert status["planning_time_s"] <= 1.25, status
                pids.add(status["worker_pid"])
        workers, _ = _worker_pids(node.log)
        assert pids <= set(workers), (pids, workers)
        assert "did not stop" not in node.log.read_text()
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()


def test_kill_9_of_a_busy_and_of_an_idle_planning_process(node):
    """kill -9 mid-plan: UNKNOWN naming SIGKILL from outside (never QUBIT_BUDGET); kill -9
    of an idle process: the next request is planned (by another process)."""
    c = node.client
    try:
        status, _ = c.request(*xy(GOAL))
        busy = status["worker_pid"]
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        n_status = len(c.statuses)
        c.send_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.8)
        assert len(c.statuses) == n_status
        os.kill(busy, signal.SIGKILL)
        assert c.spin_until(lambda: len(c.statuses) > n_status, 10.0)
        status = json.loads(c.statuses[n_status].msg.data)
        assert status["error_code"] == "UNKNOWN", status
        assert "SIGKILL from outside" in status["error_msg"] and str(busy) in status["error_msg"]
        node.set(backend="auto", planning_timeout=5.0)
        node.restore()
        node.wait_warm(2)  # the killed one's replacement too (tens of seconds at load 16-21)
        status, _ = c.request(*xy(GOAL))
        assert status["error_code"] == "NONE", status
        idle = status["worker_pid"]
        assert idle != busy
        os.kill(idle, signal.SIGKILL)
        status, _ = c.request(*xy(GOAL))       # at once: no time to notice it first
        assert status["error_code"] == "NONE", status
        assert status["worker_pid"] != idle
        c.spin_for(0.5)
        assert "while idle" in node.log.read_text()
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()


# --------------------------------------------------------------------------- parameters


def test_a_goal_right_after_set_parameters_sees_them_and_the_current_map(node):
    """set_parameters returns, the goal is sent at once: 6 times, alternating depth and
    backend; then a grid parameter: the very next goal sees the rebuilt grid."""
    c = node.client
    try:
        for depth, backend, space in [(2, "aer-statevector", 64), (3, "ideal", 512)] * 3:
            node.set(depth=depth, backend=backend)
            status, _ = c.request(*xy(GOAL))
            assert status["error_code"] == "NONE", status
            assert status["search_space"] == space and status["backend"] == backend, status
        msg = reference_map()
        data = list(msg.data)
        data[GOAL[1] * W + GOAL[0]] = 50
        msg.data = data
        assert c.send_map(msg)
        node.set(occupied_threshold=40)
        node.expect_failure("GOAL_OCCUPIED")
        node.set(occupied_threshold=65)
        assert c.request(*xy(GOAL))[0]["error_code"] == "NONE"
    finally:
        node.set(depth=3, backend="auto", occupied_threshold=65)
        node.restore()


def test_a_change_that_cannot_change_the_plan_forces_no_replan(node):
    """A change of the running planner's settings (a plan-relevant value, its
    planning_timeout) re-plans the request in flight once, at once, with the new values;
    one that cannot change the plan (the memory limit, the rate warning) does not."""
    c = node.client
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        for values, replans in (({"max_memory_mb": 0, "expected_planner_frequency": 2.0}, 0),
                                ({"planning_timeout": 61.0}, 1), ({"shots": 999}, 1)):
            n_status = len(c.statuses)
            c.send_goal(*xy(CORRIDOR_GOAL))
            c.spin_for(0.5)
            node.set(**values)
            assert c.spin_until(lambda n=n_status: len(c.statuses) > n, 120.0)
            status = json.loads(c.statuses[n_status].msg.data)
            assert status["error_code"] == "NONE", status
            assert status["replans"] == replans, (values, status)
    finally:
        node.set(backend="auto", planning_timeout=5.0, shots=1000)
        node.restore()


# --------------------------------------------------------------------------- Nav2 drop-in


def _nav2_reference(tmp_path: Path) -> Path:
    """Nav2's shape with the reference scenario's planner parameters."""
    path = tmp_path / "nav2_reference.yaml"
    path.write_text("""/**/planner_server:
  ros__parameters:
    autostart: true
    expected_planner_frequency: 1000.0
    planner_plugins: ["GridBased"]
    lattice_resolution: 0.0
    GridBased:
      plugin: "qlattice_planner::GroverLatticePlanner"
      lattice_filepath: primitives/paper_velocity.yaml
      depth: 3
      tolerance: 0.0
      backend: ideal
""")
    return path


def test_nav2_shaped_params_file(tmp_path_factory, tmp_path):
    """planner_server with planner_plugins: ["GridBased"]: both actions plan (planner_id
    GridBased or empty), another id is INVALID_PLANNER, goal_pose is not subscribed, the
    plugin's parameters live under GridBased (Nav2 names too), a request slower than
    1/expected_planner_frequency is warned about as Nav2 does; the through-poses path
    visits the goals in order."""
    from qlattice_planner.scenario import config_dir
    params = [str(config_dir() / "nav2_params.yaml"), str(_nav2_reference(tmp_path))]
    with node_process(tmp_path_factory, "-r", "__node:=planner_server", params=params,
                      node_name="planner_server") as h:
        c = h.client
        assert c.wait_for_action(30.0) and c.wait_for_action(30.0, through_poses=True)
        assert c.spin_until(lambda: c.map_pub.get_subscription_count() >= 1, 30.0)
        c.spin_for(1.0)
        assert c.goal_pub.get_subscription_count() == 0, "goal_pose is off in Nav2 mode"
        assert c.get_parameters(["GridBased.depth", "GridBased.goal_tolerance",
                                 "GridBased.tolerance"]) == {
            "GridBased.depth": 3, "GridBased.goal_tolerance": 0.0, "GridBased.tolerance": 0.0}
        h.restore()
        for planner_id in ("GridBased", ""):
            handle = c.send_action_goal(*xy(GOAL), planner_id=planner_id)
            status, result = c.action_result(handle)
            assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
        handle = c.send_action_goal(*xy(GOAL), planner_id="SmacLattice")
        status, result = c.action_result(handle)
        assert status == GoalStatus.STATUS_ABORTED
        assert result.error_code == ComputePathToPose.Result.INVALID_PLANNER
        assert "GridBased" in result.error_msg
        assert wait_for_log(h.log, "Planner loop missed its desired rate of 1000.0000 Hz",
                            h.proc, 5.0)
        # through poses: (0,0) -> (1,3) -> (0,6): the path reaches each goal cell in order
        vias = [(1, 3), (0, 6)]
        handle = c.send_through_poses([(*xy(v), 0.0) for v in vias], planner_id="GridBased")
        status, result = c.action_result(handle)
        assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
        cells = path_cells(result.path, LatticeGrid(np.zeros((H, W), dtype=bool), RES))
        assert cells[0] == START and cells[-1] == vias[-1]
        assert vias[0] in cells and cells.index(vias[0]) < len(cells) - 1
        handle = c.send_through_poses([])
        status, result = c.action_result(handle)
        assert status == GoalStatus.STATUS_ABORTED
        assert result.error_code == ComputePathThroughPoses.Result.NO_VIAPOINTS_GIVEN
        handle = c.send_through_poses([(99.0, 0.0, 0.0)])
        status, result = c.action_result(handle)
        assert result.error_code == ComputePathThroughPoses.Result.GOAL_OUTSIDE_MAP


def test_nav2_mode_refuses_a_plugin_it_does_not_have(tmp_path):
    import subprocess

    from qlattice_planner.ros.client import ros_environment
    path = tmp_path / "bad.yaml"
    path.write_text('/**/planner_server:\n  ros__parameters:\n    planner_plugins: ["GridBased"]\n'
                    '    GridBased:\n      plugin: "nav2_navfn_planner::NavfnPlanner"\n')
    from test_ros_node import node_cmd
    out = subprocess.run(node_cmd("-r", "__node:=planner_server", params=[str(path)]),
                         capture_output=True, text=True, timeout=60, env=ros_environment())
    assert out.returncode == 2 and "GridBased.plugin 'nav2_navfn_planner::NavfnPlanner'" in \
        out.stderr, out.stderr


def test_flat_reference_files_still_declare_goal_pose(node):
    assert node.client.goal_pub.get_subscription_count() >= 1
    assert REFERENCE


def test_a_queued_goal_cancelled_answers_canceled(node):
    """A goal queued behind a running one (superseding it) and cancelled at once: it is
    answered CANCELED (rclpy has moved it to CANCELING before its answer executes), the
    superseded one ABORTED, and the node plans the next goal."""
    c = node.client
    try:
        assert c.send_map(corridor_map())
        node.set(planning_timeout=60.0, **SLOW)
        first = c.send_action_goal(*xy(CORRIDOR_GOAL))
        c.spin_for(0.5)
        second = c.send_action_goal(*xy(CORRIDOR_GOAL))
        c.cancel_action(second)
        status, result = c.action_result(second)
        assert status == GoalStatus.STATUS_CANCELED, result.error_msg
        status, result = c.action_result(first)
        assert status == GoalStatus.STATUS_ABORTED and "superseded" in result.error_msg
    finally:
        node.set(backend="auto", depth=3, planning_timeout=5.0)
        node.restore()
    assert c.request(*xy(GOAL))[0]["error_code"] == "NONE"
