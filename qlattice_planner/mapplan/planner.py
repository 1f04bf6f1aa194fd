"""Whole-map planning by receding-horizon Grover segments toward a classical cost-to-go.

:func:`plan_on_map` is the one implementation behind ``qlattice-plan plan --map``
and the ROS node's ``GridBased`` planner id. The steps:

1. **Cost-to-go** (classical, timed): 16-connected Dijkstra from the goal region
   over the inflated lattice grid (:mod:`.costtogo`), bounded to the disc a plan
   can need; on small maps also the exact lattice cost-to-go (reachability check).
2. **Segments**: from the current configuration, a Grover search of depth d in
   the window its valid sequences sweep, toward the goal region when it lies in
   the window, otherwise toward on-route ends with a lower terminal cost
   (:mod:`.segment`, :mod:`.potential`). The measured segment is executed; the
   next starts at its end. Within ``final_approach_m`` of the goal the segments
   descend the exact lattice cost-to-go of a box around it (final approach).
3. **Termination**: the goal region (position tolerance; heading tolerance on
   heading lattices, with re-orientation segments at a goal cell), no progress
   (NO_VALID_PATH with the reason), ``max_segments``, the timeout, a cancel, or
   a segment end reached twice (never loops: segment ends strictly lower the
   cost-to-go in use, and the check guards it). Within the path a configuration
   may recur (e.g. turning back and forth in place); the choice among measured
   sequences prefers those that reach no configuration twice.
4. **Smoothing** (:mod:`.smoother`, ``smooth_path``), never into an obstacle.

When no segment lowers the grid estimate (a kinematic dead end that the grid
cannot see), the plan switches once to the exact (x, y, heading) cost-to-go over
the primitives (classical, reported in ``fallbacks``) if ``lattice_fallback`` is
set. Every primitive step of the result was measured from a Grover run; none is
classical.

The code follows the steps: :func:`plan_on_map` holds the loop, each step is a
function of the request's frozen :class:`~.state.PlanInputs` and the
:class:`~.state.PlanState` it updates, returning how the plan ended or None:

- :func:`prepare` (step 1) -> inputs and the state at the start;
  :func:`initial_end`: the answer when no segment is needed to know it;
- :func:`check_stop` (step 3's limits), then :func:`step` (step 2): the final
  approach (:func:`try_final_approach`), :func:`search` (the segment problem of
  :mod:`~qlattice_planner.mapplan.problem` searched by :mod:`.segment`), then
  :func:`execute` or, when every goal set failed, :func:`no_segment`
  (re-orientation, :func:`switch_to_lattice`);
- :func:`finish` (step 4): the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..lattice import Configuration, Trajectory
from ..maps.lattice_builder import LatticeGrid
from ..results import ErrorCode, Limit
from .costtogo import grid_lattice_cost_to_go, lattice_seconds_estimate, request_cost_to_go
from .geometry import path_length_m, path_poses, timed_path_poses
from .goals import GoalRegion, start_class
from .kinds import GoalSetKind, PotentialKind
from .motions import estimate_occupied, successor_table
from .options import MapPlanOptions, Pose2D, ProgressInfo
from .potential import LocalCostToGo, Potential, approach_cost_to_go
from .problem import segment_problem
from .report import (
    Fallback,
    MapPlanResult,
    MapPlanTimes,
    ReachabilityCheck,
    SegmentReport,
    StepTiming,
)
from .segment import (
    SearchOutcome,
    SegmentStopError,
    Window,
    register_formula_qubits,
    search_segment,
)
from .smoother import smooth_path
from .state import (
    FinalApproach,
    PlanEnd,
    PlanInputs,
    PlanState,
    StopToken,
    check_request,
    no_path,
)
from .timed import timed_steps

#: "Hold" segments in a row (waiting for moving obstacles) before a plan gives up.
MAX_HOLD_SEGMENTS = 8
#: Without turns in place the final approach starts at least this many of the longest
#: primitive's steps from the goal (room to turn around on arcs).
CAR_APPROACH_STEPS = 3


def plan_on_map(grid: LatticeGrid, start: Pose2D, goal: Pose2D, options: MapPlanOptions,
                should_cancel: Callable[[], bool] | None = None,
                progress: Callable[[ProgressInfo], None] | None = None) -> MapPlanResult:
    """Plan from ``start`` to ``goal`` (metres, map frame) across the whole grid.

    Raises
    ------
    MapPlanError
        START_OUTSIDE_MAP / GOAL_OUTSIDE_MAP / START_OCCUPIED / GOAL_OCCUPIED, or
        INVALID_PARAMETER for primitives made for another resolution under
        ``resolution_policy: refuse``.
    """
    t0 = time.perf_counter()
    stop = StopToken(should_cancel, None if options.timeout_s is None else t0 + options.timeout_s)
    inputs, state = prepare(grid, start, goal, options, stop, progress, t0)
    end = initial_end(inputs, state)
    while end is None and (end := check_stop(inputs, state)) is None:
        end = step(inputs, state)
    return finish(inputs, state, end)


# --------------------------------------------------------------------- before the segments

def prepare(grid: LatticeGrid, start: Pose2D, goal: Pose2D, options: MapPlanOptions,
            stop: StopToken, progress: Callable[[ProgressInfo], None] | None,
            t0: float) -> tuple[PlanInputs, PlanState]:
    """Check the request, build the goal region and the grid cost-to-go, pick the start
    class and run the reachability check where the map is small enough: the request's
    inputs and the state at its start."""
    checked = check_request(grid, start, goal, options)
    prims = options.primitives_on(grid.lattice_resolution_m)
    warnings, region = list(checked.warnings), checked.region
    sx, sy = checked.start_cell
    tc = time.perf_counter()
    h, next_cell, _ = request_cost_to_go(estimate_occupied(grid, options.footprint_m),
                                         region.cells, (sx, sy), grid.cell_cost,
                                         options.cost_weight, stop.requested)
    potential = Potential(h, next_cell)
    cost_to_go_time_s = time.perf_counter() - tc
    table = successor_table(grid, prims, options.cost_weight)
    c0, assumed = start_class(prims, start, potential.grid_h, (sx, sy), options.start_class)
    if assumed:
        warnings.append(assumed)
    origin = Configuration(sx, sy, c0)
    h0 = potential.at(origin)
    check = _reachability_check(grid, options, region, h0, origin, stop)
    inputs = PlanInputs(grid, start, goal, options, stop, progress, t0, origin, region, h0,
                        table, cost_to_go_time_s, check.report)
    unreachable = check.report is not None and not check.report.reachable
    fallbacks = [Fallback(0, check.report.time_s, "reachability check before the first "
                          "segment")] if check.report is not None and unreachable else []
    state = PlanState(origin, potential, exact_h=check.exact_h, warnings=warnings,
                      fallbacks=fallbacks, visited={origin})
    return inputs, state


class _Reachability(NamedTuple):
    report: ReachabilityCheck | None
    exact_h: np.ndarray | None


def _reachability_check(grid: LatticeGrid, options: MapPlanOptions, region: GoalRegion,
                        h0: float, origin: Configuration, stop: StopToken) -> _Reachability:
    """The exact lattice cost-to-go and whether it reaches the start, where the map has
    at most ``reachability_check_max_configs`` free configurations."""
    prims = options.primitives_on(grid.lattice_resolution_m)
    free_configs = int(np.count_nonzero(~grid.occupied)) * len(prims.classes)
    if not (math.isfinite(h0) and options.lattice_fallback
            and free_configs <= options.reachability_check_max_configs):
        return _Reachability(None, None)
    tr = time.perf_counter()
    exact_h = grid_lattice_cost_to_go(grid.occupied, prims, grid.cell_cost, options.cost_weight,
                                      region.configurations(len(prims.classes)), stop.requested,
                                      stop.seconds_left)
    if exact_h is None:   # stopped, or its search would not fit: the segments go on without
        return _Reachability(None, None)
    reachable = bool(math.isfinite(exact_h[origin.c, origin.y, origin.x]))
    return _Reachability(ReachabilityCheck(time.perf_counter() - tr, reachable, free_configs),
                         exact_h)


def initial_end(inputs: PlanInputs, state: PlanState) -> PlanEnd | None:
    """The answer when no segment needs to be searched to know it, else None."""
    if (end := check_stop(inputs, state)) is not None:   # a cancel or timeout in the cost-to-go
        return end
    if not math.isfinite(inputs.h0):
        return no_path("the goal region is not connected to the start on the inflated "
                       "lattice grid")
    cur = state.cur
    if state.exact_h is not None and not math.isfinite(state.exact_h[cur.c, cur.y, cur.x]):
        return no_path(f"no primitive sequence leads from {inputs.conf(cur)} to the goal "
                       f"region (exact lattice cost-to-go, classical reachability check; "
                       f"no segment was searched)")
    return None


# --------------------------------------------------------------------- the segment loop

def check_stop(inputs: PlanInputs, state: PlanState) -> PlanEnd | None:
    """The end at the goal, a cancel, the timeout or max_segments; None: go on."""
    cur, options = state.cur, inputs.options
    if inputs.region.contains(cur.x, cur.y, cur.c):
        return PlanEnd(ErrorCode.NONE, f"goal region reached in {len(state.segments)} segments")
    if inputs.stop.canceled():
        return PlanEnd(ErrorCode.CANCELED, "request canceled")
    if inputs.stop.expired():
        return PlanEnd(ErrorCode.TIMEOUT, f"planning exceeded {options.timeout_s:g} s",
                       Limit.TIME)
    if len(state.segments) >= options.max_segments:
        return PlanEnd(ErrorCode.NO_VALID_PATH,
                       f"goal not reached within max_segments = {options.max_segments}",
                       Limit.SEGMENTS)
    return None


def step(inputs: PlanInputs, state: PlanState) -> PlanEnd | None:
    """Search one segment from the current configuration and execute it (or fall back to
    the exact cost-to-go); the end of the plan, or None to go on."""
    ts = time.perf_counter()
    h_cur = state.potential.at(state.cur)
    try_final_approach(inputs, state)
    orienting = bool(inputs.region.cells[state.cur.y, state.cur.x]) \
        and state.potential.kind is PotentialKind.GRID
    searched = search(inputs, state, orienting)
    if isinstance(searched, PlanEnd):
        return searched
    outcome = searched.outcome
    state.simulation_time_s += outcome.simulation_time_s
    for skipped in outcome.refused:
        state.warnings.append(f"segment {len(state.segments)}: a {skipped.kind} goal set "
                              f"needs {skipped.circuit_qubits} qubits, more than max_qubits = "
                              f"{inputs.config.max_qubits}: skipped")
    if outcome.trajectory is None or not outcome.trajectory.codes:
        state.unused_runs.extend(outcome.runs)
        return no_segment(inputs, state, orienting, searched.depth)
    return execute(inputs, state, searched, h_cur, ts)


def try_final_approach(inputs: PlanInputs, state: PlanState) -> None:
    """Within ``final_approach_m`` of the goal (grid estimate), switch once to the exact
    cost-to-go of a box around the goal (:mod:`.potential`), when it reaches the current
    configuration."""
    prims, res, potential = inputs.primitives, inputs.resolution_m, state.potential
    radius = inputs.options.final_approach_m
    if radius > 0 and not any(p.dx == 0 and p.dy == 0 for p in prims):
        # no turn in place: a car turns around on arcs
        radius = max(radius, CAR_APPROACH_STEPS * prims.max_step_cells * res)
    if radius <= 0 or potential.kind is not PotentialKind.GRID or state.approach_tried or \
            potential.at(state.cur) * res > radius:
        return
    state.approach_tried = True
    source = ""
    if state.exact_h is not None:   # the reachability check's exact cost-to-go: all of it
        local = LocalCostToGo((0, 0), state.exact_h, 0.0)
        source = "the reachability check's "
    else:
        local = approach_cost_to_go(inputs.grid, prims, inputs.region, inputs.options.cost_weight,
                                    int(math.ceil(radius / res)) + prims.max_step_cells)
    if math.isfinite(local.at(state.cur)):
        state.approach = FinalApproach(source, radius, local.time_s)
        state.potential = potential.with_local(local)
        state.descend_afresh()


class Searched(NamedTuple):
    """A segment's search: its window, what the search measured, the depth it ran at."""

    window: Window
    outcome: SearchOutcome
    depth: int


