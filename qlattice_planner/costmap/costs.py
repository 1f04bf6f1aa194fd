"""nav2_costmap_2d's cost values and how its publisher turns them into OccupancyGrid values.

Costs are ``uint8``: 0 free, 1..252 inflated (traversal cost), 253 inscribed (the robot's
centre here puts its inscribed circle on an obstacle), 254 lethal, 255 no information.
Nav2's ``Costmap2DPublisher`` publishes ``global_costmap/costmap`` through a fixed table:
0 -> 0, 253 -> 99, 254 -> 100, 255 -> -1 and 1..252 -> ``1 + (97 * (cost - 1)) // 251``
(so 1..98), reproduced here by :data:`OCCUPANCY_OF_COST`.
"""

from __future__ import annotations

import numpy as np

FREE_SPACE = 0
INSCRIBED_INFLATED_OBSTACLE = 253
LETHAL_OBSTACLE = 254
NO_INFORMATION = 255


def _occupancy_table() -> np.ndarray:
    table = np.zeros(256, dtype=np.int8)
    for cost in range(1, INSCRIBED_INFLATED_OBSTACLE):
        table[cost] = 1 + (97 * (cost - 1)) // 251
    table[INSCRIBED_INFLATED_OBSTACLE] = 99
    table[LETHAL_OBSTACLE] = 100
    table[NO_INFORMATION] = -1
    table.flags.writeable = False
    return table


#: OccupancyGrid value of every cost (index: the cost), Nav2's translation table.
OCCUPANCY_OF_COST = _occupancy_table()


def _cost_table() -> np.ndarray:
    """For each OccupancyGrid value (index value + 1, so -1 is index 0) the highest cost that
    publishes as it: a standalone costmap's topic read back as costs, never cheaper."""
    table = np.zeros(102, dtype=np.uint8)
    for cost in range(256):
        table[int(OCCUPANCY_OF_COST[cost]) + 1] = cost  # increasing: the last one is the highest
    table.flags.writeable = False
    return table


_COST_OF_OCCUPANCY = _cost_table()


def costs_to_occupancy(costs: np.ndarray) -> np.ndarray:
    """The ``global_costmap/costmap`` values (int8) of a costs grid (uint8), as Nav2 publishes."""
    return OCCUPANCY_OF_COST[np.asarray(costs, dtype=np.uint8)]


def occupancy_to_costs(occupancy: np.ndarray) -> np.ndarray:
    """The costs of a published costmap's values (-1..100): each value's highest cost."""
    values = np.asarray(occupancy, dtype=np.int16)
    if values.size and (values.min() < -1 or values.max() > 100):
        raise ValueError("costmap values must be in -1..100")
    return _COST_OF_OCCUPANCY[values + 1]
