"""What a whole-map plan reports: per Grover run, per segment, per plan.

Each Grover run keeps the :class:`~qlattice_planner.results.Accounting` its planner
made; a segment and a plan combine those records (:attr:`SegmentReport.accounting`,
:attr:`MapPlanResult.accounting`), so every counter is computed once. The records are
written by :func:`~qlattice_planner.results.as_json` from their fields' export rules;
:meth:`MapPlanResult.to_dict`, the command line's JSON object of a plan, adds the values
derived over its segments (widths' maximum and median, counts by fidelity, totals).
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..results import (
    NOT_IN_JSON,
    OMIT_IF_NONE,
    Accounting,
    ErrorCode,
    Fidelity,
    Limit,
    as_json,
    json_key,
    json_meta,
    status_name,
)
from .kinds import GoalSetKind, PotentialKind
from .options import PlannerKind
from .smoother import SmoothingReport

#: A configuration as the reports write it: [x, y, class name] (the name None on
#: lattices of one class without headings).
ConfigurationList = list[int | str | None]
#: The accounting figures a run's JSON object carries (flattened into it).
RUN_KEYS = ("backend", "circuit_qubits", "oracle_cx", "simulated_qubits", "fidelity",
            "search_space", "iterations_used", "oracle_calls", "simulated_iterations", "attempts",
            "shots")
#: The accounting figures a segment's JSON object carries (flattened into it).
SEGMENT_KEYS = ("circuit_qubits", "oracle_cx", "simulated_qubits", "fidelities", "attempts",
                "oracle_calls", "simulated_iterations", "shots")


@dataclass(frozen=True)
class RunReport:
    """One Grover search of a segment (one goal set).

    ``goal_set`` is ``goal`` (the goal region), ``progress`` (configurations whose
    cost-to-go is lower by ``margin_cells``; with the adaptive policy a Grover adaptive
    search), ``orient`` (goal cells with a heading closer to the goal yaw) or ``hold``
    (among moving obstacles: ends no worse than here).
    ``accounting`` is what its planner ran; ``time_s`` its wall time.
    """

    goal_set: GoalSetKind
    margin_cells: float
    goal_configurations: int
    found: bool
    policy: str
    accounting: Accounting = field(metadata=json_meta(select=RUN_KEYS, flatten=True))
    time_s: float
    message: str = ""
    #: Grover adaptive search: cost + cost-to-go of the end after each improvement.
    cost_history: tuple[float, ...] = ()
    #: Why this backend ran (``auto``: the circuit width, or gate_level_max_seconds).
    backend_reason: str = ""


@dataclass(frozen=True)
class StepTiming:
    """A segment's absolute time among moving obstacles: the step it starts at (the steps
    of the segments before), its steps (waits included) and its code per step (0 = wait)."""

    first_step: int
    steps: int
    codes_per_step: tuple[int, ...]


@dataclass(frozen=True)
class SegmentReport:
    """One executed segment: where it started and ended, and every Grover run it took."""

    index: int
    start: ConfigurationList
    end: ConfigurationList
    codes: list[int] = field(metadata=json_key("primitives"))
    configurations: list[ConfigurationList]
    cost: float
    cost_to_go_start: float
    cost_to_go_end: float
    window: list[int]
    goal_set: GoalSetKind
    runs: tuple[RunReport, ...] = ()
    classical_time_s: float = 0.0
    simulation_time_s: float = 0.0
    #: The segment's poses [x, y, yaw] in metres (for pictures; not in the JSON).
    poses_m: list[list[float]] = field(default_factory=list, repr=False, metadata=NOT_IN_JSON)
    #: Among moving obstacles: the segment's absolute time (None otherwise).
    timing: StepTiming | None = field(default=None,
                                      metadata=json_meta(omit_if_none=True, flatten=True))
    #: Its runs' accounting combined (made with the report: never out of step with ``runs``).
    accounting: Accounting = field(init=False, metadata=json_meta(select=SEGMENT_KEYS,
                                                                  flatten=True))

    def __post_init__(self) -> None:
        object.__setattr__(self, "accounting", Accounting.combine(r.accounting for r in self.runs))


def _max_median(values: list[int]) -> dict[str, float]:
    if not values:
        return {"max": 0, "median": 0}
    return {"max": max(values), "median": statistics.median(values)}


@dataclass(frozen=True)
class Fallback:
    """A switch to the exact lattice cost-to-go (classical), and why."""

    segment: int
    time_s: float
    reason: str
    #: Segments discarded when the plan restarted from the start (None: no restart).
    restarted_from_start: int | None = field(default=None, metadata=OMIT_IF_NONE)


@dataclass(frozen=True)
class ReachabilityCheck:
    """The classical check before the first segment whether the goal region is
    reachable on the lattice at all."""

    time_s: float
    reachable: bool
    configurations: int


@dataclass(frozen=True)
class MapPlanTimes:
    """Where a plan's time went (s): the grid cost-to-go, the rest of the classical
    work, and the Grover planner (``simulation_s``); ``total_s`` is their sum."""

    cost_to_go_s: float = 0.0
    classical_s: float = 0.0
    simulation_s: float = 0.0
    total_s: float = 0.0


@dataclass(frozen=True)
class MapPlanResult:
    """Outcome of :func:`~qlattice_planner.mapplan.planner.plan_on_map`.

    Attributes
    ----------
    code : ErrorCode
        The request's answer: ``NONE`` (the goal region was reached), ``NO_VALID_PATH``
        (no segment makes progress, the message says why; or ``limit`` SEGMENTS:
        ``max_segments`` used up), ``TIMEOUT`` (``limit`` TIME, or ESTIMATED_TIME when a
        segment's estimate exceeded the time left), ``CANCELED``, ``QUBIT_BUDGET``
        (``limit`` QUBITS or MEMORY: a segment's circuit does not fit).
    limit : Limit or None
        The limit that ended the plan, if one did.
    reached : bool
        The last configuration lies in the goal region (position and heading).
    path : list of [x, y, yaw]
        Metres and radians in the map frame: the start pose first, then the
        primitives' own poses, the configuration reached last (see
        :mod:`.geometry`). On failure: the segments executed so far.
    length_m : float
    segments : tuple of SegmentReport
    times : MapPlanTimes
        ``simulation_s`` is the time inside the Grover planner (backend and oracle
        construction, simulation or emulation, the classical check of each measured
        sequence); ``classical_s`` is the rest (cost-to-go, goal sets, windows,
        tables, choosing).
    heuristic : PotentialKind
        ``grid`` or, after a fallback, ``lattice`` (see :mod:`.costtogo`).
    fallbacks : tuple of Fallback
        Each switch to the lattice cost-to-go.
    final_position_error_m, final_yaw_error_rad : float or None
    """

    code: ErrorCode
    limit: Limit | None = None
    reached: bool = False
    path: list[list[float]] = field(default_factory=list)
    length_m: float = 0.0
    segments: tuple[SegmentReport, ...] = ()
    start_configuration: ConfigurationList | None = None
    goal_cell: list[int] | None = None
    goal_classes: list[str] | None = None
    cost_to_go_start_m: float | None = None
    times: MapPlanTimes = MapPlanTimes()
    heuristic: PotentialKind = PotentialKind.GRID
    fallbacks: tuple[Fallback, ...] = ()
    final_position_error_m: float | None = None
    final_yaw_error_rad: float | None = None
    #: The circuit width a segment was refused for (QUBIT_BUDGET), if any.
    refused_circuit_qubits: int | None = None
    lattice_resolution_m: float = 0.0
    #: The grid cost-to-go h[y, x] in cells (for pictures and markers; not in the JSON).
    cost_to_go: np.ndarray | None = field(default=None, repr=False)
    depth: int = 0
    #: The backend asked for (``auto`` or a name); ``backends_run`` says what ran.
    backend: str = ""
    policy: str = ""
    message: str = ""
    warnings: tuple[str, ...] = ()
    #: Segments executed into a kinematic dead end, then dropped when the plan restarted
    #: from the start on the exact lattice cost-to-go (see ``fallbacks``).
    discarded_segments: tuple[SegmentReport, ...] = ()
    #: The classical reachability check before the first segment, when it ran.
    reachability_check: ReachabilityCheck | None = None
    #: Grover runs of segment searches that executed nothing (every goal set failed).
    unused_runs: tuple[RunReport, ...] = ()
    #: Which planner made the path: the Grover segments or the classical lattice A*.
    planner: PlannerKind = PlannerKind.GROVER
    #: Lattice A*: states expanded (None for the Grover planner).
    expansions: int | None = None
    #: Lattice A*: the cost of its primitive sequence (cells); the Grover planner's is
    #: :attr:`cost`.
    path_cost: float | None = None
    #: The smoother's report (None when the path was not smoothed).
    smoothing: SmoothingReport | None = None
    #: Classical inputs of the plan beyond the grid cost-to-go (final approach, ...).
    classical_inputs: tuple[str, ...] = ()
    #: The planned time of every path pose (s from the plan start: step x step_duration_s,
    #: intermediate poses interpolated); empty when the path has no step timing.
    path_times_s: tuple[float, ...] = ()
    #: Moving obstacles planned among (their number) and the steps the path takes.
    moving_obstacles: int = 0
    path_steps: int = 0
    step_duration_s: float = 1.0

    @property
    def accounting(self) -> Accounting:
        """Every Grover run of the plan: segments, discarded segments and searches
        that found none."""
        return Accounting.combine([s.accounting for s in self.segments + self.discarded_segments]
                                  + [r.accounting for r in self.unused_runs])

    @property
    def status_name(self) -> str:
        """The output's ``status`` word (``FOUND``, ``MAX_SEGMENTS``, ``TIMEOUT``, ...)."""
        return status_name(self.code, self.limit)

    @property
    def segments_by_fidelity(self) -> dict[str, int]:
        """Executed segments per fidelity of their Grover runs: ``gate-level``,
        ``emulated``, or ``mixed`` (runs of both, e.g. ``auto`` falling back)."""
        out = {f.value: 0 for f in Fidelity}
        for s in self.segments:
            kinds = s.accounting.fidelities
            key = kinds[0].value if len(kinds) == 1 else "mixed" if kinds else None
            if key is not None:
                out[key] = out.get(key, 0) + 1
        return out

    @property
    def planning_time_s(self) -> float:
        """``times.total_s``: the name every planner's result answers (PlanResult,
        JobResult, the CommonRoad result), read alike by the benchmarks."""
        return self.times.total_s

    @property
    def simulation_time_s(self) -> float:
        """``times.simulation_s`` (the name of the Grover planner's own time everywhere)."""
        return self.times.simulation_s

    @property
    def classical_time_s(self) -> float:
        """``times.classical_s`` (the name of the classical time everywhere)."""
        return self.times.classical_s

    @property
    def cost(self) -> float:
        """Cost of the executed primitives (cells): the sum of the segments' costs, or the
        lattice A*'s path cost."""
        if self.path_cost is not None:
            return self.path_cost
        return sum(s.cost for s in self.segments)

    def to_dict(self) -> dict[str, Any]:
        """The command line's JSON object of this plan."""
        acc = self.accounting
        return {
            "planner": self.planner.value,
            "status": self.status_name, "reached": self.reached, "path": self.path,
            "length_m": self.length_m, "message": self.message, "warnings": list(self.warnings),
            "backend": acc.backend or self.backend, "backend_requested": self.backend,
            "policy": self.policy, "depth": self.depth,
            "lattice_resolution_m": self.lattice_resolution_m,
            "start_configuration": self.start_configuration, "goal_cell": self.goal_cell,
            "goal_classes": self.goal_classes, "cost_to_go_start_m": self.cost_to_go_start_m,
            "final_position_error_m": self.final_position_error_m,
            "final_yaw_error_rad": self.final_yaw_error_rad,
            "num_segments": len(self.segments),
            "num_discarded_segments": len(self.discarded_segments),
            "reachability_check": as_json(self.reachability_check),
            "unused_runs": as_json(self.unused_runs),
            "refused_circuit_qubits": self.refused_circuit_qubits,
            "circuit_qubits": _max_median([s.accounting.circuit_qubits for s in self.segments]),
            "simulated_qubits": _max_median([s.accounting.simulated_qubits for s in self.segments]),
            "fidelity": [f.value for f in acc.fidelities],
            "backends_run": list(acc.backends),
            "oracle_calls_by_fidelity": acc.calls_by_fidelity,
            "segments_by_fidelity": self.segments_by_fidelity,
            "grover_runs": acc.attempts, "oracle_calls": acc.oracle_calls,
            "simulated_iterations": acc.simulated_iterations,
            "shots": acc.shots, "heuristic": self.heuristic,
            "fallbacks": as_json(self.fallbacks),
            "cost": self.cost, "expansions": self.expansions,
            "smoothing": as_json(self.smoothing),
            "classical_inputs": list(self.classical_inputs),
            "time": as_json(self.times),
            "segments": as_json(self.segments),
            **({"moving_obstacles": self.moving_obstacles, "step_duration_s": self.step_duration_s,
                "path_steps": self.path_steps, "duration_s": self.path_steps * self.step_duration_s,
                "path_times_s": list(self.path_times_s)} if self.moving_obstacles else {}),
        }
