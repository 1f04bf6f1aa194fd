"""Whole-map planning by receding-horizon Grover segments toward a classical cost-to-go.

:func:`plan_on_map` is the one implementation behind ``qlattice-plan plan --map``
and the ROS node. The steps:

1. **Cost-to-go** (classical, timed): 8-connected Dijkstra from the goal region
   over the inflated lattice grid (:mod:`.costtogo`).
2. **Segments**: from the current configuration, a Grover search of depth d in
   the window the primitives can reach, toward the goal region when it lies in
   the window, otherwise toward configurations with a lower cost-to-go
   (:mod:`.segment`). The whole measured segment is executed; the next starts at
   its end.
3. **Termination**: the goal region (position tolerance; heading tolerance on
   heading lattices, with re-orientation segments at a goal cell), no progress
   (NO_VALID_PATH with the reason), ``max_segments``, the timeout, a cancel, or
   a segment end reached twice (never loops: segment ends strictly lower the
   cost-to-go in use, and the check guards it). Within the path a configuration
   may recur (e.g. turning back and forth in place); the choice among measured
   sequences prefers those that reach no configuration twice.

When no segment lowers the grid estimate (a kinematic dead end that the
8-connected grid cannot see), the plan switches once to the exact (x, y,
heading) cost-to-go over the primitives (classical, reported in ``fallbacks``)
if ``lattice_fallback`` is set. Every primitive step of the result was measured
from a Grover run; none is classical.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..lattice import Configuration, MotionPrimitive, PrimitiveSet, Trajectory
from ..maps.lattice_builder import LatticeGrid
from ..planning import IterationPolicy
from ..results import ErrorCode
from .costtogo import descent_directions, grid_cost_to_go, lattice_cost_to_go
from .geometry import path_length_m, path_poses
from .goals import GoalRegion, cell_of, goal_region, start_class
from .motions import MoveTable
from .options import MapPlanError, MapPlanOptions, Pose2D, ProgressInfo, ResolutionPolicy
from .report import (
    Fallback,
    MapPlanResult,
    MapPlanStatus,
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
    cell_goals,
    config_goals,
    make_window,
    margins,
    orient_classes,
    register_formula_qubits,
    search_segment,
)

#: Weight of the heading misalignment of a segment end (cells per radian).
ALIGNMENT_CELLS_PER_RAD = 1.0


class _Potential:
    """The cost-to-go in use: the grid estimate h[y, x] or the lattice one h[c, y, x]."""

    def __init__(self, grid_h: np.ndarray) -> None:
        self.grid_h = grid_h
        self.lattice_h: np.ndarray | None = None
        self._descent: np.ndarray | None = None

    def alignment(self, primitives: PrimitiveSet, win: Window) -> np.ndarray | None:
        """(classes, h, w) of each class heading's angle to the grid descent direction
        (rad, 0 where undefined); None without headings or with the lattice h."""
        if not primitives.has_headings or self.lattice_h is not None:
            return None
        if self._descent is None:
            self._descent = descent_directions(self.grid_h)
        ox, oy = win.offset
        part = self._descent[oy:oy + win.grid.height, ox:ox + win.grid.width]
        headings = np.asarray(primitives.class_headings_rad)[:, None, None]
        gap = np.abs(np.remainder(headings - part[None] + np.pi, 2 * np.pi) - np.pi)
        return np.where(np.isnan(gap), 0.0, gap)

    @property
    def kind(self) -> str:
        return "grid" if self.lattice_h is None else "lattice"

    def at(self, conf: Configuration) -> float:
        if self.lattice_h is None:
            return float(self.grid_h[conf.y, conf.x])
        return float(self.lattice_h[conf.c, conf.y, conf.x])

    def window(self, win: Window, num_classes: int) -> np.ndarray:
        """(classes, height, width) of the window."""
        ox, oy = win.offset
        h, w = win.grid.height, win.grid.width
        if self.lattice_h is None:
            part = self.grid_h[oy:oy + h, ox:ox + w]
            return np.broadcast_to(part, (num_classes, h, w))
        return self.lattice_h[:, oy:oy + h, ox:ox + w]


def _region_goals(region: GoalRegion, win: Window) -> tuple:
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    if not cells.any():
        return ()
    if region.heading_free:
        return cell_goals(cells)
    mask = np.zeros((len(win.scenario.lattice.classes),) + cells.shape, dtype=bool)
    for c in region.classes:
        mask[c] = cells
    return config_goals(mask)


def _conf_list(primitives: PrimitiveSet, conf: Configuration) -> list:
    name = primitives.classes[conf.c] if primitives.has_headings or len(primitives.classes) > 1 \
        else None
    return [conf.x, conf.y, name]


def _segment_problem(grid: LatticeGrid, prims: PrimitiveSet, options: MapPlanOptions, potential: _Potential,
                     region: GoalRegion, cur: Configuration, depth: int, level: int,
                     adaptive: bool, orienting: bool, goal_yaw: float | None,
                     name: str) -> tuple[Window, np.ndarray, list[GoalSet]]:
    """The window of a segment of ``depth`` steps from ``cur``, the terminal cost T of
    its configurations and the goal sets to try (see :mod:`.segment`)."""
    num_classes = len(prims.classes)
    win = make_window(grid, prims, cur, depth, options.cost_weight, name)
    phi = potential.window(win, num_classes)
    align = potential.alignment(prims, win)
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    # T: the cost-to-go plus (grid estimate, heading lattices) the turn still needed
    # toward the descent of h, at the rotation cost of 1 cell/rad (none on goal cells)
    terminal = np.array(phi, dtype=np.float64)
    if align is not None:
        terminal += ALIGNMENT_CELLS_PER_RAD * align * ~cells[None]
    ws = win.scenario.start
    t_cur = float(terminal[ws.c, ws.y, ws.x])
    goal_sets: list[GoalSet] = []
    region_goals = _region_goals(region, win)
    if region_goals:
        goal_sets.append(GoalSet("goal", 0.0, region_goals))
    if orienting:
        closer = orient_classes(prims, goal_yaw, cur.c) if goal_yaw is not None else []
        mask = np.zeros((num_classes,) + cells.shape, dtype=bool)
        for c in closer:
            if c not in region.classes:
                mask[c] = cells
        if mask.any():
            goal_sets.append(GoalSet("orient", 0.0, mask))
    else:
        ladder = margins(depth, prims)
        first = len(ladder) - 1 if adaptive else min(max(0, level - 1), len(ladder) - 1)
        for k in range(first, len(ladder)):
            below = terminal < t_cur - ladder[k]
            if below.any():
                goal_sets.append(GoalSet("progress", ladder[k], below, k))
    return win, terminal, goal_sets


class _PlanEndError(Exception):
    """The plan ends with this status and message."""

    def __init__(self, status: MapPlanStatus, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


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
        self.prims, self.config = options.primitives, options.config
        self.res = grid.lattice_resolution_m
        self.deadline = None if options.timeout_s is None else self.t0 + options.timeout_s
        self.adaptive = self.config.policy is IterationPolicy.ADAPTIVE
        self.warnings: list[str] = []
        self.segments: list[SegmentReport] = []
        self.discarded: list[SegmentReport] = []
        self.unused_runs: list[RunReport] = []
        self.fallbacks: list[Fallback] = []
        self.steps: list[tuple[Configuration, MotionPrimitive]] = []
        self.reachability: ReachabilityCheck | None = None
        self.refused_circuit_qubits: int | None = None
        self.exact_h: np.ndarray | None = None
        self.level = 0
        self.sim_time = 0.0
        self.cost_to_go_time_s = 0.0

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
        self.potential = _Potential(grid_cost_to_go(grid.occupied, region.cells, grid.cell_cost,
                                                    self.options.cost_weight))
        self.cost_to_go_time_s = time.perf_counter() - tc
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
        self.exact_h = lattice_cost_to_go(
            MoveTable(grid.occupied, prims, grid.cell_cost, options.cost_weight),
            self.fixed.region.configurations(len(prims.classes)))
        cur = self.cur
        reachable = bool(math.isfinite(self.exact_h[cur.c, cur.y, cur.x]))
        self.reachability = ReachabilityCheck(time.perf_counter() - tr, reachable, free_configs)
        if not reachable:
            self.fallbacks.append(Fallback(0, self.reachability.time_s,
                                           "reachability check before the first segment"))

    def initial_failure(self) -> None:
        """Raise _PlanEndError when no segment needs to be searched to know the answer."""
        if not math.isfinite(self.fixed.h0):
            raise _PlanEndError(MapPlanStatus.NO_VALID_PATH, "the goal region is not connected to "
                            "the start on the inflated lattice grid")
        cur = self.cur
        if self.exact_h is not None and not math.isfinite(self.exact_h[cur.c, cur.y, cur.x]):
            raise _PlanEndError(MapPlanStatus.NO_VALID_PATH,
                            f"no primitive sequence leads from {self.conf(cur)} to the goal "
                            f"region (exact lattice cost-to-go, classical reachability check; "
                            f"no segment was searched)")

    # ----------------------------------------------------------------- the segment loop

    def conf(self, conf: Configuration) -> list:
        return _conf_list(self.prims, conf)

    def check_stop(self) -> None:
        """Raise _PlanEndError at the goal, a cancel, the timeout or max_segments."""
        cur, options = self.cur, self.options
        if self.fixed.region.contains(cur.x, cur.y, cur.c):
            raise _PlanEndError(MapPlanStatus.FOUND,
                            f"goal region reached in {len(self.segments)} segments")
        if self.should_cancel is not None and self.should_cancel():
            raise _PlanEndError(MapPlanStatus.CANCELED, "request canceled")
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise _PlanEndError(MapPlanStatus.TIMEOUT, f"planning exceeded {options.timeout_s:g} s")
        if len(self.segments) >= options.max_segments:
            raise _PlanEndError(MapPlanStatus.MAX_SEGMENTS,
                            f"goal not reached within max_segments = {options.max_segments}")

    def step(self) -> None:
        """Search one segment from the current configuration and execute it (or fall
        back to the exact cost-to-go, or finish)."""
        self.check_stop()
        ts = time.perf_counter()
        h_cur = self.potential.at(self.cur)
        orienting = bool(self.fixed.region.cells[self.cur.y, self.cur.x]) \
            and self.potential.kind == "grid"
        win, outcome, seg_depth = self.search(orienting)
        self.sim_time += outcome.simulation_time_s
        for kind, width, _ in outcome.refused:
            self.warnings.append(f"segment {len(self.segments)}: a {kind} goal set needs "
                                 f"{width} qubits, more than max_qubits = "
                                 f"{self.config.max_qubits}: skipped")
        if outcome.trajectory is None or not outcome.trajectory.codes:
            self.unused_runs.extend(outcome.runs)
            self.no_segment(orienting, seg_depth)
            return
        self.execute(win, outcome, h_cur, ts)

    def search(self, orienting: bool) -> tuple[Window, SearchOutcome, int]:
        """The segment's Grover search; one step shallower when this window's oracle
        needs out-of-place registers that the register formula did not count."""
        options, config = self.options, self.config
        seg_depth = options.depth
        while True:
            win, terminal, goal_sets = _segment_problem(
                self.grid, self.prims, options, self.potential, self.fixed.region, self.cur,
                seg_depth, self.level, self.adaptive, orienting, self.goal.yaw_rad,
                f"segment {len(self.segments)}")
            try:
                outcome = search_segment(win, goal_sets, config, terminal, self.deadline,
                                         self.should_cancel, self.revisits(win),
                                         options.candidate_shots)
                return win, outcome, seg_depth
            except SegmentStopError as stop:
                if stop.status is MapPlanStatus.QUBIT_BUDGET and seg_depth == options.depth > 1 \
                        and register_formula_qubits(win.scenario) <= config.max_qubits:
                    self.warnings.append(
                        f"segment {len(self.segments)}: the depth-{seg_depth} circuit needs "
                        f"{stop.circuit_qubits} qubits (out-of-place registers), more than "
                        f"max_qubits = {config.max_qubits}: searched at depth {seg_depth - 1}")
                    seg_depth -= 1
                    continue
                self.refused_circuit_qubits = stop.circuit_qubits
                raise _PlanEndError(stop.status, stop.message) from None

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

    def no_segment(self, orienting: bool, seg_depth: int) -> None:
        """Every goal set failed: at a goal cell with the wrong heading, or a dead end of
        the grid estimate (switch to the exact cost-to-go once), else no path."""
        prims, cur = self.prims, self.cur
        fallback = self.options.lattice_fallback and self.potential.kind == "grid"
        if orienting and not fallback:
            assert self.goal.yaw_rad is not None
            gap = math.degrees(prims.heading_gap_rad(cur.c, self.goal.yaw_rad))
            self.warnings.append(f"goal position reached with heading {prims.classes[cur.c]}, "
                                 f"{gap:.1f} deg from the goal yaw: no segment of depth "
                                 f"{seg_depth} turns closer")
            raise _PlanEndError(MapPlanStatus.NO_VALID_PATH, "goal cell reached but not the goal heading")
        if fallback:
            self.switch_to_lattice(orienting, seg_depth)
            return
        raise _PlanEndError(MapPlanStatus.NO_VALID_PATH,
                        f"no segment of depth {seg_depth} from {self.conf(cur)} reaches the goal "
                        f"region or lowers the {self.potential.kind} cost-to-go (BBHT bound "
                        f"reached for every goal set)")

    def switch_to_lattice(self, orienting: bool, seg_depth: int) -> None:
        """The exact (x, y, heading) cost-to-go replaces the grid estimate; from a kinematic
        dead end the plan restarts at the start."""
        tf = time.perf_counter()
        if self.exact_h is None:
            moves = MoveTable(self.grid.occupied, self.prims, self.grid.cell_cost,
                              self.options.cost_weight)
            self.exact_h = lattice_cost_to_go(
                moves, self.fixed.region.configurations(len(self.prims.classes)))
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
            self.cur = origin
        self.fallbacks.append(Fallback(len(self.segments) if restarted is None else restarted,
                                       spent, reason, restarted))
        if not math.isfinite(self.potential.at(self.cur)):
            raise _PlanEndError(MapPlanStatus.NO_VALID_PATH,
                            f"no primitive sequence leads from {self.conf(self.cur)} to the goal "
                            f"region (lattice cost-to-go is infinite)")
        self.level = 0
        self.visited = {self.cur}  # a new potential: its descent starts afresh (never loops)

    def execute(self, win: Window, outcome: SearchOutcome, h_cur: float, ts: float) -> None:
        """Append the measured segment; finish when its end was reached before."""
        assert outcome.goal_set is not None and outcome.trajectory is not None
        if outcome.goal_set.kind == "progress":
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
            poses_m=[list(p) for p in poses]))
        self.steps.extend(seg_steps)
        repeated = end in self.visited
        self.cur = end
        if repeated:
            raise _PlanEndError(MapPlanStatus.NO_VALID_PATH, f"segment end {self.conf(end)} "
                            f"reached twice: stopped instead of looping")
        self.visited.add(end)
        if self.progress is not None:
            left = self.potential.at(self.cur)
            self.progress(ProgressInfo(len(self.segments), self.options.max_segments,
                                       left * self.res if math.isfinite(left) else math.inf,
                                       self.fixed.h0 * self.res, time.perf_counter() - self.t0))

    # ----------------------------------------------------------------- the answer

    def finish(self, status: MapPlanStatus, message: str) -> MapPlanResult:
        grid, prims, cur, goal, start = self.grid, self.prims, self.cur, self.goal, self.start_pose
        region = self.fixed.region
        poses = path_poses(self.steps, self.fixed.configuration, prims, self.res,
                           grid.origin_xy_m, (start.x_m, start.y_m, start.yaw_rad))
        end_x, end_y = grid.cell_center(cur.x, cur.y)
        total = time.perf_counter() - self.t0
        h0 = self.fixed.h0
        return MapPlanResult(
            status, reached=region.contains(cur.x, cur.y, cur.c), path=[list(p) for p in poses],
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
            backend=self.config.backend, policy=self.config.policy.value, message=message,
            warnings=tuple(self.warnings), discarded_segments=tuple(self.discarded),
            reachability_check=self.reachability, unused_runs=tuple(self.unused_runs))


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
    try:
        planner.initial_failure()
        while True:
            planner.step()
    except _PlanEndError as done:
        return planner.finish(done.status, done.message)
