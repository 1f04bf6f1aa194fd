"""The global costmap that planner_server hosts, as nav2_costmap_2d computes it (ROS-free).

- :mod:`.costs`      Nav2's cost values and the OccupancyGrid translation table
- :mod:`.footprint`  robot footprints: Nav2's ``robot_radius`` disc and ``footprint`` polygons
- :mod:`.layers`     the static layer and the inflation layer
- :mod:`.costmap`    :class:`Costmap` (the master grid) and :func:`build_costmap`
- :mod:`.validity`   footprint collision checks and :func:`check_path` (IsPathValid)

May import: results, maps
"""

from .costmap import ClearKind, Costmap, CostmapError, CostmapSettings, build_costmap, costmap_plugins
from .costs import (
    FREE_SPACE,
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
    OCCUPANCY_OF_COST,
    costs_to_occupancy,
    occupancy_to_costs,
)
from .footprint import Footprint, FootprintError, footprint_from_radius, footprint_from_string
from .layers import InflationSettings, StaticLayerSettings, inflation_layer, static_layer
from .validity import PathValidity, check_path, footprint_cells, pose_cost

__all__ = [
    "ClearKind", "Costmap", "CostmapError", "CostmapSettings", "build_costmap", "costmap_plugins",
    "FREE_SPACE", "INSCRIBED_INFLATED_OBSTACLE", "LETHAL_OBSTACLE", "NO_INFORMATION",
    "OCCUPANCY_OF_COST", "costs_to_occupancy", "occupancy_to_costs",
    "Footprint", "FootprintError", "footprint_from_radius", "footprint_from_string",
    "InflationSettings", "StaticLayerSettings", "inflation_layer", "static_layer",
    "PathValidity", "check_path", "footprint_cells", "pose_cost",
]
