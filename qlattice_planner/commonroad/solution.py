"""From lattice steps to a CommonRoad trajectory, solution file and the drivability
checker's verdict.

The trajectory has one KS state per CommonRoad time step: the primitives' stored states
(carried from the real end of the previous one, never snapped), mapped to the plane along
the reference path. Speed and steering angle are those of the path actually driven in the
plane: the speed scaled by (1 - kappa l) (at lateral offset l of a road of curvature kappa a
car covers 1 - kappa l metres per metre of station), the steering angle adding the road's
curvature to the primitive's. Positions are the rectangle's centre (CommonRoad's
convention; the checker moves them back to the rear axle for the KS model). The trajectory
ends at the first state CommonRoad's own goal test accepts.

The verdict runs the checks of ``commonroad_dc.feasibility.solution_checker`` one by one on
a planning-problem set of this one problem: goal (incl. time, velocity, orientation),
start state, obstacle collision (time-varying), road boundary, KS feasibility of the
declared vehicle type. Each check runs in a forked child process (where ``fork`` exists): the
checker's C++ collision and boundary code can crash the process (a segmentation fault on
DEU_Frankfurt-147_16_I-1's 90 vehicles); a crashed check fails, naming the signal, and the
caller lives on.
"""

from __future__ import annotations

import math
import os
import pickle
import signal
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from .astar import RoadStep
from .lattice import MOVES, RoadLattice
from .problem import RoadProblem


class Check(str, Enum):
    """The drivability checker's checks, in the order they run."""

    GOAL = "goal"
    START = "start"
    COLLISION = "collision"
    BOUNDARY = "boundary"
    FEASIBILITY = "feasibility"


@dataclass(frozen=True)
class CheckVerdict:
    check: Check
    passed: bool
    detail: str = ""


@dataclass(frozen=True)
class Verdict:
    """Every check's verdict; ``valid`` only when all passed."""

    checks: tuple[CheckVerdict, ...]

    @property
    def valid(self) -> bool:
        return bool(self.checks) and all(c.passed for c in self.checks)

    @property
    def failed(self) -> tuple[CheckVerdict, ...]:
        return tuple(c for c in self.checks if not c.passed)


def road_states(lattice: RoadLattice, steps: list[RoadStep] | tuple[RoadStep, ...]
                ) -> np.ndarray:
    """Road-aligned states (T + 1, 5) ``(s, l, delta, v, rel heading)`` at every time step,
    the start first."""
    spec = lattice.spec
    first = np.array([lattice.start_station_m, lattice.start_lateral_m, 0.0,
                      spec.speed_mps(lattice.start_class), 0.0])
    rows = [first]
    for step in steps:
        rel = lattice.rel[step.config[2], MOVES.index(step.move)]
        here = rows[-1]
        part = rel.copy()
        part[:, 0] += here[0]
        part[:, 1] += here[1]
        rows.extend(part)
    return np.asarray(rows)


def plane_states(lattice: RoadLattice, road: np.ndarray) -> np.ndarray:
    """(T + 1, 5) ``(x, y, delta, v, heading)`` in the plane (module doc); headings
    continuous from the initial state's own."""
    ref = lattice.problem.reference
    s, lat, delta, v, rel = (road[:, k] for k in range(5))
    x, y, heading = lattice.centers(s, lat, rel)
    kappa = np.interp(s, ref.station_m, ref.curvature_per_m)
    scale = 1.0 - kappa * lat
    wheelbase = lattice.primitives.vehicle.wheelbase_m
    steer = np.arctan(np.tan(delta) + wheelbase * kappa / scale)
    start = lattice.problem.start_heading_rad
    heading = heading + 2 * math.pi * round((start - heading[0]) / (2 * math.pi))
    return np.stack([x, y, steer, v * scale, heading], axis=1)


def cr_trajectory(lattice: RoadLattice, plane: np.ndarray):
    """The commonroad-io Trajectory of KS states, cut at the first state in the goal."""
    from commonroad.scenario.state import KSState
    from commonroad.scenario.trajectory import Trajectory
    t0 = lattice.problem.initial_step
    states = [KSState(position=np.array([r[0], r[1]]), steering_angle=float(r[2]),
                      velocity=float(r[3]), orientation=float(r[4]), time_step=t0 + i)
              for i, r in enumerate(plane)]
    goal = lattice.problem.planning_problem.goal
    for i, state in enumerate(states):
        if i > 0 and goal.is_reached(state):
            states = states[:i + 1]
            break
    return Trajectory(t0, states)


def make_solution(lattice: RoadLattice, trajectory):
    """A commonroad-io Solution of this one planning problem (KS, the vehicle type, JB1)."""
    from commonroad.common.solution import (
        CostFunction,
        PlanningProblemSolution,
        Solution,
        VehicleModel,
        VehicleType,
    )
    pps = PlanningProblemSolution(
        planning_problem_id=lattice.problem.planning_problem_id,
        vehicle_model=VehicleModel.KS,
        vehicle_type=VehicleType(lattice.primitives.vehicle.vehicle_type),
        cost_function=CostFunction.JB1, trajectory=trajectory)
    return Solution(lattice.problem.scenario.scenario_id, [pps])


