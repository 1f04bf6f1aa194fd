"""Robot footprints as Nav2's costmap defines them (``robot_radius`` or ``footprint``).

Nav2 (``nav2_costmap_2d/footprint.cpp``, Jazzy): a ``footprint`` parameter is a string
``"[[x, y], [x, y], ...]"`` of at least three points in the robot frame (metres); without one,
``robot_radius`` makes a 16-gon of that radius. Either is padded by ``footprint_padding``
(each coordinate moved away from zero by the padding). The inscribed radius (what the
inflation layer calls inscribed) is the smallest distance from the centre to a vertex or
edge of the padded polygon, the circumscribed radius the largest.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from ..results import ErrorCode, FixedCodeError

#: Points of the polygon Nav2 makes from ``robot_radius``.
RADIUS_POLYGON_POINTS = 16


class FootprintError(FixedCodeError, ValueError):
    """A footprint parameter that is not a polygon; the message is one line."""

    CODE = ErrorCode.INVALID_PARAMETER


@dataclass(frozen=True)
class Footprint:
    """A padded robot footprint.

    Attributes
    ----------
    points_m : tuple of (x, y)
        The padded polygon in the robot frame, metres (for ``robot_radius``: Nav2's 16-gon).
    radius_m : float or None
        ``robot_radius`` when the footprint is the disc case (Nav2's ``use_radius``: path checks
        look at the centre cell only), None for a ``footprint`` polygon.
    """

    points_m: tuple[tuple[float, float], ...]
    radius_m: float | None = None

    @property
    def is_disc(self) -> bool:
        return self.radius_m is not None

    @property
    def inscribed_radius_m(self) -> float:
        return _min_max_distances(self.points_m)[0]

    @property
    def circumscribed_radius_m(self) -> float:
        return _min_max_distances(self.points_m)[1]

    def at_pose(self, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
        """The polygon placed at a pose (array of shape (n, 2), metres), as Nav2 orients it."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        pts = np.asarray(self.points_m, dtype=float)
        return np.column_stack((x_m + pts[:, 0] * c - pts[:, 1] * s,
                                y_m + pts[:, 0] * s + pts[:, 1] * c))

    def describe(self) -> str:
        if self.radius_m is not None:
            return f"robot_radius {self.radius_m:g} m"
        return f"footprint of {len(self.points_m)} points"


def _sign0(v: float) -> float:
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


def _pad(points: list[tuple[float, float]], padding_m: float) -> tuple[tuple[float, float], ...]:
    return tuple((x + _sign0(x) * padding_m, y + _sign0(y) * padding_m) for x, y in points)


def _distance_to_segment(ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from the origin to the segment a-b (Nav2's distanceToLine)."""
    dx, dy = bx - ax, by - ay
    length_sq = dx * dx + dy * dy
    t = -1.0 if length_sq == 0 else (-ax * dx - ay * dy) / length_sq
    if t < 0:
        px, py = ax, ay
    elif t > 1:
        px, py = bx, by
    else:
        px, py = ax + t * dx, ay + t * dy
    return math.hypot(px, py)


def _min_max_distances(points: tuple[tuple[float, float], ...]) -> tuple[float, float]:
    lo, hi = math.inf, 0.0
    for i, (ax, ay) in enumerate(points):
        bx, by = points[(i + 1) % len(points)]
        vertex, edge = math.hypot(ax, ay), _distance_to_segment(ax, ay, bx, by)
        lo, hi = min(lo, vertex, edge), max(hi, vertex, edge)
    return lo, hi


def footprint_from_radius(radius_m: float, padding_m: float = 0.0) -> Footprint:
    """Nav2's footprint of ``robot_radius``: a padded 16-gon, checked as a disc."""
    if not math.isfinite(radius_m) or radius_m < 0:
        raise FootprintError(f"robot_radius must be a finite number >= 0, got {radius_m!r}")
    n = RADIUS_POLYGON_POINTS
    points = [(math.cos(i * 2 * math.pi / n) * radius_m, math.sin(i * 2 * math.pi / n) * radius_m)
              for i in range(n)]
    return Footprint(_pad(points, padding_m), radius_m=radius_m)


def footprint_from_string(text: str, padding_m: float = 0.0) -> Footprint:
    """A ``footprint`` parameter (``"[[x, y], [x, y], ...]"``, at least 3 points) padded."""
    try:
        value = json.loads(text)
    except ValueError:
        raise FootprintError(f"footprint {text!r} is not of the form [[x, y], [x, y], ...]") \
            from None
    if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p)
            for p in value):
        raise FootprintError(f"footprint {text!r} is not a list of [x, y] number pairs")
    if len(value) < 3:
        raise FootprintError(f"footprint {text!r} has {len(value)} points; a polygon needs at "
                             "least 3")
    points = [(float(x), float(y)) for x, y in value]
    if not all(math.isfinite(v) for p in points for v in p):
        raise FootprintError(f"footprint {text!r} has a coordinate that is not finite")
    return Footprint(_pad(points, padding_m))


def is_footprint_given(text: str) -> bool:
    """Nav2's rule: a footprint string other than "" and "[]" replaces robot_radius."""
    return text.strip() not in ("", "[]")


@dataclass(frozen=True)
class PlannerDisc:
    """The disc radius the planners check, and why (one line; "" when nothing to say)."""

    radius_m: float
    note: str = ""


def planner_disc(costmap_radius_m: float, node_radius_m: float,
                 node_default_m: float) -> PlannerDisc:
    """One source of truth for the planners' disc: ``global_costmap.robot_radius``.

    The node-level ``robot_radius`` is a deprecated alias: at its default it defers to the
    costmap's; set to anything else (a parameter file or a change at run time) it still
    wins, with a note naming the new parameter, unless it equals the costmap's anyway.
    """
    if abs(node_radius_m - node_default_m) <= 1e-12 or abs(node_radius_m - costmap_radius_m) <= 1e-12:
        return PlannerDisc(costmap_radius_m)
    return PlannerDisc(node_radius_m,
                       f"robot_radius is deprecated: its {node_radius_m:g} m is used by the "
                       f"planners instead of global_costmap.robot_radius {costmap_radius_m:g} m "
                       "(the hosted costmap's inflation and is_path_valid); set "
                       "global_costmap.robot_radius")
