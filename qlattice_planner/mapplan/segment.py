"""One receding-horizon segment: a Grover search of depth d in the window its valid
sequences sweep, toward a goal set chosen from the cost-to-go.

The window (:func:`make_window`) is the box the valid sequences of d primitives
sweep from the current configuration, found on the grid's successor table
(:func:`~.motions.reach`), with tables filled where those sequences pass; ``ends``
marks the configurations they end in, and every goal set holds only those. The
value of a segment end is its terminal cost T (:mod:`.potential`). Goal sets, in
order (see :mod:`~qlattice_planner.mapplan.planner`):

1. ``goal``: the goal region's configurations inside the window, when there are any;
2. ``progress``: the on-route ladder (:data:`ROUTE_LADDER`): ends that lower T by
   a margin and whose excess T(e) + |e - start| - h(start) is small, most
   ambitious first (with ``adaptive``: "any decrease" only);
3. ``orient`` (only at a goal cell with the wrong heading, grid cost-to-go): goal
   cells whose class is closer to the goal yaw than the current one.

With ``iteration_policy: bbht``, once BBHT measured a valid sequence after t
iterations, more measurements at t add candidates (``candidate_shots`` in all); the
one chosen is the valid measured sequence (or a prefix of it ending in the goal
set) with the least cost + T(end), ties to the most progress. When its excess is
more than the goal set promised (its ends looked on route, but the measured
sequences to them turn a lot), up to :data:`EXTRA_SEARCHES` further goal sets are
searched and the cheapest total of all is executed. With ``adaptive`` the search
is Grover adaptive search on cost + T(end) inside the goal set: T is the
scenario's terminal cost, and after each success the cost-bounded oracle marks
only sequences whose total is below the best found, until BBHT finds none within
its bound; its best is executed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from ..backends import Backend, BudgetError, IdealBackend, QubitBudgetError
from ..backends.auto import auto_bbht_choice, choose_backend
from ..classical.lattice_astar import SuccessorTable
from ..lattice import Configuration, Lattice, LatticeTables, PrimitiveSet, Trajectory, build_tables
from ..maps.lattice_builder import LatticeGrid, reach_box, window
from ..params import BackendName
from ..planning import IterationPolicy, PlannerConfig, PlanResult, plan
from ..quantum.oracle import OraclePlan, goal_set_layout, layout_plan
from ..results import ErrorCode, Limit, PlanningError
from ..scenario import Goal, Scenario
from .kinds import GoalSetKind
from .motions import reach, reach_tables
from .report import RunReport

#: Progress margins, as fractions of d x the median primitive length, most ambitious first.
MARGIN_LADDER = (0.75, 0.55, 0.4, 0.25, 0.1, 0.0)
#: The on-route ladder of the progress goal sets: (progress margin as a fraction of d x
#: the median primitive length, excess in cells), most ambitious first. The excess of an
#: end e is T(e) + |e - start| - T(start): how much worse than perfect progress the
#: cheapest sequence to e could be at best (a sequence costs at least its displacement).
ROUTE_LADDER = ((0.75, 1.0), (0.55, 1.0), (0.4, 1.0), (0.25, 1.0), (0.1, 1.0), (0.0, 1.0),
                (0.55, 2.0), (0.25, 2.0), (0.0, 2.0), (0.25, 4.0), (0.0, 4.0), (0.0, 8.0),
                (0.0, float("inf")))
#: The smallest decrease of the cost-to-go that counts as progress (cells).
MIN_PROGRESS = 1e-6

class SegmentStopError(PlanningError):
    """A Grover run ended the plan (timeout, cancel, qubit budget); ``circuit_qubits``
    is the width that was refused, if any."""

    def __init__(self, code: ErrorCode, message: str, limit: Limit | None = None,
                 circuit_qubits: int | None = None) -> None:
        super().__init__(code, message, limit)
        self.circuit_qubits = circuit_qubits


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
    """The lattice window of one segment, its tables and the start inside it.

    ``ends`` (bool, classes x height x width, or None when unknown) marks the
    configurations some valid sequence of the segment ends in: a goal set needs no
    other configuration (the oracle marks the same sequences without them).
    """

    grid: LatticeGrid
    offset: tuple[int, int]
    scenario: Scenario
    tables: LatticeTables
    ends: np.ndarray | None = None

    @cached_property
    def oracle_plan(self) -> OraclePlan:
        """The plan of the window's plain oracle: its reachable states, state codes and
        in-place updates (the costly bit-order search) are those of every goal set's
        oracle, so they are found once per window."""
        return layout_plan(self.scenario)

    def goal_set_qubits(self, scenario: Scenario) -> int:
        """Width of the plain oracle of ``scenario``, this window's scenario with a goal
        set's goals: exactly ``oracle_layout(scenario).num_qubits``, from the window's plan
        (only the mark, its flags and ``acc`` follow the goals)."""
        return goal_set_layout(self.oracle_plan, scenario).num_qubits

    @property
    def rect(self) -> list[int]:
        return [self.offset[0], self.offset[1], self.grid.width, self.grid.height]

    def to_global(self, conf: Configuration) -> Configuration:
        return Configuration(conf.x + self.offset[0], conf.y + self.offset[1], conf.c)


def make_window(grid: LatticeGrid, primitives: PrimitiveSet, cur: Configuration, depth: int,
                cost_weight: float, name: str = "segment",
                table: SuccessorTable | None = None) -> Window:
    """The window of a segment from ``cur``, its tables and scenario.

    With the grid's successor table: the box every valid sequence of ``depth``
    primitives sweeps (:func:`~.motions.reach`), the configurations they end in,
    and tables filled for the configurations they pass (:func:`~.motions.reach_tables`);
    without: the primitives' reach box (every cell d primitives could touch) and
    :func:`~qlattice_planner.lattice.build_tables` over all of it."""
    got = None
    if table is None:
        x0, y0, x1, y1 = reach_box(grid, (cur.x, cur.y), depth, primitives.max_step_cells)
    else:
        got = reach(table, cur, depth)
        x0, y0, x1, y1 = got.box
    sub, (ox, oy) = window(grid, [(x0, y0), (x1, y1)], x1 - x0 + 1, y1 - y0 + 1)
    lattice = Lattice(sub.width, sub.height, primitives.classes)
    ends = None
    if got is None or table is None:
        tables = build_tables(lattice, primitives, sub.occupied, sub.cell_cost, cost_weight)
    else:
        tables = reach_tables(table, got, (ox, oy), sub.width, sub.height, primitives)
        ends = np.zeros((len(primitives.classes), sub.height, sub.width), dtype=bool)
        for xs, ys, cs in got.levels:
            ends[cs, ys - oy, xs - ox] = True
    start = Configuration(cur.x - ox, cur.y - oy, cur.c)
    scenario = Scenario(lattice, primitives, start, (Goal(start.x, start.y, start.c),), depth,
                        sub.occupied, name).use_tables(tables)
    return Window(sub, (ox, oy), scenario, tables, ends)


@dataclass(frozen=True, eq=False)
class GoalSet:
    """Configurations a segment's search marks, in window cells: a tuple of goals, or a
    bool (classes, height, width) mask turned into goals only when searched (a segment
    usually searches one or two of its goal sets)."""

    kind: GoalSetKind
    margin_cells: float
    source: tuple[Goal, ...] | np.ndarray
    level: int = -1  #: index in the margin ladder (progress sets)
    #: on-route progress sets: the largest excess of their ends (cells); the executed
    #: sequence should not exceed it by more than :data:`ACCEPT_SLACK_CELLS`
    excess_cells: float = float("inf")

    @cached_property
    def goals(self) -> tuple[Goal, ...]:
        return self.source if isinstance(self.source, tuple) else config_goals(self.source)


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
    #: Goal sets skipped because their circuit exceeds max_qubits.
    refused: list[RefusedGoalSet] = field(default_factory=list)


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
            raise SegmentStopError(ErrorCode.TIMEOUT, "planning timeout reached", Limit.TIME)
    try:
        result = plan(scen, config, backend=_emulator(win, scen, config),
                      timeout_s=remaining, should_cancel=should_cancel,
                      candidate_shots=candidate_shots, count_cx=False)
    except QubitBudgetError as exc:
        raise SegmentStopError(exc.code, f"segment circuit: {exc}", exc.limit,
                               exc.needed) from None
    except BudgetError as exc:   # memory (QUBIT_BUDGET) or time (TIMEOUT) estimates
        raise SegmentStopError(exc.code, f"segment: {exc}", exc.limit) from None
    elapsed = time.perf_counter() - t0
    if result.code in (ErrorCode.TIMEOUT, ErrorCode.CANCELED):
        raise SegmentStopError(result.code, result.message, result.limit)
    report = RunReport(
        goal_set=goal_set.kind, margin_cells=goal_set.margin_cells,
        goal_configurations=int(np.count_nonzero(scen.goal_mask)),
        found=result.found, policy=result.policy,
        accounting=result.accounting, time_s=elapsed, message=result.message,
        cost_history=result.cost_history, backend_reason=result.backend_reason)
    return report, result, scen, elapsed


def _emulator(win: Window, scen: Scenario, config: PlannerConfig) -> Backend | None:
    """The ``ideal`` emulator of a goal set with the width of that goal set's own oracle,
    when that is what ``auto`` (deciding by that width) or the request runs; None:
    :func:`plan` builds the backend (gate level, emulated-oracle, noise, cost-bounded
    oracles)."""
    if config.noise_model or config.policy is IterationPolicy.ADAPTIVE or \
            config.backend not in (BackendName.AUTO.value, BackendName.IDEAL.value):
        return None
    width = win.goal_set_qubits(scen)
    if width > config.max_qubits:
        raise QubitBudgetError(width, config.max_qubits)
    reason = "requested"
    if config.backend == BackendName.AUTO.value:
        if config.policy is IterationPolicy.BBHT:
            chosen, reason = auto_bbht_choice(width, scen, config.limits)
        else:
            chosen, reason = choose_backend(width, config.limits)
        if chosen != BackendName.IDEAL.value:
            return None
    backend = IdealBackend(scen, circuit_qubits=width)
    backend.requested, backend.reason = config.backend, reason
    return backend


def _goal_prefixes(scen: Scenario, traj: Trajectory) -> list[Trajectory]:
    """The non-empty prefixes of a (followed, so valid) trajectory that end in the goal
    set, shortest first, costed as :meth:`Scenario.follow` costs them
    (:meth:`Scenario.sequence_cost`, as in every other comparison). A prefix of a valid
    sequence is valid, so it is cut from ``traj`` instead of followed again; with
    moving obstacles each prefix of the timed steps (waits too) is followed."""
    confs = traj.configurations
    if scen.moving_obstacles:
        codes = traj.step_codes or traj.codes
        out = []
        for j in range(1, len(codes) + 1):
            prefix = scen.follow(codes[:j])
            if prefix is not None and prefix.codes and \
                    scen.goal_mask[scen.lattice.index(prefix.configurations[-1])]:
                out.append(prefix)
        return out
    ends = [j for j in range(1, len(confs)) if scen.goal_mask[scen.lattice.index(confs[j])]]
    if not ends:
        return []
    return [Trajectory(traj.codes[:j], traj.primitives[:j], confs[:j + 1],
                       scen.sequence_cost(traj.codes, confs, j))
            for j in ends]


#: A progress set's executed sequence may exceed the set's excess bound by this (cells)
#: before less ambitious sets are searched as well (at most EXTRA_SEARCHES more).
ACCEPT_SLACK_CELLS = 1.0
EXTRA_SEARCHES = 2
#: Totals (cost + T(end), cells) closer than this count as equal when choosing a sequence;
#: among equal ones the one ending with the lowest T (the most progress) is executed.
TIE_CELLS = 0.05


class _Candidate(NamedTuple):
    """A sequence :func:`_best` may execute, with what the choice compares."""

    revisits: int          #: configurations it reaches twice (fewest first)
    total: float           #: cost + value(end), cells
    end_value: float       #: value(end): the lowest wins a tie of totals
    measured: int          #: how often its sample was measured (the most wins then)
    trajectory: Trajectory


class RefusedGoalSet(NamedTuple):
    """A goal set skipped because its circuit exceeds ``max_qubits``."""

    kind: GoalSetKind
    circuit_qubits: int | None
    message: str


class _Found(NamedTuple):
    """A goal set's chosen sequence (of a segment's searches, the best is executed)."""

    trajectory: Trajectory
    goal_set: GoalSet
    scenario: Scenario


def _best(scen: Scenario, result: PlanResult, value: Callable[[Configuration], float],
          revisits: Callable[[Trajectory], int] | None = None) -> Trajectory | None:
    """The valid measured sequence, or prefix of one ending in the goal set, with the
    least cost + value(end), preferring those that reach no configuration twice
    (``revisits`` counts how often one does) and, among totals within
    :data:`TIE_CELLS`, the one that ends lowest (most progress). Executing a prefix
    keeps every step measured and is what a receding horizon does when the end of a
    sequence adds cost but no progress."""
    cands: list[_Candidate] = []
    seen: set[tuple[int, ...]] = set()
    for sample in result.samples:
        if not sample.valid or tuple(sample.codes) in seen:
            continue
        seen.add(tuple(sample.codes))
        traj = scen.follow(sample.codes)
        if traj is None:  # a valid sample always decodes
            continue
        ends_in_goal = _goal_prefixes(scen, traj)
        for cand in ends_in_goal or [traj]:
            end = value(cand.configurations[-1])
            cands.append(_Candidate(revisits(cand) if revisits is not None else 0,
                                    cand.cost + end, end, sample.count, cand))
    if not cands:
        return result.trajectory
    fewest = min(c.revisits for c in cands)
    least = min(c.total for c in cands if c.revisits == fewest)
    tied = [c for c in cands if c.revisits == fewest and c.total <= least + TIE_CELLS]
    return min(tied, key=lambda c: (c.end_value, c.total, -c.measured)).trajectory


def search_segment(win: Window, goal_sets: list[GoalSet], config: PlannerConfig,
                   terminal: np.ndarray, deadline: float | None,
                   should_cancel: Callable[[], bool] | None,
                   revisits: Callable[[Trajectory], int] | None = None,
                   candidate_shots: int = 1, start_value: float | None = None) -> SearchOutcome:
    """Try the goal sets in order until a search measures a valid sequence.

    A progress goal set's chosen sequence whose excess (cost + T(end) -
    ``start_value``, the start's cost-to-go without its misalignment) exceeds the
    set's promise by more than :data:`ACCEPT_SLACK_CELLS` (its ends looked on
    route, but the measured sequences to them turn a lot) is kept, and up to
    :data:`EXTRA_SEARCHES` less ambitious goal sets are searched too; the cheapest
    total of all is executed.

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

    if start_value is None:
        start_value = value(win.scenario.start)

    runs: list[RunReport] = []
    refused: list[RefusedGoalSet] = []
    sim = 0.0
    found: list[_Found] = []
    extra = EXTRA_SEARCHES
    for goal_set in goal_sets:
        try:
            report, result, scen, elapsed = _run(win, goal_set, config, deadline, should_cancel,
                                                 terminal if adaptive else None, candidate_shots)
        except SegmentStopError as stop:
            if stop.code is not ErrorCode.QUBIT_BUDGET:
                raise
            refused.append(RefusedGoalSet(goal_set.kind, stop.circuit_qubits, stop.message))
            continue
        runs.append(report)
        sim += elapsed
        if not result.found:
            continue
        best = result.trajectory if adaptive else _best(scen, result, value, revisits)
        if best is None:
            continue
        found.append(_Found(best, goal_set, scen))
        excess = best.cost + value(best.configurations[-1]) - start_value
        if goal_set.kind not in (GoalSetKind.PROGRESS, GoalSetKind.GOAL) or extra == 0 \
                or excess <= goal_set.excess_cells + ACCEPT_SLACK_CELLS:
            break
        extra -= 1   # worse than its goal set promised: try a less ambitious one too
    if found:
        chosen = min(found, key=lambda f: (revisits(f.trajectory) if revisits else 0,
                                           f.trajectory.cost
                                           + value(f.trajectory.configurations[-1])))
        return SearchOutcome(chosen.trajectory, chosen.goal_set, runs, sim, refused)
    if refused and not runs:
        widest = max(refused, key=lambda r: r.circuit_qubits or 0)
        raise SegmentStopError(ErrorCode.QUBIT_BUDGET, widest.message, Limit.QUBITS,
                               widest.circuit_qubits)
    return SearchOutcome(None, None, runs, sim, refused)


