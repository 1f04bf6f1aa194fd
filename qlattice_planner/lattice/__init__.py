"""ROS-free state-lattice model: dimensions, primitives and V/P tables.

Owns the lattice (cells and heading classes), motion primitives with their swept cells,
costs and poses, the validity / next / cost tables every planner reads (per time step
where obstacles move), and trajectories (a code sequence followed from the start). It is
the bottom of the package.

- :mod:`.model`       lattice, configurations, primitives and primitive sets
- :mod:`.tables`      C_obs grids and the V/P tables
- :mod:`.moving`      moving obstacles (velocity or schedule form), occupancy per step
- :mod:`.spacetime`   the V table of each time step (the spatiotemporal lattice)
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

from .moving import MAX_VELOCITY_CELLS, MovingObstacle, StepOccupancy, occupancy_during  # noqa: E402
from .spacetime import MAX_STEP_TABLE_ENTRIES, StepTables, build_step_tables  # noqa: E402
from .trajectory import Trajectory, configuration_lists, follow  # noqa: E402

__all__ += ["MAX_STEP_TABLE_ENTRIES", "MAX_VELOCITY_CELLS", "MovingObstacle", "StepOccupancy",
            "StepTables", "Trajectory", "build_step_tables", "configuration_lists", "follow",
            "occupancy_during"]