def search(inputs: PlanInputs, state: PlanState, orienting: bool) -> Searched | PlanEnd:
    """The segment's Grover search (or the end it met); one step shallower when this
    window's oracle needs out-of-place registers that the register formula did not count."""
    options, config = inputs.options, inputs.config
    depth = options.depth
    while True:
        problem = segment_problem(inputs, state, depth, orienting)
        win = problem.window
        try:
            outcome = search_segment(win, problem.goal_sets, config, problem.terminal,
                                     inputs.stop.deadline, inputs.stop.should_cancel,
                                     _revisit_counter(state, win), options.candidate_shots,
                                     state.potential.at(state.cur))
            return Searched(win, outcome, depth)
        except SegmentStopError as stop:
            if stop.code is ErrorCode.QUBIT_BUDGET and depth == options.depth > 1 \
                    and register_formula_qubits(win.scenario) <= config.max_qubits:
                state.warnings.append(
                    f"segment {len(state.segments)}: the depth-{depth} circuit needs "
                    f"{stop.circuit_qubits} qubits (out-of-place registers), more than "
                    f"max_qubits = {config.max_qubits}: searched at depth {depth - 1}")
                depth -= 1
                continue
            state.refused_circuit_qubits = stop.circuit_qubits
            return PlanEnd(stop.code, stop.message, stop.limit)


