"""What a whole-map plan is asked for: poses in metres, options, progress reports, errors."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from ..lattice import PrimitiveSet
from ..maps.map_server import MapError
from ..maps.moving import MetricObstacle
from ..maps.swept import check_polygon, footprint_primitives
from ..params import ResolutionPolicy, Target, check_fields, field_default, fields_of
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


_default = field_default(Target.MAP_PLAN)


@dataclass(frozen=True)
class MapPlanOptions:
    """Settings of one whole-map plan.

    Every field but ``primitives``, ``config``, ``timeout_s``, ``start_class`` and
    ``moving_obstacles`` (a request's own) is a parameter
    (:mod:`qlattice_planner.params.schema`, target ``MapPlanOptions``): its default from
    ``config/planner.yaml``, checked by its declaration. A whole set of parameter
    values becomes options by :func:`options_from_parameters`.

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
    depth: int = _default("depth")
    config: PlannerConfig = field(default_factory=PlannerConfig)
    goal_tolerance_m: float = _default("goal_tolerance_m")
    goal_yaw_tolerance_rad: float = _default("goal_yaw_tolerance_rad")
    max_segments: int = _default("max_segments")
    timeout_s: float | None = None
    cost_weight: float = _default("cost_weight")
    lattice_fallback: bool = _default("lattice_fallback")
    resolution_policy: ResolutionPolicy = _default("resolution_policy")
    start_class: int | None = None
    candidate_shots: int = _default("candidate_shots")
    reachability_check_max_configs: int = _default("reachability_check_max_configs")
    smooth: bool = _default("smooth")
    final_approach_m: float = _default("final_approach_m")
    #: Moving obstacles in metres, times in seconds from the plan start
    #: (:mod:`qlattice_planner.maps.moving`); the segments search in space-time.
    moving_obstacles: tuple[MetricObstacle, ...] = ()
    #: Seconds of every primitive step, waits included (``step_duration``).
    step_duration_s: float = _default("step_duration_s")
    #: The vehicle's radius the moving obstacles are rasterised with (``robot_radius``).
    robot_radius_m: float = _default("robot_radius_m")
    #: The vehicle's footprint polygon (x, y) in metres in the robot frame (Nav2's
    #: ``footprint``); empty: the disc of ``robot_radius_m``, which the grid's inflation
    #: carries. With a polygon the grid must not be inflated (``robot_radius`` 0 for the
    #: grid): the primitives sweep the footprint's cells (:meth:`primitives_on`).
    footprint_m: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        problems = check_fields(self, Target.MAP_PLAN)
        if self.timeout_s is not None and not (self.timeout_s > 0 and math.isfinite(self.timeout_s)):
            problems.append(f"timeout_s must be > 0 (or None), got {self.timeout_s!r}")
        if self.start_class is not None and not 0 <= self.start_class < len(self.primitives.classes):
            problems.append(f"start_class {self.start_class} is not a class of the primitives")
        if self.footprint_m:
            try:
                object.__setattr__(self, "footprint_m", check_polygon(self.footprint_m))
            except MapError as exc:
                problems.append(str(exc))
        if problems:
            raise ValueError("; ".join(problems))

    def primitives_on(self, resolution_m: float) -> PrimitiveSet:
        """The primitives the planners search with on a lattice of ``resolution_m`` cells:
        with a footprint polygon each primitive's swept cells are the footprint's along it
        (:func:`~qlattice_planner.maps.swept.footprint_primitives`, cached), else the
        primitives themselves (the disc is the grid's inflation)."""
        if not self.footprint_m:
            return self.primitives
        return footprint_primitives(self.primitives, self.footprint_m, float(resolution_m))

    @property
    def vehicle_radius_m(self) -> float:
        """The radius of a disc holding the vehicle: ``robot_radius_m``, or the polygon's
        circumscribed radius (moving obstacles are rasterised and smoothed paths kept clear
        with it: conservative for a polygon)."""
        if not self.footprint_m:
            return self.robot_radius_m
        return max(math.hypot(x, y) for x, y in self.footprint_m)

    @property
    def footprint_clearance_m(self) -> float:
        """How far smoothed poses keep from occupied cells beyond the grid's own rule: 0 for
        the disc (the grid is inflated by it), the circumscribed radius for a polygon."""
        return self.vehicle_radius_m if self.footprint_m else 0.0


def options_from_parameters(values: Mapping[str, Any], primitives: PrimitiveSet,
                            **request: Any) -> MapPlanOptions:
    """The one place parameter values become settings: :class:`PlannerConfig` (its
    :class:`~qlattice_planner.backends.BackendLimits` fields included) and
    :class:`MapPlanOptions`, every field that a parameter sets taken from ``values``
    (parameter name -> value, each checked by its declaration); ``request``: the
    fields that are no parameter (``timeout_s``, ``start_class``, ``moving_obstacles``).
    ValueError (one line naming the parameter) for a bad value."""
    config = PlannerConfig(**fields_of(Target.LIMITS, values), **fields_of(Target.PLANNER, values))
    return MapPlanOptions(primitives, config=config, **fields_of(Target.MAP_PLAN, values),
                          **request)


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
