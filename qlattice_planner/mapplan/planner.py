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
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..classical.lattice_astar import cost_per_cell
from ..lattice import Configuration, MotionPrimitive, PrimitiveSet, Trajectory
from ..maps.lattice_builder import LatticeGrid
from ..planning import IterationPolicy
from ..results import ErrorCode, Limit
from .costtogo import grid_lattice_cost_to_go, request_cost_to_go
from .geometry import path_length_m, path_poses, timed_path_poses
from .goals import GoalRegion, cell_of, goal_region, start_class
from .kinds import GoalSetKind, PotentialKind
from .motions import estimate_occupied, successor_table
from .options import MapPlanError, MapPlanOptions, Pose2D, ProgressInfo, ResolutionPolicy
from .potential import LocalCostToGo, Potential, approach_cost_to_go, terminal_costs
from .report import (
    Fallback,
    MapPlanResult,
    MapPlanTimes,
    ReachabilityCheck,
    RunReport,
    SegmentReport,
)
from .segment import (
    GoalSet,
    SearchOutcome,
    SegmentStopError,
    Window,
    make_window,
    margins,
    orient_classes,
    register_formula_qubits,
    route_ladder,
    search_segment,
)
from .smoother import smooth_path
from .timed import timed_steps, with_moving_obstacles

#: "Hold" segments in a row (waiting for moving obstacles) before a plan gives up.
MAX_HOLD_SEGMENTS = 8

def _region_goals(region: GoalRegion, win: Window) -> np.ndarray | None:
    """bool (classes, h, w): the goal region's configurations a segment can end in."""
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    if not cells.any():
        return None
    mask = np.zeros((len(win.scenario.lattice.classes),) + cells.shape, dtype=bool)
    for c in region.classes:
        mask[c] = cells
    if win.ends is not None:
        mask &= win.ends
    return mask if mask.any() else None


def _conf_list(primitives: PrimitiveSet, conf: Configuration) -> list:
    name = primitives.classes[conf.c] if primitives.has_headings or len(primitives.classes) > 1 \
        else None
    return [conf.x, conf.y, name]


def _segment_problem(planner: _MapPlanner, cur: Configuration, depth: int,
                     orienting: bool, name: str) -> tuple[Window, np.ndarray, list[GoalSet]]:
    """The window of a segment of ``depth`` steps from ``cur``, the terminal cost T of
    its configurations and the goal sets to try (see :mod:`.segment`); every goal set
    holds only configurations some sequence of the segment ends in."""
    prims, options, potential = planner.prims, planner.options, planner.potential
    region = planner.fixed.region
    num_classes = len(prims.classes)
    win = make_window(planner.grid, prims, cur, depth, options.cost_weight, name, planner.table)
    if options.moving_obstacles:
        with_moving_obstacles(win, options, planner.steps_done)
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    terminal = terminal_costs(potential, prims, win, cells, planner.goal.yaw_rad, region.classes)
    ws = win.scenario.start
    t_cur = float(terminal[ws.c, ws.y, ws.x])
    ends = win.ends if win.ends is not None else np.ones(terminal.shape, dtype=bool)
    goal_sets: list[GoalSet] = []
    region_goals = _region_goals(region, win)
    if region_goals is not None:   # promises perfect progress: measured worse, try more
        goal_sets.append(GoalSet(GoalSetKind.GOAL, 0.0, region_goals, excess_cells=0.0))
    if orienting:
        goal_yaw = planner.goal.yaw_rad
        closer = orient_classes(prims, goal_yaw, cur.c) if goal_yaw is not None else []
        mask = np.zeros((num_classes,) + cells.shape, dtype=bool)
        for c in closer:
            if c not in region.classes:
                mask[c] = cells
        mask &= ends
        if mask.any():
            goal_sets.append(GoalSet(GoalSetKind.ORIENT, 0.0, mask))
    elif planner.adaptive:
        below = (terminal < t_cur - margins(depth, prims)[-1]) & ends
        if below.any():
            goal_sets.append(GoalSet(GoalSetKind.PROGRESS, 0.0, below, 0))
    else:
        goal_sets += _route_goal_sets(planner, win, terminal, t_cur, ends, depth)
    if win.scenario.moving_obstacles:
        # among moving obstacles, last: ends no worse than here, so that the vehicle can
        # wait (or step aside) until the way is clear (see :mod:`.timed`)
        hold = (terminal <= t_cur + 1e-9) & ends
        if hold.any():
            goal_sets.append(GoalSet(GoalSetKind.HOLD, 0.0, hold))
    return win, terminal, goal_sets


