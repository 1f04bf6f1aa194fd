"""A CommonRoad scenario and one of its planning problems, read with commonroad-io into
what the road lattice needs: dt, the reference path of the route, the drivable area, the
obstacles' shapes at every time step as disc covers, the initial state and the goal states.

Every failure to read or interpret the input raises :class:`CommonRoadInputError` with a
one-line message naming what is wrong (the CLI exits 2 on it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..results import ErrorCode, FixedCodeError
from .frenet import ReferencePath
from .options import default

#: A route's reference path is extended straight by this much at both ends (m).
ROUTE_EXTENSION_M = 30.0
#: Grown into each other, touching lanelets form one drivable area (m).
LANELET_MERGE_M = 0.05


class CommonRoadInputError(FixedCodeError, ValueError):
    """The scenario or planning problem cannot be planned: says what is wrong."""

    CODE = ErrorCode.INVALID_PARAMETER


@dataclass(frozen=True)
class DiscCover:
    """Discs (centres (n, 2), radii (n,)) that cover an obstacle's shapes at one time step."""

    centers: np.ndarray
    radii: np.ndarray


@dataclass(frozen=True)
class GoalState:
    """One goal state: intervals as (low, high) or None; the position as a shapely geometry."""

    time_steps: tuple[int, int] | None
    velocity_mps: tuple[float, float] | None
    orientation_rad: tuple[float, float] | None
    position: Any = None   # a shapely geometry, or None (no position: e.g. survival)


@dataclass(frozen=True)
class RoadProblem:
    """Everything the road planner reads of one planning problem.

    ``obstacles_at(step)`` is the disc cover of every obstacle present at that time step
    (CommonRoad's time step, not the lattice's); ``drivable`` the union of the lanelets.
    """

    name: str
    scenario: Any = field(repr=False)
    planning_problem_set: Any = field(repr=False)
    planning_problem: Any = field(repr=False)
    dt_s: float
    reference: ReferencePath
    drivable: Any = field(repr=False)
    initial_step: int
    start_xy: tuple[float, float]
    start_heading_rad: float
    start_speed_mps: float
    goals: tuple[GoalState, ...]
    obstacle_discs: dict[int, DiscCover] = field(repr=False, default_factory=dict)

    @property
    def planning_problem_id(self) -> int:
        return int(self.planning_problem.planning_problem_id)

    @property
    def last_goal_step(self) -> int | None:
        """The latest time step any goal state accepts (None: no time limit)."""
        ends = [g.time_steps[1] for g in self.goals if g.time_steps is not None]
        return max(ends) if len(ends) == len(self.goals) else None

    def obstacles_at(self, step: int) -> DiscCover:
        return self.obstacle_discs.get(step, _EMPTY)


_EMPTY = DiscCover(np.zeros((0, 2)), np.zeros(0))


