"""Planner ids and where their parameters live: our flat file, or Nav2's planner_server shape.

**Flat** (``config/planner.yaml``): every parameter at the top level; one planner,
whose id is the ``planner_id`` parameter (``GridBased``).

**Nav2 mode** (``planner_plugins`` given, as in Nav2's ``nav2_params.yaml``)::

    planner_server:
      ros__parameters:
        expected_planner_frequency: 20.0
        planner_plugins: ["GridBased"]
        GridBased:
          plugin: "qlattice_planner::GroverLatticePlanner"
          depth: 4
          tolerance: 0.25

Node-level parameters (:data:`NODE_SCOPE`: interfaces, the map's lattice grid)
stay at the top level; every other parameter is per planner, ``<id>.<name>``
(Nav2's names too: ``<id>.tolerance``, ``<id>.max_planning_time``, ...);
``<id>.allow_unknown`` is the node's ``allow_unknown`` (the grid is shared, as
Nav2's costmap is). ``<id>.plugin`` names the planner kind
(:data:`~qlattice_planner.server.job.PLUGINS`). ``goal_topic`` defaults to off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..params import ALIASES, GRID_PARAMETERS, PARAMETERS
from ..server.job import DEFAULT_PLUGIN, PLUGINS, PlannerKind
from .parameters import Settings, normalize_value

#: Parameters with one value per node (interfaces and the map's lattice grid).
NODE_SCOPE = ("autostart", "startup_timeout", "planner_id", "map_topic", "map_frame", "goal_topic",
              "expected_planner_frequency", "predicted_objects_topic",
              "predicted_objects_max_age", "trajectory_topic") + GRID_PARAMETERS
#: Changes that cannot change a plan: no re-plan of the request in flight.
PLAN_NEUTRAL = ("planning_timeout", "max_memory_mb") + tuple(
    n for n in NODE_SCOPE if n not in GRID_PARAMETERS)
#: Node-level parameters also accepted under a planner id in Nav2 mode (Smac's allow_unknown).
PLUGIN_GRID_ALIASES = ("allow_unknown",)
#: Defaults that differ in Nav2 mode (bt_navigator consumes goal_pose there).
NAV2_DEFAULTS = {"goal_topic": ""}
#: Extra planner ids of the flat layout beside ``planner_id`` (id -> kind): the classical
#: lattice A* on the same lattice, for A/B against the Grover planner (Nav2 mode names its
#: planners and plugins itself).
FLAT_EXTRA_PLANNERS: dict[str, PlannerKind] = {"LatticeAStar": PlannerKind.LATTICE_ASTAR}


def plugin_kind(planner_id: str, plugin: str) -> PlannerKind:
    """The kind of a Nav2 ``<id>.plugin``; ValueError naming the known plugins."""
    if plugin in PLUGINS:
        return PLUGINS[plugin]
    raise ValueError(f"{planner_id}.plugin '{plugin}' is not a planner of this node (known: "
                     f"{', '.join(PLUGINS)})")


@dataclass(frozen=True)
class Declared:
    """One declared ROS parameter: the parameter it sets and for which planner (None: node)."""

    ros_name: str
    name: str
    planner_id: str | None
    alias: bool = False


@dataclass(frozen=True)
class Layout:
    """Which ROS parameter names exist (see the module docstring)."""

    planner_ids: tuple[str, ...] = ()   #: empty: flat

    @property
    def nav2(self) -> bool:
        return bool(self.planner_ids)

    def declarations(self) -> list[Declared]:
        out = []
        for name in PARAMETERS:
            if not self.nav2 or name in NODE_SCOPE:
                if self.nav2 and name == "planner_id":
                    continue
                out.append(Declared(name, name, None))
            else:
                out += [Declared(f"{p}.{name}", name, p) for p in self.planner_ids]
        if self.nav2:
            out += [Declared(f"{p}.{name}", name, None, True) for name in PLUGIN_GRID_ALIASES
                    for p in self.planner_ids]
        for alias, name in ALIASES.items():
            if not self.nav2:
                out.append(Declared(alias, name, None, True))
            elif name in NODE_SCOPE:
                out += [Declared(f"{p}.{alias}", name, None, True) for p in self.planner_ids]
            else:
                out += [Declared(f"{p}.{alias}", name, p, True) for p in self.planner_ids]
        return out

    def default(self, name: str):
        from ..params import default
        return NAV2_DEFAULTS[name] if self.nav2 and name in NAV2_DEFAULTS else default(name)

    def by_ros_name(self) -> dict[str, Declared]:
        return {d.ros_name: d for d in self.declarations()}

    def twins(self, declared: Declared) -> list[str]:
        """The other ROS names of the same value (a Nav2 alias and our name)."""
        return [d.ros_name for d in self.declarations()
                if d.name == declared.name and d.planner_id == declared.planner_id
                and d.ros_name != declared.ros_name]


@dataclass(frozen=True)
class Planner:
    """One planner id: its kind, validated settings and settings version."""

    planner_id: str
    kind: PlannerKind
    settings: Settings
    version: int = 1


class ParameterState:
    """Every parameter value of the node, validated per planner (ROS-free).

    ``values`` maps ROS names to values. Node-level values are shared by every
    planner; a planner's :class:`~.parameters.Settings` see both. A change that can
    alter a plan bumps that planner's version (node-level grid changes bump the
    map instead, in the node)."""

    def __init__(self, layout: Layout, values: dict[str, Any],
                 plugins: dict[str, str] | None = None) -> None:
        self.layout = layout
        self._declared = layout.by_ros_name()
        self.node: dict[str, Any] = {}
        self.own: dict[str, dict[str, Any]] = {p: {} for p in layout.planner_ids}
        for d in self._declared.values():
            if d.alias:
                continue
            target = self.node if d.planner_id is None else self.own[d.planner_id]
            target[d.name] = normalize_value(values[d.ros_name])
        self._resolve_aliases(values)
        kinds = {p: plugin_kind(p, (plugins or {}).get(p, DEFAULT_PLUGIN))
                 for p in layout.planner_ids}
        self.planners = self._validate(self.node, self.own, kinds)

    def _resolve_aliases(self, values: dict[str, Any]) -> None:
        """A Nav2 name given at start wins over our default; both given differently is an error."""
        for d in self._declared.values():
            if not d.alias:
                continue
            target = self.node if d.planner_id is None else self.own[d.planner_id]
            given = normalize_value(values[d.ros_name])
            if given == target[d.name]:
                continue
            if target[d.name] != self.layout.default(d.name):
                raise ValueError(f"{d.ros_name} (Nav2's name) and {d.name} are both given, "
                                 f"differently: {given!r} and {target[d.name]!r}")
            target[d.name] = given

    def _validate(self, node: dict, own: dict, kinds: dict[str, PlannerKind],
                  versions: dict[str, int] | None = None) -> dict[str, Planner]:
        if not self.layout.nav2:
            settings = Settings.from_values(node)
            pid = settings.planner_id
            out = {pid: Planner(pid, PlannerKind.GROVER, settings,
                                (versions or {}).get(pid, 1))}
            for extra, kind in FLAT_EXTRA_PLANNERS.items():
                out.setdefault(extra, Planner(extra, kind, settings, (versions or {}).get(extra, 1)))
            return out
        return {p: Planner(p, kinds[p], Settings.from_values({**node, **own[p],
                                                               "planner_id": p}),
                           (versions or {}).get(p, 1))
                for p in self.layout.planner_ids}

    # ------------------------------------------------------------------ queries

    @property
    def first(self) -> Planner:
        return next(iter(self.planners.values()))

    def planner_for(self, planner_id: str) -> Planner:
        """The planner a goal's ``planner_id`` names (empty: the only one, or the first in
        flat mode); ValueError naming the planners otherwise (Nav2's rule)."""
        if planner_id in self.planners:
            return self.planners[planner_id]
        if not planner_id and (len(self.planners) == 1 or not self.layout.nav2):
            return self.first
        raise ValueError(f"planner_id '{planner_id}' is not a planner of this node (planners: "
                         f"{', '.join(self.planners)}" + (", or empty" if len(self.planners) == 1
                                                          else "") + ")")

    def declared(self, ros_name: str) -> Declared | None:
        return self._declared.get(ros_name)

    # ------------------------------------------------------------------ changes

    def change(self, changes: dict[str, Any]) -> tuple[list[str], bool]:
        """Apply ``{ros name: value}`` (ours only); ValueError (one line) rejects all.

        Returns the changed parameter names and whether the map's grid must be rebuilt.
        """
        node, own = dict(self.node), {p: dict(v) for p, v in self.own.items()}
        names, bumped, grid = [], set(), False
        for ros_name, value in changes.items():
            d = self._declared[ros_name]
            target = node if d.planner_id is None else own[d.planner_id]
            target[d.name] = normalize_value(value)
            names.append(ros_name)
            grid |= d.name in GRID_PARAMETERS
            if d.name not in PLAN_NEUTRAL and d.name not in GRID_PARAMETERS:
                bumped |= set(self.planners) if d.planner_id is None else {d.planner_id}
        kinds = {p: self.planners[p].kind for p in self.layout.planner_ids}
        versions = {p: pl.version + (p in bumped) for p, pl in self.planners.items()}
        if not self.layout.nav2 and node.get("planner_id") != self.node.get("planner_id"):
            versions[node["planner_id"]] = versions.get(self.first.planner_id, 1)
        planners = self._validate(node, own, kinds, versions)
        self.node, self.own, self.planners = node, own, planners
        return names, grid
