"""The ROS-free occupancy map every loader produces and the lattice builder reads."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Occupancy value of an unknown cell (as in nav_msgs/OccupancyGrid).
UNKNOWN = -1


@dataclass(frozen=True)
class MapData:
    """An occupancy grid in nav_msgs/OccupancyGrid conventions.

    Attributes
    ----------
    occupancy : ndarray of int8, shape (height, width)
        ``occupancy[my, mx]``: -1 unknown, 0..100 occupancy probability in
        percent. Row 0 is the row at the origin (the bottom of a map image).
    resolution_m : float
        Cell edge length in metres.
    origin_xy_m : tuple of float
        World position of the outer corner of cell (0, 0), metres.
    frame_id : str
    """

    occupancy: np.ndarray = field(repr=False)
    resolution_m: float
    origin_xy_m: tuple[float, float] = (0.0, 0.0)
    frame_id: str = "map"

    @property
    def width(self) -> int:
        return int(self.occupancy.shape[1])

    @property
    def height(self) -> int:
        return int(self.occupancy.shape[0])
