"""Independent checks of whole-map plans, written apart from the planner.

The collision rule is the one a costmap applies, implemented by brute force:
a point collides when the map cell holding it is outside the map, or when some
occupied map cell (value >= threshold, or unknown) has its centre within the
robot radius of that cell's centre. Every pose and the straight segment between
consecutive poses are sampled at a quarter of a map cell.
"""

from __future__ import annotations

import math

import numpy as np


def blocked_map_cells(map_data, radius_m: float, threshold: int = 65) -> np.ndarray:
    """bool [my, mx]: cells a robot centre may not be in (brute force over obstacles)."""
    occ = np.asarray(map_data.occupancy)
    obstacle = (occ >= threshold) | (occ < 0)
    h, w = occ.shape
    blocked = obstacle.copy()
    r_cells = radius_m / map_data.resolution_m
    reach = int(math.floor(r_cells + 1e-9))
    for dy in range(-reach, reach + 1):   # every offset of the disk, one shifted OR each
        for dx in range(-reach, reach + 1):
            if dx * dx + dy * dy > r_cells ** 2 + 1e-9 or (dx, dy) == (0, 0):
                continue
            src = obstacle[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)]
            blocked[max(0, dy):h - max(0, -dy), max(0, dx):w - max(0, -dx)] |= src
    return blocked


def path_collisions(map_data, blocked: np.ndarray, path) -> list[tuple[float, float]]:
    """Sampled points of the path (poses and segments between them) that collide."""
    res = map_data.resolution_m
    x0, y0 = map_data.origin_xy_m
    h, w = blocked.shape
    bad = []
    pts = [tuple(p[:2]) for p in path]
    samples = [pts[0]]
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / (res / 4)))
        samples += [(ax + (bx - ax) * k / n, ay + (by - ay) * k / n) for k in range(1, n + 1)]
    for x, y in samples:
        mx, my = math.floor((x - x0) / res), math.floor((y - y0) / res)
        if not (0 <= mx < w and 0 <= my < h) or blocked[my, mx]:
            bad.append((x, y))
    return bad


def yaw_gap(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def path_revisits(path, radius_m: float = 0.15, gap_m: float = 1.0) -> list[int]:
    """Indices of poses within ``radius_m`` of an earlier pose that the path left more
    than ``gap_m`` of travel before (a loop), by brute force over all pose pairs."""
    pts = [tuple(p[:2]) for p in path]
    travel = [0.0]
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        travel.append(travel[-1] + math.hypot(bx - ax, by - ay))
    out = []
    for j, (x, y) in enumerate(pts):
        if any(travel[i] < travel[j] - gap_m and math.hypot(x - pts[i][0], y - pts[i][1]) < radius_m
               for i in range(j)):
            out.append(j)
    return out