def route_ladder(depth: int, primitives: PrimitiveSet) -> list[tuple[float, float]]:
    """:data:`ROUTE_LADDER` in cells: (progress margin, largest excess)."""
    unit = depth * median_step_cells(primitives)
    return [(max(MIN_PROGRESS, f * unit), x) for f, x in ROUTE_LADDER]


def margins(depth: int, primitives: PrimitiveSet) -> list[float]:
    """The progress margins in cells, most ambitious first, the last one "any decrease"."""
    unit = depth * median_step_cells(primitives)
    return [max(MIN_PROGRESS, f * unit) for f in MARGIN_LADDER]


def orient_classes(primitives: PrimitiveSet, yaw: float, current: int) -> list[int]:
    """Classes closer to ``yaw`` than the current one."""
    now = primitives.heading_gap_rad(current, yaw)
    return [c for c in range(len(primitives.classes))
            if primitives.heading_gap_rad(c, yaw) < now - 1e-9]


__all__ = ["ACCEPT_SLACK_CELLS", "EXTRA_SEARCHES", "GoalSet", "MARGIN_LADDER", "ROUTE_LADDER",
           "SearchOutcome", "SegmentStopError", "Window", "config_goals", "make_window",
           "margins", "median_step_cells", "orient_classes", "register_formula_qubits",
           "route_ladder", "search_segment"]
