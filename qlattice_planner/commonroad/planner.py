"""Plan one CommonRoad planning problem on the road lattice with Grover segments or the
classical A*, and check the result with CommonRoad's drivability checker.

The status is SOLVED only when the checker accepts the trajectory (every check of
:mod:`.solution`); a trajectory the planner found but the checker rejects is INVALID and
says which check failed and why, so no invalid solution is returned as success.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import Enum
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..params.files import config_dir
from ..planning import PlannerConfig
from ..results import ErrorCode, FixedCodeError, Limit
from ..vehicle import (
    KSParameters,
    RoadLatticeSpec,
    RoadPrimitiveSet,
    VehicleType,
    generate_primitives,
    load_primitives,
)
from .astar import RoadStep, road_astar
from .grover import SegmentReport, plan_grover
from .lattice import RoadLattice
from .options import RoadPlannerKind, RoadPlanOptions
from .problem import CommonRoadInputError, RoadProblem, read_scenario, road_problem
from .solution import (
    Verdict,
    check_solution,
    cr_trajectory,
    make_solution,
    plane_states,
    road_states,
    solution_cost,
)


class CommonRoadTimeoutError(FixedCodeError, TimeoutError):
    """The time limit passed before the plan was made and checked."""

    CODE = ErrorCode.TIMEOUT
    LIMIT = Limit.TIME


def check_deadline(deadline_s: float | None, stage: str) -> None:
    """Raise :class:`CommonRoadTimeoutError` naming ``stage`` when ``deadline_s``
    (``time.perf_counter``) has passed: every stage of a plan calls it between its steps."""
    if deadline_s is not None and time.perf_counter() > deadline_s:
        raise CommonRoadTimeoutError(f"the time limit passed while {stage}")


class RoadPlanStatus(str, Enum):
    """SOLVED: found and accepted by the drivability checker; INVALID: found, rejected."""

    SOLVED = "solved"
    INVALID = "invalid"
    NOT_FOUND = "not_found"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class CommonRoadResult:
    """What one planning run did, for printing and JSON."""

    scenario: str
    planning_problem_id: int
    planner: RoadPlannerKind
    status: RoadPlanStatus
    message: str
    planning_time_s: float
    check_time_s: float
    steps: tuple[RoadStep, ...] = ()
    segments: tuple[SegmentReport, ...] = ()
    expansions: int = 0
    verdict: Verdict | None = None
    cost_jb1: float | None = None
    lattice_cost: float = 0.0
    start_speed_mps: float = 0.0
    lattice_start_speed_mps: float = 0.0
    num_states: int = 0
    plane: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def solved(self) -> bool:
        return self.status is RoadPlanStatus.SOLVED

    def widths(self) -> list[int]:
        return [s.circuit_qubits for s in self.segments if s.circuit_qubits]

    def to_dict(self) -> dict[str, Any]:
        widths = self.widths()
        return {
            "scenario": self.scenario, "planning_problem": self.planning_problem_id,
            "planner": self.planner.value, "status": self.status.value,
            "message": self.message, "planning_time_s": round(self.planning_time_s, 3),
            "check_time_s": round(self.check_time_s, 3),
            "steps": [{"config": list(s.config), "move": s.move.value, "step": s.step}
                      for s in self.steps],
            "states": self.num_states, "lattice_cost": round(self.lattice_cost, 3),
            "cost_JB1": self.cost_jb1,
            "start_speed_mps": self.start_speed_mps,
            "lattice_start_speed_mps": self.lattice_start_speed_mps,
            "checks": None if self.verdict is None else [
                {"check": c.check.value, "passed": c.passed, "detail": c.detail}
                for c in self.verdict.checks],
            "a_star_expansions": self.expansions,
            "segments": [s.__dict__ for s in self.segments],
            "segment_qubits": {"min": min(widths), "max": max(widths)} if widths else None,
        }


def primitives_for(dt_s: float, options: RoadPlanOptions | None = None) -> RoadPrimitiveSet:
    """The primitives of this dt and the options' vehicle: the cached file
    (config/primitives/car, made by ``tools/car_primitives.py`` with the primitive duration
    chosen for that dt), else the set generated now (the commonroad extra's published
    parameters, :class:`~qlattice_planner.vehicle.RoadLatticeSpec`'s duration)."""
    opts = options or RoadPlanOptions.defaults()
    return _primitives(dt_s, opts.vehicle_type)


@lru_cache(maxsize=4)
def _primitives(dt_s: float, vehicle: VehicleType) -> RoadPrimitiveSet:
    path = config_dir() / "primitives" / "car" / f"ks_vehicle{int(vehicle)}_dt{dt_s:g}.json"
    if path.is_file():
        return load_primitives(path)
    return generate_primitives(RoadLatticeSpec(dt_s=dt_s), KSParameters.published(vehicle))


def load_problem(path: str | Path, problem_id: int | None = None,
                 options: RoadPlanOptions | None = None,
                 deadline_s: float | None = None) -> RoadProblem:
    """Read one planning problem (the lowest id when ``problem_id`` is None); raises
    :class:`CommonRoadTimeoutError` when ``deadline_s`` passes while reading."""
    opts = options or RoadPlanOptions.defaults()
    scenario, pps = read_scenario(path)
    check_deadline(deadline_s, "reading the scenario")
    return road_problem(scenario, pps, problem_id, horizon_steps=opts.horizon_steps,
                        name=Path(path).stem,
                        checkpoint=lambda stage: check_deadline(deadline_s, stage))


def plan_problem(problem: RoadProblem, options: RoadPlanOptions | None = None,
                 config: PlannerConfig | None = None,
                 should_cancel: Callable[[], bool] | None = None,
                 check: bool = True,
                 deadline_s: float | None = None) -> tuple[CommonRoadResult, Any]:
    """Plan, build the trajectory, check it; (result, commonroad-io Solution or None)."""
    opts = options or RoadPlanOptions.defaults()
    planner = opts.planner
    t0 = time.perf_counter()
    deadline = t0 + opts.timeout_s if deadline_s is None else min(deadline_s,
                                                                  t0 + opts.timeout_s)
    try:
        return _plan(problem, opts, config, should_cancel, check, t0, deadline)
    except CommonRoadTimeoutError as exc:
        return CommonRoadResult(problem.name, problem.planning_problem_id, planner,
                                RoadPlanStatus.TIMEOUT, exc.message,
                                time.perf_counter() - t0, 0.0,
                                start_speed_mps=problem.start_speed_mps), None


def _plan(problem: RoadProblem, opts: RoadPlanOptions, config: PlannerConfig | None,
          should_cancel: Callable[[], bool] | None, check: bool, t0: float,
          deadline: float) -> tuple[CommonRoadResult, Any]:
    """:func:`plan_problem`'s stages, each checking ``deadline``."""
    planner = opts.planner
    prims = primitives_for(problem.dt_s, opts)
    check_deadline(deadline, "reading the primitives")
    lattice = RoadLattice.build(problem, prims, opts.horizon_steps * problem.dt_s)
    check_deadline(deadline, "building the lattice")
    base = CommonRoadResult(problem.name, problem.planning_problem_id, planner,
                            RoadPlanStatus.NOT_FOUND, "", 0.0, 0.0,
                            start_speed_mps=problem.start_speed_mps,
                            lattice_start_speed_mps=prims.spec.speed_mps(lattice.start_class))
    if lattice.start_collides():
        return replace(base, message="the initial state collides with an obstacle"), None
    segments: tuple[SegmentReport, ...] = ()
    expansions = 0
    if planner is RoadPlannerKind.ASTAR:
        out = road_astar(lattice, (0, 0, lattice.start_class), deadline=deadline,
                         should_stop=should_cancel, max_expansions=opts.astar_max_expansions)
        steps, expansions = out.steps, out.expansions
        why = "" if out.found else (out.stopped or "no trajectory within the horizon")
    else:
        steps, segments, why = _grover_with_fallback(lattice, opts, config, deadline,
                                                     should_cancel)
    planning = time.perf_counter() - t0
    cost = sum(lattice.move_cost(s.move) for s in steps)
    if why:
        status = RoadPlanStatus.TIMEOUT if why == "timeout" else RoadPlanStatus.NOT_FOUND
        return replace(base, status=status, message=why, planning_time_s=planning,
                       steps=tuple(steps), segments=segments, expansions=expansions,
                       lattice_cost=cost), None
    check_deadline(deadline, "searching")
    plane = plane_states(lattice, road_states(lattice, steps))
    trajectory = cr_trajectory(lattice, plane)
    solution = make_solution(lattice, trajectory)
    check_deadline(deadline, "building the trajectory")  # never an unchecked success
    t1 = time.perf_counter()
    verdict = check_solution(problem, solution) if check else None
    jb1 = solution_cost(problem, solution) if check else None
    check_time = time.perf_counter() - t1
    if verdict is None or verdict.valid:
        status, message = RoadPlanStatus.SOLVED, "solved" + ("" if check else " (not checked)")
    else:
        status = RoadPlanStatus.INVALID
        message = "; ".join(f"{c.check.value}: {c.detail}" for c in verdict.failed)
    return replace(base, status=status, message=message, planning_time_s=planning,
                   check_time_s=check_time, steps=tuple(steps), segments=segments,
                   expansions=expansions, verdict=verdict, cost_jb1=jb1, lattice_cost=cost,
                   num_states=len(trajectory.state_list), plane=plane), solution


#: The shallowest segment depth :func:`_grover_with_fallback` falls back to.
MIN_FALLBACK_DEPTH = 2


def _grover_with_fallback(lattice: RoadLattice, opts: RoadPlanOptions,
                          config: PlannerConfig | None, deadline: float,
                          should_cancel: Callable[[], bool] | None
                          ) -> tuple[tuple[RoadStep, ...], tuple[SegmentReport, ...], str]:
    """Grover segments of ``opts.depth`` steps; where they find no plan (a greedy segment
    chose a branch that leaves the goal out of reach, or no sequence of that many steps is
    safe from a fast start among traffic), again with one step fewer per segment, down to
    :data:`MIN_FALLBACK_DEPTH`: shallower segments re-decide more often. Every segment of
    every attempt ran and is reported; the message names the depths tried when all fail."""
    segments: list[SegmentReport] = []
    reasons = []
    seg_steps: list[RoadStep] = []
    for depth in range(opts.depth, min(opts.depth, MIN_FALLBACK_DEPTH) - 1, -1):
        seg_steps, reports, why = plan_grover(lattice, depth,
                                              config or PlannerConfig(seed=opts.seed),
                                              deadline, should_cancel)
        segments.extend(reports)
        if not why:
            return tuple(seg_steps), tuple(segments), ""
        reasons.append(f"depth {depth}: {why}")
        if why == "timeout":
            return tuple(seg_steps), tuple(segments), why
    message = reasons[0] if len(reasons) == 1 else "; ".join(reasons)
    return tuple(seg_steps), tuple(segments), message


__all__ = ["CommonRoadInputError", "CommonRoadResult", "CommonRoadTimeoutError", "RoadPlanOptions",
           "RoadPlanStatus", "RoadPlannerKind", "check_deadline", "load_problem", "plan_problem",
           "primitives_for"]