def _revisit_counter(state: PlanState, win: Window) -> Callable[[Trajectory], int]:
    visited = state.visited

    def count(traj: Trajectory) -> int:
        """How often a sequence reaches a configuration twice (within it, or a segment
        end of the plan); such sequences are executed only if no other is."""
        seen = set(visited)
        n = 0
        for c in traj.configurations[1:]:
            g = win.to_global(c)
            n += g in seen
            seen.add(g)
        return n
    return count


def no_segment(inputs: PlanInputs, state: PlanState, orienting: bool,
               depth: int) -> PlanEnd | None:
    """Every goal set failed: at a goal cell with the wrong heading, or a dead end of the
    grid estimate (switch to the exact cost-to-go once), else no path."""
    prims, cur, goal_yaw = inputs.primitives, state.cur, inputs.goal.yaw_rad
    fallback = inputs.options.lattice_fallback and state.potential.kind is PotentialKind.GRID
    if orienting and not fallback:
        assert goal_yaw is not None
        gap = math.degrees(prims.heading_gap_rad(cur.c, goal_yaw))
        state.warnings.append(f"goal position reached with heading {prims.classes[cur.c]}, "
                              f"{gap:.1f} deg from the goal yaw: no segment of depth "
                              f"{depth} turns closer")
        return no_path("goal cell reached but not the goal heading")
    if fallback:
        return switch_to_lattice(inputs, state, orienting, depth)
    return no_path(f"no segment of depth {depth} from {inputs.conf(cur)} reaches the goal "
                   f"region or lowers the {state.potential.kind} cost-to-go (BBHT bound "
                   f"reached for every goal set)")


