"""Maps: occupancy grids (map_server, Moving AI, OccupancyGrid) to lattices.

Owns :class:`MapData` (an occupancy grid with resolution, origin and frame), the readers
and writer of map_server YAML/image maps and Moving AI ``.map`` / ``.map.scen`` files,
and the map -> lattice rules (inflation, downsampling, windows). ROS-free.

- :mod:`.model`            MapData
- :mod:`.map_server`       map_server YAML + image files, MapError
- :mod:`.movingai`         Moving AI grid benchmarks
- :mod:`.lattice_builder`  LatticeGrid: C_obs and cell costs at the lattice resolution
- :mod:`.moving`           moving obstacles in metres, rasterised per time step
- :mod:`.swept`            a footprint polygon's swept cells along each primitive

May import: results, lattice
"""

from .lattice_builder import (
    MAP_TYPES,
    LatticeGrid,
    downsample_any,
    inflate_mask,
    is_nav2_costmap,
    lattice_grid,
    map_to_occupied,
    occupied_map_cells,
    window,
)
from .map_server import MapError, load_map_image, load_map_yaml, save_map_yaml
from .model import MapData
from .moving import MetricObstacle, MovingObstacleError, parse_moving_obstacles, rasterise
from .movingai import MovingAIProblem, cell_to_scenario, load_movingai_map, load_scenarios, scenario_to_cell

__all__ = [
    "MapData",
    "MetricObstacle", "MovingObstacleError", "parse_moving_obstacles", "rasterise",
    "MapError", "load_map_image", "load_map_yaml", "save_map_yaml",
    "MovingAIProblem", "cell_to_scenario", "load_movingai_map", "load_scenarios",
    "scenario_to_cell",
    "LatticeGrid", "MAP_TYPES", "downsample_any", "is_nav2_costmap", "lattice_grid",
    "inflate_mask", "map_to_occupied", "occupied_map_cells",
    "window",
]
