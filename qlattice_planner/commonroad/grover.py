"""Receding-horizon Grover segments on the road lattice, through the project's own
oracle and Grover search (:func:`qlattice_planner.planning.plan`).

A segment from configuration (j0, m0, f) at lattice step k0 searches d steps:

1. Reach (classical): the configurations the valid moves reach level by level from the
   start, with the moves' validity in each step k0 + q (:meth:`.RoadLattice.valid_moves`).
2. Window: a project :class:`~qlattice_planner.lattice.Lattice` over the reached box in a
   frame moving at the start's speed v_f (station x' = j - j0 - 2 f q at level q), so the
   moves are translations there: class i to i' moves i + i' - 2f cells. In that frame the
   null primitive is "keep lane and speed" of class f; the null of every other class is
   invalid (a car cannot stop dead). Each class has at most 7 moves: 3 qubits a step.
3. V_k: the reach's validity becomes the window's step tables (adopted by the scenario,
   :meth:`~qlattice_planner.scenario.Scenario.use_step_tables`), so the oracle marks exactly
   the code sequences valid at CommonRoad's own time steps.
4. Goal set (classical, from the reach): the window ends that meet the CommonRoad goal at
   step k0 + d, or whose last move meets it at one of its own time steps; else the ends
   with the best value (lattice cost so far + duration x the lower bound of steps still
   needed + a lateral term toward the goal's lanes) among those from which braking to a
   stop stays valid for :data:`SAFE_STOP_STEPS` steps.
5. Grover: :func:`~qlattice_planner.planning.plan` on that scenario with the caller's
   :class:`~qlattice_planner.planning.PlannerConfig` (``auto``: gate-level statevector when
   the circuit is narrow enough, else the ``ideal`` emulation, as its accounting says).
   The measured sequence (checked by ``Scenario.follow`` in the step tables) is executed.

What is classical is said in every segment report (reach, goal set); the sequence executed
is always one that Grover measured.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..lattice import Configuration, Lattice, LatticeTables, MotionPrimitive, PrimitiveSet, StepTables
from ..planning import PlannerConfig, plan
from ..scenario import Goal, Scenario
from ..vehicle import MoveKind
from .astar import RoadStep
from .lattice import LATERAL_HALF_CELLS, MOVES, RoadLattice

#: Braking steps an end's stop must stay valid for, to be in a progress goal set.
SAFE_STOP_STEPS = 4
#: The value of an end may exceed the best end's by this (s) and still be in the goal set.
GOAL_SET_SLACK_S = 0.15
#: Weight (s per lateral cell) of the distance to the goal's lanes in an end's value.
LATERAL_WEIGHT_S = 0.3


@dataclass(frozen=True)
class SegmentReport:
    """One Grover segment: what was searched, how wide its circuit is, what ran."""

    first_step: int
    depth: int
    goal_kind: str               # "goal" (CommonRoad goal) or "progress"
    reachable_ends: int          # configurations some valid sequence ends in (classical)
    marked_ends: int             # of them in the goal set
    window_configurations: int
    circuit_qubits: int
    simulated_qubits: int
    backend: str
    fidelity: str
    oracle_calls: int
    found: bool
    time_s: float
    message: str


@dataclass(frozen=True)
class _Reach:
    levels: list[np.ndarray]            # (n_q, 3) configurations of each level
    valid: list[np.ndarray]             # (n_q, moves) validity of level q's moves in step k0+q
    cost: list[np.ndarray]              # (n_q,) least lattice cost to each configuration
    arrived: np.ndarray                 # (n_d,) the last level's ends entered by a move that
    #                                     met the goal during its step


def _reach(lattice: RoadLattice, start: tuple[int, int, int], k0: int, depth: int) -> _Reach:
    levels = [np.array([start], dtype=np.int64)]
    valid, cost = [], [np.zeros(1)]
    move_cost = np.array([lattice.move_cost(k) for k in MOVES])
    arrived = np.zeros(0, dtype=bool)
    for q in range(depth):
        ok = lattice.valid_moves(levels[q], k0 + q)
        valid.append(ok)
        targets = lattice.move_targets(levels[q])[ok]
        costs = (cost[q][:, None] + move_cost[None, :])[ok]
        if not len(targets):
            levels.append(np.zeros((0, 3), dtype=np.int64))
            cost.append(np.zeros(0))
            continue
        uniq, inv = np.unique(targets, axis=0, return_inverse=True)
        least = np.full(len(uniq), np.inf)
        np.minimum.at(least, inv.ravel(), costs)
        levels.append(uniq)
        cost.append(least)
        if q == depth - 1:
            hits = lattice.moves_reach_goal(levels[q], k0 + q)[ok]
            arrived = np.zeros(len(uniq), dtype=bool)
            np.logical_or.at(arrived, inv.ravel(), hits)
    if len(arrived) != len(levels[depth]):
        arrived = np.zeros(len(levels[depth]), dtype=bool)
    return _Reach(levels, valid, cost, arrived)


@dataclass(frozen=True)
class _Window:
    scenario: Scenario
    frame_class: int
    class_lo: int
    m_lo: int
    x_lo: int
    codes: tuple[tuple[MoveKind, ...], ...]   # per window class: the move of code 1, 2, ...
    start: tuple[int, int, int]
    k0: int

    def to_window(self, config: np.ndarray, q: int) -> np.ndarray:
        j, m, i = config[..., 0], config[..., 1], config[..., 2]
        start_j = self.start[0]
        return np.stack([j - start_j - 2 * self.frame_class * q - self.x_lo, m - self.m_lo,
                         i - self.class_lo], axis=-1)

    def move_of(self, window_class: int, code: int) -> MoveKind:
        if code == 0:
            return MoveKind.KEEP
        return self.codes[window_class][code - 1]


def _window(lattice: RoadLattice, reach: _Reach, start: tuple[int, int, int], k0: int,
            depth: int, goals: np.ndarray) -> _Window:
    f = start[2]
    allc = np.concatenate(reach.levels)
    lvl = np.concatenate([np.full(len(c), q) for q, c in enumerate(reach.levels)])
    x = allc[:, 0] - start[0] - 2 * f * lvl
    x_lo, x_hi = int(x.min()), int(x.max())
    m_lo, m_hi = int(allc[:, 1].min()), int(allc[:, 1].max())
    c_lo, c_hi = int(allc[:, 2].min()), int(allc[:, 2].max())
    width, height, num_c = x_hi - x_lo + 1, m_hi - m_lo + 1, c_hi - c_lo + 1
    names = tuple(f"v{lattice.spec.speed_mps(i):g}" for i in range(c_lo, c_hi + 1))
    codes, by_class = [], []
    for c in range(num_c):
        i = c + c_lo
        kinds = tuple(k for mv, k in enumerate(MOVES) if lattice.exists[i, mv]
                      and not (k is MoveKind.KEEP and i == f)
                      and c_lo <= i + k.class_change <= c_hi)
        codes.append(kinds)
        by_class.append(tuple(MotionPrimitive(
            i + (i + k.class_change) - 2 * f, k.lateral_cells, c, c + k.class_change, (),
            lattice.move_cost(k)) for k in kinds))
    prims = PrimitiveSet(names, tuple(by_class),
                         tuple(lattice.spec.speed_mps(i) for i in range(c_lo, c_hi + 1)))
    lat = Lattice(width, height, names)
    win = _Window(Scenario(lat, prims, Configuration(-x_lo, start[1] - m_lo, f - c_lo), (),
                           depth, np.zeros((height, width), dtype=bool), "road segment",
                           step_duration_s=lattice.spec.duration_s),
                  f, c_lo, m_lo, x_lo, tuple(codes), start, k0)
    static, steps = _tables(lattice, win, reach, depth)
    ends = win.to_window(goals, depth)
    scen = win.scenario.with_changes(goals=tuple(Goal(int(a), int(b), int(c)) for a, b, c in ends))
    scen = scen.use_tables(static).use_step_tables(steps)
    return _Window(scen, f, c_lo, m_lo, x_lo, win.codes, start, k0)


def _tables(lattice: RoadLattice, win: _Window, reach: _Reach, depth: int
            ) -> tuple[LatticeTables, StepTables]:
    lat, prims = win.scenario.lattice, win.scenario.primitives
    num_codes, n = prims.num_codes, lat.num_configurations
    ids = np.arange(n)
    xs, ys, cs = ids % lat.width, (ids // lat.width) % lat.height, ids // (lat.width * lat.height)
    valid = np.zeros((num_codes, n), dtype=bool)
    nxt = np.tile(ids, (num_codes, 1))
    cost = np.zeros((num_codes, n))
    f_c = win.frame_class - win.class_lo
    keep_cost = lattice.move_cost(MoveKind.KEEP)
    on_f = cs == f_c
    valid[0, on_f], cost[0, on_f] = True, keep_cost
    for c, moves in enumerate(prims.by_class):
        here = cs == c
        for code, p in enumerate(moves, start=1):
            tx, ty = xs[here] + p.dx, ys[here] + p.dy
            inside = (tx >= 0) & (tx < lat.width) & (ty >= 0) & (ty < lat.height)
            src = ids[here][inside]
            valid[code, src] = True
            nxt[code, src] = tx[inside] + lat.width * (ty[inside] + lat.height * p.end_class)
            cost[code, src] = p.cost
    static = LatticeTables(valid, nxt, cost)
    step_valid = np.zeros((depth, num_codes, n), dtype=bool)
    for q in range(depth):
        level = reach.levels[q]
        if not len(level):
            continue
        w = win.to_window(level, q)
        idx = w[:, 0] + lat.width * (w[:, 1] + lat.height * w[:, 2])
        for mv, kind in enumerate(MOVES):
            ok = reach.valid[q][:, mv]
            for row in np.nonzero(ok)[0]:
                code = _code(win, int(w[row, 2]), kind)
                step_valid[q, code, idx[row]] = True
    step_valid &= static.valid[None]
    occupancy = np.zeros((depth, lat.height, lat.width), dtype=bool)
    lost = (static.valid[None] & ~step_valid).any(axis=1).reshape(depth, lat.num_classes,
                                                                   lat.height, lat.width)
    occupancy[:] = lost.any(axis=1)
    return static, StepTables(static, step_valid, occupancy)


def _code(win: _Window, window_class: int, kind: MoveKind) -> int:
    if kind is MoveKind.KEEP and window_class + win.class_lo == win.frame_class:
        return 0
    return 1 + win.codes[window_class].index(kind)


def _goal_set(lattice: RoadLattice, reach: _Reach, k0: int, depth: int
              ) -> tuple[str, np.ndarray]:
    ends, cost = reach.levels[depth], reach.cost[depth]
    at_goal = lattice.at_goal(ends, k0 + depth) | reach.arrived
    if at_goal.any():
        return "goal", ends[at_goal]
    safe = _safe_stop(lattice, ends, k0 + depth)
    if not safe.any():
        safe = np.asarray(lattice.valid_moves(ends, k0 + depth).any(axis=1))
    if not safe.any():
        return "progress", ends[:0]
    dur = lattice.spec.duration_s
    togo = np.array([lattice.steps_to_goal(tuple(e), k0 + depth) for e in ends]) * dur
    value = cost + togo + LATERAL_WEIGHT_S * _lateral_gap(lattice, ends)
    value = np.where(safe, value, np.inf)
    return "progress", ends[value <= value.min() + GOAL_SET_SLACK_S]


def _lateral_gap(lattice: RoadLattice, ends: np.ndarray) -> np.ndarray:
    """Lateral cells from each end to the nearest lateral row of a goal position (0 without)."""
    gaps = []
    for cells in lattice.goal_cells:
        if cells is None or not cells.any():
            return np.zeros(len(ends))
        rows = np.nonzero(cells.any(axis=1))[0] - LATERAL_HALF_CELLS
        gaps.append(np.min(np.abs(ends[:, 1][:, None] - rows[None, :]), axis=1))
    return np.min(np.stack(gaps), axis=0) if gaps else np.zeros(len(ends))


def _safe_stop(lattice: RoadLattice, ends: np.ndarray, step: int) -> np.ndarray:
    """Braking from each end (hardest braking the class has, then keep at standstill) stays
    valid for :data:`SAFE_STOP_STEPS` steps."""
    cur = ends.copy()
    alive = np.ones(len(ends), dtype=bool)
    order = [MOVES.index(k) for k in (MoveKind.BRAKE_HARD, MoveKind.BRAKE, MoveKind.SLOW_DOWN,
                                      MoveKind.KEEP)]
    for q in range(min(SAFE_STOP_STEPS, lattice.max_steps - step)):   # nothing known beyond
        ok = lattice.valid_moves(cur, step + q)
        targets = lattice.move_targets(cur)
        pick = np.full(len(cur), -1)
        for mv in reversed(order):
            has = lattice.exists[cur[:, 2], mv]
            pick = np.where(has, mv, pick)
        rows = np.arange(len(cur))
        alive &= (pick >= 0) & ok[rows, np.maximum(pick, 0)]
        cur = targets[rows, np.maximum(pick, 0)]
    return alive


def grover_segment(lattice: RoadLattice, start: tuple[int, int, int], k0: int, depth: int,
                   config: PlannerConfig, deadline: float | None,
                   should_cancel: Callable[[], bool] | None = None
                   ) -> tuple[list[RoadStep], SegmentReport]:
    """One segment (module doc); returns the executed steps (empty when none measured)."""
    t0 = time.perf_counter()
    depth = max(1, min(depth, lattice.max_steps - k0))
    reach = _reach(lattice, start, k0, depth)
    kind, goals = _goal_set(lattice, reach, k0, depth)
    nends = len(reach.levels[depth])
    if not len(goals):
        return [], SegmentReport(k0, depth, kind, nends, 0, 0, 0, 0, "", "", 0, False,
                                 time.perf_counter() - t0, "no valid sequence of "
                                 f"{depth} steps leads anywhere safe")
    win = _window(lattice, reach, start, k0, depth, goals)
    remaining = None if deadline is None else max(0.0, deadline - time.perf_counter())
    result = plan(win.scenario, config, timeout_s=remaining, should_cancel=should_cancel)
    acc = result.accounting
    steps: list[RoadStep] = []
    found = result.found and result.trajectory is not None
    if found and result.trajectory is not None:
        steps = _decode(lattice, win, result.trajectory.step_codes or result.trajectory.codes)
    report = SegmentReport(
        k0, depth, kind, nends, len(goals), win.scenario.lattice.num_configurations,
        acc.circuit_qubits, acc.simulated_qubits, acc.backend, acc.fidelity,
        int(acc.oracle_calls), found, time.perf_counter() - t0, result.message)
    return steps, report


def _decode(lattice: RoadLattice, win: _Window, codes) -> list[RoadStep]:
    cur = np.array(win.start, dtype=np.int64)
    out = []
    for q, code in enumerate(codes):
        wclass = int(cur[2]) - win.class_lo
        kind = win.move_of(wclass, int(code))
        out.append(RoadStep((int(cur[0]), int(cur[1]), int(cur[2])), kind, win.k0 + q))
        cur = lattice.move_targets(cur[None])[0, MOVES.index(kind)]
    return out


def plan_grover(lattice: RoadLattice, depth: int, config: PlannerConfig, deadline: float | None,
                should_cancel: Callable[[], bool] | None = None
                ) -> tuple[list[RoadStep], list[SegmentReport], str]:
    """Segments from the start until a step boundary meets the goal; (steps, reports,
    why it stopped: '' when the goal was reached)."""
    cur = (0, 0, lattice.start_class)
    k = 0
    steps: list[RoadStep] = []
    reports: list[SegmentReport] = []
    while k < lattice.max_steps:
        if deadline is not None and time.perf_counter() > deadline:
            return steps, reports, "timeout"
        seg, report = grover_segment(lattice, cur, k, depth, config, deadline, should_cancel)
        reports.append(report)
        if not seg:
            if deadline is not None and time.perf_counter() > deadline:
                return steps, reports, "timeout"
            return steps, reports, report.message or "a segment measured no valid sequence"
        for step in seg:
            steps.append(step)
            here = np.array([step.config])
            mv = MOVES.index(step.move)
            nxt = lattice.move_targets(here)[0, mv]
            cur, k = (int(nxt[0]), int(nxt[1]), int(nxt[2])), step.step + 1
            if lattice.moves_reach_goal(here, step.step)[0, mv] or \
                    lattice.at_goal(np.array([cur]), k)[0]:
                return steps, reports, ""
    return steps, reports, f"no goal within the horizon of {lattice.max_steps} steps"


__all__ = ["SegmentReport", "grover_segment", "plan_grover"]
