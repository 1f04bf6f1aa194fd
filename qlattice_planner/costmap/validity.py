"""Footprint collision checks on a costmap and Nav2 Jazzy's IsPathValid answer.

Nav2 Jazzy's ``PlannerServer::isPathValid``: an empty path is invalid; the check starts at the
pose closest to the robot (poses already passed are not checked); with ``robot_radius`` (the
disc case) a pose is invalid when its centre cell is LETHAL or INSCRIBED or outside the map,
with a ``footprint`` when the footprint's cost is LETHAL (``FootprintCollisionChecker``: any
vertex outside the map is LETHAL, else the highest cost on the polygon's outline, Bresenham
lines between the vertices' cells). Differences here, each stricter or more informative:
the cells inside the polygon count too (a lethal cell the outline misses is still a
collision); NO_INFORMATION makes a pose invalid unless unknown space is allowed (Nav2 Jazzy
lets it pass); and ``invalid_pose_indices`` lists every invalid pose from the first checked
one (Nav2 Jazzy stops at the first and leaves the list empty), so ``is_valid`` is the same.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .costmap import Costmap
from .costs import INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION
from .footprint import Footprint


@dataclass(frozen=True)
class PathValidity:
    """The answer to one IsPathValid request.

    Attributes
    ----------
    is_valid : bool
    invalid_pose_indices : tuple of int
        Every pose (index into the request's path) found invalid, in order.
    first_checked_index : int
        The pose the check started at (the one closest to the robot; 0 without a robot pose).
    reason : str
        One line: why the path is invalid ("" when valid).
    """

    is_valid: bool
    invalid_pose_indices: tuple[int, ...]
    first_checked_index: int
    reason: str = ""


def _line_cells(x0: int, y0: int, x1: int, y1: int) -> list[tuple[int, int]]:
    """Bresenham's cells from (x0, y0) to (x1, y1), both ends included (Nav2's LineIterator)."""
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    sx, sy = (1 if x1 >= x0 else -1), (1 if y1 >= y0 else -1)
    cells = []
    x, y = x0, y0
    if dx >= dy:
        num = dx // 2
        for _ in range(dx + 1):
            cells.append((x, y))
            num += dy
            if num >= dx:
                num -= dx
                y += sy
            x += sx
    else:
        num = dy // 2
        for _ in range(dy + 1):
            cells.append((x, y))
            num += dx
            if num >= dy:
                num -= dy
                x += sx
            y += sy
    return cells


def _inside_cells(costmap: Costmap, polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mx, my) of the cells whose centres lie inside the polygon (even-odd rule)."""
    ox, oy = costmap.origin_xy_m
    res = costmap.resolution_m
    lo = np.floor((polygon.min(axis=0) - (ox, oy)) / res).astype(int)
    hi = np.floor((polygon.max(axis=0) - (ox, oy)) / res).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, (costmap.size_x - 1, costmap.size_y - 1))
    if (hi < lo).any():
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    mxs, mys = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    px, py = ox + (mxs + 0.5) * res, oy + (mys + 0.5) * res
    inside = np.zeros(mxs.shape, dtype=bool)
    n = len(polygon)
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i], polygon[(i + 1) % n]
        crosses = (ay > py) != (by > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = ax + (py - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (px < x_at)
    return mxs[inside], mys[inside]


def footprint_cells(costmap: Costmap, footprint: Footprint, x_m: float, y_m: float,
                    yaw_rad: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The cells a polygon footprint covers at a pose (outline and inside: arrays mx, my), or
    None when a vertex lies outside the map (Nav2: lethal)."""
    polygon = footprint.at_pose(x_m, y_m, yaw_rad)
    corners = [costmap.world_to_map(float(px), float(py)) for px, py in polygon]
    if any(c is None for c in corners):
        return None
    outline = [cell for i, a in enumerate(corners)
               for cell in _line_cells(*a, *corners[(i + 1) % len(corners)])]  # type: ignore[misc]
    inside_x, inside_y = _inside_cells(costmap, polygon)
    mx = np.concatenate((np.array([c[0] for c in outline], dtype=int), inside_x))
    my = np.concatenate((np.array([c[1] for c in outline], dtype=int), inside_y))
    return mx, my


def pose_cost(costmap: Costmap, footprint: Footprint, x_m: float, y_m: float,
              yaw_rad: float) -> tuple[int, bool]:
    """(highest cost the robot touches at the pose, whether any touched cell is unknown).

    The disc case reads the centre cell; a polygon its cells (:func:`footprint_cells`).
    Outside the map the cost is LETHAL.
    """
    if footprint.is_disc:
        cell = costmap.world_to_map(x_m, y_m)
        if cell is None:
            return LETHAL_OBSTACLE, False
        cost = int(costmap.costs[cell[1], cell[0]])
        return cost, cost == NO_INFORMATION
    cells = footprint_cells(costmap, footprint, x_m, y_m, yaw_rad)
    if cells is None:
        return LETHAL_OBSTACLE, False
    touched = costmap.costs[cells[1], cells[0]]
    unknown = bool((touched == NO_INFORMATION).any())
    known = touched[touched != NO_INFORMATION]
    return (int(known.max()) if known.size else 0), unknown


def _blocked(costmap: Costmap, footprint: Footprint, pose: tuple[float, float, float],
             allow_unknown: bool) -> str:
    """Why a pose is invalid ("" when it is not)."""
    cost, unknown = pose_cost(costmap, footprint, *pose)
    limit = INSCRIBED_INFLATED_OBSTACLE if footprint.is_disc else LETHAL_OBSTACLE
    if cost >= limit:
        return "lethal" if cost == LETHAL_OBSTACLE else "inscribed"
    if unknown and not allow_unknown:
        return "unknown"
    return ""


def check_path(costmap: Costmap, poses: Sequence[tuple[float, float, float]],
               footprint: Footprint, allow_unknown: bool,
               robot_xy_m: tuple[float, float] | None = None) -> PathValidity:
    """IsPathValid on a costmap: every pose from the one closest to the robot (or the first)."""
    if not poses:
        return PathValidity(False, (), 0, "the path has no poses")
    start = 0
    if robot_xy_m is not None:
        rx, ry = robot_xy_m
        start = min(range(len(poses)), key=lambda i: math.hypot(poses[i][0] - rx,
                                                                poses[i][1] - ry))
    invalid, first_reason = [], ""
    for i in range(start, len(poses)):
        why = _blocked(costmap, footprint, poses[i], allow_unknown)
        if why:
            invalid.append(i)
            first_reason = first_reason or (f"pose {i} at ({poses[i][0]:.3f}, {poses[i][1]:.3f}) "
                                            f"touches {why} cost ({footprint.describe()})")
    return PathValidity(not invalid, tuple(invalid), start, first_reason)
