"""The classical planner beside the Grover one: lattice A* on the same map and lattice.

:func:`plan_astar_on_map` takes exactly the request of
:func:`~qlattice_planner.mapplan.planner.plan_on_map` (the lattice grid, start and
goal in metres, :class:`~.options.MapPlanOptions`) and answers the same
:class:`~.report.MapPlanResult`: the same goal region (position and heading
tolerance), start class, primitive costs and path geometry, the same smoother,
``planner: lattice-astar`` and no Grover segment. It is
``qlattice-plan astar --map`` and the node's ``LatticeAStar`` planner id, and
the side-by-side reference of every whole-map benchmark row.

The search is :func:`~qlattice_planner.classical.lattice_astar.lattice_astar`
with the grid cost-to-go (the one the segments use, :mod:`.costtogo`) as its
heuristic; its per-grid successor table is cached like the grid graph.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..classical.lattice_astar import LatticePath, cost_per_cell, lattice_astar
from ..classical.spacetime_astar import TimedLatticePath, spacetime_lattice_astar
from ..lattice import Configuration
from ..maps.lattice_builder import LatticeGrid
from ..maps.moving import RasterStoppedError, rasterise
from ..results import ErrorCode, Limit
from .costtogo import ASTAR_CORRIDOR_FACTOR, goal_directed_cost_to_go
from .geometry import path_length_m, timed_path_poses
from .goals import GoalRegion, goal_region, start_class
from .motions import estimate_occupied, successor_table
from .options import MapPlanOptions, PlannerKind, Pose2D
from .report import MapPlanResult, MapPlanTimes
from .smoother import smooth_path
from .state import check_request, configuration_list


def plan_astar_on_map(grid: LatticeGrid, start: Pose2D, goal: Pose2D, options: MapPlanOptions,
                      should_cancel: Callable[[], bool] | None = None) -> MapPlanResult:
    """Plan from ``start`` to ``goal`` (metres, map frame) by lattice A*.

    Raises MapPlanError like :func:`~qlattice_planner.mapplan.planner.plan_on_map`.
    """
    t0 = time.perf_counter()
    res = grid.lattice_resolution_m
    prims = options.primitives_on(res)
    checked = check_request(grid, start, goal, options)
    warnings, region = list(checked.warnings), checked.region
    sx, sy = checked.start_cell
    deadline = None if options.timeout_s is None else t0 + options.timeout_s
    code, message = ErrorCode.NONE, ""
    ended_by: Limit | None = None   # the limit that ended the search, if one did

    def should_stop() -> bool:
        return bool((should_cancel is not None and should_cancel())
                    or (deadline is not None and time.perf_counter() > deadline))

    tc = time.perf_counter()
    ctg = goal_directed_cost_to_go(estimate_occupied(grid, options.footprint_m), region.cells,
                                   (sx, sy), grid.cell_cost,
                                   options.cost_weight, should_stop,
                                   corridor_factor=ASTAR_CORRIDOR_FACTOR, with_lower_bound=True)
    h = ctg.h
    cost_to_go_s = time.perf_counter() - tc
    c0, assumed = start_class(prims, start, h, (sx, sy), options.start_class)
    if assumed:
        warnings.append(assumed)
    h0 = float(h[sy, sx])
    found = None
    if should_stop():   # the cost-to-go took the time (a detour, a loaded machine)
        canceled = should_cancel is not None and should_cancel()
        code, ended_by = ((ErrorCode.CANCELED, None) if canceled
                          else (ErrorCode.TIMEOUT, Limit.TIME))
        message = ("request canceled" if canceled else
                   f"planning exceeded {options.timeout_s:g} s (in the grid cost-to-go)")
    elif not math.isfinite(h0):
        code, message = (ErrorCode.NO_VALID_PATH,
                         "the goal region is not connected to the start on the inflated "
                         "lattice grid")
    elif options.moving_obstacles:
        found = _spacetime(grid, options, Configuration(sx, sy, c0), region,
                           ctg.lower_bound(), should_stop)
    else:
        table = successor_table(grid, prims, options.cost_weight)
        # beyond the settled corridor the bound of the search: still a lower bound
        found = lattice_astar(table, None, Configuration(sx, sy, c0), region.cells,
                              goal_classes=region.classes, heuristic=ctg.lower_bound(),
                              euclidean_floor=False, should_stop=should_cancel,
                              deadline=deadline)
    if found is not None:
        if found.found:
            moves = sum(1 for _, p in found.steps if not p.is_null)
            message = f"goal region reached: {moves} primitives, cost " \
                      f"{found.cost:.3f} cells, {found.expansions} expansions"
        elif found.stopped in ("should_stop", "deadline"):
            canceled = should_cancel is not None and should_cancel()
            code, ended_by = ((ErrorCode.CANCELED, None) if canceled
                              else (ErrorCode.TIMEOUT, Limit.TIME))
            message = ("request canceled" if canceled else
                       f"planning exceeded {options.timeout_s:g} s ({found.expansions} "
                       f"expansions)")
        else:
            code, message = (ErrorCode.NO_VALID_PATH,
                             f"no primitive sequence leads from the start to the goal region "
                             f"({found.expansions} expansions{', limit' if found.stopped else ''})")
    steps = found.steps if found is not None and found.found else []
    origin = Configuration(sx, sy, c0)
    end = found.end if found is not None and found.found and found.end is not None else origin
    poses, times = timed_path_poses(steps, origin, prims, res, grid.origin_xy_m,
                                    options.step_duration_s, (start.x_m, start.y_m, start.yaw_rad))
    smoothing = None
    moving = len(options.moving_obstacles)
    if options.smooth and steps and not moving:
        # the smoother moves the poses one for one: each keeps its planned time
        poses, smoothing = smooth_path(poses, grid, prims.has_headings, should_stop,
                                       options.footprint_clearance_m)
        if smoothing.interrupted:
            warnings.append("smoothing stopped early (a cancel or the deadline): the rest of "
                            "the path keeps the primitives' poses")
    ex, ey = grid.cell_center(end.x, end.y)
    total = time.perf_counter() - t0
    return MapPlanResult(
        code, limit=ended_by, reached=bool(found is not None and found.found),
        path=[list(p) for p in poses], length_m=path_length_m(poses),
        start_configuration=configuration_list(prims, origin), goal_cell=list(region.goal_cell),
        goal_classes=[prims.classes[c] for c in region.classes],
        cost_to_go_start_m=h0 * res if math.isfinite(h0) else None,
        times=MapPlanTimes(cost_to_go_s, total, 0.0, total),
        final_position_error_m=math.hypot(ex - goal.x_m, ey - goal.y_m),
        final_yaw_error_rad=(prims.heading_gap_rad(end.c, goal.yaw_rad)
                             if goal.yaw_rad is not None and prims.has_headings else None),
        lattice_resolution_m=res, cost_to_go=h, depth=0, backend="", policy="",
        message=message, warnings=tuple(warnings), planner=PlannerKind.LATTICE_ASTAR,
        expansions=None if found is None else found.expansions,
        path_cost=found.cost if found is not None and found.found else None,
        smoothing=smoothing, path_times_s=tuple(times), moving_obstacles=moving,
        path_steps=len(steps), step_duration_s=options.step_duration_s,
        classical_inputs=((f"spatiotemporal lattice A* among {moving} moving obstacles "
                           "rasterised per step (the static grid cost-to-go as its heuristic)",)
                          if moving else ()))


def _spacetime(grid: LatticeGrid, options: MapPlanOptions, start: Configuration,
               region: GoalRegion, h: np.ndarray, should_stop: Callable[[], bool]
               ) -> LatticePath | TimedLatticePath:
    """The spatiotemporal lattice A* among the moving obstacles. Waits cost nothing, so
    its states repeat a configuration at every step: the horizon is bounded by twice the
    steps of the static lattice A*'s path plus four segments of ``depth`` (a path that
    must wait longer is not searched for; the message says the horizon)."""
    prims = options.primitives_on(grid.lattice_resolution_m)
    goal = region.configurations(len(prims.classes))
    static = lattice_astar(successor_table(grid, prims, options.cost_weight), None, start, goal,
                           heuristic=h, should_stop=should_stop)
    if not static.found:
        return static
    horizon = 2 * len(static.steps) + 4 * options.depth

    def during(k: int) -> np.ndarray:
        frames = rasterise(grid, options.moving_obstacles, options.vehicle_radius_m,
                           options.step_duration_s, 1, first_step=k, should_stop=should_stop)
        return np.asarray(frames[0], dtype=bool)

    heuristic = np.where(np.isfinite(h), h * cost_per_cell(prims), np.inf)
    try:
        return spacetime_lattice_astar(grid.occupied, prims, start, goal, during, heuristic,
                                       horizon, grid.cell_cost, options.cost_weight,
                                       should_stop=should_stop)
    except RasterStoppedError:
        return LatticePath(False, math.inf, stopped="should_stop")


def goal_configurations(grid: LatticeGrid, options: MapPlanOptions, goal: Pose2D) -> np.ndarray:
    """bool (classes, height, width) of the goal region of a request (for references)."""
    region = goal_region(grid, options.primitives, goal, options.goal_tolerance_m,
                         options.goal_yaw_tolerance_rad)
    return region.configurations(len(options.primitives.classes))
