"""The goal region of a map plan and the start configuration.

The goal region is a set of lattice configurations: every free cell whose
centre lies within ``goal_tolerance_m`` of the goal point, plus the goal's own
cell, and, on a heading lattice with a goal yaw, only the classes within
``goal_yaw_tolerance_rad`` of that yaw (always including the nearest one). A
lattice without headings, or a goal without yaw, accepts every class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..lattice import PrimitiveSet
from ..maps.lattice_builder import LatticeGrid
from ..maps.moving import MAX_COORDINATE_M
from ..results import ErrorCode
from .options import MapPlanError, Pose2D


@dataclass(frozen=True)
class GoalRegion:
    """Goal cells and goal classes.

    Attributes
    ----------
    cells : ndarray of bool (height, width)
        Free cells within the position tolerance.
    classes : tuple of int
        Accepted classes (all when the heading is free).
    heading_free : bool
        True when every class is accepted.
    goal_cell : tuple of int
    """

    cells: np.ndarray
    classes: tuple[int, ...]
    heading_free: bool
    goal_cell: tuple[int, int]

    def contains(self, x: int, y: int, c: int) -> bool:
        return bool(self.cells[y, x]) and c in self.classes

    def configurations(self, num_classes: int) -> np.ndarray:
        """bool (classes, height, width) of the goal configurations."""
        out = np.zeros((num_classes,) + self.cells.shape, dtype=bool)
        for c in self.classes:
            out[c] = self.cells
        return out


def check_pose(pose: Pose2D, what: str) -> None:
    """MapPlanError ``INVALID_POSE`` for a pose with a non-finite coordinate or one
    beyond :data:`MAX_COORDINATE_M`: where poses enter the map planners."""
    values = (pose.x_m, pose.y_m) + (() if pose.yaw_rad is None else (pose.yaw_rad,))
    if not all(math.isfinite(v) for v in values):
        raise MapPlanError(ErrorCode.INVALID_POSE, f"{what} pose ({pose.x_m:.6g}, {pose.y_m:.6g}, "
                                                   f"yaw {pose.yaw_rad}) is not finite")
    if max(abs(pose.x_m), abs(pose.y_m)) > MAX_COORDINATE_M:
        raise MapPlanError(ErrorCode.INVALID_POSE,
                           f"{what} pose rejected: position ({pose.x_m:.6g}, {pose.y_m:.6g}) m "
                           f"lies beyond the planner's range of +-{MAX_COORDINATE_M:g} m")


def cell_of(grid: LatticeGrid, pose: Pose2D, what: str) -> tuple[int, int]:
    """Lattice cell of a pose; MapPlanError ``<WHAT>_OUTSIDE_MAP`` when none, or
    ``INVALID_POSE`` (:func:`check_pose`)."""
    check_pose(pose, what)
    cell = grid.world_to_cell(pose.x_m, pose.y_m)
    if cell is None:
        ox, oy = grid.origin_xy_m
        res = grid.lattice_resolution_m
        code = ErrorCode.START_OUTSIDE_MAP if what == "start" else ErrorCode.GOAL_OUTSIDE_MAP
        raise MapPlanError(code,
                           f"{what} ({pose.x_m:.3f}, {pose.y_m:.3f}) m is outside the "
                           f"{grid.width}x{grid.height} lattice spanning [{ox:.3f}, "
                           f"{ox + grid.width * res:.3f}] x [{oy:.3f}, {oy + grid.height * res:.3f}] m")
    return int(cell[0]), int(cell[1])


def goal_region(grid: LatticeGrid, primitives: PrimitiveSet, goal: Pose2D,
                tolerance_m: float, yaw_tolerance_rad: float) -> GoalRegion:
    """The goal region (module docstring); MapPlanError when it holds no free cell."""
    gx, gy = cell_of(grid, goal, "goal")
    res = grid.lattice_resolution_m
    # only the box of cells the tolerance can reach (a whole-grid distance took 10-60 ms)
    reach = int(math.ceil(tolerance_m / res)) + 2 if math.isfinite(tolerance_m) else grid.width
    x0, x1 = max(0, gx - reach), min(grid.width, gx + reach + 1)
    y0, y1 = max(0, gy - reach), min(grid.height, gy + reach + 1)
    xs = grid.origin_xy_m[0] + (np.arange(x0, x1) + 0.5) * res
    ys = grid.origin_xy_m[1] + (np.arange(y0, y1) + 0.5) * res
    near = np.zeros((grid.height, grid.width), dtype=bool)
    near[y0:y1, x0:x1] = np.hypot(xs[None, :] - goal.x_m, ys[:, None] - goal.y_m) \
        <= tolerance_m + 1e-9
    near[gy, gx] = True
    cells = near & ~grid.occupied
    if not cells.any():
        raise MapPlanError(ErrorCode.GOAL_OCCUPIED,
                           f"goal ({goal.x_m:.3f}, {goal.y_m:.3f}) m lies in occupied lattice cell "
                           f"({gx}, {gy}) and no free cell centre is within the goal tolerance "
                           f"{tolerance_m:g} m")
    n = len(primitives.classes)
    if goal.yaw_rad is None or not primitives.has_headings:
        return GoalRegion(cells, tuple(range(n)), True, (gx, gy))
    gaps = [primitives.heading_gap_rad(c, goal.yaw_rad) for c in range(n)]
    nearest = min(range(n), key=lambda c: gaps[c])
    classes = tuple(c for c in range(n) if gaps[c] <= yaw_tolerance_rad + 1e-9 or c == nearest)
    return GoalRegion(cells, classes, len(classes) == n, (gx, gy))


def _heading_class(primitives: PrimitiveSet, yaw_rad: float) -> int:
    """The class nearest ``yaw_rad`` on a lattice with headings."""
    c = primitives.nearest_heading_class(yaw_rad)
    if c is None:
        raise ValueError("the primitive set has no class headings")
    return c


def start_class(primitives: PrimitiveSet, start: Pose2D, h: np.ndarray,
                cell: tuple[int, int], chosen: int | None) -> tuple[int, str]:
    """Class of the start configuration and a note ("" when nothing was assumed).

    An explicit class wins; a heading lattice takes the class nearest the start
    yaw, or without a yaw the class nearest the direction of steepest descent of
    the cost-to-go h (toward the goal); any other lattice takes class 0.
    """
    if chosen is not None:
        return chosen, ""
    if not primitives.has_headings:
        return 0, ""
    if start.yaw_rad is not None:
        return _heading_class(primitives, start.yaw_rad), ""
    x, y = cell
    best, direction = math.inf, 0.0
    height, width = h.shape
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            nx, ny = x + dx, y + dy
            if (dx or dy) and 0 <= nx < width and 0 <= ny < height:
                slope = (h[ny, nx] - h[y, x]) / math.hypot(dx, dy)
                if slope < best:
                    best, direction = slope, math.atan2(dy, dx)
    c = _heading_class(primitives, direction)
    return c, (f"start yaw not given: heading {primitives.classes[c]} "
               f"({math.degrees(primitives.class_headings_rad[c]):.1f} deg) toward the goal assumed")
