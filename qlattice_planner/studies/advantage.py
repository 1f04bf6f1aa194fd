"""Where, if anywhere, Grover lattice planning would beat classical search in time.

The source paper argues the method "could outperform classical graph search if
b_avg > sqrt(b_max)": Grover searches the b_max^d code sequences in about
sqrt(b_max^d) oracle calls, a classical tree search expands about b_avg^d
states. That compares *queries*. Babbush et al. (PRX Quantum 2, 010103, 2021)
ask the question in *time*: a quadratic speedup pays only when the classical
side needs so many steps that its cheap steps add up to more than the quantum
side's few, slow, error-corrected ones. Per problem (:func:`evaluate`):

- N = (2^m)^d code sequences of the search register (2^m codes per step), M counted
  from the lattice tables;
- b_max as the paper defines it: the most primitives leaving a configuration (the
  largest class's primitive count, the null code not counted); b_avg: valid
  successors per state the classical lattice A* expanded
  (:func:`~qlattice_planner.classical.astar`, non-null codes too), and the paper's
  condition b_avg > sqrt(b_max);
- expected oracle calls: BBHT (M unknown) and T(M) repeated (M known), exact;
- classical work: A* expansions, and N / M guesses of random sampling;
- the fault-tolerant runtime of one Grover iteration (oracle and diffuser,
  Microsoft's resource estimator, :mod:`qlattice_planner.quantum.fault_tolerant`)
  and our measured A* time per expansion and time per classical check of a
  guessed sequence;
- the break-even time per classical expansion (Babbush et al.'s comparison):
  expected calls x time per call / A* expansions. A classical expansion faster
  than that wins; the ratio says by how much.

Every point's counts and fault-tolerant estimate are a pure function of its
:class:`ProblemSpec` (and the seed in it): independent tasks (:mod:`qlattice_planner.tasks`,
any worker count, checkpointed). The two classical times are measurements: they are
taken afterwards in the study's own process, one point at a time, in rounds (one timed
A* search and one timed batch of checks each) repeated until both verdicts have held
for :data:`STABLE_ROUNDS` rounds (:func:`classical_times`); each says its median and
interquartile range, and a verdict names a winner only when the quantum time lies
outside the classical interquartile range (:class:`Verdict`).
The oracle is built from the states reachable within d steps
(:mod:`qlattice_planner.quantum.oracle`): that classical work, reported as
``oracle_states``, is itself of the order of a breadth-first search, which the
comparison leaves out in the quantum side's favour.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..classical.astar import astar, heuristic
from ..lattice import Configuration, Lattice
from ..quantum import fault_tolerant as ft
from ..quantum.grover import grover_iteration
from ..quantum.oracle import build_oracle
from ..quantum.oracle.machine import plain_machine, reachable
from ..quantum.resources import counted_circuit
from ..results import as_json, json_key
from ..scenario import Goal, Scenario, config_dir, load_primitive_file
from ..tasks import Codec, EngineOptions, Task, TaskEngine
from .costs import ExpectedCalls, count_solutions

#: The reference primitive set (velocity classes low / high).
REFERENCE_PRIMITIVES = config_dir() / "primitives" / "paper_velocity.yaml"
#: Nav2's differential-drive lattice (16 headings), made for 5 cm cells.
NAV2_DIFF = config_dir() / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"
#: Progress a map segment's goal set asks for, in units of d x the longest step.
SEGMENT_MARGIN = 0.6
#: Timing rounds in a row whose verdicts must agree before the classical timing stops.
STABLE_ROUNDS = 3
#: Guessed sequences checked per timing round.
CHECK_GUESSES = 2000


def map_segment(map_path: Path, start_xy_yaw: tuple[float, float, float | None],
                goal_xy: tuple[float, float], depth: int, resolution_m: float = 0.05,
                robot_radius_m: float = 0.0, primitives_file: Path = NAV2_DIFF) -> Scenario:
    """The first receding-horizon segment of a plan on a map, as the map planner builds
    it: the window the primitives can reach from the start in ``depth`` steps, the goal
    cell if it lies there, else every free window cell whose straight-line distance to
    the goal is shorter than the start's by :data:`SEGMENT_MARGIN` x d x the longest
    step (any class). Start and goal in metres in the map frame; the start class is the
    heading nearest the yaw (class 0 without headings or yaw)."""
    from ..maps import load_map_yaml, load_movingai_map, map_to_occupied
    from ..maps.lattice_builder import reach_box, window
    path = Path(map_path)
    data = load_movingai_map(path) if path.suffix == ".map" else load_map_yaml(path)
    grid = map_to_occupied(data, resolution_m, robot_radius_m=robot_radius_m)
    prims = load_primitive_file(primitives_file)
    start, goal = grid.world_to_cell(*start_xy_yaw[:2]), grid.world_to_cell(*goal_xy)
    if start is None or goal is None:
        raise ValueError(f"{'start' if start is None else 'goal'} lies outside the map "
                         f"{path.name}")
    if grid.occupied[start[1], start[0]]:
        raise ValueError(f"the start cell {start} of {path.name} is occupied")
    yaw = start_xy_yaw[2]
    cls = (prims.nearest_heading_class(yaw) if yaw is not None else None) or 0
    step = prims.max_step_cells
    x0, y0, x1, y1 = reach_box(grid, start, depth, step)
    sub, (ox, oy) = window(grid, [(x0, y0), (x1, y1)], x1 - x0 + 1, y1 - y0 + 1)
    gx, gy = goal[0] - ox, goal[1] - oy
    if 0 <= gx < sub.width and 0 <= gy < sub.height and not sub.occupied[gy, gx]:
        goals: tuple[Goal, ...] = (Goal(gx, gy),)
    else:
        limit = math.dist(start, goal) - SEGMENT_MARGIN * depth * step
        goals = tuple(Goal(x, y) for y in range(sub.height) for x in range(sub.width)
                      if not sub.occupied[y, x] and math.dist((x + ox, y + oy), goal) <= limit)
    return Scenario(Lattice(sub.width, sub.height, prims.classes), prims,
                    Configuration(start[0] - ox, start[1] - oy, cls), goals, depth, sub.occupied,
                    f"{path.parent.name} segment d{depth}")


@dataclass(frozen=True)
class ProblemSpec:
    """One point: a lattice problem, fully determined by these fields.

    A ``width`` x ``height`` lattice with the primitives of ``primitives_file``,
    obstacles drawn with probability ``obstacle_density`` per cell (``seed``), the
    start at the middle of the bottom row in the first class, the goal cell at the
    end of a random valid ``depth``-step trajectory from it (non-null codes; any
    class), so M >= 1.
    """

    width: int
    height: int
    depth: int
    obstacle_density: float = 0.0
    seed: int = 0
    primitives_file: str = str(REFERENCE_PRIMITIVES)

    @property
    def label(self) -> str:
        return (f"{self.width}x{self.height} d{self.depth} rho{self.obstacle_density:g} "
                f"s{self.seed}")

    def scenario(self) -> Scenario:
        prims = load_primitive_file(Path(self.primitives_file))
        rng = np.random.default_rng(self.seed)
        lattice = Lattice(self.width, self.height, prims.classes)
        start = Configuration(self.width // 2, 0, 0)
        occupied = rng.random((self.height, self.width)) < self.obstacle_density
        occupied[start.y, start.x] = False
        base = Scenario(lattice, prims, start, (Goal(start.x, start.y),), self.depth, occupied,
                        self.label)
        goal = _random_end(base, rng)
        return base.with_changes(goals=(Goal(goal.x, goal.y),))


def _random_end(scenario: Scenario, rng: np.random.Generator) -> Configuration:
    """The end of a random walk of d valid non-null primitives (shorter where it gets
    stuck), from the start."""
    tab = scenario.tables
    s = scenario.start_index
    for _ in range(scenario.depth):
        codes = [c for c in range(1, tab.num_codes) if tab.valid[c, s]]
        if not codes:
            break
        s = int(tab.next[int(rng.choice(codes)), s])
    return scenario.lattice.configuration(s)


@dataclass(frozen=True)
class PointCounts:
    """What one problem costs in calls, gates and fault-tolerant time: a pure function of
    the problem and the assumptions (the expensive part of a point, run as a task)."""

    label: str
    width: int
    height: int
    depth: int
    search_space: int
    num_solutions: int
    b_max: int
    codes_per_step: int
    b_avg: float
    circuit_qubits: int
    iteration_cx: int
    bbht_calls: float | None
    known_m_calls: float | None
    astar_expansions: int
    astar_found: bool
    random_guesses: float | None
    oracle_states: int
    iteration_runtime_s: float | None
    physical_qubits: int | None
    t_count_per_iteration: int | None
    assumptions: dict[str, Any]


class Verdict(str, Enum):
    """Who is faster at a point, against one classical method."""

    QUANTUM = "Grover faster"            #: the quantum time below the classical IQR
    CLASSICAL = "classical faster"       #: the quantum time above the classical IQR
    NO_CLEAR_WINNER = "no clear winner"  #: the quantum time inside the classical IQR
    NOT_ESTIMATED = "not estimated"      #: no fault-tolerant estimate (or no classical time)

    @staticmethod
    def of(quantum_s: float | None, classical: Spread | None) -> Verdict:
        """The verdict of a quantum time against a classical time's spread."""
        if quantum_s is None or classical is None:
            return Verdict.NOT_ESTIMATED
        if quantum_s < classical.q1:
            return Verdict.QUANTUM
        if quantum_s > classical.q3:
            return Verdict.CLASSICAL
        return Verdict.NO_CLEAR_WINNER