def switch_to_lattice(inputs: PlanInputs, state: PlanState, orienting: bool,
                      depth: int) -> PlanEnd | None:
    """The exact (x, y, heading) cost-to-go replaces the grid estimate; from a kinematic
    dead end the plan restarts at the start."""
    grid, prims, options = inputs.grid, inputs.primitives, inputs.options
    tf = time.perf_counter()
    if state.exact_h is None:
        if (end := _unaffordable_lattice(inputs)) is not None:
            return end
        state.exact_h = grid_lattice_cost_to_go(
            grid.occupied, prims, grid.cell_cost, options.cost_weight,
            inputs.region.configurations(len(prims.classes)), inputs.stop.requested,
            inputs.stop.seconds_left)
        if state.exact_h is None:
            return check_stop(inputs, state) or _unaffordable_lattice(inputs, measured=True)
    state.potential = state.potential.with_lattice(state.exact_h)
    spent = time.perf_counter() - tf
    reason = (f"no segment of depth {depth} from {inputs.conf(state.cur)} "
              + ("turns closer to the goal heading" if orienting
                 else "lowers the grid cost-to-go"))
    state.warnings.append(f"switched to the exact lattice cost-to-go at segment "
                          f"{len(state.segments)} ({spent:.3f} s, classical)")
    restarted = None
    if _dead_end(inputs, state):
        restarted = len(state.segments)
        restart(inputs, state)
    state.fallbacks.append(Fallback(len(state.segments) if restarted is None else restarted,
                                    spent, reason, restarted))
    if not math.isfinite(state.potential.at(state.cur)):
        return no_path(f"no primitive sequence leads from {inputs.conf(state.cur)} to the goal "
                       f"region (lattice cost-to-go is infinite)")
    state.descend_afresh()
    return None


