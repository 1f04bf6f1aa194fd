"""The node's parameters as ROS sees them, and the validated :class:`Settings` (ROS-free).

Every parameter is declared once, in :mod:`qlattice_planner.params.schema` (its
default in ``config/planner.yaml``); this module turns the declarations into ROS
descriptors' fields and checks a whole set of values. Nav2's Smac planner names are
accepted as aliases of ours (:data:`ALIASES`): setting either sets both.
"""

from __future__ import annotations

import array
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ..backends.auto import aer_installed
from ..lattice import PrimitiveSet
from ..mapplan import MapPlanOptions, options_from_parameters
from ..params import ALIASES, GRID_PARAMETERS, PARAMETERS, BackendName, Param, Target, config_dir, fields_of
from ..planning import PlannerConfig
from ..scenario import ScenarioError, load_primitive_file

__all__ = ["ALIASES", "GRID_PARAMETERS", "PARAMETERS", "NodeParameters", "Settings", "constraints",
           "normalize_value", "resolve_primitives_path"]


def constraints(param: Param) -> str:
    """The descriptor's ``additional_constraints`` text (choices and list rules)."""
    if param.choices:
        return "one of: " + ", ".join(param.choices)
    if param.name == "schedule":
        return "non-empty list of integers >= 0 with policy 'schedule'"
    if param.name == "noise_model":
        return "a noise model as qlattice-plan --noise takes it; gate-level backends only"
    return ""


def resolve_primitives_path(value: str) -> Path:
    path = Path(value).expanduser()
    return path if path.is_absolute() else config_dir() / path


def normalize_value(value: Any) -> Any:
    """Parameter value as a plain Python value (integer arrays come as array.array)."""
    if isinstance(value, (list, tuple, array.array)) or hasattr(value, "tolist"):
        return [int(x) for x in value]
    return value


@dataclass(frozen=True)
class NodeParameters:
    """The node's own parameters (schema target ``Settings``): interfaces, the map's
    lattice grid, the primitive file, the start class, the request timeout. Each field
    is a parameter (:mod:`qlattice_planner.params.schema`) and set from it by name."""

    autostart: bool
    startup_timeout: float
    planner_id: str
    map_topic: str
    map_frame: str
    goal_topic: str
    predicted_objects_topic: str
    predicted_objects_max_age: float
    trajectory_topic: str
    expected_planner_frequency: float
    primitives_file: str
    lattice_resolution: float
    occupied_threshold: int
    allow_unknown: bool
    map_type: str
    start_class_name: str
    planning_timeout: float


@dataclass(frozen=True)
class Settings(NodeParameters):
    """Validated parameter values, as the node and its worker use them: the node's own
    (:class:`NodeParameters`) and the whole-map plan options every request starts from
    (:attr:`options`, its timeout set per request), both built from the same values by
    :meth:`from_values`."""

    options: MapPlanOptions
    primitives_path: Path

    @property
    def config(self) -> PlannerConfig:
        """The planner config of every request (``options.config``)."""
        return self.options.config

    @property
    def primitives(self) -> PrimitiveSet:
        return self.options.primitives

    @property
    def start_class(self) -> int | None:
        """The class index of ``start_class_name`` (None: by the start's yaw)."""
        return self.options.start_class

    @property
    def depth(self) -> int:
        return self.options.depth

    @property
    def goal_tolerance(self) -> float:
        return self.options.goal_tolerance_m

    @property
    def grid_parameters(self) -> tuple[float, int, bool, float, str]:
        """lattice_resolution, occupied_threshold, allow_unknown, robot_radius, map_type."""
        return (self.lattice_resolution, self.occupied_threshold, self.allow_unknown,
                self.options.robot_radius_m, self.map_type)

    @staticmethod
    def from_values(values: Mapping[str, Any]) -> Settings:
        """Validate parameter values (name -> value, every parameter); ValueError (one
        line) when any is invalid."""
        node = NodeParameters(**fields_of(Target.NODE, values))
        path, primitives = _primitives(node.primitives_file)
        name = node.start_class_name
        if name and name not in primitives.classes:
            raise ValueError(f"start_class {name!r} is not a class of {path.name} (classes: "
                             f"{', '.join(primitives.classes)})")
        options = options_from_parameters(values, primitives,
                                          start_class=primitives.classes.index(name)
                                          if name else None)
        _check_device(options.config)
        return Settings(**{f.name: getattr(node, f.name) for f in fields(NodeParameters)},
                        options=options, primitives_path=path)

    def job_settings(self) -> MapPlanOptions:
        """The whole-map plan options of a request (its timeout is set per request)."""
        return self.options


def _check_device(config: PlannerConfig) -> None:
    """A device that this Aer cannot run is refused at once (one line), when the backend
    may run gate level."""
    if config.backend == BackendName.STATEVECTOR or (config.backend == BackendName.AUTO
                                                     and aer_installed()):
        from ..backends.aer import DeviceError, resolve_device
        try:
            resolve_device(config.device)
        except DeviceError as exc:
            raise ValueError(str(exc)) from None


def _primitives(raw_path: str) -> tuple[Path, PrimitiveSet]:
    try:
        path = resolve_primitives_path(raw_path)
    except FileNotFoundError as exc:
        raise ValueError(f"primitives_file {raw_path!r}: {exc}") from None
    try:
        return path, load_primitive_file(path)
    except ScenarioError as exc:
        raise ValueError(str(exc)) from None
