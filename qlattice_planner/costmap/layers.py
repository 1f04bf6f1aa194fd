"""The static layer and the inflation layer, as nav2_costmap_2d (Jazzy) computes them.

Static layer (``StaticLayer::interpretValue``): an OccupancyGrid value equal to
``unknown_cost_value`` is NO_INFORMATION when ``track_unknown_space`` else FREE; a value
>= ``lethal_cost_threshold`` is LETHAL; anything else is FREE with ``trinary_costmap``, else
``value / lethal_cost_threshold * 254`` truncated. The master grid takes it unchanged (Nav2's
true overwrite).

Inflation layer (``InflationLayer``): around every LETHAL cell (and NO_INFORMATION cell with
``inflate_around_unknown``) each cell within ``ceil(inflation_radius / resolution)`` cells of
its nearest one gets ``computeCost(d)`` of that distance ``d`` in cells: 254 at 0, 253 while
``d * resolution <= inscribed_radius``, else ``int(252 * exp(-cost_scaling_factor *
(d * resolution - inscribed_radius)))``; the master keeps the larger of old and new cost,
and an unknown cell takes the new cost only when it is >= 253 (any cost > 0 with
``inflate_unknown``). Nav2 finds the nearest obstacle with a wavefront that carries each
cell's source obstacle to its neighbours; here it is the exact Euclidean distance transform
(``scipy.ndimage``), which is what that wavefront approximates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .costs import FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION


@dataclass(frozen=True)
class StaticLayerSettings:
    """Nav2's costmap-level parameters the static layer reads (Nav2's defaults)."""

    track_unknown_space: bool = False
    lethal_cost_threshold: int = 100
    unknown_cost_value: int = 255
    trinary_costmap: bool = True


@dataclass(frozen=True)
class InflationSettings:
    """The ``inflation_layer`` plugin's parameters (Nav2's defaults)."""

    inflation_radius_m: float = 0.55
    cost_scaling_factor: float = 10.0
    inflate_unknown: bool = False
    inflate_around_unknown: bool = False


def static_layer(occupancy: np.ndarray, s: StaticLayerSettings) -> np.ndarray:
    """Costs (uint8) of OccupancyGrid values (int8, -1..100) read as Nav2's static layer."""
    value = np.asarray(occupancy).astype(np.int8).view(np.uint8)  # -1 is 255, as in C++
    threshold = max(min(int(s.lethal_cost_threshold), 100), 0)
    unknown_value = int(s.unknown_cost_value) & 0xFF
    if s.trinary_costmap or threshold == 0:
        other = np.zeros(value.shape, dtype=np.uint8)
    else:
        other = np.trunc(value.astype(np.float64) / threshold * LETHAL_OBSTACLE).astype(np.uint8)
    out = np.where(value >= threshold, np.uint8(LETHAL_OBSTACLE), other)
    unknown_cost = NO_INFORMATION if s.track_unknown_space else FREE_SPACE
    return np.where(value == unknown_value, np.uint8(unknown_cost), out).astype(np.uint8)


def cell_inflation_radius(inflation_radius_m: float, resolution_m: float) -> int:
    """Nav2's ``cellDistance``: the radius in cells, rounded up."""
    return int(max(0.0, math.ceil(inflation_radius_m / resolution_m)))


def cost_of_distance(distance_cells: float, resolution_m: float, inscribed_radius_m: float,
                     cost_scaling_factor: float) -> int:
    """Nav2's ``computeCost`` of a distance in cells."""
    if distance_cells == 0:
        return LETHAL_OBSTACLE
    if distance_cells * resolution_m <= inscribed_radius_m:
        return INSCRIBED_INFLATED_OBSTACLE
    factor = math.exp(-1.0 * cost_scaling_factor * (distance_cells * resolution_m
                                                   - inscribed_radius_m))
    return int((INSCRIBED_INFLATED_OBSTACLE - 1) * factor)


def _cost_cache(radius_cells: int, resolution_m: float, inscribed_radius_m: float,
                s: InflationSettings) -> np.ndarray:
    """Cost by (|dx|, |dy|) cell offset, as Nav2 caches it (distance ``hypot(dx, dy)``)."""
    n = radius_cells + 2
    cache = np.zeros((n, n), dtype=np.uint8)
    for i in range(n):
        for j in range(n):
            cache[i, j] = cost_of_distance(math.hypot(i, j), resolution_m, inscribed_radius_m,
                                           s.cost_scaling_factor)
    return cache


def inflation_layer(master: np.ndarray, resolution_m: float, inscribed_radius_m: float,
                    s: InflationSettings) -> np.ndarray:
    """The master costs (uint8, shape (h, w)) with the inflation layer applied (a new array)."""
    costs = np.asarray(master, dtype=np.uint8)
    radius = cell_inflation_radius(s.inflation_radius_m, resolution_m)
    sources = costs == LETHAL_OBSTACLE
    if s.inflate_around_unknown:
        sources |= costs == NO_INFORMATION
    if radius == 0 or not sources.any():
        return costs.copy()
    nearest = ndimage.distance_transform_edt(~sources, return_distances=False,
                                             return_indices=True)
    rows, cols = np.indices(costs.shape)
    dy = np.abs(rows - nearest[0])
    dx = np.abs(cols - nearest[1])
    within = np.hypot(dx, dy) <= radius
    cache = _cost_cache(radius, resolution_m, inscribed_radius_m, s)
    new = np.zeros(costs.shape, dtype=np.uint8)
    new[within] = cache[dx[within], dy[within]]
    unknown = costs == NO_INFORMATION
    takes = new > FREE_SPACE if s.inflate_unknown else new >= INSCRIBED_INFLATED_OBSTACLE
    out = np.maximum(costs, new)
    replace = within & unknown & takes
    out[replace] = new[replace]
    return out
