"""The hosted global costmap's parameters as one typed record.

:data:`~qlattice_planner.params.schema.COSTMAP_PARAMETERS` declares them under Nav2's names
(``global_costmap.<name>``, the inflation layer's under
``global_costmap.inflation_layer.<name>``); :class:`CostmapParameters` has one field per
parameter, named by the last part of its ROS name, and :func:`costmap_parameters` fills it
from declared values, so no reader indexes the values by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .schema import COSTMAP_PARAMETERS


@dataclass(frozen=True)
class CostmapParameters:
    """Checked ``global_costmap.*`` values (units as in the schema: m, Hz)."""

    resolution: float
    robot_radius: float
    footprint: str
    footprint_padding: float
    plugins: tuple[str, ...]
    track_unknown_space: bool
    lethal_cost_threshold: int
    unknown_cost_value: int
    trinary_costmap: bool
    publish_frequency: float
    inflation_radius: float
    cost_scaling_factor: float
    inflate_unknown: bool
    inflate_around_unknown: bool


def field_of(ros_name: str) -> str:
    """The :class:`CostmapParameters` field a ``global_costmap.*`` parameter sets."""
    return ros_name.rsplit(".", 1)[-1]


def costmap_parameters(values: Mapping[str, Any]) -> CostmapParameters:
    """The record of ``values`` (ROS name -> value), each checked by its parameter; a
    ValueError (one line) names a bad one."""
    given = {field_of(name): param.check(values[name])
             for name, param in COSTMAP_PARAMETERS.items()}
    given["plugins"] = tuple(given["plugins"])
    return CostmapParameters(**given)

