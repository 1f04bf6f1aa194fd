"""Every planner parameter, declared once: name, type, range or choices, description, and
the one field it sets.

The default of each is read from ``config/planner.yaml`` (:func:`.files.default`).
Everything that takes a parameter derives from this table: the node's descriptors and
its validation of changes, the command-line options of ``qlattice-plan``, the fields and
checks of :class:`~qlattice_planner.backends.BackendLimits`,
:class:`~qlattice_planner.planning.PlannerConfig` and
:class:`~qlattice_planner.mapplan.MapPlanOptions` (built from parameter values by
:func:`~qlattice_planner.mapplan.options_from_parameters`, each field by
:func:`fields_of`), and the node's
:class:`~qlattice_planner.ros.parameters.Settings`. A bad value is refused with one line
that names the parameter (:meth:`Param.check`). Adding a parameter of an existing field
means one :class:`Param` here and its default in ``config/planner.yaml``; the docs'
table comes from :func:`parameter_table`.
"""

from __future__ import annotations

import array
import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any

from .choices import (
    BackendName,
    Device,
    IterationPolicy,
    MapType,
    ResolutionPolicy,
    canonical_backend,
)
from .files import default


class Target(Enum):
    """The settings object whose field a parameter sets (by its class name).

    ``PlannerConfig`` derives from ``BackendLimits``, so a ``LIMITS`` field is a field
    of both: one value, declared once.
    """

    LIMITS = "BackendLimits"      #: :class:`qlattice_planner.backends.BackendLimits`
    PLANNER = "PlannerConfig"     #: :class:`qlattice_planner.planning.PlannerConfig`
    MAP_PLAN = "MapPlanOptions"   #: :class:`qlattice_planner.mapplan.MapPlanOptions`
    NODE = "Settings"             #: :class:`qlattice_planner.ros.parameters.Settings`


