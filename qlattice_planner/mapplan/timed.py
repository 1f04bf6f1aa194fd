"""Receding-horizon segments in space-time: moving obstacles on a segment's window.

Every segment starts at the absolute step the executed segments reached (``steps_done``):
its window's scenario gets the cells the moving obstacles (metres,
:mod:`qlattice_planner.maps.moving`) occupy during the window's steps ``steps_done`` ..
``steps_done + d - 1``, rasterised with the robot radius, as a
:class:`~qlattice_planner.lattice.StepOccupancy`; its oracle then has step-indexed V
(no extra qubits). Its last step must also stay clear of what the obstacles occupy during
the next d steps, so that every segment ends where the vehicle could wait. The cost-to-go
the segments descend stays static (the obstacles move, the map's distances do not); only
what each step may do changes.
"""

from __future__ import annotations

from ..lattice import Configuration, MotionPrimitive, PrimitiveSet, StepOccupancy, Trajectory
from ..maps.moving import rasterise
from .options import MapPlanOptions
from .segment import Window

#: Segments after a segment whose occupancy its last step must also be clear of.
LOOKAHEAD_SEGMENTS = 1


def with_moving_obstacles(win: Window, options: MapPlanOptions, first_step: int) -> None:
    """Give the window's scenario the moving obstacles of its steps (in place).

    The last step also counts the cells occupied during the d steps after the segment
    (:data:`LOOKAHEAD_SEGMENTS`): a segment may only end, and pass in its last step, where
    the vehicle could then wait a whole segment, so the receding horizon never drives into a
    place an obstacle is about to sweep over (and a next segment can always wait there)."""
    depth = win.scenario.depth
    ahead = LOOKAHEAD_SEGMENTS * depth
    during = rasterise(win.grid, options.moving_obstacles, options.vehicle_radius_m,
                       options.step_duration_s, depth + ahead, first_step=first_step)
    steps = during[:depth].copy()
    steps[-1] |= during[depth:].any(axis=0)
    moving = (StepOccupancy(steps),) if steps.any() else ()
    win.scenario = win.scenario.with_changes(
        moving_obstacles=moving, step_duration_s=options.step_duration_s).use_tables(win.tables)


def timed_steps(traj: Trajectory, primitives: PrimitiveSet
                ) -> list[tuple[Configuration, MotionPrimitive]]:
    """Every step of a trajectory with the configuration it starts from; a wait (code 0 of
    ``step_codes``) is the class's null primitive. Without step codes: its primitives."""
    if not traj.step_codes:
        return list(zip(traj.configurations[:-1], traj.primitives))
    out: list[tuple[Configuration, MotionPrimitive]] = []
    moves = iter(zip(traj.configurations[:-1], traj.primitives))
    conf = traj.configurations[0]
    for code in traj.step_codes:
        if code == 0:
            out.append((conf, MotionPrimitive.null(conf.c)))
            continue
        start, prim = next(moves)
        out.append((start, prim))
        conf = Configuration(start.x + prim.dx, start.y + prim.dy, prim.end_class)
    return out