def _route_goal_sets(planner: _MapPlanner, win: Window, terminal: np.ndarray, t_cur: float,
                     ends: np.ndarray, depth: int) -> list[GoalSet]:
    """The progress goal sets of the on-route ladder (:data:`.segment.ROUTE_LADDER`):
    ends that lower T by a margin and whose excess (T(e) + |e - start| - T(start), a
    lower bound of how much worse than perfect progress a sequence to e is) is small."""
    ws = win.scenario.start
    ys, xs = np.mgrid[0:win.grid.height, 0:win.grid.width]
    ratio = cost_per_cell(planner.prims)
    h_start = planner.potential.at(planner.cur)   # without the start's misalignment
    excess = terminal + ratio * np.hypot(xs - ws.x, ys - ws.y)[None] - h_start
    progress = t_cur - terminal
    out = []
    for k, (margin, most) in enumerate(route_ladder(depth, planner.prims)):
        mask = ends & (progress >= margin) & (excess <= most)
        if mask.any():
            out.append(GoalSet(GoalSetKind.PROGRESS, margin, mask, k, most))
    return out


#: Without turns in place the final approach starts at least this many of the longest
#: primitive's steps from the goal (room to turn around on arcs).
CAR_APPROACH_STEPS = 3


@dataclass(frozen=True)
class PlanEnd:
    """How the segment loop ended: the answer's code, its message, the limit reached."""

    code: ErrorCode
    message: str
    limit: Limit | None = None


def _no_path(message: str) -> PlanEnd:
    return PlanEnd(ErrorCode.NO_VALID_PATH, message)


@dataclass(frozen=True)
class _Start:
    """The request's fixed facts: the start cell and class, the goal region, h at the start."""

    cell: tuple[int, int]
    c0: int
    region: GoalRegion
    h0: float

    @property
    def configuration(self) -> Configuration:
        return Configuration(self.cell[0], self.cell[1], self.c0)