class FieldForm(Enum):
    """How a parameter's value becomes its field's value (and back, for the check)."""

    SAME = "same"                          #: the value itself
    TUPLE = "tuple"                        #: a list parameter, a tuple field
    NONE_IF_NEGATIVE = "none if negative"  #: -1 (e.g. "random seed") is the field's None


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
    target : Target
        The settings object the value goes to.
    field : str
        The field of ``target`` it sets ("" : the parameter's own name).
    form : FieldForm
        How the value becomes the field's value.
    enum : type or None
        The Enum a field of a closed set holds (its values are :attr:`choices`).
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
    target: Target = Target.NODE
    field: str = ""
    form: FieldForm = FieldForm.SAME
    enum: type[Enum] | None = None

    @property
    def default(self) -> Any:
        return default(self.name)

    @property
    def field_name(self) -> str:
        """The field of ``target`` this parameter sets."""
        return self.field or self.name

    def to_field(self, value: Any) -> Any:
        """A checked value as the field holds it (an Enum member, a tuple, None)."""
        if self.enum is not None:
            return self.enum(value)
        if self.form is FieldForm.TUPLE:
            return tuple(value)
        if self.form is FieldForm.NONE_IF_NEGATIVE:
            return None if value < 0 else value
        return value

    def from_field(self, value: Any) -> Any:
        """A field's value as this parameter's value (for :meth:`check`)."""
        if self.enum is not None and isinstance(value, Enum):
            return value.value
        if self.form is FieldForm.TUPLE and isinstance(value, tuple):
            return list(value)
        if self.form is FieldForm.NONE_IF_NEGATIVE and value is None:
            return -1
        if self.kind is Kind.INT and isinstance(value, float) and value.is_integer():
            return int(value)
        return value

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
        accepted as its new one, with a warning (``rename``)."""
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
    Param("startup_timeout", Kind.FLOAT, "seconds configure (and activate) wait for a warm "
          "planning process before they fail: active means ready", low=1.0, high=3600.0,
          group=_LIFECYCLE),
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
    Param("trajectory_topic", Kind.STR, "Autoware autoware_planning_msgs/msg/Trajectory topic "
          "every published plan also goes to (the Path's poses and stamps with velocities and "
          "accelerations from them; empty: off; taken at the first configure)", group=_LIFECYCLE),
    Param("expected_planner_frequency", Kind.FLOAT, "Nav2 planner_server's: an action "
          "request slower than 1/this is warned about (0: no warning, warned at configure)",
          low=0.0, high=1000.0, group=_LIFECYCLE),
    Param("primitives_file", Kind.STR, "primitive file (YAML, or a Nav2 lattice JSON); a "
          "relative path is resolved against the package's config folder", non_empty=True,
          alias="lattice_filepath", group=_LATTICE),
    Param("depth", Kind.INT, "primitive steps d of each Grover search (one segment)",
          low=1, high=16, group=_LATTICE, target=Target.MAP_PLAN),
    Param("lattice_resolution", Kind.FLOAT, "lattice cell size in metres; the map resolution "
          "when that is coarser (0: the map resolution)", low=0.0, high=1000.0, group=_LATTICE),
    Param("occupied_threshold", Kind.INT, "map values >= this are occupied (0..100); lower "
          "positive values are traversal costs", low=0, high=100, group=_LATTICE),
    Param("allow_unknown", Kind.BOOL, "treat unknown map cells (-1) as free", group=_LATTICE),
    Param("robot_radius", Kind.FLOAT, "inflate obstacles by this radius, metres (a Nav2 "
          "costmap is inflated already: see map_type); in the node a deprecated alias of "
          "global_costmap.robot_radius, which the planners use while this stays at its "
          "default (else this, with a warning); a global_costmap.footprint polygon replaces "
          "both", low=0.0, high=100.0, group=_LATTICE,
          target=Target.MAP_PLAN, field="robot_radius_m"),
    Param("map_type", Kind.STR, "how map values are read: occupancy (threshold, inflate by "
          "robot_radius), costmap (a Nav2 costmap: >= 99 blocks, no second inflation), auto "
          "(costmap when the values 99 and 1..98 occur)", choices=MapType.values(),
          group=_LATTICE),
    Param("step_duration", Kind.FLOAT, "seconds of every primitive step, the null one "
          "(a wait) included: Path poses are stamped plan start + step x this, moving "
          "obstacles are rasterised per step", low=1e-3, high=3600.0, group=_LATTICE,
          target=Target.MAP_PLAN, field="step_duration_s"),
    Param("cost_weight", Kind.FLOAT, "weight of map costs (1..occupied_threshold-1) in "
          "primitive and path costs (0: ignored)", low=0.0, high=1000.0, group=_LATTICE,
          target=Target.MAP_PLAN),
    Param("start_class", Kind.STR, "class of the start configuration (empty: the heading class "
          "nearest the start yaw for heading lattices, else the first class)", group=_LATTICE,
          target=Target.NODE, field="start_class_name"),
    Param("goal_tolerance", Kind.FLOAT, "goal position tolerance, metres (0: the goal cell)",
          low=0.0, high=1000.0, alias="tolerance", group=_GOAL,
          target=Target.MAP_PLAN, field="goal_tolerance_m"),
    Param("goal_yaw_tolerance", Kind.FLOAT, "heading lattices: goal classes within this angle "
          "(rad) of the goal yaw, always the nearest one", low=0.0, high=3.1416, group=_GOAL,
          target=Target.MAP_PLAN, field="goal_yaw_tolerance_rad"),
    Param("max_segments", Kind.INT, "Grover segments before a plan gives up", low=1,
          high=100000, group=_GOAL, target=Target.MAP_PLAN),
    Param("planning_timeout", Kind.FLOAT, "seconds per request, end to end (0: no limit)",
          low=0.0, high=3600.0, alias="max_planning_time", group=_GOAL),
    Param("smooth_path", Kind.BOOL, "smooth the path like Nav2's smoother, never into an "
          "obstacle (turns in place and the end poses stay)", group=_GOAL,
          target=Target.MAP_PLAN, field="smooth"),
    Param("lattice_fallback", Kind.BOOL, "when no segment lowers the grid cost-to-go (a "
          "kinematic dead end of the 8-connected estimate), switch to the exact (x, y, "
          "heading) cost-to-go over the primitives (classical, reported) instead of failing",
          group=_GOAL, target=Target.MAP_PLAN),
    Param("reachability_check_max_configs", Kind.INT, "with lattice_fallback, maps of at "
          "most this many free (cell, class) configurations get the exact lattice "
          "cost-to-go before the first segment, so an unreachable goal is answered at once "
          "(classical, reported; 0: never)", low=0, high=1_000_000_000, group=_GOAL,
          target=Target.MAP_PLAN),
    Param("final_approach", Kind.FLOAT, "within this grid distance (m) of the goal the "
          "segments descend the exact lattice cost-to-go of a box around the goal "
          "(classical, reported), so they arrive at the goal heading (0: never)", low=0.0,
          high=1000.0, group=_GOAL, target=Target.MAP_PLAN, field="final_approach_m"),
    Param("resolution_policy", Kind.STR, "a primitive file made for another cell size than "
          "the lattice's: rescale (keep the cells, scale the geometry, warn) or refuse",
          choices=ResolutionPolicy.values(), group=_GOAL, target=Target.MAP_PLAN,
          enum=ResolutionPolicy),
    Param("backend", Kind.STR, "simulation backend (auto: gate-level statevector up to "
          "gate_level_max_qubits, else the emulator auto_emulator; the old name "
          "aer-compiled is accepted, with a warning)",
          choices=BackendName.values(), group=_QUANTUM, rename=canonical_backend,
          target=Target.PLANNER, enum=BackendName),
    Param("auto_emulator", Kind.STR, "what auto runs beyond gate level: ideal (exact Grover "
          "statistics of the marked set from the V/P tables, width from the register layout) "
          "or emulated-oracle (the synthesised oracle run bit by bit; aer-compiled is "
          "accepted, with a warning); both emulated",
          choices=(BackendName.IDEAL.value, BackendName.EMULATED_ORACLE.value), group=_QUANTUM,
          rename=canonical_backend, target=Target.LIMITS, enum=BackendName),
    Param("device", Kind.STR, "Aer device of the statevector backend (auto: GPU when the "
          "installed Aer has one)", choices=Device.values(), group=_QUANTUM, target=Target.LIMITS),
    Param("iteration_policy", Kind.STR, "Grover iterations per attempt",
          choices=IterationPolicy.values(), group=_QUANTUM,
          target=Target.PLANNER, field="policy", enum=IterationPolicy),
    Param("iterations", Kind.INT, "Grover iterations of the 'fixed' policy", low=0,
          high=100000, group=_QUANTUM, target=Target.PLANNER),
    Param("schedule", Kind.INT_LIST, "iterations per attempt of the 'schedule' policy "
          "(non-empty with policy 'schedule')", low=0, group=_QUANTUM,
          target=Target.PLANNER, form=FieldForm.TUPLE),
    Param("bbht_lambda", Kind.FLOAT, "growth factor of BBHT's iteration range (> 1; "
          "Boyer et al.: 6/5)", low=1.0, high=4.0, group=_QUANTUM, target=Target.PLANNER),
    Param("candidate_shots", Kind.INT, "whole-map plans with policy bbht: measurements of "
          "the circuit at the iteration count where BBHT succeeded (its own one included); "
          "the segment is the best valid one", low=1, high=1_000_000, group=_QUANTUM,
          target=Target.MAP_PLAN),
    Param("max_attempts", Kind.INT, "attempts before giving up when no sampled sequence is "
          "valid", low=1, high=1000, group=_QUANTUM, target=Target.PLANNER),
    Param("shots", Kind.INT, "measurements per attempt of fixed, optimal and schedule", low=1,
          high=10_000_000, group=_QUANTUM, target=Target.LIMITS),
    Param("seed", Kind.INT, "seed of the sampling (-1: random)", low=-1, high=2**31 - 1,
          group=_QUANTUM, target=Target.PLANNER, form=FieldForm.NONE_IF_NEGATIVE),
    Param("max_qubits", Kind.INT, "widest full gate-level circuit planned, on every backend",
          low=1, high=1024, group=_QUANTUM, target=Target.LIMITS),
    Param("gate_level_max_qubits", Kind.INT, "widest circuit the auto backend simulates "
          "gate-level", low=0, high=1024, group=_QUANTUM, target=Target.LIMITS),
    Param("gate_level_max_seconds", Kind.FLOAT, "auto: gate-level only when the run's time "
          "estimate is within this (s; 0: the width alone decides)", low=0.0, high=3600.0,
          group=_QUANTUM, target=Target.LIMITS),
    Param("max_memory_mb", Kind.INT, "memory limit of the planning process and of every "
          "simulation estimate (MB; 0: 75 % of the free memory)", low=0, high=1 << 30,
          group=_QUANTUM, target=Target.LIMITS),
    Param("counting_qubits", Kind.INT, "phase bits of the counting policy (0: ceil(log2 sqrt N) "
          "+ 2)", low=0, high=16, group=_QUANTUM, target=Target.PLANNER),
    Param("noise_model", Kind.STR, "noise of the gate-level simulation (\"\": none); terms "
          "joined by ';': depolarizing:P1,P2, readout:P, device:NAME (offline fake IBM device)",
          group=_QUANTUM, target=Target.LIMITS),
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


def fields_of(target: Target, values: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of ``target`` that parameters set, from parameter values (checked, then
    in the field's form): ``target``'s keyword arguments, no list written by hand."""
    return {p.field_name: p.to_field(p.check(values[p.name])) for p in PARAMETERS.values()
            if p.target is target}


def check_fields(obj: Any, *targets: Target) -> list[str]:
    """Check the fields of the settings object ``obj`` that the parameters of ``targets``
    set, by those parameters; each field is set to its canonical form (an Enum member,
    a deprecated name's new one). Returns the one-line problems (empty: valid)."""
    problems = []
    for p in PARAMETERS.values():
        if p.target not in targets:
            continue
        try:
            value = p.to_field(p.check(p.from_field(getattr(obj, p.field_name))))
        except ValueError as exc:
            problems.append(str(exc))
            continue
        object.__setattr__(obj, p.field_name, value)
    return problems


def field_default(target: Target) -> Callable[[str], Any]:
    """``default(field)``: a dataclass field of ``target`` whose default is its
    parameter's, from ``config/planner.yaml`` (in the field's form)."""
    by_field = {p.field_name: p for p in PARAMETERS.values() if p.target is target}

    def make(field_name: str) -> Any:
        param = by_field[field_name]
        return dataclasses.field(default_factory=lambda: param.to_field(param.default))
    return make


@dataclass(frozen=True)
class ParameterRow:
    """One parameter as the docs' table shows it (:func:`parameter_table`)."""

    name: str
    kind: Kind
    default: Any
    requirement: str   #: the valid values in words (range or choices)
    description: str
    alias: str | None  #: Nav2's name, accepted too
    group: str         #: the section of ``config/planner.yaml``
    sets: str          #: the field set, e.g. ``MapPlanOptions.goal_tolerance_m``


def parameter_table() -> list[ParameterRow]:
    """Every parameter, in the order of ``config/planner.yaml``, as typed rows."""
    return [ParameterRow(p.name, p.kind, p.default, p.requirement, p.description, p.alias,
                         p.group, f"{p.target.value}.{p.field_name}")
            for p in PARAMETERS.values()]

