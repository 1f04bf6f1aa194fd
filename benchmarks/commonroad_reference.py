"""The benchmark's reference planner: CommonRoad's reactive planner
(``commonroad-reactive-planner``, the ``commonroad-reference`` extra) on the same loaded
planning problems, its trajectory checked by the same drivability-checker verdict as the
project's planners (:func:`qlattice_planner.commonroad.solution.check_solution`).

The reactive planner samples quintic/quartic Frenet polynomials along a reference path
(Werling et al.) and drives the best collision-free, kinematically admissible one; it is
re-planned every ``replanning_frequency`` time steps from the state it has reached, as its
own example script does. Here it runs with its published defaults (BMW 320i, 6 s horizon,
4 sampling levels), at the scenario's dt, on one process (its worker pool off: the
benchmark's machine has 2 cores), on the reference path of the project's road lattice
(the route planner's, :func:`~qlattice_planner.commonroad.problem.route_polyline`).

It stops when its state meets the goal (CommonRoad's own test), when a cycle finds no
trajectory, when the goal's last time step has passed, or at the time limit: checked
between cycles, and the planner runs in a forked child that is killed at the limit (a
cycle itself cannot be interrupted). The checker runs afterwards, as for the project's
planners.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from qlattice_planner.commonroad.planner import RoadPlanStatus
from qlattice_planner.commonroad.problem import RoadProblem
from qlattice_planner.commonroad.solution import Verdict, check_solution, solution_cost

#: Straight extension of the reference path behind the start (m).
BACK_EXTENSION_M = 20.0
#: Speed above the start's over which the path is extended ahead for one horizon (m/s).
SPEED_MARGIN_MPS = 10.0
#: Time steps driven when the goal has no time limit (as the road lattice's horizon).
UNBOUNDED_GOAL_STEPS = 200


@dataclass(frozen=True)
class ReferenceResult:
    """One reactive-planner run: what the benchmark prints for it.

    Attributes
    ----------
    status : RoadPlanStatus
        SOLVED only when the checker accepts the trajectory (as for the project's planners).
    message : str
        Why it stopped, or the failed checks.
    planning_time_s : float
        The planner's own time: set-up (collision checker, coordinate system) and every
        cycle; loading and the checker not included.
    check_time_s : float
        The drivability checker's time.
    cycles : int
        Planning cycles run.
    num_states : int
        States of the trajectory (the initial one included).
    verdict : Verdict or None
        The checker's verdict (None: no trajectory to check).
    cost_jb1 : float or None
        CommonRoad's JB1 cost of a checked trajectory.
    """

    status: RoadPlanStatus
    message: str
    planning_time_s: float
    check_time_s: float = 0.0
    cycles: int = 0
    num_states: int = 0
    verdict: Verdict | None = None
    cost_jb1: float | None = None


def reference_available() -> bool:
    """Whether ``commonroad-reactive-planner`` imports."""
    try:
        import commonroad_rp.reactive_planner  # noqa: F401
    except ImportError:
        return False
    return True


def extended(points: np.ndarray, back_m: float, ahead_m: float) -> np.ndarray:
    """``points`` (n >= 2, distinct ends) extended straight along their end segments by
    ``back_m`` before the first and ``ahead_m`` after the last point: the planner samples
    a whole horizon ahead (up to ~200 m on a highway), and a sample past the path's end
    raises the coordinate system's projection error."""
    first = points[0] - points[1]
    last = points[-1] - points[-2]
    first = first / np.linalg.norm(first)
    last = last / np.linalg.norm(last)
    return np.vstack([points[0] + back_m * first, points, points[-1] + ahead_m * last])


def _config(dt_s: float) -> Any:
    """The planner's published defaults at ``dt_s``, on one process, quiet."""
    import logging

    from commonroad_rp.utility.config import ReactivePlannerConfiguration
    config = ReactivePlannerConfiguration()
    config.planning.dt = dt_s
    config.debug.multiproc = False
    config.debug.show_plots = config.debug.save_plots = False
    config.debug.logging_level = "ERROR"
    logging.getLogger("RP_LOGGER").setLevel(logging.ERROR)
    return config


def _planner(problem: RoadProblem) -> Any:
    """A reactive planner on a copy of the scenario (it may add obstacles to its own)."""
    from commonroad_rp.reactive_planner import ReactivePlanner
    config = _config(problem.dt_s)
    config.update(scenario=copy.deepcopy(problem.scenario),
                  planning_problem=copy.deepcopy(problem.planning_problem))
    from commonroad_rp.utility.utils_coordinate_system import create_coordinate_system
    planner = ReactivePlanner(config)
    # its default pre-processing (spline smoothing, adaptive resampling): set_reference_path
    # with a bare polyline builds the coordinate system without the parameters that
    # commonroad-clcs 2025 requires
    horizon_s = config.planning.dt * config.planning.time_steps_computation
    ahead_m = (problem.start_speed_mps + SPEED_MARGIN_MPS) * horizon_s
    planner.set_reference_path(coordinate_system=create_coordinate_system(
        extended(problem.reference.points, BACK_EXTENSION_M, ahead_m)))
    return planner


def _drive(planner: Any, problem: RoadProblem, deadline_s: float) -> tuple[str, int]:
    """Run the re-planning loop; ("", cycles) at the goal, else (why it stopped, cycles)."""
    last_step = problem.last_goal_step
    if last_step is None:
        last_step = problem.initial_step + UNBOUNDED_GOAL_STEPS
    every = planner.config.planning.replanning_frequency
    planner.record_state_and_input(planner.x_0)
    optimal = None
    cycles = 0
    # a solution needs a state after the initial one (as for the road lattice's planners)
    while len(planner.record_state_list) < 2 or not planner.goal_reached():
        driven = len(planner.record_state_list) - 1
        if planner.x_0.time_step >= last_step:
            return "the goal's last time step passed", cycles
        offset = driven % every
        if offset == 0:
            if time.perf_counter() > deadline_s:
                return "timeout", cycles
            planner.set_desired_velocity(current_speed=planner.x_0.velocity)
            optimal = planner.plan()
            cycles += 1
            if not optimal:
                return "a planning cycle found no admissible trajectory", cycles
        assert optimal is not None  # planned at offset 0
        # optimal: (Cartesian trajectory, longitudinal states, lateral states)
        trajectory, lon, lat = optimal
        planner.record_state_and_input(trajectory.state_list[1 + offset])
        planner.reset(initial_state_cart=planner.record_state_list[-1],
                      initial_state_curv=(lon[1 + offset], lat[1 + offset]),
                      collision_checker=planner.collision_checker,
                      coordinate_system=planner.coordinate_system)
    return "", cycles


@dataclass(frozen=True)
class _Driven:
    """What the re-planning loop drove: why it stopped ("" at the goal), the states."""

    why: str
    cycles: int
    states: tuple[Any, ...]
    planning_s: float


def _run(problem: RoadProblem, deadline_s: float) -> _Driven:
    t0 = time.perf_counter()
    try:
        planner = _planner(problem)
        why, cycles = _drive(planner, problem, deadline_s)
    except Exception as exc:  # noqa: BLE001 - the planner asserts and raises its own kinds
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return _Driven(f"the reactive planner failed: {type(exc).__name__}: {first}", 0, (),
                       time.perf_counter() - t0)
    return _Driven(why, cycles, tuple(planner.record_state_list), time.perf_counter() - t0)


def _run_within(problem: RoadProblem, deadline_s: float) -> _Driven:
    """:func:`_run` in a forked child killed at ``deadline_s`` (a planning cycle is not
    interruptible: on a busy machine one took several seconds), so the reference keeps
    the same limit as the project's planners; in this process where fork is missing."""
    import multiprocessing
    if "fork" not in multiprocessing.get_all_start_methods():
        return _run(problem, deadline_s)
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(problem, deadline_s, send), daemon=True)
    child.start()
    send.close()
    try:
        if receive.poll(max(0.0, deadline_s - time.perf_counter())):
            try:
                driven: _Driven = receive.recv()
                return driven
            except EOFError:
                return _Driven("the reactive planner's process ended without an answer", 0, (),
                               time.perf_counter() - t0)
        child.kill()
        return _Driven("timeout", 0, (), time.perf_counter() - t0)
    finally:
        child.join(1.0)
        receive.close()


