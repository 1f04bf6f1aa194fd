"""What a :func:`~qlattice_planner.mapplan.planner.plan_on_map` request plans from, and what
changes as it plans.

The segment loop (:mod:`qlattice_planner.mapplan.planner`) reads two records:

- :class:`PlanInputs` (frozen): the request and the facts found once before the first
  segment (goal region, start configuration, the grid cost-to-go's time, the successor
  table, the reachability check), and the :class:`StopToken` that every search polls;
- :class:`PlanState`: what each segment changes (the current configuration, the
  potential in use, the executed steps and segment reports, the counters), every field
  set by its constructor.

Each step is a function of the two that updates the state and returns how the plan
ended, or None to go on (:class:`PlanEnd`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..classical.lattice_astar import SuccessorTable
from ..lattice import Configuration, MotionPrimitive, PrimitiveSet
from ..maps.lattice_builder import LatticeGrid
from ..params import ResolutionPolicy
from ..planning import IterationPolicy, PlannerConfig
from ..results import ErrorCode, Limit
from .goals import GoalRegion, cell_of, goal_region
from .options import MapPlanError, MapPlanOptions, Pose2D, ProgressInfo
from .potential import Potential
from .report import ConfigurationList, Fallback, ReachabilityCheck, RunReport, SegmentReport


@dataclass(frozen=True)
class PlanEnd:
    """How the segment loop ended: the answer's code, its message, the limit reached."""

    code: ErrorCode
    message: str
    limit: Limit | None = None


def no_path(message: str) -> PlanEnd:
    """The NO_VALID_PATH end with its reason."""
    return PlanEnd(ErrorCode.NO_VALID_PATH, message)


@dataclass(frozen=True)
class StopToken:
    """A request's cancel callback and deadline (``time.perf_counter`` seconds)."""

    should_cancel: Callable[[], bool] | None
    deadline: float | None

    def canceled(self) -> bool:
        return self.should_cancel is not None and bool(self.should_cancel())

    def expired(self) -> bool:
        return self.deadline is not None and time.perf_counter() > self.deadline

    def requested(self) -> bool:
        """A cancel or the deadline (polled inside the cost-to-go search and the smoother)."""
        return self.canceled() or self.expired()

    def seconds_left(self) -> float:
        """Seconds to the deadline (inf without one, never below 0)."""
        if self.deadline is None:
            return math.inf
        return max(0.0, self.deadline - time.perf_counter())


def configuration_list(primitives: PrimitiveSet, conf: Configuration) -> ConfigurationList:
    """``conf`` as the reports write it (:data:`ConfigurationList`)."""
    name = primitives.classes[conf.c] if primitives.has_headings or len(primitives.classes) > 1 \
        else None
    return [conf.x, conf.y, name]


@dataclass(frozen=True)
class CheckedRequest:
    """What the checks every map planner makes first found: the start cell, the goal
    region and the notes (a resolution mismatch, an ignored goal yaw)."""

    start_cell: tuple[int, int]
    region: GoalRegion
    warnings: tuple[str, ...]


def check_request(grid: LatticeGrid, start: Pose2D, goal: Pose2D,
                  options: MapPlanOptions) -> CheckedRequest:
    """The request's start cell and goal region, checked.

    Raises
    ------
    MapPlanError
        INVALID_PARAMETER for primitives made for another resolution under
        ``resolution_policy: refuse``; the pose errors of :func:`~.goals.cell_of` and
        :func:`~.goals.goal_region`; START_OCCUPIED.
    """
    prims, warnings = options.primitives, []
    note = prims.resolution_mismatch(grid.lattice_resolution_m)
    if note:
        if options.resolution_policy is ResolutionPolicy.REFUSE:
            raise MapPlanError(ErrorCode.INVALID_PARAMETER,
                               note + "; refused (resolution_policy: refuse)")
        warnings.append(note)
    sx, sy = cell_of(grid, start, "start")
    if grid.occupied[sy, sx]:
        raise MapPlanError(ErrorCode.START_OCCUPIED, f"start ({start.x_m:.3f}, "
                           f"{start.y_m:.3f}) m lies in occupied lattice cell ({sx}, {sy})")
    region = goal_region(grid, prims, goal, options.goal_tolerance_m,
                         options.goal_yaw_tolerance_rad)
    if goal.yaw_rad is not None and not prims.has_headings:
        warnings.append("goal yaw ignored: the primitives have no heading classes")
    return CheckedRequest((sx, sy), region, tuple(warnings))


