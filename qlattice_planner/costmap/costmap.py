"""The master costmap: the static layer and the inflation layer over a static map.

As Nav2's global costmap does with a static map (not rolling, size not locked), the master
grid takes the map's size, resolution and origin; the ``resolution`` parameter only matters
without a map. Clearing (Nav2's ClearEntireCostmap, ClearCostmapExceptRegion,
ClearCostmapAroundRobot) resets clearable layers; neither the static nor the inflation layer
is clearable in Nav2, so on this costmap every clear re-derives the master grid from the
static map (:func:`build_costmap`), which is what Nav2's costmap holds after one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..maps import MapData
from ..results import ErrorCode, FixedCodeError
from .costs import OCCUPANCY_OF_COST, occupancy_to_costs
from .footprint import Footprint
from .layers import InflationSettings, StaticLayerSettings, inflation_layer, static_layer

#: The plugin names this costmap knows, in Nav2's order (static first, inflation on top).
STATIC_LAYER, INFLATION_LAYER = "static_layer", "inflation_layer"
KNOWN_PLUGINS = (STATIC_LAYER, INFLATION_LAYER)


class CostmapError(FixedCodeError, ValueError):
    """A costmap setting that cannot be used; the message is one line."""

    CODE = ErrorCode.INVALID_PARAMETER


class ClearKind(Enum):
    """Nav2's three clearing services."""

    ENTIRELY = "clear_entirely_global_costmap"
    EXCEPT_REGION = "clear_except_global_costmap"
    AROUND_ROBOT = "clear_around_global_costmap"


@dataclass(frozen=True)
class CostmapSettings:
    """What the costmap is built with (the ``global_costmap`` parameters, checked)."""

    footprint: Footprint
    plugins: tuple[str, ...] = KNOWN_PLUGINS
    static: StaticLayerSettings = StaticLayerSettings()
    inflation: InflationSettings = InflationSettings()
    global_frame: str = "map"
    resolution_m: float = 0.05


def costmap_plugins(names: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """The ``plugins`` list checked: names of this costmap's layers, static_layer first."""
    plugins = tuple(names)
    unknown = [n for n in plugins if n not in KNOWN_PLUGINS]
    if unknown:
        raise CostmapError(f"global_costmap.plugins: {', '.join(map(repr, unknown))} is not a "
                           f"layer of this costmap (known: {', '.join(KNOWN_PLUGINS)})")
    if len(set(plugins)) != len(plugins) or not plugins or plugins[0] != STATIC_LAYER:
        raise CostmapError(f"global_costmap.plugins {list(plugins)} must start with "
                           f"'{STATIC_LAYER}' and name each layer once")
    return plugins


@dataclass(frozen=True)
class Costmap:
    """A master costmap grid.

    Attributes
    ----------
    costs : ndarray of uint8, shape (size_y, size_x)
        ``costs[my, mx]``, Nav2's values (0 free .. 254 lethal, 255 unknown).
    resolution_m : float
    origin_xy_m : tuple of float
        World position of the outer corner of cell (0, 0).
    frame_id : str
    inscribed_radius_m : float
        The footprint's inscribed radius the inflation used.
    from_costmap : bool
        The static map was a published costmap already (read back, not inflated again).
    """

    costs: np.ndarray
    resolution_m: float
    origin_xy_m: tuple[float, float]
    frame_id: str
    inscribed_radius_m: float
    from_costmap: bool = False

    @property
    def size_x(self) -> int:
        return int(self.costs.shape[1])

    @property
    def size_y(self) -> int:
        return int(self.costs.shape[0])

    def world_to_map(self, x_m: float, y_m: float) -> tuple[int, int] | None:
        """Nav2's ``worldToMap``: the cell of a point, None outside the grid."""
        ox, oy = self.origin_xy_m
        if not (math.isfinite(x_m) and math.isfinite(y_m)) or x_m < ox or y_m < oy:
            return None
        mx, my = int((x_m - ox) / self.resolution_m), int((y_m - oy) / self.resolution_m)
        return (mx, my) if mx < self.size_x and my < self.size_y else None

    def occupancy(self) -> np.ndarray:
        """The ``global_costmap/costmap`` OccupancyGrid values (Nav2's translation table)."""
        return OCCUPANCY_OF_COST[self.costs]

    def as_map_data(self) -> MapData:
        """The costmap as the planners' map input (a Nav2 costmap: >= 99 blocks, 1..98 costs)."""
        return MapData(occupancy=self.occupancy(), resolution_m=self.resolution_m,
                       origin_xy_m=self.origin_xy_m, frame_id=self.frame_id)

    def same_grid(self, other: Costmap | None) -> bool:
        """Same costs, geometry and frame (a republication would change nothing)."""
        return (other is not None and other.costs.shape == self.costs.shape
                and other.resolution_m == self.resolution_m
                and other.origin_xy_m == self.origin_xy_m and other.frame_id == self.frame_id
                and bool(np.array_equal(other.costs, self.costs)))


def looks_like_costmap(occupancy: np.ndarray) -> bool:
    """A published Nav2 costmap's values: 99 (inscribed) and an inflation gradient (1..98)."""
    values = np.asarray(occupancy)
    return bool((values == 99).any() and ((values >= 1) & (values <= 98)).any())


def build_costmap(static_map: MapData, settings: CostmapSettings) -> Costmap:
    """The master costmap of a static map: its layers, in the order of ``settings.plugins``.

    A map whose values are a published costmap's (:func:`looks_like_costmap`: a standalone
    costmap's ``global_costmap/costmap`` given as the map) is read back through Nav2's
    translation table (each value its highest cost) and not inflated a second time.
    """
    inscribed = settings.footprint.inscribed_radius_m
    if looks_like_costmap(static_map.occupancy):
        costs = occupancy_to_costs(static_map.occupancy)
        return Costmap(costs, static_map.resolution_m, static_map.origin_xy_m,
                       static_map.frame_id, inscribed, from_costmap=True)
    costs = static_layer(static_map.occupancy, settings.static)
    if INFLATION_LAYER in settings.plugins:
        costs = inflation_layer(costs, static_map.resolution_m, inscribed, settings.inflation)
    return Costmap(costs, static_map.resolution_m, static_map.origin_xy_m, static_map.frame_id,
                   inscribed)