@dataclass(frozen=True)
class Spread:
    """Median and interquartile range (first and third quartile) of repeated timings."""

    median: float
    q1: float
    q3: float

    @staticmethod
    def of(samples: Sequence[float]) -> Spread:
        if len(samples) < 2:
            return Spread(samples[0], samples[0], samples[0])
        q1, median, q3 = statistics.quantiles(samples, n=4, method="inclusive")
        return Spread(median, q1, q3)

    def times(self, factor: float) -> Spread:
        """This spread of a time per unit as the spread of ``factor`` units."""
        return Spread(self.median * factor, self.q1 * factor, self.q3 * factor)


@dataclass(frozen=True)
class ClassicalTimes:
    """The two measured classical times of a point (seconds, this machine): one sample
    per timing round."""

    astar_s_per_expansion: tuple[float, ...]
    check_s_per_guess: tuple[float, ...]

    @property
    def rounds(self) -> int:
        return len(self.astar_s_per_expansion)


@dataclass(frozen=True)
class AdvantageRow(PointCounts):
    """What one problem costs on each side, and who is faster: its :class:`PointCounts`
    and what the measured classical times make of them.

    Times are seconds. ``quantum_s`` = BBHT's expected calls x the fault-tolerant
    runtime of one Grover iteration; ``astar_s`` = A* expansions x the median measured
    time per expansion; ``random_s`` = N / M x the median measured time per classical
    check; ``*_spread_s``: their median and interquartile range over the
    ``timing_rounds``. ``break_even_s`` = ``quantum_s`` / A* expansions (Babbush et
    al.): the time per classical expansion at which A* and Grover take equally long.
    ``verdict_*``: who is faster, named only when ``quantum_s`` lies outside the
    classical interquartile range.
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "sqrt_b_max": "sqrt_b_max", "astar_speedup": "astar_speedup",
        "random_speedup": "random_speedup"}

    paper_condition: bool
    astar_s_per_expansion: float
    check_s_per_guess: float
    quantum_s: float | None
    astar_s: float
    random_s: float | None
    break_even_s: float | None
    astar_spread_s: Spread
    random_spread_s: Spread | None
    verdict_astar: Verdict
    verdict_random: Verdict
    timing_rounds: int
    timing: str

    @property
    def astar_speedup(self) -> float | None:
        """How many times faster A* is than the quantum search (< 1: quantum faster)."""
        if self.quantum_s is None or self.astar_s <= 0:
            return None
        return self.quantum_s / self.astar_s

    @property
    def random_speedup(self) -> float | None:
        if self.quantum_s is None or not self.random_s:
            return None
        return self.quantum_s / self.random_s

    @property
    def sqrt_b_max(self) -> float:
        """The paper's condition's right-hand side."""
        return math.sqrt(self.b_max)


def _seconds(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _guess_checker(scenario: Scenario, seed: int) -> Callable[[], object]:
    """One batch of :data:`CHECK_GUESSES` classical checks of uniformly guessed code
    sequences."""
    rng = np.random.default_rng(seed)
    n_codes = 1 << scenario.bits_per_step
    seqs = rng.integers(0, n_codes, size=(CHECK_GUESSES, scenario.depth))

    def check_all() -> None:
        for codes in seqs:
            scenario.is_solution(codes)
    return check_all


def oracle_states(scenario: Scenario) -> int:
    """States the oracle's synthesis walks: those reachable before each step."""
    return int(sum(len(r) for r in reachable(plain_machine(scenario), scenario.depth)))


