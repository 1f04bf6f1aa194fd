"""The node's parameters as ROS sees them, and the validated :class:`Settings` (ROS-free).

Every parameter is declared once, in :mod:`qlattice_planner.params.schema` (its
default in ``config/planner.yaml``); this module turns the declarations into ROS
descriptors' fields and checks a whole set of values. Nav2's Smac planner names are
accepted as aliases of ours (:data:`ALIASES`): setting either sets both.
"""

from __future__ import annotations

import array
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..backends.auto import aer_installed
from ..lattice import PrimitiveSet
from ..mapplan import MapPlanOptions
from ..params import ALIASES, GRID_PARAMETERS, PARAMETERS, Param, config_dir
from ..planning import PlannerConfig
from ..scenario import ScenarioError, load_primitive_file

__all__ = ["ALIASES", "GRID_PARAMETERS", "PARAMETERS", "Settings", "constraints",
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
class Settings:
    """Validated parameter values, as the node and its worker use them."""

    values: dict = field(repr=False)
    config: PlannerConfig
    primitives: PrimitiveSet
    primitives_path: Path
    start_class: int | None

    @property
    def depth(self) -> int:
        return self.values["depth"]

    @property
    def lattice_resolution(self) -> float:
        return self.values["lattice_resolution"]

    @property
    def goal_tolerance(self) -> float:
        return self.values["goal_tolerance"]

    @property
    def map_frame(self) -> str:
        return self.values["map_frame"]

    @property
    def map_topic(self) -> str:
        return self.values["map_topic"]

    @property
    def planner_id(self) -> str:
        return self.values["planner_id"]

    @property
    def planning_timeout(self) -> float:
        return self.values["planning_timeout"]

    @property
    def autostart(self) -> bool:
        return self.values["autostart"]

    @property
    def startup_timeout_s(self) -> float:
        return self.values["startup_timeout"]

    @property
    def grid_parameters(self) -> tuple[float, int, bool, float, str]:
        """lattice_resolution, occupied_threshold, allow_unknown, robot_radius, map_type."""
        v = self.values
        return (v["lattice_resolution"], v["occupied_threshold"], v["allow_unknown"],
                v["robot_radius"], v["map_type"])

    @staticmethod
    def from_values(values: dict) -> Settings:
        """Validate parameter values; ValueError (one line) when any is invalid."""
        v = {name: PARAMETERS[name].check(normalize_value(values[name])) for name in PARAMETERS}
        config = PlannerConfig(
            backend=v["backend"], auto_emulator=v["auto_emulator"], policy=v["iteration_policy"],
            iterations=v["iterations"],
            schedule=tuple(v["schedule"]), shots=v["shots"],
            seed=None if v["seed"] < 0 else v["seed"], max_attempts=v["max_attempts"],
            max_qubits=v["max_qubits"], gate_level_max_qubits=v["gate_level_max_qubits"],
            gate_level_max_seconds=v["gate_level_max_seconds"], max_memory_mb=v["max_memory_mb"],
            counting_qubits=v["counting_qubits"], device=v["device"],
            noise_model=v["noise_model"])
        if config.backend == "aer-statevector" or (config.backend == "auto" and aer_installed()):
            from ..backends.aer import DeviceError, resolve_device
            try:
                resolve_device(config.device)
            except DeviceError as exc:
                raise ValueError(str(exc)) from None
        path, primitives = _primitives(v["primitives_file"])
        name = v["start_class"]
        if name and name not in primitives.classes:
            raise ValueError(f"start_class {name!r} is not a class of {path.name} (classes: "
                             f"{', '.join(primitives.classes)})")
        return Settings(v, config, primitives, path,
                        primitives.classes.index(name) if name else None)

    def job_settings(self) -> MapPlanOptions:
        """The whole-map plan options of a request (its timeout is set per request)."""
        v = self.values
        return MapPlanOptions(self.primitives, depth=v["depth"], config=self.config,
                              goal_tolerance_m=v["goal_tolerance"],
                              goal_yaw_tolerance_rad=v["goal_yaw_tolerance"],
                              max_segments=v["max_segments"], cost_weight=v["cost_weight"],
                              start_class=self.start_class, smooth=v["smooth_path"],
                              step_duration_s=v["step_duration"],
                              robot_radius_m=v["robot_radius"])


def _primitives(raw_path: str) -> tuple[Path, PrimitiveSet]:
    try:
        path = resolve_primitives_path(raw_path)
    except FileNotFoundError as exc:
        raise ValueError(f"primitives_file {raw_path!r}: {exc}") from None
    try:
        return path, load_primitive_file(path)
    except ScenarioError as exc:
        raise ValueError(str(exc)) from None