def _unaffordable_lattice(inputs: PlanInputs, measured: bool = False) -> PlanEnd | None:
    """TIMEOUT (ESTIMATED_TIME) when the exact lattice cost-to-go is estimated to take longer
    than the time left (before it starts; ``measured``: its search, after the graph's build
    time predicted it); None when it fits."""
    grid, prims = inputs.grid, inputs.primitives
    left = inputs.stop.seconds_left()
    if measured:
        what = "its search, predicted from its graph's build time,"
    else:
        estimate = lattice_seconds_estimate(grid.occupied, prims, grid.cell_cost,
                                            inputs.options.cost_weight)
        if estimate <= left:
            return None
        what = f"estimated {estimate:.1f} s,"
    configs = int(np.count_nonzero(~grid.occupied)) * len(prims.classes)
    return PlanEnd(ErrorCode.TIMEOUT,
                   f"no segment makes progress and the exact lattice cost-to-go over {configs} "
                   f"configurations ({what}) does not fit the {left:.2f} s left",
                   Limit.ESTIMATED_TIME)


def _dead_end(inputs: PlanInputs, state: PlanState) -> bool:
    """The current configuration leads nowhere on the exact cost-to-go, the start does."""
    at = state.potential.at
    return not math.isfinite(at(state.cur)) and state.cur != inputs.origin \
        and math.isfinite(at(inputs.origin))


def restart(inputs: PlanInputs, state: PlanState) -> None:
    """From a kinematic dead end (e.g. forward-only primitives): drop the segments and plan
    again from the start, now on the exact cost-to-go."""
    state.warnings.append(f"{inputs.conf(state.cur)} is a dead end (no primitive sequence "
                          f"leads on to the goal region): the {len(state.segments)} "
                          f"segments to it were discarded and the plan restarted from "
                          f"the start")
    state.discarded.extend(state.segments)
    state.segments = []
    state.steps.clear()
    state.timed.clear()
    state.cur = inputs.origin


def execute(inputs: PlanInputs, state: PlanState, searched: Searched, h_cur: float,
            ts: float) -> PlanEnd | None:
    """Append the measured segment; the end when its end was reached before (or the
    waits among moving obstacles ran out)."""
    outcome, win = searched.outcome, searched.window
    assert outcome.goal_set is not None and outcome.trajectory is not None
    state.segments.append(_segment_report(inputs, state, win, outcome, h_cur, ts))
    traj = outcome.trajectory
    state.steps.extend((win.to_global(conf), prim)
                       for conf, prim in zip(traj.configurations[:-1], traj.primitives))
    state.timed.extend((win.to_global(conf), prim)
                       for conf, prim in timed_steps(traj, inputs.primitives))
    end = win.to_global(traj.configurations[-1])
    repeated = end in state.visited
    state.cur = end
    if outcome.goal_set.kind is GoalSetKind.HOLD:   # time passed: not a loop, but bounded
        state.holds += 1
        if state.holds > MAX_HOLD_SEGMENTS:
            return no_path(f"waited {MAX_HOLD_SEGMENTS} segments for moving obstacles "
                           "without progress")
        return None
    state.holds = 0
    if repeated:
        return no_path(f"segment end {inputs.conf(end)} reached twice: stopped instead of "
                       f"looping")
    state.visited.add(end)
    if inputs.progress is not None:
        left = state.potential.at(state.cur)
        inputs.progress(ProgressInfo(len(state.segments), inputs.options.max_segments,
                                     left * inputs.resolution_m if math.isfinite(left)
                                     else math.inf, inputs.h0 * inputs.resolution_m,
                                     time.perf_counter() - inputs.t0))
    return None


def _segment_report(inputs: PlanInputs, state: PlanState, win: Window, outcome: SearchOutcome,
                    h_cur: float, ts: float) -> SegmentReport:
    """The report of the measured segment from the current configuration (before it is
    executed); among moving obstacles with its absolute first step and step codes."""
    traj, goal_set = outcome.trajectory, outcome.goal_set
    assert traj is not None and goal_set is not None
    seg_steps = [(win.to_global(conf), prim)
                 for conf, prim in zip(traj.configurations[:-1], traj.primitives)]
    end = win.to_global(traj.configurations[-1])
    poses = path_poses(seg_steps, seg_steps[0][0], inputs.primitives, inputs.resolution_m,
                       inputs.grid.origin_xy_m)
    timing = None
    if inputs.options.moving_obstacles:
        codes = tuple(traj.step_codes or traj.codes)
        timing = StepTiming(state.steps_done, len(codes), codes)
    return SegmentReport(
        index=len(state.segments), start=inputs.conf(state.cur), end=inputs.conf(end),
        codes=list(traj.codes),
        configurations=[inputs.conf(win.to_global(c)) for c in traj.configurations],
        cost=traj.cost, cost_to_go_start=h_cur, cost_to_go_end=state.potential.at(end),
        window=win.rect, goal_set=goal_set.kind, runs=tuple(outcome.runs),
        simulation_time_s=outcome.simulation_time_s,
        classical_time_s=time.perf_counter() - ts - outcome.simulation_time_s,
        poses_m=[list(p) for p in poses], timing=timing)