def _scenario_of(spec: ProblemSpec | Scenario) -> tuple[Scenario, int]:
    if isinstance(spec, ProblemSpec):
        return spec.scenario(), spec.seed
    return spec, 0


def point_counts(spec: ProblemSpec | Scenario,
                 assumptions: ft.Assumptions | None = None) -> PointCounts:
    """The task of one point: counts, widths, expected calls, the fault-tolerant estimate
    of one Grover iteration. A :class:`Scenario` may be given directly (a map segment)."""
    scenario, _ = _scenario_of(spec)
    assumptions = assumptions or ft.Assumptions()
    m = count_solutions(scenario)
    n = scenario.search_space
    calls = ExpectedCalls.of(m, n, "M counted from the lattice tables")
    search = astar(scenario, h=heuristic(scenario))
    oracle = build_oracle(scenario)
    iteration = grover_iteration(oracle)
    runtime = phys = t_count = None
    if ft.available():
        est = ft.estimate_circuit(iteration, assumptions, "one Grover iteration")
        runtime, phys, t_count = est.runtime_s, est.physical_qubits, est.t_count
    label = spec.label if isinstance(spec, ProblemSpec) else scenario.name
    return PointCounts(
        label, scenario.lattice.width, scenario.lattice.height, scenario.depth, n, m,
        max(len(p) for p in scenario.primitives.by_class), 1 << scenario.bits_per_step,
        search.mean_branching, oracle.num_qubits,
        int(counted_circuit(iteration).count_ops().get("cx", 0)), calls.bbht, calls.known_m,
        search.expansions, search.found, calls.random, oracle_states(scenario), runtime, phys,
        t_count, as_json(assumptions) if ft.available() else {"estimator": "not installed"})


