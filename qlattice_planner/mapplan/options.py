"""What a whole-map plan is asked for: poses in metres, options, progress reports, errors."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar

from ..lattice import PrimitiveSet
from ..params import check, default
from ..planning import PlannerConfig
from ..results import ErrorCode, PlanningError


@dataclass(frozen=True)
class Pose2D:
    """A pose in the map frame: position in metres, yaw in radians (None: not given)."""

    x_m: float
    y_m: float
    yaw_rad: float | None = None

    def __post_init__(self) -> None:
        values = (self.x_m, self.y_m) + (() if self.yaw_rad is None else (self.yaw_rad,))
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            raise MapPlanError(ErrorCode.INVALID_POSE, f"pose must hold finite numbers, got {self}")


class PlannerKind(str, Enum):
    """Which planner plans a request (the node's planner ids name them)."""

    GROVER = "grover-segments"      #: receding-horizon Grover segments (:func:`plan_on_map`)
    LATTICE_ASTAR = "lattice-astar"  #: the classical lattice A* (:func:`plan_astar_on_map`)


class ResolutionPolicy(str, Enum):
    """What to do when a primitive file was made for another cell size than the lattice's."""

    RESCALE = "rescale"   #: keep the cells, scale the metric geometry, and warn
    REFUSE = "refuse"     #: raise MapPlanError INVALID_PARAMETER


@dataclass(frozen=True)
class MapPlanOptions:
    """Settings of one whole-map plan; defaults from ``config/planner.yaml``.

    Attributes
    ----------
    primitives : PrimitiveSet
        Motion primitives (in cells); heading lattices honour the goal yaw.
    depth : int
        Primitive steps d of each Grover segment (``depth``).
    config : PlannerConfig
        Backend, iteration policy, shots, seed, qubit limit of every segment.
        With ``policy`` ``adaptive`` a segment runs Grover adaptive search on
        the end's cost-to-go (see :mod:`.segment`).
    goal_tolerance_m : float
        Goal position tolerance: every free lattice cell whose centre lies within
        it of the goal point (and the goal's own cell) is a goal cell; Nav2's
        ``tolerance``.
    goal_yaw_tolerance_rad : float
        Heading lattices with a goal yaw: goal classes are those within this
        angle of the yaw, and always the nearest one (0: the nearest only).
    max_segments : int
        Segments before the plan gives up (status MAX_SEGMENTS).
    timeout_s : float or None
        Wall-clock limit of the whole plan (checked between and inside segments).
    cost_weight : float
        Weight of the grid's traversal costs in primitive costs and the cost-to-go.
    lattice_fallback : bool
        When no segment lowers the grid cost-to-go (a kinematic dead end of the
        8-connected estimate), switch to the exact (x, y, heading) cost-to-go over
        the primitives (classical, reported) instead of failing.
    resolution_policy : ResolutionPolicy
        A Nav2 file's grid_resolution differing from the lattice's.
    reachability_check_max_configs : int
        With ``lattice_fallback``, maps of at most this many free (cell, class)
        configurations get the exact lattice cost-to-go before the first segment
        (classical, about 0.1 s at this size, reported in ``reachability_check``):
        a goal no primitive sequence reaches answers NO_VALID_PATH at once
        instead of after every goal set's BBHT bound (seconds per bound on
        gate-level backends), and a later fallback reuses it. Segments still
        descend the grid estimate. 0: never.
    candidate_shots : int
        With ``policy`` ``bbht``: measurements of the circuit at the iteration
        count where BBHT succeeded (its own one included); the segment is the
        best of the valid ones (see :mod:`.segment`). Counted in shots and
        oracle calls.
    start_class : int or None
        Class of the start; None: the heading nearest the start yaw (heading
        lattices; without a yaw the heading toward the goal), else class 0.
    smooth : bool
        Smooth the path (:mod:`.smoother`, Nav2's smoother; ``smooth_path``).
    final_approach_m : float
        Within this grid distance of the goal the segments descend the exact
        lattice cost-to-go of a box around the goal (classical, reported;
        :mod:`.potential`), so they arrive at the goal heading; 0: never.
    """

    primitives: PrimitiveSet
    depth: int = field(default_factory=lambda: default("depth"))
    config: PlannerConfig = field(default_factory=PlannerConfig)
    goal_tolerance_m: float = field(default_factory=lambda: default("goal_tolerance"))
    goal_yaw_tolerance_rad: float = field(default_factory=lambda: default("goal_yaw_tolerance"))
    max_segments: int = field(default_factory=lambda: default("max_segments"))
    timeout_s: float | None = None
    cost_weight: float = field(default_factory=lambda: default("cost_weight"))
    lattice_fallback: bool = True
    resolution_policy: ResolutionPolicy = ResolutionPolicy.RESCALE
    start_class: int | None = None
    candidate_shots: int = 32
    reachability_check_max_configs: int = 250_000
    smooth: bool = field(default_factory=lambda: default("smooth_path"))
    final_approach_m: float = 1.5
    #: Moving obstacles in metres, times in seconds from the plan start
    #: (:mod:`qlattice_planner.maps.moving`); the segments search in space-time.
    moving_obstacles: tuple = ()
    #: Seconds of every primitive step, waits included (``step_duration``).
    step_duration_s: float = field(default_factory=lambda: default("step_duration"))
    #: The vehicle's radius the moving obstacles are rasterised with (``robot_radius``).
    robot_radius_m: float = 0.0

    #: Fields checked by the node parameter they come from.
    PARAMETER_OF: ClassVar[dict[str, str]] = {
        "depth": "depth", "goal_tolerance_m": "goal_tolerance",
        "goal_yaw_tolerance_rad": "goal_yaw_tolerance", "max_segments": "max_segments",
        "cost_weight": "cost_weight"}

    def __post_init__(self) -> None:
        object.__setattr__(self, "resolution_policy", ResolutionPolicy(self.resolution_policy))
        problems = []
        for name, param in self.PARAMETER_OF.items():
            try:
                check(param, getattr(self, name))
            except ValueError as exc:
                problems.append(str(exc))
        if self.timeout_s is not None and not (self.timeout_s > 0 and math.isfinite(self.timeout_s)):
            problems.append(f"timeout_s must be > 0 (or None), got {self.timeout_s!r}")
        for name, low in (("candidate_shots", 1), ("reachability_check_max_configs", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                problems.append(f"{name} must be an integer >= {low}, got {value!r}")
        if not (self.step_duration_s > 0 and math.isfinite(self.step_duration_s)):
            problems.append(f"step_duration_s must be > 0, got {self.step_duration_s!r}")
        if self.start_class is not None and not 0 <= self.start_class < len(self.primitives.classes):
            problems.append(f"start_class {self.start_class} is not a class of the primitives")
        if problems:
            raise ValueError("; ".join(problems))


@dataclass(frozen=True)
class ProgressInfo:
    """Reported after every segment (for progress bars and the node's feedback)."""

    segments_done: int
    max_segments: int
    distance_left_m: float
    cost_to_go_start_m: float
    elapsed_s: float


class MapPlanError(PlanningError, ValueError):
    """A request that cannot be planned at all; ``code`` is its answer (START_OUTSIDE_MAP,
    GOAL_OUTSIDE_MAP, START_OCCUPIED, GOAL_OCCUPIED, INVALID_POSE, INVALID_PARAMETER)."""
