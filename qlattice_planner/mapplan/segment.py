"""One receding-horizon segment: a Grover search of depth d in the window the
primitives can reach, toward a goal set chosen from the cost-to-go.

The value of a segment end is its terminal cost T: the cost-to-go h, plus on
heading lattices with the grid estimate the turn still needed toward the descent
of h (see :mod:`.planner`). Goal sets, tried in order until a search measures a
valid sequence (BBHT reports "none" within its bound otherwise):

1. ``goal``: the goal region's configurations inside the window, when there are any;
2. ``progress``: configurations whose T is lower than the current one by a
   margin, the margin relaxed step by step down to "any decrease"
   (:data:`MARGIN_LADDER`, in units of d times the median primitive length; a
   plan starts each segment one step more ambitious than the last success;
   with ``adaptive``, "any decrease" only);
3. ``orient`` (only at a goal cell with the wrong heading, grid cost-to-go): goal
   cells whose class is closer to the goal yaw than the current one.

With ``iteration_policy: bbht``, once BBHT measured a valid sequence after t
iterations, more measurements at t add candidates (``candidate_shots`` in all); the one
executed is the valid measured sequence (or a prefix of it ending in the goal
set) with the least cost + T(end). With ``adaptive`` the search is Grover
adaptive search on cost + T(end) inside the goal set: T is the scenario's
terminal cost, and after each success the cost-bounded oracle marks only
sequences whose total is below the best found, until BBHT finds none within
its bound; its best is executed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..backends import BudgetError, QubitBudgetError, TimeBudgetError
from ..lattice import Configuration, Lattice, LatticeTables, PrimitiveSet, Trajectory, build_tables
from ..maps.lattice_builder import LatticeGrid, reach_box, window
from ..planning import IterationPolicy, PlannerConfig, PlanResult, PlanStatus, plan
from ..scenario import Goal, Scenario
from .report import MapPlanStatus, RunReport

#: Progress margins, as fractions of d x the median primitive length, most ambitious first.
MARGIN_LADDER = (0.75, 0.55, 0.4, 0.25, 0.1, 0.0)
#: The smallest decrease of the cost-to-go that counts as progress (cells).
MIN_PROGRESS = 1e-6

class SegmentStopError(Exception):
    """A Grover run ended the plan (timeout, cancel, qubit budget)."""

    def __init__(self, status: MapPlanStatus, message: str,
                 circuit_qubits: int | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.circuit_qubits = circuit_qubits   # the width that was refused, if any


def median_step_cells(primitives: PrimitiveSet) -> float:
    """Median displacement (cells) of the primitives that move."""
    lengths = [p.length_cells for p in primitives if p.length_cells > 0]
    return float(np.median(lengths)) if lengths else 1.0


def register_formula_qubits(scenario: Scenario) -> int:
    """Width of the P/V/C oracle's registers: d*m primitive qubits, the configuration
    register, one flag per step but the last, and the phase qubit."""
    d = scenario.depth
    return d * scenario.bits_per_step + scenario.lattice.config_bits + max(0, d - 1) + 1


@dataclass
class Window:
    """The lattice window of one segment, its tables and the start inside it."""

    grid: LatticeGrid
    offset: tuple[int, int]
    scenario: Scenario
    tables: LatticeTables

    @property
    def rect(self) -> list[int]:
        return [self.offset[0], self.offset[1], self.grid.width, self.grid.height]

    def to_global(self, conf: Configuration) -> Configuration:
        return Configuration(conf.x + self.offset[0], conf.y + self.offset[1], conf.c)


def make_window(grid: LatticeGrid, primitives: PrimitiveSet, cur: Configuration, depth: int,
                cost_weight: float, name: str = "segment") -> Window:
    """The reach box of ``cur`` (every cell d primitives can touch), its tables and scenario."""
    x0, y0, x1, y1 = reach_box(grid, (cur.x, cur.y), depth, primitives.max_step_cells)
    sub, (ox, oy) = window(grid, [(x0, y0), (x1, y1)], x1 - x0 + 1, y1 - y0 + 1)
    lattice = Lattice(sub.width, sub.height, primitives.classes)
    tables = build_tables(lattice, primitives, sub.occupied, sub.cell_cost, cost_weight)
    start = Configuration(cur.x - ox, cur.y - oy, cur.c)
    scenario = Scenario(lattice, primitives, start, (Goal(start.x, start.y, start.c),), depth,
                        sub.occupied, name).use_tables(tables)
    return Window(sub, (ox, oy), scenario, tables)


@dataclass(frozen=True, eq=False)
class GoalSet:
    """Configurations a segment's search marks, in window cells: a tuple of goals, or a
    bool (classes, height, width) mask turned into goals only when searched (a segment
    usually searches one or two of its goal sets)."""

    kind: str
    margin_cells: float
    source: tuple[Goal, ...] | np.ndarray
    level: int = -1  #: index in the margin ladder (progress sets)

    @cached_property
    def goals(self) -> tuple[Goal, ...]:
        return self.source if isinstance(self.source, tuple) else config_goals(self.source)


def cell_goals(mask: np.ndarray) -> tuple[Goal, ...]:
    """Goals of every True cell of a (height, width) mask, any class."""
    ys, xs = np.nonzero(mask)
    return tuple(map(Goal, xs.tolist(), ys.tolist(), [None] * len(xs)))


def config_goals(mask: np.ndarray) -> tuple[Goal, ...]:
    """Goals of every True configuration of a (classes, height, width) mask."""
    cs, ys, xs = np.nonzero(mask)
    return tuple(map(Goal, xs.tolist(), ys.tolist(), cs.tolist()))


@dataclass
class SearchOutcome:
    """The executed sequence of a segment (None when every goal set failed)."""

    trajectory: Trajectory | None
    goal_set: GoalSet | None
    runs: list[RunReport]
    simulation_time_s: float
    #: Goal sets skipped because their circuit exceeds max_qubits: (kind, width, message).
    refused: list[tuple[str, int | None, str]] = field(default_factory=list)


def _run(win: Window, goal_set: GoalSet, config: PlannerConfig, deadline: float | None,
         should_cancel: Callable[[], bool] | None, terminal: np.ndarray | None = None,
         candidate_shots: int = 1) -> tuple[RunReport, PlanResult, Scenario, float]:
    """One Grover search of a goal set; raises SegmentStopError on timeout, cancel or budget.

    ``terminal`` (classes, height, width) is the terminal cost of the window's
    configurations: Grover adaptive search then minimises cost + terminal(end)."""
    flat = None if terminal is None else np.ascontiguousarray(terminal, dtype=np.float64).ravel()
    scen = win.scenario.with_changes(goals=goal_set.goals, terminal_cost=flat).use_tables(win.tables)
    t0 = time.perf_counter()
    remaining = None
    if deadline is not None:
        remaining = deadline - t0
        if remaining <= 0:
            raise SegmentStopError(MapPlanStatus.TIMEOUT, "planning timeout reached")
    try:
        result = plan(scen, config, timeout_s=remaining, should_cancel=should_cancel,
                      candidate_shots=candidate_shots)
    except QubitBudgetError as exc:
        raise SegmentStopError(MapPlanStatus.QUBIT_BUDGET, f"segment circuit: {exc}",
                               exc.needed) from None
    except TimeBudgetError as exc:
        raise SegmentStopError(MapPlanStatus.TIMEOUT, f"segment: {exc}") from None
    except BudgetError as exc:
        raise SegmentStopError(MapPlanStatus.QUBIT_BUDGET, f"segment: {exc}") from None
    elapsed = time.perf_counter() - t0
    if result.status in (PlanStatus.TIMEOUT, PlanStatus.CANCELED):
        raise SegmentStopError(MapPlanStatus(result.status.value), result.message)
    report = RunReport(
        goal_set=goal_set.kind, margin_cells=goal_set.margin_cells,
        goal_configurations=int(np.count_nonzero(scen.goal_mask)),
        found=result.status is PlanStatus.FOUND, policy=result.policy,
        accounting=result.accounting, time_s=elapsed, message=result.message,
        cost_history=result.cost_history, backend_reason=result.backend_reason)
    return report, result, scen, elapsed


def _prefixes(scen: Scenario, traj: Trajectory):
    """Every non-empty prefix of a trajectory, shortest first, costed by the scenario
    (its tables' traversal costs included, as in every other comparison)."""
    for j in range(1, len(traj.codes) + 1):
        yield scen.follow(traj.codes[:j])


def _best(scen: Scenario, result: PlanResult, value: Callable[[Configuration], float],
          revisits: Callable[[Trajectory], int] | None = None) -> Trajectory | None:
    """The valid measured sequence, or prefix of one ending in the goal set, with the
    least cost + value(end), preferring those that reach no configuration twice
    (``revisits`` counts how often one does). Executing a prefix keeps every step
    measured and is what a receding horizon does when the end of a sequence adds
    cost but no progress."""
    best, best_key = None, None
    for sample in result.samples:
        if not sample.valid:
            continue
        traj = scen.follow(sample.codes)
        if traj is None:  # a valid sample always decodes
            continue
        ends_in_goal = [p for p in _prefixes(scen, traj)
                        if scen.goal_mask[scen.lattice.index(p.configurations[-1])]]
        for cand in ends_in_goal or [traj]:
            key = (revisits(cand) if revisits is not None else 0,
                   cand.cost + value(cand.configurations[-1]), -sample.count)
            if best_key is None or key < best_key:
                best, best_key = cand, key
    return best if best is not None else result.trajectory


def search_segment(win: Window, goal_sets: list[GoalSet], config: PlannerConfig,
                   terminal: np.ndarray, deadline: float | None,
                   should_cancel: Callable[[], bool] | None,
                   revisits: Callable[[Trajectory], int] | None = None,
                   candidate_shots: int = 1) -> SearchOutcome:
    """Try the goal sets in order until a search measures a valid sequence.

    A goal set whose circuit exceeds ``max_qubits`` (the layout depends on the
    goal set) is skipped and listed in ``refused``; SegmentStopError
    QUBIT_BUDGET only when every goal set was refused.

    ``terminal[c, y, x]`` is the cost-to-go of a window configuration. With
    the ``adaptive`` policy the search is Grover adaptive search on cost +
    terminal(end) inside the goal set (the oracle marks only sequences below
    the best total found, see :func:`~qlattice_planner.planning.plan`); with
    the others the executed sequence is the valid measured one with the least
    cost + terminal(end).
    """
    adaptive = config.policy is IterationPolicy.ADAPTIVE

    def value(conf: Configuration) -> float:
        return float(terminal[conf.c, conf.y, conf.x])

    runs: list[RunReport] = []
    refused: list[tuple[str, int | None, str]] = []
    sim = 0.0
    for goal_set in goal_sets:
        try:
            report, result, scen, elapsed = _run(win, goal_set, config, deadline, should_cancel,
                                                 terminal if adaptive else None, candidate_shots)
        except SegmentStopError as stop:
            if stop.status is not MapPlanStatus.QUBIT_BUDGET:
                raise
            refused.append((goal_set.kind, stop.circuit_qubits, stop.message))
            continue
        runs.append(report)
        sim += elapsed
        if result.status is not PlanStatus.FOUND:
            continue
        best = result.trajectory if adaptive else _best(scen, result, value, revisits)
        return SearchOutcome(best, goal_set, runs, sim, refused)
    if refused and not runs:
        kind, width, message = max(refused, key=lambda r: r[1] or 0)
        raise SegmentStopError(MapPlanStatus.QUBIT_BUDGET, message, width)
    return SearchOutcome(None, None, runs, sim, refused)


def margins(depth: int, primitives: PrimitiveSet) -> list[float]:
    """The progress margins in cells, most ambitious first, the last one "any decrease"."""
    unit = depth * median_step_cells(primitives)
    return [max(MIN_PROGRESS, f * unit) for f in MARGIN_LADDER]


def heading_gap(primitives: PrimitiveSet, c: int, yaw: float | None) -> float:
    return 0.0 if yaw is None else primitives.heading_gap_rad(c, yaw)


def orient_classes(primitives: PrimitiveSet, yaw: float, current: int) -> list[int]:
    """Classes closer to ``yaw`` than the current one."""
    now = primitives.heading_gap_rad(current, yaw)
    return [c for c in range(len(primitives.classes))
            if primitives.heading_gap_rad(c, yaw) < now - 1e-9]


__all__ = ["GoalSet", "MARGIN_LADDER", "SearchOutcome", "SegmentStopError", "Window", "cell_goals",
           "config_goals", "heading_gap", "make_window", "margins", "median_step_cells",
           "orient_classes", "register_formula_qubits", "search_segment"]
