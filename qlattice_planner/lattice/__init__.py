"""ROS-free state-lattice model: dimensions, primitives and V/P tables.

Owns the lattice (cells and heading classes), motion primitives with their swept cells,
costs and poses, the validity / next / cost tables every planner reads, and trajectories
(a code sequence followed from the start). It is the bottom of the package.

- :mod:`.model`       lattice, configurations, primitives and primitive sets
- :mod:`.tables`      C_obs grids and the V/P tables
- :mod:`.trajectory`  following a code sequence, configuration lists for JSON

May import: nothing
"""

from .model import (
    MAX_CONFIGURATIONS,
    MAX_PRIMITIVE_STEP_CELLS,
    Cell,
    Configuration,
    Lattice,
    MotionPrimitive,
    Pose,
    PrimitiveSet,
    bits_for,
    default_swept_cells,
    make_primitive,
    polyline_cells,
    straight_poses,
)
from .tables import LatticeTables, build_tables, occupancy_grid

__all__ = [
    "MAX_CONFIGURATIONS", "MAX_PRIMITIVE_STEP_CELLS",
    "Cell", "Configuration", "Lattice", "LatticeTables", "MotionPrimitive",
    "PrimitiveSet", "bits_for", "build_tables", "default_swept_cells",
    "make_primitive", "occupancy_grid", "Pose", "polyline_cells", "straight_poses",
]

from .trajectory import Trajectory, configuration_lists, follow  # noqa: E402

__all__ += ["Trajectory", "configuration_lists", "follow"]
