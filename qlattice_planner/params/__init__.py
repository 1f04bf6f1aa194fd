"""The planner's parameters: each declared once, with its default from config/planner.yaml.

- :mod:`.choices`  the closed sets: :class:`BackendName`, :class:`IterationPolicy`,
                   :class:`Device`, :class:`MapType`, :class:`ResolutionPolicy`; deprecated
                   backend names and their new ones
- :mod:`.files`    the shipped config folder and the defaults of ``config/planner.yaml``
- :mod:`.schema`   :data:`PARAMETERS`: name, type, range or choices, description, Nav2
                   alias and the field it sets (:class:`Target`); the one validation
                   and the fields (:func:`fields_of`) that the node, the command line,
                   ``BackendLimits``, ``PlannerConfig`` and ``MapPlanOptions`` use;
                   :func:`parameter_table` for the docs

May import: nothing
"""

from .choices import (
    DEPRECATED_BACKENDS,
    BackendName,
    DeprecatedNameWarning,
    Device,
    IterationPolicy,
    MapType,
    ResolutionPolicy,
    canonical_backend,
)
from .costmap import CostmapParameters, costmap_parameters
from .files import NODE_KEY, NODE_PATTERN, config_dir, default, planner_defaults
from .schema import (
    ALIASES,
    COSTMAP_PARAMETERS,
    GRID_PARAMETERS,
    PARAMETERS,
    FieldForm,
    Kind,
    Param,
    ParameterRow,
    Target,
    check,
    check_fields,
    field_default,
    fields_of,
    parameter_table,
)

__all__ = ["ALIASES", "COSTMAP_PARAMETERS", "CostmapParameters", "costmap_parameters",
           "DEPRECATED_BACKENDS", "GRID_PARAMETERS", "NODE_KEY",
           "NODE_PATTERN", "PARAMETERS", "BackendName", "DeprecatedNameWarning", "Device", "FieldForm",
           "IterationPolicy", "Kind", "MapType", "Param", "ParameterRow", "ResolutionPolicy",
           "Target", "canonical_backend", "check", "check_fields", "config_dir", "default",
           "field_default", "fields_of", "parameter_table", "planner_defaults"]