def classical_times(spec: ProblemSpec | Scenario, counts: PointCounts, repeats: int = 5,
                    max_repeats: int | None = None) -> ClassicalTimes:
    """Measure A*'s time per expansion and the time per check of a guessed sequence, in
    rounds: at least ``repeats``, then more until the verdicts against A* and random
    sampling (:func:`combine`) have been the same for :data:`STABLE_ROUNDS` rounds in a
    row, at most ``max_repeats`` (default 4 x ``repeats``, at least 20).

    Run in the study's own process, one point after another, never beside other work
    of the study: these are measurements of this machine, not functions of the inputs.
    """
    scenario, seed = _scenario_of(spec)
    h = heuristic(scenario)       # computed once, like a cost-to-go shared by searches
    _ = scenario.goal_mask
    expansions = max(1, astar(scenario, h=h).expansions)
    check = _guess_checker(scenario, seed)
    limit = max(repeats, max_repeats if max_repeats is not None else max(20, 4 * repeats))
    per_expansion: list[float] = []
    per_guess: list[float] = []
    verdicts: list[tuple[Verdict, Verdict]] = []
    while len(per_expansion) < limit:
        per_expansion.append(_seconds(lambda: astar(scenario, h=h)) / expansions)
        per_guess.append(_seconds(check) / CHECK_GUESSES)
        times = ClassicalTimes(tuple(per_expansion), tuple(per_guess))
        row = combine(counts, times)
        verdicts.append((row.verdict_astar, row.verdict_random))
        recent = verdicts[-STABLE_ROUNDS:]
        if len(verdicts) >= repeats and len(recent) == STABLE_ROUNDS and len(set(recent)) == 1:
            break
    return ClassicalTimes(tuple(per_expansion), tuple(per_guess))


def combine(c: PointCounts, times: ClassicalTimes) -> AdvantageRow:
    """The row of a point from its counts and its measured classical times."""
    runtime = c.iteration_runtime_s
    quantum_s = None if runtime is None or c.bbht_calls is None else c.bbht_calls * runtime
    astar_spread = Spread.of(times.astar_s_per_expansion).times(c.astar_expansions)
    check = Spread.of(times.check_s_per_guess)
    random_spread = None if c.random_guesses is None else check.times(c.random_guesses)
    break_even = None if quantum_s is None else quantum_s / max(1, c.astar_expansions)
    return AdvantageRow(
        **asdict(c), paper_condition=c.b_avg > math.sqrt(c.b_max),
        astar_s_per_expansion=Spread.of(times.astar_s_per_expansion).median,
        check_s_per_guess=check.median, quantum_s=quantum_s, astar_s=astar_spread.median,
        random_s=None if random_spread is None else random_spread.median,
        break_even_s=break_even, astar_spread_s=astar_spread, random_spread_s=random_spread,
        verdict_astar=Verdict.of(quantum_s, astar_spread),
        verdict_random=Verdict.of(quantum_s, random_spread), timing_rounds=times.rounds,
        timing=f"classical times measured here (Python, this machine) in {times.rounds} "
               f"rounds of one A* search (its heuristic computed once beforehand, not timed) "
               f"and {CHECK_GUESSES} checks of guessed sequences, until both verdicts held "
               f"{STABLE_ROUNDS} rounds in a row; median and interquartile range over the "
               "rounds, a winner named only outside that range")