def write_solution(solution, path: str | Path) -> Path:
    """Write ``solution`` as CommonRoad solution XML at ``path``."""
    from commonroad.common.solution import CommonRoadSolutionWriter
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    CommonRoadSolutionWriter(solution).write_to_file(output_path=str(p.parent or "."),
                                                     filename=p.name, overwrite=True)
    return p


def read_solution(path: str | Path):
    from commonroad.common.solution import CommonRoadSolutionReader
    return CommonRoadSolutionReader.open(str(path))


def _one_problem_set(problem: RoadProblem):
    from commonroad.planning.planning_problem import PlanningProblemSet
    return PlanningProblemSet([problem.planning_problem])


def check_solution(problem: RoadProblem, solution) -> Verdict:
    """The drivability checker's verdict, check by check (module doc), on ``problem``'s
    scenario and planning problem; any planner's solution (the benchmark's reference
    planner's too) goes through the same checks."""
    from commonroad_dc.feasibility import solution_checker as sc
    scenario, pps = problem.scenario, _one_problem_set(problem)
    runs = [
        (Check.GOAL, lambda: sc.goal_reached(scenario, pps, solution), True),
        (Check.START, lambda: sc.starts_at_correct_state(solution, pps), True),
        (Check.COLLISION, lambda: sc.obstacle_collision(scenario, pps, solution), False),
        (Check.BOUNDARY, lambda: sc.boundary_collision(scenario, pps, solution), False),
        (Check.FEASIBILITY, lambda: all(r[0] for r in sc.solution_feasible(
            solution, scenario.dt, pps).values()), True),
    ]
    out = []
    for check, run, want in runs:
        got, error = isolated(run)
        if error:
            out.append(CheckVerdict(check, False, error))
        else:
            detail = "" if got == want else _why(check, solution)
            out.append(CheckVerdict(check, got == want, detail))
    return Verdict(tuple(out))


def _outcome(run: Callable[[], object]) -> tuple[bool, str]:
    """(bool(run()), "") or (False, the exception's first line)."""
    try:
        return bool(run()), ""
    except Exception as exc:  # noqa: BLE001 - the checker raises its own exceptions on failure
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return False, f"{type(exc).__name__}: {first}"


def isolated(run: Callable[[], object]) -> tuple[bool, str]:
    """:func:`_outcome` of ``run`` in a forked child (in this process where there is no
    fork): a child killed by a signal gives (False, "the drivability checker crashed
    (SIGSEGV)")."""
    if not hasattr(os, "fork"):
        return _outcome(run)
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:       # the child: one result down the pipe, then leave at once
        code = 0
        try:
            os.close(read_fd)
            with os.fdopen(write_fd, "wb") as pipe:
                pickle.dump(_outcome(run), pipe)
        except BaseException:  # noqa: BLE001 - the child must never return into the caller
            code = 1
        os._exit(code)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as pipe:
        data = pipe.read()
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        name = signal.Signals(os.WTERMSIG(status)).name
        return False, f"the drivability checker crashed ({name})"
    try:
        got, error = pickle.loads(data)
    except Exception:  # noqa: BLE001 - a child that died before writing its result
        return False, "the drivability checker's process ended without a result"
    return bool(got), str(error)


def _why(check: Check, solution) -> str:
    traj = solution.planning_problem_solutions[0].trajectory
    last = traj.state_list[-1]
    if check is Check.GOAL:
        return (f"the last state (time step {last.time_step}, {last.velocity:.1f} m/s, "
                f"heading {last.orientation:.2f} rad) is outside every goal state")
    if check is Check.COLLISION:
        return "a state meets an obstacle at its time step"
    if check is Check.BOUNDARY:
        return "a state leaves the road boundary"
    return "the KS model with the vehicle's limits cannot drive a transition"


def solution_cost(problem: RoadProblem, solution) -> float | None:
    """CommonRoad's JB1 cost of the solution (None when the evaluator fails)."""
    try:
        from commonroad_dc.costs.evaluation import CostFunctionEvaluator
        evaluator = CostFunctionEvaluator.init_from_solution(solution)
        result = evaluator.evaluate_solution(problem.scenario, _one_problem_set(problem),
                                             solution)
        return float(result.total_costs)
    except Exception:  # noqa: BLE001 - the evaluator's partial costs need optional properties
        return None


__all__ = ["Check", "CheckVerdict", "Verdict", "check_solution", "cr_trajectory",
           "isolated", "make_solution", "plane_states", "read_solution", "road_states", "solution_cost",
           "write_solution"]
