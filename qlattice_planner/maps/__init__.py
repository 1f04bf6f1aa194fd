"""Maps: occupancy grids (map_server, Moving AI, OccupancyGrid) to lattices."""

from .model import MapData

__all__ = ["MapData"]
