"""Every planner parameter, declared once: name, type, range or choices, description.

The default of each is read from ``config/planner.yaml`` (:func:`.files.default`).
Everything that takes a parameter derives from this table: the node's descriptors
and its validation of changes, the command-line options of ``qlattice-plan`` and
the checks of :class:`~qlattice_planner.planning.PlannerConfig` and
:class:`~qlattice_planner.mapplan.MapPlanOptions`. A bad value is refused with one
line that names the parameter (:meth:`Param.check`).
"""

from __future__ import annotations

import array
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from .choices import BackendName, Device, IterationPolicy, MapType, canonical_backend
from .files import default


class Kind(Enum):
    """The value type of a parameter (its ROS parameter type)."""

    BOOL = "bool"
    INT = "integer"
    FLOAT = "number"
    STR = "string"
    INT_LIST = "list of integers"
    STR_LIST = "list of strings"


@dataclass(frozen=True)
class Param:
    """One parameter.

    Attributes
    ----------
    name : str
    kind : Kind
    description : str
    low, high : float or None
        Inclusive range of a number (of each entry, for a list).
    choices : tuple of str
        The allowed strings (a closed set, from an Enum).
    non_empty : bool
        A string that must not be empty.
    alias : str or None
        Nav2's name of the same parameter (Smac planner), accepted too.
    group : str
        Section of ``config/planner.yaml`` (for listings).
    rename : callable or None
        Maps a deprecated value to its new one (with a warning), e.g. an old backend
        name; other values pass unchanged.
    """

    name: str
    kind: Kind
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    non_empty: bool = False
    alias: str | None = None
    group: str = ""
    rename: Callable[[str], str] | None = None

    @property
    def default(self) -> Any:
        return default(self.name)

    @property
    def requirement(self) -> str:
        """What a valid value is, in words (error messages and help)."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.kind is Kind.BOOL:
            return "true or false"
        if self.kind is Kind.STR:
            return "a non-empty string" if self.non_empty else "a string"
        what = {Kind.INT: "an integer", Kind.FLOAT: "a finite number",
                Kind.INT_LIST: "a list of integers", Kind.STR_LIST: "a list of strings"}[self.kind]
        return what + self._range_text()

    def _range_text(self) -> str:
        lo, hi = self.low, self.high
        if lo is not None and hi is not None:
            return f" in {_fmt(lo)}..{_fmt(hi)}"
        if lo is not None:
            return f" >= {_fmt(lo)}"
        return "" if hi is None else f" <= {_fmt(hi)}"

    def check(self, value: Any) -> Any:
        """The value as a plain Python value of this parameter's type; ValueError (one
        line naming the parameter) when it is not valid. A deprecated value is
        accepted as its new one, with a warning (:attr:`rename`)."""
        if self.rename is not None and isinstance(value, str):
            value = self.rename(value)
        ok, out = _CHECKS[self.kind](self, value)
        if ok:
            return out
        if self.choices and isinstance(value, str):
            raise ValueError(f"{self.name} {value!r} is not one of {', '.join(self.choices)}")
        raise ValueError(f"{self.name} must be {self.requirement}, got {value!r}")

    def parse(self, text: str) -> Any:
        """A command-line value: the text converted to this type, then :meth:`check`."""
        if self.kind is Kind.INT:
            value: Any = _number(text, int)
        elif self.kind is Kind.FLOAT:
            value = _number(text, float)
        elif self.kind is Kind.INT_LIST:
            value = [_number(v, int) for v in text.split(",") if v.strip()]
        elif self.kind is Kind.STR_LIST:
            value = [v.strip() for v in text.split(",") if v.strip()]
        elif self.kind is Kind.BOOL:
            value = {"true": True, "false": False}.get(text.strip().lower(), text)
        else:
            value = text
        return self.check(value)

    def in_range(self, x: float) -> bool:
        return (self.low is None or x >= self.low) and (self.high is None or x <= self.high)


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def _number(text: str, kind: type) -> Any:
    try:
        return kind(text)
    except ValueError:
        return text


def _check_bool(p: Param, v: Any) -> tuple[bool, Any]:
    return isinstance(v, bool), v


def _check_int(p: Param, v: Any) -> tuple[bool, Any]:
    ok = isinstance(v, int) and not isinstance(v, bool) and p.in_range(v)
    return ok, v


def _check_float(p: Param, v: Any) -> tuple[bool, Any]:
    ok = (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
          and p.in_range(v))
    return ok, float(v) if ok else v


def _check_str(p: Param, v: Any) -> tuple[bool, Any]:
    ok = isinstance(v, str) and (v != "" or not p.non_empty) and (not p.choices
                                                                    or v in p.choices)
    return ok, v


def _check_int_list(p: Param, v: Any) -> tuple[bool, Any]:
    if isinstance(v, (tuple, array.array)) or hasattr(v, "tolist"):
        v = list(v)
    ok = isinstance(v, list) and all(isinstance(x, int) and not isinstance(x, bool)
                                     and p.in_range(x) for x in v)
    return ok, [int(x) for x in v] if ok else v


def _check_str_list(p: Param, v: Any) -> tuple[bool, Any]:
    v = list(v) if isinstance(v, tuple) else v
    return isinstance(v, list) and all(isinstance(x, str) for x in v), v


_CHECKS = {Kind.BOOL: _check_bool, Kind.INT: _check_int, Kind.FLOAT: _check_float,
           Kind.STR: _check_str, Kind.INT_LIST: _check_int_list, Kind.STR_LIST: _check_str_list}


def _params(*items: Param) -> dict[str, Param]:
    return {p.name: p for p in items}


_LIFECYCLE, _LATTICE, _GOAL, _QUANTUM = "lifecycle and interfaces", "the lattice", \
    "the goal and the whole-map plan", "the quantum search"

#: Every parameter, in the order of ``config/planner.yaml``.
PARAMETERS: dict[str, Param] = _params(
    Param("autostart", Kind.BOOL, "configure and activate at start (false: wait for the "
          "lifecycle manager)", group=_LIFECYCLE),
    Param("planner_id", Kind.STR, "the planner_id ComputePathToPose goals may name for the "
          "Grover planner (empty: any)", group=_LIFECYCLE),
    Param("map_topic", Kind.STR, "OccupancyGrid to plan on: a map_server map or a Nav2 costmap "
          "(e.g. global_costmap/costmap)", non_empty=True, group=_LIFECYCLE),
    Param("map_frame", Kind.STR, "frame of the map; goals and starts must be in it",
          non_empty=True, group=_LIFECYCLE),
    Param("goal_topic", Kind.STR, "PoseStamped topic whose goals are planned from the last "
          "start (RViz's goal_pose; empty: no goal topic; off by default in Nav2 mode, where "
          "bt_navigator consumes goal_pose)", group=_LIFECYCLE),
    Param("predicted_objects_topic", Kind.STR, "Autoware autoware_perception_msgs/msg/"
          "PredictedObjects topic of moving obstacles (each object's most confident predicted "
          "path and its shape; empty: none)", group=_LIFECYCLE),
    Param("predicted_objects_max_age", Kind.FLOAT, "predicted objects older than this "
          "(seconds, their header stamp against the request's time) are dropped, never "
          "planned with", low=0.0, high=3600.0, group=_LIFECYCLE),
    Param("expected_planner_frequency", Kind.FLOAT, "Nav2 planner_server's: an action "
          "request slower than 1/this is warned about (0: no warning, warned at configure)",
          low=0.0, high=1000.0, group=_LIFECYCLE),
    Param("primitives_file", Kind.STR, "primitive file (YAML, or a Nav2 lattice JSON); a "
          "relative path is resolved against the package's config folder", non_empty=True,
          alias="lattice_filepath", group=_LATTICE),
    Param("depth", Kind.INT, "primitive steps d of each Grover search (one segment)",
          low=1, high=16, group=_LATTICE),
    Param("lattice_resolution", Kind.FLOAT, "lattice cell size in metres; the map resolution "
          "when that is coarser (0: the map resolution)", low=0.0, high=1000.0, group=_LATTICE),
    Param("occupied_threshold", Kind.INT, "map values >= this are occupied (0..100); lower "
          "positive values are traversal costs", low=0, high=100, group=_LATTICE),
    Param("allow_unknown", Kind.BOOL, "treat unknown map cells (-1) as free", group=_LATTICE),
    Param("robot_radius", Kind.FLOAT, "inflate obstacles by this radius, metres (a Nav2 "
          "costmap is inflated already: see map_type)", low=0.0, high=100.0, group=_LATTICE),
    Param("map_type", Kind.STR, "how map values are read: occupancy (threshold, inflate by "
          "robot_radius), costmap (a Nav2 costmap: >= 99 blocks, no second inflation), auto "
          "(costmap when the values 99 and 1..98 occur)", choices=MapType.values(),
          group=_LATTICE),
    Param("step_duration", Kind.FLOAT, "seconds of every primitive step, the null one "
          "(a wait) included: Path poses are stamped plan start + step x this, moving "
          "obstacles are rasterised per step", low=1e-3, high=3600.0, group=_LATTICE),
    Param("cost_weight", Kind.FLOAT, "weight of map costs (1..occupied_threshold-1) in "
          "primitive and path costs (0: ignored)", low=0.0, high=1000.0, group=_LATTICE),
    Param("start_class", Kind.STR, "class of the start configuration (empty: the heading class "
          "nearest the start yaw for heading lattices, else the first class)", group=_LATTICE),
    Param("goal_tolerance", Kind.FLOAT, "goal position tolerance, metres (0: the goal cell)",
          low=0.0, high=1000.0, alias="tolerance", group=_GOAL),
    Param("goal_yaw_tolerance", Kind.FLOAT, "heading lattices: goal classes within this angle "
          "(rad) of the goal yaw, always the nearest one", low=0.0, high=3.1416, group=_GOAL),
    Param("max_segments", Kind.INT, "Grover segments before a plan gives up", low=1,
          high=100000, group=_GOAL),
    Param("planning_timeout", Kind.FLOAT, "seconds per request, end to end (0: no limit)",
          low=0.0, high=3600.0, alias="max_planning_time", group=_GOAL),
    Param("smooth_path", Kind.BOOL, "smooth the path like Nav2's smoother, never into an "
          "obstacle (turns in place and the end poses stay)", group=_GOAL),
    Param("backend", Kind.STR, "simulation backend (auto: gate-level statevector up to "
          "gate_level_max_qubits, else the emulator auto_emulator; the old name "
          "aer-compiled is accepted, with a warning)",
          choices=BackendName.values(), group=_QUANTUM, rename=canonical_backend),
    Param("auto_emulator", Kind.STR, "what auto runs beyond gate level: ideal (exact Grover "
          "statistics of the marked set from the V/P tables, width from the register layout) "
          "or emulated-oracle (the synthesised oracle run bit by bit; aer-compiled is "
          "accepted, with a warning); both emulated",
          choices=(BackendName.IDEAL.value, BackendName.EMULATED_ORACLE.value), group=_QUANTUM,
          rename=canonical_backend),
    Param("device", Kind.STR, "Aer device of the statevector backend (auto: GPU when the "
          "installed Aer has one)", choices=Device.values(), group=_QUANTUM),
    Param("iteration_policy", Kind.STR, "Grover iterations per attempt",
          choices=IterationPolicy.values(), group=_QUANTUM),
    Param("iterations", Kind.INT, "Grover iterations of the 'fixed' policy", low=0,
          high=100000, group=_QUANTUM),
    Param("schedule", Kind.INT_LIST, "iterations per attempt of the 'schedule' policy "
          "(non-empty with policy 'schedule')", low=0, group=_QUANTUM),
    Param("max_attempts", Kind.INT, "attempts before giving up when no sampled sequence is "
          "valid", low=1, high=1000, group=_QUANTUM),
    Param("shots", Kind.INT, "measurements per attempt of fixed, optimal and schedule", low=1,
          high=10_000_000, group=_QUANTUM),
    Param("seed", Kind.INT, "seed of the sampling (-1: random)", low=-1, high=2**31 - 1,
          group=_QUANTUM),
    Param("max_qubits", Kind.INT, "widest full gate-level circuit planned, on every backend",
          low=1, high=1024, group=_QUANTUM),
    Param("gate_level_max_qubits", Kind.INT, "widest circuit the auto backend simulates "
          "gate-level", low=0, high=1024, group=_QUANTUM),
    Param("gate_level_max_seconds", Kind.FLOAT, "auto: gate-level only when the run's time "
          "estimate is within this (s; 0: the width alone decides)", low=0.0, high=3600.0,
          group=_QUANTUM),
    Param("max_memory_mb", Kind.INT, "memory limit of the planning process and of every "
          "simulation estimate (MB; 0: 75 % of the free memory)", low=0, high=1 << 30,
          group=_QUANTUM),
    Param("counting_qubits", Kind.INT, "phase bits of the counting policy (0: ceil(log2 sqrt N) "
          "+ 2)", low=0, high=16, group=_QUANTUM),
    Param("noise_model", Kind.STR, "noise of the gate-level simulation (\"\": none); terms "
          "joined by ';': depolarizing:P1,P2, readout:P, device:NAME (offline fake IBM device)",
          group=_QUANTUM),
)

_COSTMAP = "the global costmap"
_G, _INFLATION = "global_costmap.", "global_costmap.inflation_layer."

#: The global costmap the node hosts, in Nav2's names and shape (``global_costmap:`` in
#: ``config/planner.yaml``; ROS names ``global_costmap.<name>``, the inflation layer's
#: under ``global_costmap.inflation_layer``). Declared by the costmap server, not a planner's.
COSTMAP_PARAMETERS: dict[str, Param] = _params(
    Param(_G + "resolution", Kind.FLOAT, "cell size (m) without a map; a static map sets the "
          "costmap's size, resolution and origin (as Nav2's static layer)", low=1e-4,
          high=1000.0, group=_COSTMAP),
    Param(_G + "robot_radius", Kind.FLOAT, "radius of a round robot (m), used when footprint "
          "is empty: Nav2's 16-gon, path checks at the centre cell", low=0.0, high=100.0,
          group=_COSTMAP),
    Param(_G + "footprint", Kind.STR, "robot polygon \"[[x, y], ...]\" in the robot frame (m), "
          "at least 3 points; \"[]\": a disc of robot_radius", group=_COSTMAP),
    Param(_G + "footprint_padding", Kind.FLOAT, "added to the footprint's coordinates away "
          "from the centre (m)", low=0.0, high=10.0, group=_COSTMAP),
    Param(_G + "plugins", Kind.STR_LIST, "layers, static_layer first: static_layer, "
          "inflation_layer", group=_COSTMAP),
    Param(_G + "track_unknown_space", Kind.BOOL, "unknown map cells stay unknown (255); false: "
          "free", group=_COSTMAP),
    Param(_G + "lethal_cost_threshold", Kind.INT, "map values >= this are lethal", low=0,
          high=100, group=_COSTMAP),
    Param(_G + "unknown_cost_value", Kind.INT, "map value (as unsigned char; -1 is 255) read as "
          "unknown", low=0, high=255, group=_COSTMAP),
    Param(_G + "trinary_costmap", Kind.BOOL, "map values below the lethal threshold are free "
          "(false: scaled to 0..254)", group=_COSTMAP),
    Param(_G + "publish_frequency", Kind.FLOAT, "Hz of the check for a changed costmap to "
          "publish on global_costmap/costmap and costmap_raw (a static costmap changes with "
          "its map and clears only)", low=0.0, high=1000.0, group=_COSTMAP),
    Param(_INFLATION + "inflation_radius", Kind.FLOAT, "distance (m) from an obstacle up to "
          "which costs are inflated", low=0.0, high=100.0, group=_COSTMAP),
    Param(_INFLATION + "cost_scaling_factor", Kind.FLOAT, "decay rate of the inflated cost "
          "beyond the inscribed radius: 252 exp(-factor (d - inscribed))", low=0.0,
          high=1000.0, group=_COSTMAP),
    Param(_INFLATION + "inflate_unknown", Kind.BOOL, "unknown cells take any inflated cost "
          "(false: only inscribed and lethal)", group=_COSTMAP),
    Param(_INFLATION + "inflate_around_unknown", Kind.BOOL, "unknown cells are inflated "
          "around like obstacles", group=_COSTMAP),
)

#: Nav2 (Smac planner) parameter names accepted as aliases of ours.
ALIASES: dict[str, str] = {p.alias: p.name for p in PARAMETERS.values() if p.alias}

#: Parameters whose change rebuilds the lattice grid of the current map.
GRID_PARAMETERS = ("lattice_resolution", "occupied_threshold", "allow_unknown", "robot_radius",
                   "map_type")


def check(name: str, value: Any) -> Any:
    """:meth:`Param.check` of the parameter ``name``."""
    return PARAMETERS[name].check(value)