def _child(problem: RoadProblem, deadline_s: float, send: Any) -> None:
    send.send(_run(problem, deadline_s))
    send.close()


def _solution(states: tuple[Any, ...], problem: RoadProblem) -> Any:
    """The driven states as a CommonRoad solution (KS, BMW 320i, JB1), positions moved
    from the rear axle to the centre (CommonRoad's convention), as the planner's own
    evaluation does."""
    from commonroad_rp.utility.evaluation import (
        create_full_solution_trajectory,
        create_planning_problem_solution,
    )
    config = _config(problem.dt_s)
    trajectory = create_full_solution_trajectory(config, list(states))
    return create_planning_problem_solution(config, trajectory, problem.scenario,
                                            problem.planning_problem)


def plan_reference(problem: RoadProblem, timeout_s: float) -> ReferenceResult:
    """Plan ``problem`` with the reactive planner within ``timeout_s`` and check the result
    (module doc)."""
    driven = _run_within(problem, time.perf_counter() + timeout_s)
    if driven.why:
        status = RoadPlanStatus.TIMEOUT if driven.why == "timeout" else RoadPlanStatus.NOT_FOUND
        return ReferenceResult(status, driven.why, driven.planning_s, cycles=driven.cycles,
                               num_states=len(driven.states))
    solution = _solution(driven.states, problem)
    t1 = time.perf_counter()
    verdict = check_solution(problem, solution)
    cost = solution_cost(problem, solution)
    check_s = time.perf_counter() - t1
    if verdict.valid:
        status, message = RoadPlanStatus.SOLVED, "solved"
    else:
        status = RoadPlanStatus.INVALID
        message = "; ".join(f"{c.check.value}: {c.detail}" for c in verdict.failed)
    return ReferenceResult(status, message, driven.planning_s, check_s, driven.cycles,
                           len(driven.states), verdict, cost)


__all__ = ["BACK_EXTENSION_M", "ReferenceResult", "SPEED_MARGIN_MPS", "UNBOUNDED_GOAL_STEPS",
           "extended", "plan_reference", "reference_available"]
