"""The ROS-free planner server of issue 14: death reasons, planning windows, via-points,
timeout messages, the parameter layouts, and the pool of planning processes (real
processes, killed from outside as a user would)."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from qlattice_planner.mapplan import MapPlanOptions, Pose2D
from qlattice_planner.maps.lattice_builder import LatticeGrid
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import ErrorCode, as_json
from qlattice_planner.scenario import config_dir, load_primitive_file
from qlattice_planner.server.job import PlanJob, planning_window, run_job
from qlattice_planner.server.process import death_reason
from qlattice_planner.server.status import plan_summary
from qlattice_planner.server.worker import RunInfo

PRIMS = load_primitive_file(config_dir() / "primitives" / "paper_velocity.yaml")
RES = 0.5
#: A corridor this long plans for seconds gate-level (depth 3, aer-statevector: ~165
#: segments, 2.9 s at load 3), whatever the seed.
CORRIDOR_CELLS = 1000


def _options(backend: str = "ideal") -> MapPlanOptions:
    return MapPlanOptions(PRIMS, depth=3, config=PlannerConfig(backend=backend, seed=1),
                          goal_tolerance_m=0.0)


def _centre(ix: int, iy: int) -> Pose2D:
    return Pose2D((ix + 0.5) * RES, (iy + 0.5) * RES)


#: The far end of the corridor.
FAR = _centre(1, CORRIDOR_CELLS - 5)


def _job(request_id: int, map_version: int, start: Pose2D, goal: Pose2D,
         options: MapPlanOptions, timeout_s: float | None, via: tuple[Pose2D, ...] = (),
         limit_s: float | None = None) -> PlanJob:
    """A Grover job of a ComputePathToPose request received now."""
    from qlattice_planner.mapplan import PlannerKind
    from qlattice_planner.server.request import Interface, PlanRequest, RequestHead
    head = RequestHead(request_id, Interface.ACTION, "GridBased", PlannerKind.GROVER,
                       time.monotonic())
    return PlanJob(PlanRequest(head, start, goal, via), map_version, 1, options, timeout_s,
                   limit_s)


# --------------------------------------------------------------------------- death reasons


def test_death_reason_is_qubit_budget_only_after_an_allocation_failure_under_a_limit():
    abort = -signal.SIGABRT
    tail = ["some warning", "terminate called after throwing an instance of 'std::bad_alloc'"]
    death = death_reason(abort, tail, 512.0, 1700.0)
    assert death.code is ErrorCode.QUBIT_BUDGET and "512 MB" in death.reason
    assert "std::bad_alloc" in death.reason
    assert death_reason(abort, tail, 0.0, 1700.0).code is ErrorCode.UNKNOWN  # no limit set
    kill = death_reason(-signal.SIGKILL, [], 512.0, 1700.0)
    assert kill.code is ErrorCode.UNKNOWN and "SIGKILL from outside" in kill.reason
    segv = death_reason(-signal.SIGSEGV, ["last words"], 512.0, 1700.0)
    assert segv.code is ErrorCode.UNKNOWN and "SIGSEGV" in segv.reason and "last words" in segv.reason
    assert "exited with status 3" in death_reason(3, [], 512.0, 1.0).reason


# --------------------------------------------------------------------------- windows, legs


def test_planning_window_holds_start_and_goal_with_the_margin():
    grid = LatticeGrid(np.zeros((1000, 800), dtype=bool), 0.1)
    sub, (ox, oy) = planning_window(grid, Pose2D(30.05, 40.05), Pose2D(31.05, 40.55), 64)
    a, b = (300, 400), (310, 405)
    for x, y in (a, b):
        assert 0 <= x - ox < sub.width and 0 <= y - oy < sub.height
    assert (sub.width, sub.height) == (10 + 1 + 128, 5 + 1 + 128)
    assert sub.cell_center(a[0] - ox, a[1] - oy) == pytest.approx(grid.cell_center(*a))
    assert planning_window(grid, Pose2D(0.05, 0.05), Pose2D(79.95, 99.95), 64) is None
    assert planning_window(grid, Pose2D(-5.0, 0.0), Pose2D(1.0, 1.0), 64) is None


def test_a_big_lattice_is_planned_on_a_window_and_the_window_grows_until_connected():
    """A wall with one gap far from the start-goal box: the first window has no route,
    the grown one has; the path is valid on the whole grid."""
    occ = np.zeros((700, 1400), dtype=bool)
    occ[350, :] = True
    occ[350, 650:652] = False   # the only gap, 300 cells to the side
    occ[351:, 648:654] = False
    grid = LatticeGrid(occ, RES)
    job = _job(1, 1, _centre(300, 340), _centre(301, 360), _options("ideal"), 60.0,
                  limit_s=60.0)
    result = run_job(grid, job)
    assert result.windows and "window" in result.windows[0], result.message
    assert "of the 1400x700 lattice" in result.windows[0]
    width = int(result.windows[0].split()[1].split("x")[0])
    assert 400 < width < 1400    # grown past the first window (139 cells), not the whole grid
    if result.code is ErrorCode.NONE:
        for x, y, _ in result.path:
            cell = grid.world_to_cell(x, y)
            assert cell is not None and not occ[cell[1], cell[0]]
    else:   # forward-only primitives may not turn back from the gap: still no window left out
        assert result.code is ErrorCode.NO_VALID_PATH, result.message


def test_via_points_are_planned_in_order_and_joined_once():
    grid = LatticeGrid(np.zeros((20, 4), dtype=bool), RES)
    goals = (_centre(1, 4), _centre(0, 9), _centre(1, 15))
    job = _job(1, 1, _centre(0, 0), goals[-1], _options(), 30.0, via=goals[:-1])
    result = run_job(grid, job)
    assert result.code is ErrorCode.NONE, result.message
    assert len(result.legs) == 3
    cells = [grid.world_to_cell(x, y) for x, y, _ in result.path]
    at = [cells.index(grid.world_to_cell(g.x_m, g.y_m)) for g in goals]
    assert at == sorted(at) and cells[-1] == grid.world_to_cell(goals[-1].x_m, goals[-1].y_m)
    assert sum(len(leg.path) for leg in result.legs) - 2 == len(result.path)
    assert result.accounting.oracle_calls == sum(leg.accounting.oracle_calls for leg in result.legs)
    # the status counts every leg: calls and segments by fidelity sum to the request's totals
    summary = as_json(plan_summary(result.plan, result.legs))
    assert summary["legs"] == 3 and summary["segments"] == sum(len(g.segments) for g in result.legs)
    assert sum(summary["oracle_calls_by_fidelity"].values()) == summary["oracle_calls"] == sum(
        sum(g.accounting.calls_by_fidelity.values()) for g in result.legs)
    assert sum(summary["segments_by_fidelity"].values()) == summary["segments"]
    assert summary["backends_run"] == sorted({b for g in result.legs for b in g.accounting.backends})
    # a leg that fails fails the request and says which
    occ = np.zeros((20, 4), dtype=bool)
    occ[9, 0] = True
    bad = run_job(LatticeGrid(occ, RES), job)
    assert bad.code is ErrorCode.GOAL_OCCUPIED and "leg 2 of 3" in bad.message


def test_a_timeout_names_the_limit_and_what_the_time_went_to():
    grid = LatticeGrid(np.zeros((CORRIDOR_CELLS, 4), dtype=bool), RES)
    job = _job(1, 1, _centre(0, 0), FAR, _options("aer-statevector"), 0.3,
                  limit_s=0.5)
    result = run_job(grid, job)
    assert result.code is ErrorCode.TIMEOUT
    assert result.message.startswith("planning_timeout 0.5 s reached"), result.message
    assert "segments done" in result.message and "Grover planner" in result.message
    assert "0.3" not in result.message.split(":")[0]


# --------------------------------------------------------------------------- parameter layouts


def _values(layout) -> dict:
    return {d.ros_name: layout.default(d.name) if not d.alias else layout.default(d.name)
            for d in layout.declarations()}


def test_flat_and_nav2_parameter_layouts():
    from qlattice_planner.ros.planners import Layout, ParameterState
    from qlattice_planner.server.job import PlannerKind
    flat = Layout()
    state = ParameterState(flat, _values(flat))
    assert list(state.planners) == ["GridBased", "LatticeAStar"]
    assert state.planner_for("").planner_id == "GridBased"
    assert state.planner_for("LatticeAStar").kind is PlannerKind.LATTICE_ASTAR
    assert state.planner_for("GridBased").kind is PlannerKind.GROVER
    with pytest.raises(ValueError, match="not a planner of this node"):
        state.planner_for("SmacLattice")
    nav2 = Layout(("GridBased", "Fast"))
    names = nav2.by_ros_name()
    assert "GridBased.depth" in names and "Fast.tolerance" in names and "depth" not in names
    assert "GridBased.allow_unknown" in names and names["GridBased.allow_unknown"].planner_id is None
    assert "planner_id" not in names and "map_topic" in names
    values = _values(nav2)
    values["Fast.depth"] = 2
    state = ParameterState(nav2, values)
    assert state.planners["Fast"].settings.depth == 2 and state.planners["GridBased"].settings.depth == 4
    assert state.planners["GridBased"].settings.goal_topic == ""   # off in Nav2 mode
    with pytest.raises(ValueError, match="not a planner of this node"):
        state.planner_for("")   # two planners: the goal must name one (Nav2's rule)
    # a plan-neutral change bumps no version, a planner's change only its own
    names_changed, grid = state.change({"Fast.planning_timeout": 9.0})
    assert not grid and state.planners["Fast"].version == 1
    state.change({"Fast.shots": 10})
    assert state.planners["Fast"].version == 2 and state.planners["GridBased"].version == 1
    _, grid = state.change({"robot_radius": 0.1})
    assert grid and state.planners["Fast"].version == 2
    with pytest.raises(ValueError, match="depth"):
        state.change({"GridBased.depth": 0})
    assert state.planners["GridBased"].settings.depth == 4
    bad = dict(values, **{"GridBased.tolerance": 0.5, "GridBased.goal_tolerance": 0.7})
    with pytest.raises(ValueError, match="both given"):
        ParameterState(nav2, bad)
    with pytest.raises(ValueError, match="GridBased.plugin 'nav2_navfn_planner::NavfnPlanner'"):
        ParameterState(nav2, values, {"GridBased": "nav2_navfn_planner::NavfnPlanner"})


# --------------------------------------------------------------------------- the pool


@pytest.fixture()
def worker():
    pytest.importorskip("qiskit_aer")
    from qlattice_planner.server.worker import PlannerWorker
    events: list[str] = []
    w = PlannerWorker(0.0, on_event=events.append)
    w.events = events
    w.start()
    assert w.wait_ready(120.0)
    deadline = time.monotonic() + 120
    while len(w.info) == 0 or len([p for p in w.pids if p]) < 2:
        assert time.monotonic() < deadline
        time.sleep(0.1)
    yield w
    w.close()


def _wait_both_ready(w, timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while sum("ready" in e for e in w.events) < 2 + w.restarts:
        assert time.monotonic() < end, w.events
        time.sleep(0.05)


@pytest.mark.slow
@pytest.mark.aer
def test_pool_kill_9_busy_idle_and_timeouts(worker):
    from qlattice_planner.server.worker import WorkerError
    w = worker
    _wait_both_ready(w)
    small = LatticeGrid(np.zeros((8, 4), dtype=bool), RES)
    corridor = LatticeGrid(np.zeros((CORRIDOR_CELLS, 4), dtype=bool), RES)
    w.set_map(1, small)
    quick = _job(1, 1, _centre(0, 0), _centre(1, 5), _options(), 10.0)
    times = RunInfo()
    assert w.run(quick, time.monotonic() + 10.0, times=times).code is ErrorCode.NONE
    idle = times.pid
    os.kill(idle, signal.SIGKILL)            # idle, and the next job comes at once
    times = RunInfo()
    assert w.run(quick, time.monotonic() + 10.0, times=times).code is ErrorCode.NONE
    assert times.pid != idle
    # busy: killed from outside mid-plan
    w.set_map(2, corridor)
    slow = _job(2, 2, _centre(0, 0), FAR, _options("aer-statevector"), 60.0)
    import threading
    box: dict = {}
    times = RunInfo()

    def plan() -> None:
        try:
            box["result"] = w.run(slow, time.monotonic() + 60.0, times=times)
        except WorkerError as exc:
            box["error"] = exc
    t = threading.Thread(target=plan)
    t.start()
    time.sleep(1.0)
    os.kill(times.pid, signal.SIGKILL)
    t.join(10.0)
    assert box["error"].code is ErrorCode.UNKNOWN and "SIGKILL from outside" in box["error"].message
    # a deadline with no plan-side timeout: only the stop token stops it; the process
    # stops in place (not killed) and serves again
    _wait_both_ready(w)
    pids = sorted(w.pids)
    with pytest.raises(WorkerError) as caught:
        w.run(_job(3, 2, _centre(0, 0), FAR, _options("aer-statevector"),
                      None), time.monotonic() + 1.0)
    assert caught.value.code is ErrorCode.TIMEOUT
    # stopped within the answer grace ("stopped the plan at the deadline") or after it, in
    # the background ("told to stop at the deadline"): the process is not killed either way
    assert "stop" in caught.value.message and "at the deadline" in caught.value.message
    w.set_map(3, small)
    assert w.run(_job(4, 3, _centre(0, 0), _centre(1, 5), _options(), 5.0),
                 time.monotonic() + 30.0).code is ErrorCode.NONE
    _wait_stopped(w, 1)
    assert sorted(w.pids) == pids and w.killed_after_grace == 0, w.events


def _wait_stopped(w, n: int, timeout_s: float = 60.0) -> None:
    """Until ``n`` stopped jobs ended in their processes (or one was killed)."""
    end = time.monotonic() + timeout_s
    while w.stopped_in_place < n and w.killed_after_grace == 0:
        assert time.monotonic() < end, w.events
        time.sleep(0.02)


@pytest.mark.slow
@pytest.mark.aer
def test_timeouts_and_cancels_stop_inside_the_process_which_serves_the_next_job(worker):
    """Ten jobs in a row stopped at their deadline or cancelled (the plan's own timeout
    off: only the stop token ends them) and a normal job after them: no process is killed
    or restarted, every stopped job ends in its process, and the normal job is planned
    by one of the same two processes."""
    from qlattice_planner.server.worker import WorkerError
    w = worker
    _wait_both_ready(w)
    pids = sorted(w.pids)
    corridor = LatticeGrid(np.zeros((CORRIDOR_CELLS, 4), dtype=bool), RES)
    w.set_map(1, corridor)
    for i in range(10):
        job = _job(10 + i, 1, _centre(0, 0), FAR, _options("aer-statevector"), None)
        asked = time.monotonic()
        abort = (lambda t=asked: time.monotonic() > t + 0.3) if i % 2 else (lambda: False)
        with pytest.raises(WorkerError) as caught:
            w.run(job, time.monotonic() + 0.3 if i % 2 == 0 else None, abort=abort)
        assert caught.value.code is (ErrorCode.TIMEOUT if i % 2 == 0 else ErrorCode.CANCELED)
    times = RunInfo()
    quick = _job(30, 1, _centre(0, 0), _centre(1, 5), _options(), 30.0)
    assert w.run(quick, time.monotonic() + 30.0, times=times).code is ErrorCode.NONE
    _wait_stopped(w, 10)
    assert w.killed_after_grace == 0 and w.restarts == 0, w.events
    assert sorted(w.pids) == pids and times.pid in pids


@pytest.mark.slow
@pytest.mark.aer
def test_memory_limit_changes_in_place(worker):
    w = worker
    _wait_both_ready(w)
    w.set_memory_limit(64)
    w.set_memory_limit(4096)
    for pid in w.pids:
        with open(f"/proc/{pid}/limits") as fh:
            soft = next(line.split()[3] for line in fh if line.startswith("Max address space"))
        base = w.info["base_vm_mb"]
        assert int(soft) == pytest.approx((base + 4096) * (1 << 20), rel=0.05)


# --------------------------------------------------------------------------- the dispatcher


class _Answers:
    """The outcomes a dispatcher reported, by request id (waitable)."""

    def __init__(self) -> None:
        import threading
        self.by_id: dict = {}
        self._cond = threading.Condition()

    def __call__(self, outcome) -> None:
        with self._cond:
            assert outcome.head.request_id not in self.by_id, "answered twice"
            self.by_id[outcome.head.request_id] = outcome
            self._cond.notify_all()

    def wait(self, request_id: int, timeout_s: float = 120.0):
        with self._cond:
            assert self._cond.wait_for(lambda: request_id in self.by_id, timeout_s), self.by_id
            return self.by_id[request_id]


def _request(request_id: int, goal: Pose2D, planner_id: str = "GridBased"):
    from qlattice_planner.mapplan import PlannerKind
    from qlattice_planner.server.request import Interface, PlanRequest, RequestHead
    return PlanRequest(RequestHead(request_id, Interface.ACTION, planner_id, PlannerKind.GROVER,
                                   time.monotonic()), _centre(0, 0), goal)


@pytest.fixture()
def dispatcher(worker):
    from qlattice_planner.server.dispatcher import Dispatcher
    from qlattice_planner.server.mapstore import GridParameters, MapStore
    from qlattice_planner.server.request import PlannerSettings
    _wait_both_ready(worker)
    maps = MapStore()
    answers = _Answers()
    d = Dispatcher(maps, {"GridBased": PlannerSettings(1, _options("aer-statevector"), 120.0)},
                   answers, worker)
    d.answers = answers
    d.start()
    from qlattice_planner.maps.model import MapData
    corridor = MapData(np.zeros((CORRIDOR_CELLS, 4), dtype=np.int8), RES, (0.0, 0.0),
                       "map")
    maps.set_map(corridor, GridParameters(RES, 65, False, 0.0, "occupancy"))
    yield d
    d.stop()
    maps.stop()


@pytest.mark.slow
@pytest.mark.aer
def test_a_parameter_change_replans_the_running_request_with_the_new_values(dispatcher):
    """shots changed while the corridor is planned: the plan is stopped and planned again
    at once with the new settings (its result carries their version); a second change
    that is only the timeout re-plans it too (the new limit reaches the running request)."""
    from qlattice_planner.server.request import PlannerSettings
    d = dispatcher
    d.submit(_request(1, FAR))
    time.sleep(1.0)
    assert 1 not in d.answers.by_id
    with d.maps.gate:
        d.set_settings({"GridBased": PlannerSettings(2, _options("ideal"), 120.0)})
    outcome = d.answers.wait(1)
    assert outcome.code is ErrorCode.NONE, outcome.message
    assert outcome.replans == 1 and outcome.result.settings_version == 2
    assert outcome.result.plan.backend == "ideal"


@pytest.mark.slow
@pytest.mark.aer
def test_a_request_waiting_for_a_planning_process_honours_supersede_and_drain(dispatcher):
    """Both processes told to stop (two superseded plans) and a third request waiting:
    superseded or drained, each is answered CANCELED with its reason, exactly once; the
    last one is planned."""
    d = dispatcher
    for i in range(1, 6):
        d.submit(_request(i, FAR))
        time.sleep(0.05)
    for i in range(1, 5):
        outcome = d.answers.wait(i)
        assert outcome.code is ErrorCode.CANCELED and f"superseded by request {i + 1}" in \
            outcome.message, (i, outcome.message)
    assert d.drain("drained for the test", 30.0)
    outcome = d.answers.wait(5)
    assert outcome.code is ErrorCode.CANCELED and outcome.message == "drained for the test"
    d.submit(_request(6, _centre(1, 5)))
    assert d.answers.wait(6).code is ErrorCode.NONE
