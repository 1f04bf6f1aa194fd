"""The space-time figure of a whole-map plan among moving obstacles (``--plot``).

The figure (:mod:`qlattice_planner.plots.spacetime`) is drawn on the part of the lattice
around the path (10 cells of margin): its static obstacles, the moving obstacles'
cells rasterised per step as the planner saw them, and the vehicle at every step
boundary (its pose interpolated at k x step_duration_s) with the cells its poses lie in
during each step.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..mapplan import MapPlanOptions, MapPlanResult
from ..maps.lattice_builder import LatticeGrid, window
from ..maps.moving import rasterise

MARGIN_CELLS = 10


def plot_map_spacetime(grid: LatticeGrid, result: MapPlanResult, options: MapPlanOptions,
                       path: Path, title: str) -> None:
    from ..plots.spacetime import SpaceTime, plot_spacetime
    res, (ox, oy) = grid.lattice_resolution_m, grid.origin_xy_m
    poses = np.asarray(result.path, dtype=float).reshape(-1, 3)
    times = np.asarray(result.path_times_s or [0.0] * len(poses), dtype=float)
    cells = np.floor((poses[:, :2] - (ox, oy)) / res).astype(int)
    lo = np.maximum(cells.min(axis=0) - MARGIN_CELLS, 0)
    hi = np.minimum(cells.max(axis=0) + MARGIN_CELLS, (grid.width - 1, grid.height - 1))
    sub, _ = window(grid, [tuple(lo), tuple(hi)], int(hi[0] - lo[0] + 1),
                           int(hi[1] - lo[1] + 1))
    steps = max(1, result.path_steps)
    dt = options.step_duration_s
    moving = rasterise(sub, options.moving_obstacles, options.vehicle_radius_m, dt, steps)
    boundary = []
    for k in range(steps + 1):
        t = k * dt
        x = float(np.interp(t, times, poses[:, 0]))
        y = float(np.interp(t, times, poses[:, 1]))
        boundary.append(((x - sub.origin_xy_m[0]) / res, (y - sub.origin_xy_m[1]) / res))
    during = []
    for k in range(steps):
        inside = (times >= k * dt - 1e-9) & (times <= (k + 1) * dt + 1e-9)
        mine = {(int(math.floor((px - sub.origin_xy_m[0]) / res)),
                 int(math.floor((py - sub.origin_xy_m[1]) / res))) for px, py in poses[inside, :2]}
        during.append(sorted(mine))
    st = SpaceTime(np.asarray(sub.occupied), moving, boundary, during, dt, res, sub.origin_xy_m)
    plot_spacetime(st, path, title)
