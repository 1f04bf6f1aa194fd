"""An independent reference for moving obstacles in metres (written apart from maps/moving.py).

Poses at a time, footprint distances and the space-time collision check of a timed path are
computed here from first principles (scalar Python, no numpy geometry of the project): a
box's distance in its own frame, a disc's from its centre, a polygon's from its edges with a
winding-number inside test. Used by the rasteriser tests, the node test and bench_moving.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def pose_at(entry: dict, t: float) -> tuple[float, float, float] | None:
    """Pose of a ``moving_obstacles`` entry (the file's mapping) at time t; None if absent."""
    start = float(entry.get("start_time_s", 0.0))
    if t < start - 1e-12:
        return None
    if "path" in entry:
        path = [list(map(float, p)) for p in entry["path"]]
        if len(path[0]) == 2:
            yaws = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(path, path[1:])]
            yaws = yaws + yaws[-1:] if yaws else [0.0]
            path = [[p[0], p[1], y] for p, y in zip(path, yaws)]
        if len(path) == 1:
            return tuple(path[0])  # type: ignore[return-value]
        u = (t - start) / float(entry["time_step_s"])
        if u >= len(path) - 1:
            return tuple(path[-1])  # type: ignore[return-value]
        i = int(math.floor(u))
        f = u - i
        a, b = path[i], path[i + 1]
        turn = math.pi - (math.pi - (b[2] - a[2])) % (2 * math.pi)  # in (-pi, pi]: half turns ccw
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * turn)
    x, y = map(float, entry["position"])
    vx, vy = map(float, entry.get("velocity", [0.0, 0.0]))
    yaw = float(entry["yaw_rad"]) if "yaw_rad" in entry else (
        math.atan2(vy, vx) if (vx or vy) else 0.0)
    return (x + vx * (t - start), y + vy * (t - start), yaw)


def _segment_distance(px, py, ax, ay, bx, by) -> float:
    ex, ey = bx - ax, by - ay
    n = ex * ex + ey * ey
    u = 0.0 if n == 0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / n))
    return math.hypot(px - ax - u * ex, py - ay - u * ey)


def _winding(px, py, poly) -> int:
    w = 0
    for (ax, ay), (bx, by) in zip(poly, poly[1:] + poly[:1]):
        cross = (bx - ax) * (py - ay) - (px - ax) * (by - ay)
        if ay <= py < by and cross > 0:
            w += 1
        elif by <= py < ay and cross < 0:
            w -= 1
    return w


def footprint_distance(entry: dict, pose: tuple[float, float, float], px: float, py: float) -> float:
    """Distance from a point to the entry's footprint at ``pose`` (0 inside)."""
    x, y, yaw = pose
    # the point in the obstacle's frame
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y)
    shape = entry.get("shape", "disc" if "radius" in entry else "polygon" if "footprint" in entry
                      else "box")
    if shape == "disc":
        return max(0.0, math.hypot(lx, ly) - float(entry["radius"]))
    if shape == "box":
        hx, hy = float(entry["size"][0]) / 2, float(entry["size"][1]) / 2
        return math.hypot(max(abs(lx) - hx, 0.0), max(abs(ly) - hy, 0.0))
    poly = [tuple(map(float, p)) for p in entry["footprint"]]
    if _winding(lx, ly, poly) != 0:
        return 0.0
    return min(_segment_distance(lx, ly, *a, *b) for a, b in zip(poly, poly[1:] + poly[:1]))


def clearance(entries: Sequence[dict], timed_path: Sequence[tuple[float, float, float]],
              samples_per_s: float = 200.0) -> tuple[float, float]:
    """(smallest distance from the vehicle's centre to any footprint, the time of it) along a
    timed path ``[(t, x, y), ...]`` (linear between its points), sampled every 1/samples_per_s s
    and at every path point; inf when no obstacle is ever present."""
    best, when = math.inf, math.nan
    for (t0, x0, y0), (t1, x1, y1) in zip(timed_path, timed_path[1:]):
        n = max(1, math.ceil((t1 - t0) * samples_per_s))
        for j in range(n + 1):
            f = j / n
            t, x, y = t0 + f * (t1 - t0), x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            for entry in entries:
                pose = pose_at(entry, t)
                if pose is None:
                    continue
                d = footprint_distance(entry, pose, x, y)
                if d < best:
                    best, when = d, t
    return best, when