def rectangle_discs(center: np.ndarray, heading: float, length: float, width: float,
                    count: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``count`` equal discs along a rectangle's length that cover it (default: pieces no
    longer than half the width, so a disc reaches at most 12 % beyond the long sides)."""
    n = count or max(1, math.ceil(2 * length / width))
    piece = length / n
    radius = math.hypot(piece / 2, width / 2)
    offsets = (np.arange(n) + 0.5) * piece - length / 2
    axis = np.array([math.cos(heading), math.sin(heading)])
    return np.asarray(center, dtype=np.float64) + offsets[:, None] * axis, np.full(n, radius)


def shape_discs(shape) -> tuple[np.ndarray, np.ndarray]:
    """Disc cover of a commonroad-io shape (rectangle, circle, polygon, shape group)."""
    from commonroad.geometry.shape import Circle, Polygon, Rectangle, ShapeGroup
    if isinstance(shape, Rectangle):
        return rectangle_discs(shape.center, shape.orientation, shape.length, shape.width)
    if isinstance(shape, Circle):
        return np.asarray(shape.center, dtype=np.float64).reshape(1, 2), np.array([shape.radius])
    if isinstance(shape, ShapeGroup):
        parts = [shape_discs(s) for s in shape.shapes]
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
    if isinstance(shape, Polygon):
        rect = shape.shapely_object.minimum_rotated_rectangle
        xy = np.asarray(rect.exterior.coords)[:4]
        e1, e2 = xy[1] - xy[0], xy[2] - xy[1]
        long_, short = (e1, e2) if np.linalg.norm(e1) >= np.linalg.norm(e2) else (e2, e1)
        return rectangle_discs(xy.mean(axis=0), math.atan2(long_[1], long_[0]),
                               max(float(np.linalg.norm(long_)), 1e-3),
                               max(float(np.linalg.norm(short)), 1e-3))
    raise CommonRoadInputError(f"obstacle shape {type(shape).__name__} is not supported")


def _interval(value) -> tuple[float, float] | None:
    if value is None:
        return None
    return float(value.start), float(value.end)


def _shapely(shape):
    from commonroad.geometry.shape import ShapeGroup
    from shapely.ops import unary_union
    if isinstance(shape, ShapeGroup):
        return unary_union([_shapely(s) for s in shape.shapes])
    return shape.shapely_object


def _goal_states(problem) -> tuple[GoalState, ...]:
    out = []
    for state in problem.goal.state_list:
        position = state.position if state.has_value("position") else None
        steps = state.time_step if getattr(state, "time_step", None) is not None else None
        out.append(GoalState(
            None if steps is None else (int(steps.start), int(steps.end)),
            _interval(state.velocity) if state.has_value("velocity") else None,
            _interval(state.orientation) if state.has_value("orientation") else None,
            None if position is None else _shapely(position)))
    return tuple(out)


#: Largest gap (rad) between the initial heading and the route's at the start that the
#: lattice takes (CommonRoad's start tolerance).
START_HEADING_TOLERANCE_RAD = 0.1


def _heading_gap(polyline: np.ndarray, position: np.ndarray, heading: float) -> float:
    """|initial heading - path heading| (rad) at the point of ``polyline`` nearest
    ``position``."""
    s, _, theta = ReferencePath.from_polyline(polyline).project(float(position[0]),
                                                                float(position[1]))
    return abs(math.remainder(heading - theta, 2 * math.pi))


def route_polyline(scenario, problem) -> np.ndarray:
    """The route planner's reference path; without a route (e.g. a goal without position),
    or where that route starts on a lanelet heading elsewhere than the vehicle (overlapping
    lanelets of a junction: more than :data:`START_HEADING_TOLERANCE_RAD` off), the
    initial lanelet whose heading matches the vehicle's best and its longest chain of
    successors."""
    start = np.asarray(problem.initial_state.position, dtype=np.float64)
    heading = float(problem.initial_state.orientation)
    try:
        from commonroad_route_planner.fast_api.fast_api import (
            generate_reference_path_from_lanelet_network_and_planning_problem,
        )
        ref = generate_reference_path_from_lanelet_network_and_planning_problem(
            scenario.lanelet_network, problem)
        route = np.asarray(ref.reference_path, dtype=np.float64)
        if _heading_gap(route, start, heading) <= START_HEADING_TOLERANCE_RAD:
            return route
    except Exception:  # noqa: BLE001 - the route planner raises bare Exceptions; fall back
        pass
    net = scenario.lanelet_network
    ids = net.find_lanelet_by_position([start])[0]
    if not ids:
        raise CommonRoadInputError("the initial position is on no lanelet and no route "
                                   "was found") from None
    first = min((net.find_lanelet_by_id(i) for i in ids),
                key=lambda ll: _heading_gap(ll.center_vertices, start, heading))
    chain = [first]
    while chain[-1].successor and len(chain) < 50:
        chain.append(net.find_lanelet_by_id(chain[-1].successor[0]))
    return np.vstack([lanelet.center_vertices for lanelet in chain])


#: Called between the stages of reading a problem with the stage's name; raises to stop
#: (e.g. at a time limit).
Checkpoint = Callable[[str], None]


def _no_checkpoint(stage: str) -> None:
    """A :data:`Checkpoint` that never stops."""


def _obstacle_discs(scenario, first: int, last: int,
                    checkpoint: Checkpoint = _no_checkpoint) -> dict[int, DiscCover]:
    per_step: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    for obstacle in list(scenario.static_obstacles) + list(scenario.dynamic_obstacles):
        checkpoint("reading the obstacles")
        for step in range(first, last + 1):
            occ = obstacle.occupancy_at_time(step)
            if occ is not None:
                per_step.setdefault(step, []).append(shape_discs(occ.shape))
    return {step: DiscCover(np.concatenate([p[0] for p in parts]),
                            np.concatenate([p[1] for p in parts]))
            for step, parts in per_step.items()}


def read_scenario(path: str | Path):
    """(scenario, planning problem set) of a CommonRoad XML file."""
    from commonroad.common.file_reader import CommonRoadFileReader
    p = Path(path)
    if not p.is_file():
        raise CommonRoadInputError(f"{p}: no such scenario file")
    try:
        return CommonRoadFileReader(str(p)).open()
    except Exception as exc:  # noqa: BLE001 - commonroad-io raises many kinds
        raise CommonRoadInputError(f"{p}: not a CommonRoad scenario: "
                                   f"{type(exc).__name__}: {exc}".splitlines()[0]) from None


def road_problem(scenario, planning_problem_set, problem_id: int | None = None,
                 horizon_steps: int | None = None, name: str = "",
                 checkpoint: Checkpoint = _no_checkpoint) -> RoadProblem:
    """The :class:`RoadProblem` of one planning problem (the first when ``problem_id`` is None),
    with obstacles over ``horizon_steps`` time steps (or up to the last goal time; None:
    ``config/commonroad.yaml``'s), ``checkpoint`` called between the stages."""
    if horizon_steps is None:
        horizon_steps = int(default("horizon_steps"))
    from shapely.ops import unary_union
    problems = planning_problem_set.planning_problem_dict
    if not problems:
        raise CommonRoadInputError("the scenario has no planning problem")
    if problem_id is None:
        problem_id = sorted(problems)[0]
    if problem_id not in problems:
        raise CommonRoadInputError(f"no planning problem {problem_id} (there are "
                                   f"{', '.join(map(str, sorted(problems)))})")
    problem = problems[problem_id]
    init = problem.initial_state
    for attr in ("position", "orientation", "velocity", "time_step"):
        if getattr(init, attr, None) is None:
            raise CommonRoadInputError(f"planning problem {problem_id}: the initial state has "
                                       f"no {attr}")
    lanelets = scenario.lanelet_network.lanelets
    if not lanelets:
        raise CommonRoadInputError("the scenario has no lanelets")
    drivable = unary_union([ll.polygon.shapely_object.buffer(LANELET_MERGE_M)
                            for ll in lanelets])
    checkpoint("building the drivable area")
    goals = _goal_states(problem)
    first = int(init.time_step)
    last_goal = max((g.time_steps[1] for g in goals if g.time_steps is not None),
                    default=first + horizon_steps)
    last = min(last_goal, first + horizon_steps)
    reference = ReferencePath.from_polyline(route_polyline(scenario, problem), ROUTE_EXTENSION_M)
    checkpoint("planning the route")
    return RoadProblem(
        name or str(scenario.scenario_id), scenario, planning_problem_set, problem,
        float(scenario.dt), reference, drivable, first,
        (float(init.position[0]), float(init.position[1])), float(init.orientation),
        float(init.velocity), goals, _obstacle_discs(scenario, first, last, checkpoint))


__all__ = ["Checkpoint", "CommonRoadInputError", "DiscCover", "GoalState", "ROUTE_EXTENSION_M", "RoadProblem",
           "read_scenario", "rectangle_discs", "route_polyline", "road_problem", "shape_discs"]