@dataclass(frozen=True)
class PlanInputs:
    """One request and what was found once before its first segment.

    Attributes
    ----------
    grid, start, goal, options
        The request (``options.primitives`` on ``grid``'s lattice).
    stop : StopToken
        The request's cancel and deadline.
    progress : callable or None
        Called with a :class:`~.options.ProgressInfo` after each segment that progressed.
    t0 : float
        ``time.perf_counter()`` when the request began.
    origin : Configuration
        The start cell and the start class.
    region : GoalRegion
    h0 : float
        The grid cost-to-go at the start (cells; inf when the goal is not connected).
    table : SuccessorTable
        The grid's successor table (windows and reach).
    cost_to_go_time_s : float
        Time of the grid cost-to-go (classical).
    reachability : ReachabilityCheck or None
        The classical reachability check, where it ran.
    """

    grid: LatticeGrid
    start: Pose2D
    goal: Pose2D
    options: MapPlanOptions
    stop: StopToken
    progress: Callable[[ProgressInfo], None] | None
    t0: float
    origin: Configuration
    region: GoalRegion
    h0: float
    table: SuccessorTable
    cost_to_go_time_s: float
    reachability: ReachabilityCheck | None

    @property
    def primitives(self) -> PrimitiveSet:
        """The primitives searched with (a footprint polygon's swept cells on this lattice)."""
        return self.options.primitives_on(self.grid.lattice_resolution_m)

    @property
    def config(self) -> PlannerConfig:
        return self.options.config

    @property
    def resolution_m(self) -> float:
        return self.grid.lattice_resolution_m

    @property
    def adaptive(self) -> bool:
        return self.config.policy is IterationPolicy.ADAPTIVE

    def conf(self, conf: Configuration) -> ConfigurationList:
        """``conf`` as the reports write it."""
        return configuration_list(self.primitives, conf)


@dataclass(frozen=True)
class FinalApproach:
    """The exact cost-to-go adopted near the goal: where it came from, its radius, its time."""

    source: str
    radius_m: float
    time_s: float


#: One executed primitive step: the configuration it starts at and its primitive.
Step = tuple[Configuration, MotionPrimitive]


@dataclass
class PlanState:
    """What the segments change, from the start configuration to the plan's end.

    Attributes
    ----------
    cur : Configuration
        Where the next segment starts.
    potential : Potential
        The cost-to-go the segments descend (grid, final approach or lattice).
    visited : set of Configuration
        Segment ends of the current descent (a new potential starts afresh).
    exact_h : ndarray or None
        The exact lattice cost-to-go, once computed (reachability check or fallback).
    warnings, fallbacks
        Notes and switches to the lattice cost-to-go, in order.
    segments, discarded, unused_runs
        Executed segments; those dropped by a restart; runs of searches that found none.
    steps : list of Step
        Every executed primitive step.
    timed : list of Step
        Every executed step with waits (null primitives): its length is the absolute step
        the next segment starts at.
    holds : int
        Consecutive "hold" segments (waiting for moving obstacles).
    simulation_time_s : float
        Time inside the Grover planner so far.
    refused_circuit_qubits : int or None
        The circuit width a segment was refused for (QUBIT_BUDGET).
    approach_tried : bool
        The final approach was considered (it is tried once).
    approach : FinalApproach or None
        The final approach, once adopted.
    """

    cur: Configuration
    potential: Potential
    exact_h: np.ndarray | None = None
    warnings: list[str] = field(default_factory=list)
    fallbacks: list[Fallback] = field(default_factory=list)
    visited: set[Configuration] = field(default_factory=set)
    segments: list[SegmentReport] = field(default_factory=list)
    discarded: list[SegmentReport] = field(default_factory=list)
    unused_runs: list[RunReport] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    timed: list[Step] = field(default_factory=list)
    holds: int = 0
    simulation_time_s: float = 0.0
    refused_circuit_qubits: int | None = None
    approach_tried: bool = False
    approach: FinalApproach | None = None

    @property
    def steps_done(self) -> int:
        """The absolute step index the next segment starts at (waits included)."""
        return len(self.timed)

    def descend_afresh(self) -> None:
        """A new potential: its descent starts at the current configuration (never loops)."""
        self.visited = {self.cur}