def evaluate(spec: ProblemSpec | Scenario, assumptions: ft.Assumptions | None = None,
             repeats: int = 5) -> AdvantageRow:
    """One point of the curve (the module doc), in this process."""
    counts = point_counts(spec, assumptions)
    return combine(counts, classical_times(spec, counts, repeats))


#: How a point's counts go into a checkpoint and come back exactly.
COUNTS_CODEC: Codec[PointCounts] = Codec(encode=asdict, decode=lambda d: PointCounts(**d))


def default_specs(depths: Sequence[int] = (2, 3, 4, 5, 6, 7, 8),
                  sizes: Sequence[tuple[int, int]] = ((4, 8), (8, 16), (16, 32)),
                  obstacle_density: float = 0.15, seed: int = 0) -> list[ProblemSpec]:
    """The curve: growing lattices and depths with the reference primitives."""
    return [ProblemSpec(w, h, d, obstacle_density, seed) for w, h in sizes for d in depths]


@dataclass(frozen=True)
class Crossover:
    """Where the quantum search time falls below a classical one, if anywhere.

    ``measured``: the first evaluated point (smallest N) where it does (None: none
    does). ``extrapolated_n``: where straight lines through log(time) against
    log(N) of the evaluated points would cross (None: the lines do not meet
    beyond the data, or too few points); an extrapolation, not a measurement.
    """

    against: str
    measured: str | None
    extrapolated_n: float | None
    slopes: tuple[float, float] | None


def crossover(rows: Sequence[AdvantageRow], against: str) -> Crossover:
    """:class:`Crossover` of the quantum search against ``astar`` or ``random``."""
    pts: list[tuple[int, float, float, str]] = []
    for r in rows:
        classical = r.astar_s if against == "astar" else r.random_s
        if r.quantum_s is not None and classical:
            pts.append((r.search_space, r.quantum_s, classical, r.label))
    pts.sort()
    measured = next((label for _, q, c, label in pts if q < c), None)
    if len({p[0] for p in pts}) < 2:
        return Crossover(against, measured, None, None)
    x = np.log([p[0] for p in pts])
    yq = np.log([p[1] for p in pts])
    yc = np.log([p[2] for p in pts])
    sq, iq = np.polyfit(x, yq, 1)
    sc, ic = np.polyfit(x, yc, 1)
    extrapolated = None
    if sc > sq:  # the classical line is steeper: they meet at some N
        lx = (iq - ic) / (sc - sq)
        if lx > x.max():
            extrapolated = float(math.exp(min(lx, 700.0)))
    return Crossover(against, measured, extrapolated, (float(sq), float(sc)))


@dataclass(frozen=True)
class AdvantageCurve:
    """Every evaluated point and the crossovers against A* and random sampling."""

    rows: tuple[AdvantageRow, ...]
    astar: Crossover = field(metadata=json_key("crossover_astar"))
    random: Crossover = field(metadata=json_key("crossover_random"))


def advantage_curve(specs: Sequence[ProblemSpec | Scenario],
                    assumptions: ft.Assumptions | None = None, repeats: int = 5,
                    progress=None, engine: TaskEngine | None = None) -> AdvantageCurve:
    """Every point: its counts as independent tasks of ``engine`` (None: in this process),
    then its classical times measured here, one point after another (so parallel
    workers never disturb a measurement)."""
    tasks = [Task(f"{i:03d} {_label(s)}", point_counts, (s, assumptions))
             for i, s in enumerate(specs)]
    own = engine or TaskEngine(EngineOptions(workers=1))
    try:
        counts = own.run(tasks, COUNTS_CODEC)
    finally:
        if engine is None:
            own.close()
    rows = []
    for spec, c in zip(specs, counts):
        if progress is not None:
            progress(_label(spec))
        rows.append(combine(c, classical_times(spec, c, repeats)))
    return AdvantageCurve(tuple(rows), crossover(rows, "astar"), crossover(rows, "random"))


def _label(spec: ProblemSpec | Scenario) -> str:
    return spec.label if isinstance(spec, ProblemSpec) else spec.name