class _MapPlanner:
    """One :func:`plan_on_map` request: its state while segments are searched and executed."""

    def __init__(self, grid: LatticeGrid, start: Pose2D, goal: Pose2D, options: MapPlanOptions,
                 should_cancel: Callable[[], bool] | None,
                 progress: Callable[[ProgressInfo], None] | None) -> None:
        self.t0 = time.perf_counter()
        self.grid, self.start_pose, self.goal, self.options = grid, start, goal, options
        self.should_cancel, self.progress = should_cancel, progress
        self.prims, self.config = options.primitives_on(grid.lattice_resolution_m), options.config
        self.res = grid.lattice_resolution_m
        self.deadline = None if options.timeout_s is None else self.t0 + options.timeout_s
        self.adaptive = self.config.policy is IterationPolicy.ADAPTIVE
        self.warnings: list[str] = []
        self.segments: list[SegmentReport] = []
        self.discarded: list[SegmentReport] = []
        self.unused_runs: list[RunReport] = []
        self.fallbacks: list[Fallback] = []
        self.steps: list[tuple[Configuration, MotionPrimitive]] = []
        #: every executed step, waits (null primitives) included, and their number: the
        #: absolute step index the next segment starts at
        self.timed: list[tuple[Configuration, MotionPrimitive]] = []
        self.steps_done = 0
        self.holds = 0  #: consecutive "hold" segments (waiting for moving obstacles)
        self.reachability: ReachabilityCheck | None = None
        self.refused_circuit_qubits: int | None = None
        self.exact_h: np.ndarray | None = None
        self.level = 0
        self.sim_time = 0.0
        self.cost_to_go_time_s = 0.0
        self.approach_tried = False
        self.approach_m = 0.0
        self.approach_from = ""
        self.approach_s: float | None = None

    # ----------------------------------------------------------------- before the segments

    def prepare(self) -> None:
        """Check the request, build the goal region and the grid cost-to-go, pick the
        start class, and run the reachability check where the map is small enough."""
        grid, prims, start = self.grid, self.prims, self.start_pose
        note = prims.resolution_mismatch(self.res)
        if note:
            if self.options.resolution_policy is ResolutionPolicy.REFUSE:
                raise MapPlanError(ErrorCode.INVALID_PARAMETER,
                                   note + "; refused (resolution_policy: refuse)")
            self.warnings.append(note)
        sx, sy = cell_of(grid, start, "start")
        if grid.occupied[sy, sx]:
            raise MapPlanError(ErrorCode.START_OCCUPIED, f"start ({start.x_m:.3f}, "
                               f"{start.y_m:.3f}) m lies in occupied lattice cell ({sx}, {sy})")
        region = goal_region(grid, prims, self.goal, self.options.goal_tolerance_m,
                             self.options.goal_yaw_tolerance_rad)
        if self.goal.yaw_rad is not None and not prims.has_headings:
            self.warnings.append("goal yaw ignored: the primitives have no heading classes")
        tc = time.perf_counter()
        h, next_cell, _ = request_cost_to_go(estimate_occupied(grid, self.options.footprint_m),
                                             region.cells, (sx, sy),
                                             grid.cell_cost, self.options.cost_weight,
                                             self.stop_requested)
        self.potential = Potential(h, next_cell)
        self.cost_to_go_time_s = time.perf_counter() - tc
        self.table = successor_table(grid, prims, self.options.cost_weight)
        c0, assumed = start_class(prims, start, self.potential.grid_h, (sx, sy),
                                  self.options.start_class)
        if assumed:
            self.warnings.append(assumed)
        self.cur = Configuration(sx, sy, c0)
        self.fixed = _Start((sx, sy), c0, region, self.potential.at(self.cur))
        self.visited = {self.cur}
        self._reachability_check()

    def _reachability_check(self) -> None:
        options, grid, prims = self.options, self.grid, self.prims
        free_configs = int(np.count_nonzero(~grid.occupied)) * len(prims.classes)
        if not (math.isfinite(self.fixed.h0) and options.lattice_fallback
                and free_configs <= options.reachability_check_max_configs):
            return
        tr = time.perf_counter()
        self.exact_h = grid_lattice_cost_to_go(
            grid.occupied, prims, grid.cell_cost, options.cost_weight,
            self.fixed.region.configurations(len(prims.classes)))
        cur = self.cur
        reachable = bool(math.isfinite(self.exact_h[cur.c, cur.y, cur.x]))
        self.reachability = ReachabilityCheck(time.perf_counter() - tr, reachable, free_configs)
        if not reachable:
            self.fallbacks.append(Fallback(0, self.reachability.time_s,
                                           "reachability check before the first segment"))

    def stop_requested(self) -> bool:
        """A cancel or the deadline (polled inside the cost-to-go search)."""
        return bool((self.should_cancel is not None and self.should_cancel())
                    or (self.deadline is not None and time.perf_counter() > self.deadline))

    def initial_failure(self) -> PlanEnd | None:
        """The answer when no segment needs to be searched to know it, else None."""
        if (end := self.check_stop()) is not None:   # a cancel or timeout in the cost-to-go
            return end
        if not math.isfinite(self.fixed.h0):
            return _no_path("the goal region is not connected to the start on the inflated "
                            "lattice grid")
        cur = self.cur
        if self.exact_h is not None and not math.isfinite(self.exact_h[cur.c, cur.y, cur.x]):
            return _no_path(f"no primitive sequence leads from {self.conf(cur)} to the goal "
                            f"region (exact lattice cost-to-go, classical reachability check; "
                            f"no segment was searched)")
        return None

    # ----------------------------------------------------------------- the segment loop

    def conf(self, conf: Configuration) -> list:
        return _conf_list(self.prims, conf)

    def check_stop(self) -> PlanEnd | None:
        """The end at the goal, a cancel, the timeout or max_segments; None: go on."""
        cur, options = self.cur, self.options
        if self.fixed.region.contains(cur.x, cur.y, cur.c):
            return PlanEnd(ErrorCode.NONE, f"goal region reached in {len(self.segments)} segments")
        if self.should_cancel is not None and self.should_cancel():
            return PlanEnd(ErrorCode.CANCELED, "request canceled")
        if self.deadline is not None and time.perf_counter() > self.deadline:
            return PlanEnd(ErrorCode.TIMEOUT, f"planning exceeded {options.timeout_s:g} s",
                           Limit.TIME)
        if len(self.segments) >= options.max_segments:
            return PlanEnd(ErrorCode.NO_VALID_PATH,
                           f"goal not reached within max_segments = {options.max_segments}",
                           Limit.SEGMENTS)
        return None

    def step(self) -> PlanEnd | None:
        """Search one segment from the current configuration and execute it (or fall
        back to the exact cost-to-go); the end of the plan, or None to go on."""
        if (end := self.check_stop()) is not None:
            return end
        ts = time.perf_counter()
        h_cur = self.potential.at(self.cur)
        self.maybe_approach()
        orienting = bool(self.fixed.region.cells[self.cur.y, self.cur.x]) \
            and self.potential.kind is PotentialKind.GRID
        searched = self.search(orienting)
        if isinstance(searched, PlanEnd):
            return searched
        win, outcome, seg_depth = searched
        self.sim_time += outcome.simulation_time_s
        for skipped in outcome.refused:
            self.warnings.append(f"segment {len(self.segments)}: a {skipped.kind} goal set "
                                 f"needs {skipped.circuit_qubits} qubits, more than max_qubits = "
                                 f"{self.config.max_qubits}: skipped")
        if outcome.trajectory is None or not outcome.trajectory.codes:
            self.unused_runs.extend(outcome.runs)
            return self.no_segment(orienting, seg_depth)
        return self.execute(win, outcome, h_cur, ts)

    def maybe_approach(self) -> None:
        """Within ``final_approach_m`` of the goal (grid estimate), switch once to the exact
        cost-to-go of a box around the goal (:mod:`.potential`), when it reaches the
        current configuration."""
        radius = self.options.final_approach_m
        if radius > 0 and not any(p.dx == 0 and p.dy == 0 for p in self.prims):
            # no turn in place: a car turns around on arcs
            radius = max(radius, CAR_APPROACH_STEPS * self.prims.max_step_cells * self.res)
        if radius <= 0 or self.potential.kind is not PotentialKind.GRID or self.approach_tried or \
                self.potential.at(self.cur) * self.res > radius:
            return
        self.approach_tried = True
        if self.exact_h is not None:   # the reachability check's exact cost-to-go: all of it
            local = LocalCostToGo((0, 0), self.exact_h, 0.0)
            self.approach_from = "the reachability check's "
        else:
            local = approach_cost_to_go(self.grid, self.prims, self.fixed.region,
                                        self.options.cost_weight,
                                        int(math.ceil(radius / self.res)) + self.prims.max_step_cells)
        self.approach_s = local.time_s
        if math.isfinite(local.at(self.cur)):
            self.approach_m = radius
            self.potential.local = local
            self.visited = {self.cur}  # a new potential: its descent starts afresh
            self.level = 0

    def search(self, orienting: bool) -> tuple[Window, SearchOutcome, int] | PlanEnd:
        """The segment's Grover search (or the end it met); one step shallower when this window's oracle
        needs out-of-place registers that the register formula did not count."""
        options, config = self.options, self.config
        seg_depth = options.depth
        while True:
            win, terminal, goal_sets = _segment_problem(
                self, self.cur, seg_depth, orienting, f"segment {len(self.segments)}")
            try:
                outcome = search_segment(win, goal_sets, config, terminal, self.deadline,
                                         self.should_cancel, self.revisits(win),
                                         options.candidate_shots, self.potential.at(self.cur))
                return win, outcome, seg_depth
            except SegmentStopError as stop:
                if stop.code is ErrorCode.QUBIT_BUDGET and seg_depth == options.depth > 1 \
                        and register_formula_qubits(win.scenario) <= config.max_qubits:
                    self.warnings.append(
                        f"segment {len(self.segments)}: the depth-{seg_depth} circuit needs "
                        f"{stop.circuit_qubits} qubits (out-of-place registers), more than "
                        f"max_qubits = {config.max_qubits}: searched at depth {seg_depth - 1}")
                    seg_depth -= 1
                    continue
                self.refused_circuit_qubits = stop.circuit_qubits
                return PlanEnd(stop.code, stop.message, stop.limit)

    def revisits(self, win: Window) -> Callable[[Trajectory], int]:
        visited = self.visited

        def count(traj: Trajectory) -> int:
            """How often a sequence reaches a configuration twice (within it, or a
            segment end of the plan); such sequences are executed only if no other is."""
            seen = set(visited)
            n = 0
            for c in traj.configurations[1:]:
                g = win.to_global(c)
                n += g in seen
                seen.add(g)
            return n
        return count

    def no_segment(self, orienting: bool, seg_depth: int) -> PlanEnd | None:
        """Every goal set failed: at a goal cell with the wrong heading, or a dead end of
        the grid estimate (switch to the exact cost-to-go once), else no path."""
        prims, cur = self.prims, self.cur
        fallback = self.options.lattice_fallback and self.potential.kind is PotentialKind.GRID
        if orienting and not fallback:
            assert self.goal.yaw_rad is not None
            gap = math.degrees(prims.heading_gap_rad(cur.c, self.goal.yaw_rad))
            self.warnings.append(f"goal position reached with heading {prims.classes[cur.c]}, "
                                 f"{gap:.1f} deg from the goal yaw: no segment of depth "
                                 f"{seg_depth} turns closer")
            return _no_path("goal cell reached but not the goal heading")
        if fallback:
            return self.switch_to_lattice(orienting, seg_depth)
        return _no_path(f"no segment of depth {seg_depth} from {self.conf(cur)} reaches the goal "
                        f"region or lowers the {self.potential.kind} cost-to-go (BBHT bound "
                        f"reached for every goal set)")

    def switch_to_lattice(self, orienting: bool, seg_depth: int) -> PlanEnd | None:
        """The exact (x, y, heading) cost-to-go replaces the grid estimate; from a kinematic
        dead end the plan restarts at the start."""
        tf = time.perf_counter()
        if self.exact_h is None:
            self.exact_h = grid_lattice_cost_to_go(
                self.grid.occupied, self.prims, self.grid.cell_cost, self.options.cost_weight,
                self.fixed.region.configurations(len(self.prims.classes)))
        self.potential.lattice_h = self.exact_h
        spent = time.perf_counter() - tf
        reason = (f"no segment of depth {seg_depth} from {self.conf(self.cur)} "
                  + ("turns closer to the goal heading" if orienting
                     else "lowers the grid cost-to-go"))
        restarted = None
        self.warnings.append(f"switched to the exact lattice cost-to-go at segment "
                             f"{len(self.segments)} ({spent:.3f} s, classical)")
        origin = self.fixed.configuration
        if not math.isfinite(self.potential.at(self.cur)) and self.cur != origin \
                and math.isfinite(self.potential.at(origin)):
            # a kinematic dead end (e.g. forward-only primitives): plan again from the
            # start, now on the exact cost-to-go
            restarted = len(self.segments)
            self.warnings.append(f"{self.conf(self.cur)} is a dead end (no primitive sequence "
                                 f"leads on to the goal region): the {len(self.segments)} "
                                 f"segments to it were discarded and the plan restarted from "
                                 f"the start")
            self.discarded.extend(self.segments)
            self.segments = []
            self.steps.clear()
            self.timed.clear()
            self.steps_done = 0
            self.cur = origin
        self.fallbacks.append(Fallback(len(self.segments) if restarted is None else restarted,
                                       spent, reason, restarted))
        if not math.isfinite(self.potential.at(self.cur)):
            return _no_path(f"no primitive sequence leads from {self.conf(self.cur)} to the goal "
                            f"region (lattice cost-to-go is infinite)")
        self.level = 0
        self.visited = {self.cur}  # a new potential: its descent starts afresh (never loops)
        return None

    def execute(self, win: Window, outcome: SearchOutcome, h_cur: float,
                ts: float) -> PlanEnd | None:
        """Append the measured segment; the end when its end was reached before."""
        assert outcome.goal_set is not None and outcome.trajectory is not None
        if outcome.goal_set.kind is GoalSetKind.PROGRESS:
            self.level = outcome.goal_set.level
        traj = outcome.trajectory
        seg_steps = [(win.to_global(conf), prim)
                     for conf, prim in zip(traj.configurations[:-1], traj.primitives)]
        end = win.to_global(traj.configurations[-1])
        poses = path_poses(seg_steps, seg_steps[0][0], self.prims, self.res,
                           self.grid.origin_xy_m)
        self.segments.append(SegmentReport(
            index=len(self.segments), start=self.conf(self.cur), end=self.conf(end),
            codes=list(traj.codes),
            configurations=[self.conf(win.to_global(c)) for c in traj.configurations],
            cost=traj.cost, cost_to_go_start=h_cur, cost_to_go_end=self.potential.at(end),
            window=win.rect, goal_set=outcome.goal_set.kind, runs=tuple(outcome.runs),
            simulation_time_s=outcome.simulation_time_s,
            classical_time_s=time.perf_counter() - ts - outcome.simulation_time_s,
            poses_m=[list(p) for p in poses], **self.timing(traj)))
        self.steps.extend(seg_steps)
        timed = [(win.to_global(conf), prim) for conf, prim in timed_steps(traj, self.prims)]
        self.timed.extend(timed)
        self.steps_done += len(timed)
        repeated = end in self.visited
        self.cur = end
        if outcome.goal_set.kind is GoalSetKind.HOLD:   # time passed: not a loop, but bounded
            self.holds += 1
            if self.holds > MAX_HOLD_SEGMENTS:
                return _no_path(f"waited {MAX_HOLD_SEGMENTS} segments for moving obstacles "
                                "without progress")
            return None
        self.holds = 0
        if repeated:
            return _no_path(f"segment end {self.conf(end)} reached twice: stopped instead of "
                            f"looping")
        self.visited.add(end)
        if self.progress is not None:
            left = self.potential.at(self.cur)
            self.progress(ProgressInfo(len(self.segments), self.options.max_segments,
                                       left * self.res if math.isfinite(left) else math.inf,
                                       self.fixed.h0 * self.res, time.perf_counter() - self.t0))
        return None

    def timing(self, traj: Trajectory) -> dict:
        """A segment's absolute time among moving obstacles (SegmentReport fields)."""
        if not self.options.moving_obstacles:
            return {}
        codes = tuple(traj.step_codes or traj.codes)
        return {"first_step": self.steps_done, "steps": len(codes), "step_codes": codes}

    # ----------------------------------------------------------------- the answer

    def finish(self, end: PlanEnd) -> MapPlanResult:
        grid, prims, cur, goal, start = self.grid, self.prims, self.cur, self.goal, self.start_pose
        region = self.fixed.region
        moving = len(self.options.moving_obstacles)
        poses, times = timed_path_poses(self.timed, self.fixed.configuration, prims, self.res,
                                        grid.origin_xy_m, self.options.step_duration_s,
                                        (start.x_m, start.y_m, start.yaw_rad))
        smoothing = None
        if self.options.smooth and self.steps and not moving:
            # the smoother moves the poses one for one: each keeps its planned time
            poses, smoothing = smooth_path(poses, grid, prims.has_headings, self.stop_requested,
                                           self.options.footprint_clearance_m)
        elif self.options.smooth and moving:
            self.warnings.append("path not smoothed: with moving obstacles it keeps the "
                                 "checked cells and times of its steps")
        end_x, end_y = grid.cell_center(cur.x, cur.y)
        total = time.perf_counter() - self.t0
        h0 = self.fixed.h0
        return MapPlanResult(
            end.code, limit=end.limit, reached=region.contains(cur.x, cur.y, cur.c),
            path=[list(p) for p in poses],
            length_m=path_length_m(poses), segments=tuple(self.segments),
            start_configuration=self.conf(self.fixed.configuration),
            goal_cell=list(region.goal_cell), goal_classes=[prims.classes[c] for c in region.classes],
            cost_to_go_start_m=h0 * self.res if math.isfinite(h0) else None,
            times=MapPlanTimes(self.cost_to_go_time_s, total - self.sim_time, self.sim_time, total),
            heuristic=self.potential.kind, fallbacks=tuple(self.fallbacks),
            final_position_error_m=math.hypot(end_x - goal.x_m, end_y - goal.y_m),
            final_yaw_error_rad=(prims.heading_gap_rad(cur.c, goal.yaw_rad)
                                 if goal.yaw_rad is not None and prims.has_headings else None),
            refused_circuit_qubits=self.refused_circuit_qubits, lattice_resolution_m=self.res,
            cost_to_go=self.potential.grid_h, depth=self.options.depth,
            backend=self.config.backend, policy=self.config.policy.value, message=end.message,
            warnings=tuple(self.warnings), discarded_segments=tuple(self.discarded),
            reachability_check=self.reachability, unused_runs=tuple(self.unused_runs),
            smoothing=smoothing, classical_inputs=self.classical_inputs(),
            path_times_s=tuple(times), moving_obstacles=moving, path_steps=self.steps_done,
            step_duration_s=self.options.step_duration_s)

    def classical_inputs(self) -> tuple[str, ...]:
        """What classical computation guided the segments (beyond the checks)."""
        out = [f"grid cost-to-go (16-connected Dijkstra, {self.cost_to_go_time_s:.3f} s); the "
               "window and goal sets from the configurations the primitives reach there"]
        if self.options.moving_obstacles:
            out.append(f"{len(self.options.moving_obstacles)} moving obstacles rasterised per "
                       "step onto each segment's window (classical); the cost-to-go stays static")
        if self.potential.local is not None and self.approach_s is not None:
            out.append(f"final approach: {self.approach_from}exact lattice cost-to-go within "
                       f"{self.approach_m:g} m of the goal ({self.approach_s:.3f} s)")
        return tuple(out)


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
    planner = _MapPlanner(grid, start, goal, options, should_cancel, progress)
    planner.prepare()
    end = planner.initial_failure()
    while end is None:
        end = planner.step()
    return planner.finish(end)
