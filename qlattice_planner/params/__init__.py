"""The planner's parameters: each declared once, with its default from config/planner.yaml.

- :mod:`.choices`  the closed sets: :class:`BackendName`, :class:`IterationPolicy`,
                   :class:`Device`, :class:`MapType`; deprecated backend names and their
                   new ones
- :mod:`.files`    the shipped config folder and the defaults of ``config/planner.yaml``
- :mod:`.schema`   :data:`PARAMETERS`: name, type, range or choices, description, Nav2
                   alias; the one validation that the node, the command line,
                   ``PlannerConfig`` and ``MapPlanOptions`` use

May import: nothing
"""

from .choices import (
    DEPRECATED_BACKENDS,
    BackendName,
    DeprecatedNameWarning,
    Device,
    IterationPolicy,
    MapType,
    canonical_backend,
)
from .files import NODE_KEY, NODE_PATTERN, config_dir, default, planner_defaults
from .schema import ALIASES, COSTMAP_PARAMETERS, GRID_PARAMETERS, PARAMETERS, Kind, Param, check

__all__ = ["ALIASES", "COSTMAP_PARAMETERS", "DEPRECATED_BACKENDS", "GRID_PARAMETERS", "NODE_KEY",
           "NODE_PATTERN", "PARAMETERS", "BackendName", "DeprecatedNameWarning", "Device", "IterationPolicy",
           "Kind", "MapType", "Param", "canonical_backend", "check", "config_dir", "default",
           "planner_defaults"]
