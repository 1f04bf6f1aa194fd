"""Where, if anywhere, Grover lattice planning would beat classical search in time.

The source paper argues the method "could outperform classical graph search if
b_avg > sqrt(b_max)": Grover searches the b_max^d code sequences in about
sqrt(b_max^d) oracle calls, a classical tree search expands about b_avg^d
states. That compares *queries*. Babbush et al. (PRX Quantum 2, 010103, 2021)
ask the question in *time*: a quadratic speedup pays only when the classical
side needs so many steps that its cheap steps add up to more than the quantum
side's few, slow, error-corrected ones. Per problem (:func:`evaluate`):

- N = b_max^d (b_max = 2^m codes per step), M counted from the lattice tables;
- b_avg: valid successors per state the classical lattice A* expanded
  (:func:`~qlattice_planner.classical.astar`), and the paper's condition;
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
taken afterwards in the study's own process, one point at a time, and say how.
The oracle is built from the states reachable within d steps
(:mod:`qlattice_planner.quantum.oracle`): that classical work, reported as
``oracle_states``, is itself of the order of a breadth-first search, which the
comparison leaves out in the quantum side's favour.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..classical.astar import astar, heuristic
from ..lattice import Configuration, Lattice
from ..quantum import fault_tolerant as ft
from ..quantum.grover import grover_iteration
from ..quantum.oracle import build_oracle
from ..quantum.oracle.machine import plain_machine, reachable
from ..quantum.resources import counted_circuit
from ..scenario import Goal, Scenario, config_dir, load_primitive_file
from ..tasks import Codec, EngineOptions, Task, TaskEngine
from .costs import ExpectedCalls, count_solutions

#: The reference primitive set (velocity classes low / high).
REFERENCE_PRIMITIVES = config_dir() / "primitives" / "paper_velocity.yaml"
#: Nav2's differential-drive lattice (16 headings), made for 5 cm cells.
NAV2_DIFF = config_dir() / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"
#: Progress a map segment's goal set asks for, in units of d x the longest step.
SEGMENT_MARGIN = 0.6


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


@dataclass(frozen=True)
class ClassicalTimes:
    """The two measured classical times of a point (seconds, this machine)."""

    astar_s_per_expansion: float
    check_s_per_guess: float
    repeats: int


@dataclass(frozen=True)
class AdvantageRow(PointCounts):
    """What one problem costs on each side, and who is faster: its :class:`PointCounts`
    and what the measured classical times make of them.

    Times are seconds. ``quantum_s`` = BBHT's expected calls x the fault-tolerant
    runtime of one Grover iteration; ``astar_s`` = A* expansions x the measured time
    per expansion; ``random_s`` = N / M x the measured time per classical check.
    ``break_even_s`` = ``quantum_s`` / A* expansions (Babbush et al.): the time per
    classical expansion at which A* and Grover take equally long.
    """

    paper_condition: bool
    astar_s_per_expansion: float
    check_s_per_guess: float
    quantum_s: float | None
    astar_s: float
    random_s: float | None
    break_even_s: float | None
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

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "sqrt_b_max": math.sqrt(self.b_max),
                "astar_speedup": self.astar_speedup, "random_speedup": self.random_speedup}


def _measure(fn, repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` runs."""
    times = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _check_time(scenario: Scenario, seed: int, guesses: int = 2000) -> float:
    """Median time of one classical check of a uniformly guessed code sequence."""
    rng = np.random.default_rng(seed)
    n_codes = 1 << scenario.bits_per_step
    seqs = rng.integers(0, n_codes, size=(guesses, scenario.depth))

    def check_all() -> None:
        for codes in seqs:
            scenario.is_solution(codes)
    return _measure(check_all, 3) / guesses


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
        1 << scenario.bits_per_step, search.mean_branching, oracle.num_qubits,
        int(counted_circuit(iteration).count_ops().get("cx", 0)), calls.bbht, calls.known_m,
        search.expansions, search.found, calls.random, oracle_states(scenario), runtime, phys,
        t_count, assumptions.to_dict() if ft.available() else {"estimator": "not installed"})


def classical_times(spec: ProblemSpec | Scenario, repeats: int = 5) -> ClassicalTimes:
    """Measure A*'s time per expansion and the time per check of a guessed sequence.

    Run in the study's own process, one point after another, never beside other work
    of the study: these are measurements of this machine, not functions of the inputs.
    """
    scenario, seed = _scenario_of(spec)
    h = heuristic(scenario)       # computed once, like a cost-to-go shared by searches
    _ = scenario.goal_mask
    expansions = astar(scenario, h=h).expansions
    per_expansion = _measure(lambda: astar(scenario, h=h), repeats) / max(1, expansions)
    return ClassicalTimes(per_expansion, _check_time(scenario, seed), repeats)


def combine(c: PointCounts, times: ClassicalTimes) -> AdvantageRow:
    """The row of a point from its counts and its measured classical times."""
    runtime = c.iteration_runtime_s
    quantum_s = None if runtime is None or c.bbht_calls is None else c.bbht_calls * runtime
    astar_s = c.astar_expansions * times.astar_s_per_expansion
    random_s = None if c.random_guesses is None else c.random_guesses * times.check_s_per_guess
    break_even = None if quantum_s is None else quantum_s / max(1, c.astar_expansions)
    return AdvantageRow(
        **asdict(c), paper_condition=c.b_avg > math.sqrt(c.b_max),
        astar_s_per_expansion=times.astar_s_per_expansion,
        check_s_per_guess=times.check_s_per_guess, quantum_s=quantum_s, astar_s=astar_s,
        random_s=random_s, break_even_s=break_even,
        timing=f"classical times measured here (Python, this machine): median of "
               f"{times.repeats} A* searches / expansions (its heuristic computed once "
               "beforehand, not timed), median of 3 x 2000 checks of guessed sequences")


def evaluate(spec: ProblemSpec | Scenario, assumptions: ft.Assumptions | None = None,
             repeats: int = 5) -> AdvantageRow:
    """One point of the curve (the module doc), in this process."""
    return combine(point_counts(spec, assumptions), classical_times(spec, repeats))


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

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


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
    astar: Crossover
    random: Crossover

    def to_dict(self) -> dict[str, Any]:
        return {"rows": [r.to_dict() for r in self.rows], "crossover_astar": self.astar.to_dict(),
                "crossover_random": self.random.to_dict()}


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
        rows.append(combine(c, classical_times(spec, repeats)))
    return AdvantageCurve(tuple(rows), crossover(rows, "astar"), crossover(rows, "random"))


def _label(spec: ProblemSpec | Scenario) -> str:
    return spec.label if isinstance(spec, ProblemSpec) else spec.name
