"""The settings of CommonRoad planning, declared once: ``config/commonroad.yaml`` holds every
default, :data:`PARAMETERS` each one's type and range, :class:`RoadPlanOptions` the checked
values.

``qlattice-plan commonroad``, :func:`~.planner.plan_problem` and
``benchmarks/bench_commonroad.py`` take their defaults from here, so none of them writes a
default of its own. The declarations reuse the node parameters' :class:`~qlattice_planner.params.Param`
(type, range, the one-line error naming the setting); they are not node parameters (the
node plans on maps, not CommonRoad scenarios), so they live in their own file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import Enum
from functools import lru_cache
from typing import Any

import yaml

from ..params import FieldForm, Kind, Param
from ..params.files import config_dir
from ..vehicle import VehicleType

#: The file of the defaults (in the package's ``config`` folder) and its top-level key.
OPTIONS_FILE = "commonroad.yaml"
OPTIONS_KEY = "commonroad"


class RoadPlannerKind(str, Enum):
    """Which search plans on the road lattice."""

    GROVER = "grover"
    ASTAR = "astar"


PARAMETERS: dict[str, Param] = {p.name: p for p in (
    Param("planner", Kind.STR, "Grover segments or the classical lattice A*",
          choices=tuple(k.value for k in RoadPlannerKind), enum=RoadPlannerKind),
    Param("depth", Kind.INT, "lattice steps per Grover segment (3 qubits a step)",
          low=1, high=8),
    Param("timeout_s", Kind.FLOAT, "time limit of one problem in seconds, every stage "
          "included (loading, route, obstacles, search, checker)", low=1e-3, high=86400),
    Param("horizon_steps", Kind.INT, "time steps of obstacles read when the goal has no "
          "time limit", low=1, high=100_000),
    Param("vehicle_type", Kind.INT, "CommonRoad vehicle type of the plans (1 Ford Escort, "
          "2 BMW 320i, 3 VW Vanagon)", low=1, high=3, enum=VehicleType),
    Param("astar_max_expansions", Kind.INT, "most expansions of one A* search", low=1,
          high=100_000_000),
    Param("seed", Kind.INT, "seed of Grover's sampling (-1: random)", low=-1,
          form=FieldForm.NONE_IF_NEGATIVE),
)}


@lru_cache(maxsize=1)
def file_defaults() -> dict[str, Any]:
    """The raw defaults of ``config/commonroad.yaml``; ValueError (one line) when the file
    does not declare exactly the settings of :data:`PARAMETERS`."""
    path = config_dir() / OPTIONS_FILE
    data = yaml.safe_load(path.read_text())
    values = data.get(OPTIONS_KEY) if isinstance(data, dict) else None
    if not isinstance(values, dict):
        raise ValueError(f"{path}: expected a mapping under {OPTIONS_KEY!r}")
    missing = sorted(set(PARAMETERS) - set(values))
    unknown = sorted(set(values) - set(PARAMETERS))
    if missing or unknown:
        raise ValueError(f"{path}: missing {missing}, unknown {unknown}")
    return dict(values)


def default(name: str) -> Any:
    """The checked default of one setting (its parameter's value, e.g. -1 for no seed)."""
    return PARAMETERS[name].check(file_defaults()[name])


@dataclass(frozen=True)
class RoadPlanOptions:
    """The settings of one CommonRoad plan (:data:`PARAMETERS` says what each means)."""

    planner: RoadPlannerKind
    depth: int
    timeout_s: float
    horizon_steps: int
    vehicle_type: VehicleType
    astar_max_expansions: int
    seed: int | None

    @staticmethod
    def defaults() -> RoadPlanOptions:
        """The options of ``config/commonroad.yaml``."""
        return RoadPlanOptions(**{name: p.to_field(default(name))
                                  for name, p in PARAMETERS.items()})

    def replaced(self, **values: Any) -> RoadPlanOptions:
        """A copy with ``values`` (parameter values, e.g. ``planner="astar"``, ``seed=-1``)
        checked and set; None leaves a setting as it is (an option not given)."""
        changes = {name: PARAMETERS[name].to_field(PARAMETERS[name].check(value))
                   for name, value in values.items() if value is not None}
        return dataclasses.replace(self, **changes)


__all__ = ["OPTIONS_FILE", "OPTIONS_KEY", "PARAMETERS", "RoadPlanOptions", "RoadPlannerKind",
           "default", "file_defaults"]