# --------------------------------------------------------------------- the answer

def finish(inputs: PlanInputs, state: PlanState, end: PlanEnd) -> MapPlanResult:
    """The plan's result: the executed steps as timed poses (smoothed where that keeps
    their checked cells and times) and every report."""
    grid, prims, cur, goal, start = inputs.grid, inputs.primitives, state.cur, inputs.goal, \
        inputs.start
    options, region, res = inputs.options, inputs.region, inputs.resolution_m
    moving = len(options.moving_obstacles)
    poses, times = timed_path_poses(state.timed, inputs.origin, prims, res, grid.origin_xy_m,
                                    options.step_duration_s, (start.x_m, start.y_m, start.yaw_rad))
    smoothing, warnings = None, list(state.warnings)
    if options.smooth and state.steps and not moving:
        # the smoother moves the poses one for one: each keeps its planned time
        poses, smoothing = smooth_path(poses, grid, prims.has_headings, inputs.stop.requested,
                                       inputs.options.footprint_clearance_m)
    elif options.smooth and moving:
        warnings.append("path not smoothed: with moving obstacles it keeps the checked cells "
                        "and times of its steps")
    end_x, end_y = grid.cell_center(cur.x, cur.y)
    total = time.perf_counter() - inputs.t0
    sim, h0 = state.simulation_time_s, inputs.h0
    return MapPlanResult(
        end.code, limit=end.limit, reached=region.contains(cur.x, cur.y, cur.c),
        path=[list(p) for p in poses],
        length_m=path_length_m(poses), segments=tuple(state.segments),
        start_configuration=inputs.conf(inputs.origin),
        goal_cell=list(region.goal_cell), goal_classes=[prims.classes[c] for c in region.classes],
        cost_to_go_start_m=h0 * res if math.isfinite(h0) else None,
        times=MapPlanTimes(inputs.cost_to_go_time_s, total - sim, sim, total),
        heuristic=state.potential.kind, fallbacks=tuple(state.fallbacks),
        final_position_error_m=math.hypot(end_x - goal.x_m, end_y - goal.y_m),
        final_yaw_error_rad=(prims.heading_gap_rad(cur.c, goal.yaw_rad)
                             if goal.yaw_rad is not None and prims.has_headings else None),
        refused_circuit_qubits=state.refused_circuit_qubits, lattice_resolution_m=res,
        cost_to_go=state.potential.grid_h, depth=options.depth,
        backend=inputs.config.backend, policy=inputs.config.policy.value, message=end.message,
        warnings=tuple(warnings), discarded_segments=tuple(state.discarded),
        reachability_check=inputs.reachability, unused_runs=tuple(state.unused_runs),
        smoothing=smoothing, classical_inputs=classical_inputs(inputs, state),
        path_times_s=tuple(times), moving_obstacles=moving, path_steps=state.steps_done,
        step_duration_s=options.step_duration_s)


def classical_inputs(inputs: PlanInputs, state: PlanState) -> tuple[str, ...]:
    """What classical computation guided the segments (beyond the checks)."""
    out = [f"grid cost-to-go (16-connected Dijkstra, {inputs.cost_to_go_time_s:.3f} s); the "
           "window and goal sets from the configurations the primitives reach there"]
    moving = inputs.options.moving_obstacles
    if moving:
        out.append(f"{len(moving)} moving obstacles rasterised per step onto each segment's "
                   "window (classical); the cost-to-go stays static")
    if state.approach is not None:
        a = state.approach
        out.append(f"final approach: {a.source}exact lattice cost-to-go within "
                   f"{a.radius_m:g} m of the goal ({a.time_s:.3f} s)")
    return tuple(out)
