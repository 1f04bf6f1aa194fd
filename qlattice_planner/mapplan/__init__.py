"""Whole-map planning: receding-horizon Grover segments toward a classical cost-to-go (ROS-free).

- :mod:`.options`   poses, options, progress reports, errors
- :mod:`.costtogo`  the classical cost-to-go (grid Dijkstra; exact lattice fallback)
- :mod:`.goals`     the goal region and the start configuration
- :mod:`.segment`   one Grover segment: window, goal sets, margin ladder, choice
- :mod:`.state`     a request's inputs (frozen) and the plan state the segments change
- :mod:`.problem`   one segment's window, terminal cost and goal sets
- :mod:`.planner`   :func:`plan_on_map`, the segment loop and its steps
- :mod:`.geometry`  path poses in metres from the primitives' own geometry
- :mod:`.report`    per run / segment / plan reports, written as JSON by ``as_json``
- :mod:`.motions`   per-primitive validity over a whole grid (lattice A*, reach, fallback)
- :mod:`.potential` the cost-to-go the segments descend (grid, final approach, lattice)
- :mod:`.smoother`  Nav2's path smoother, never into an obstacle
- :mod:`.astar`     :func:`plan_astar_on_map`, the classical lattice A* beside the segments

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning
"""

from ..params import ResolutionPolicy
from .geometry import path_length_m, path_poses, trajectory_poses
from .options import (
    MapPlanError,
    MapPlanOptions,
    PlannerKind,
    Pose2D,
    ProgressInfo,
    options_from_parameters,
)
from .planner import plan_on_map
from .report import (
    Fallback,
    MapPlanResult,
    MapPlanTimes,
    ReachabilityCheck,
    RunReport,
    SegmentReport,
)

__all__ = ["Fallback", "MapPlanError", "MapPlanOptions", "MapPlanResult",
           "MapPlanTimes", "PlannerKind", "Pose2D", "ProgressInfo", "ReachabilityCheck", "ResolutionPolicy",
           "RunReport", "SegmentReport", "path_length_m", "path_poses", "plan_on_map",
           "options_from_parameters", "trajectory_poses"]
