"""Read scenario and primitive files (YAML) into :class:`Scenario` objects.

The file format is a contract shared with tests and outside tools::

    lattice: {width: 4, height: 8, classes: [low, high]}
    primitives:                  # per start class, codes 1..n; 0 (null) implicit
      low:
        - {dx: 0, dy: 1, to: low}
        - {dx: 1, dy: 2, to: high, cells: [[1, 1], [1, 2]], cost: 2.5}
      high: [...]
    start: [0, 0, low]
    goals: [[1, 5]]              # a missing or null class means any class
    depth: 3
    obstacles: [[2, 3], [0, 4]]  # C_obs, optional
    step_duration_s: 1.0         # optional: every primitive, null included, takes one step
    moving_obstacles:            # optional (:mod:`.moving`)
      - {name: car, cells: [[-1, 3]], velocity: [1, 0]}

``primitives`` may also be a path (relative to the scenario file) of a
primitive file holding ``primitives`` (and optionally ``classes`` and
``speeds_mps``). Every error is a :class:`ScenarioError` naming the key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..lattice import Configuration, Lattice, MotionPrimitive, PrimitiveSet, make_primitive, occupancy_grid
from .errors import ScenarioError, StartOccupiedError
from .model import Goal, Scenario
from .moving import parse_moving_obstacles, parse_step_duration
from .nav2_lattice import load_nav2_lattice
from .values import DEFAULT_CLASS
from .values import read_int as _int
from .values import read_list as _list
from .values import read_mapping as _mapping
from .values import read_number as _number


def _read_yaml(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError("file", f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError("file", f"not UTF-8 text (byte {exc.start})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ScenarioError("yaml", f"{problem}{where}") from None


def _class_index(name: Any, classes: tuple[str, ...], key: str) -> int:
    if name not in classes:
        raise ScenarioError(key, f"unknown class {name!r} (classes: {', '.join(classes)})")
    return classes.index(name)


def parse_classes(value: Any, key: str = "lattice.classes") -> tuple[str, ...]:
    names = _list(value, key)
    if not names:
        raise ScenarioError(key, "must not be empty")
    for i, n in enumerate(names):
        if not isinstance(n, str) or not n:
            raise ScenarioError(f"{key}[{i}]", f"must be a non-empty string, got {n!r}")
    if len(set(names)) != len(names):
        raise ScenarioError(key, f"class names must be unique, got {names}")
    return tuple(names)


def _end_class(e: dict[str, Any], k: str, classes: tuple[str, ...], has_classes: bool) -> int:
    """A primitive's ``to`` class: required with classes, absent (or the default) without."""
    if has_classes:
        if "to" not in e:
            raise ScenarioError(f"{k}.to", "is required when the lattice has classes")
        return _class_index(e["to"], classes, f"{k}.to")
    if e.get("to") not in (None, DEFAULT_CLASS):
        raise ScenarioError(f"{k}.to", "given but the lattice has no classes")
    return 0


def _swept_cells(value: Any, k: str) -> list[tuple[int, int]] | None:
    """A primitive's optional ``cells`` as (dx, dy) offsets; None for the default ones."""
    if value is None:
        return None
    cells = []
    for j, cell in enumerate(_list(value, f"{k}.cells")):
        ck = f"{k}.cells[{j}]"
        if not isinstance(cell, list) or len(cell) != 2:
            raise ScenarioError(ck, f"must be [dx, dy], got {cell!r}")
        cells.append((_int(cell[0], ck), _int(cell[1], ck)))
    return cells


def _primitive_cost(value: Any, k: str) -> float | None:
    """A primitive's optional ``cost`` (>= 0); None for the default (its length)."""
    if value is None:
        return None
    cost = _number(value, f"{k}.cost")
    if cost < 0:
        raise ScenarioError(f"{k}.cost", f"must be >= 0, got {cost}")
    return cost


def _parse_primitive(entry: Any, k: str, start: int, classes: tuple[str, ...],
                     has_classes: bool) -> MotionPrimitive:
    """One entry of a class's primitive list."""
    e = _mapping(entry, k)
    unknown = set(e) - {"dx", "dy", "to", "cells", "cost"}
    if unknown:
        raise ScenarioError(k, f"unknown keys {sorted(unknown)}")
    for req in ("dx", "dy"):
        if req not in e:
            raise ScenarioError(f"{k}.{req}", "is required")
    dx, dy = _int(e["dx"], f"{k}.dx"), _int(e["dy"], f"{k}.dy")
    end = _end_class(e, k, classes, has_classes)
    cells = _swept_cells(e.get("cells"), k)
    cost = _primitive_cost(e.get("cost"), k)
    try:
        prim = make_primitive(dx, dy, start, end, cells, cost)
    except ValueError as exc:
        raise ScenarioError(k, str(exc)) from None
    if prim.is_null:
        raise ScenarioError(k, "duplicates the implicit null primitive (code 0)")
    return prim


def _parse_primitive_list(entries: Any, key: str, start: int, classes: tuple[str, ...],
                          has_classes: bool) -> tuple[MotionPrimitive, ...]:
    return tuple(_parse_primitive(entry, f"{key}[{i}]", start, classes, has_classes)
                 for i, entry in enumerate(_list(entries, key)))


def parse_primitives(value: Any, classes: tuple[str, ...] | None,
                     key: str = "primitives", speeds: Any = None) -> PrimitiveSet:
    """Primitive set from the ``primitives`` value of a scenario or primitive file."""
    has_classes = classes is not None
    classes = classes or (DEFAULT_CLASS,)
    if has_classes:
        table = _mapping(value, key)
        unknown = [c for c in table if c not in classes]
        if unknown:
            raise ScenarioError(f"{key}.{unknown[0]}", f"unknown class {unknown[0]!r} "
                                f"(classes: {', '.join(classes)})")
        by_class = tuple(_parse_primitive_list(table.get(c) or [], f"{key}.{c}", i, classes, True)
                         for i, c in enumerate(classes))
    else:
        if isinstance(value, dict):
            raise ScenarioError(key, "must be a plain list when the lattice has no classes")
        by_class = (_parse_primitive_list(value, key, 0, classes, False),)
    if not any(by_class):
        raise ScenarioError(key, "must define at least one primitive")
    speed_values = _parse_speeds(speeds, classes) if speeds is not None else ()
    return PrimitiveSet(classes, by_class, speed_values)


def _parse_speeds(value: Any, classes: tuple[str, ...]) -> tuple[float, ...]:
    key = "speeds_mps"
    if isinstance(value, dict):
        missing = [c for c in classes if c not in value]
        if missing:
            raise ScenarioError(f"{key}.{missing[0]}", "is required (one speed per class)")
        values = [value[c] for c in classes]
    else:
        values = _list(value, key)
        if len(values) != len(classes):
            raise ScenarioError(key, f"needs {len(classes)} values, got {len(values)}")
    speeds = tuple(_number(v, f"{key}[{i}]") for i, v in enumerate(values))
    if any(s <= 0 for s in speeds):
        raise ScenarioError(key, f"speeds must be > 0, got {list(speeds)}")
    return speeds


def load_primitive_file(path: str | Path, classes: tuple[str, ...] | None = None) -> PrimitiveSet:
    """Read a primitive file; its ``classes`` must match ``classes`` if both are given.

    A ``.json`` file is read as a Nav2 Smac State Lattice file (headings as classes).
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        prims = load_nav2_lattice(path)
        if classes is not None and prims.classes != classes:
            raise ScenarioError("classes", f"the Nav2 lattice file has headings "
                                f"{list(prims.classes)}, the lattice {list(classes)}",
                                str(path))
        return prims
    try:
        data = _read_yaml(path)
        if isinstance(data, list):
            data = {"primitives": data}
        data = _mapping(data, "primitives file")
        if "primitives" not in data:
            raise ScenarioError("primitives", "is required")
        file_classes = parse_classes(data["classes"], "classes") if "classes" in data else None
        if classes is not None and file_classes is not None and file_classes != classes:
            raise ScenarioError("classes", f"{list(file_classes)} differ from the lattice's "
                                f"{list(classes)}")
        return parse_primitives(data["primitives"], classes or file_classes,
                                speeds=data.get("speeds_mps"))
    except ScenarioError as exc:
        raise exc.with_source(str(path)) from None


def _cell(value: Any, key: str, lattice: Lattice, with_class: bool,
          class_optional: bool = False) -> tuple[int, int, int | None]:
    expected = "[x, y, class]" if with_class else "[x, y]"
    if not isinstance(value, list) or len(value) not in ((2, 3) if with_class else (2,)):
        raise ScenarioError(key, f"must be {expected}, got {value!r}")
    if with_class and not class_optional and (len(value) == 2 or value[2] is None):
        raise ScenarioError(key, f"must be {expected} (the lattice has classes), got {value!r}")
    x, y = _int(value[0], key), _int(value[1], key)
    if not lattice.contains(x, y):
        raise ScenarioError(key, f"cell ({x}, {y}) is outside the {lattice.width}x{lattice.height} lattice")
    c = None
    if len(value) == 3 and value[2] is not None:
        c = _class_index(value[2], lattice.classes, key)
    return x, y, c


#: Top-level keys of a scenario file, and those of them that are required.
SCENARIO_KEYS = frozenset({"lattice", "primitives", "start", "goals", "depth", "obstacles", "name",
                           "speeds_mps", "moving_obstacles", "step_duration_s"})
REQUIRED_KEYS = ("lattice", "primitives", "start", "goals", "depth")


def _check_keys(data: dict[str, Any]) -> None:
    """No unknown top-level key, every required one present."""
    unknown = set(data) - SCENARIO_KEYS
    if unknown:
        raise ScenarioError(sorted(unknown)[0],
                            f"unknown key (known: {', '.join(sorted(SCENARIO_KEYS))})")
    for req in REQUIRED_KEYS:
        if req not in data:
            raise ScenarioError(req, "is required")


def _parse_lattice(value: Any) -> tuple[Lattice, tuple[str, ...] | None]:
    """The ``lattice`` section: the lattice, and its class names (None when it defines none)."""
    lat = _mapping(value, "lattice")
    for req in ("width", "height"):
        if req not in lat:
            raise ScenarioError(f"lattice.{req}", "is required")
    width, height = _int(lat["width"], "lattice.width"), _int(lat["height"], "lattice.height")
    if width < 1 or height < 1:
        raise ScenarioError("lattice", f"width and height must be >= 1, got {width}x{height}")
    classes = parse_classes(lat["classes"]) if lat.get("classes") is not None else None
    try:
        lattice = Lattice(width, height, classes or (DEFAULT_CLASS,))
    except ValueError as exc:
        raise ScenarioError("lattice", str(exc)) from None
    return lattice, classes


def _scenario_primitives(data: dict[str, Any], classes: tuple[str, ...] | None,
                         base_dir: Path) -> PrimitiveSet:
    """The ``primitives`` section: inline, or a primitive file relative to ``base_dir``."""
    if not isinstance(data["primitives"], str):
        return parse_primitives(data["primitives"], classes, speeds=data.get("speeds_mps"))
    prim_path = Path(data["primitives"])
    if not prim_path.is_absolute():
        prim_path = base_dir / prim_path
    if not prim_path.is_file():
        raise ScenarioError("primitives", f"primitive file {prim_path} not found")
    primitives = load_primitive_file(prim_path, classes)
    if classes is None and primitives.classes != (DEFAULT_CLASS,):
        raise ScenarioError("lattice.classes", f"is required: the primitive file defines "
                            f"classes {list(primitives.classes)}")
    return primitives


def _parse_depth(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ScenarioError("depth", f"must be an integer >= 1, got {value!r}")
    return value


def _parse_start(value: Any, lattice: Lattice, with_class: bool) -> Configuration:
    sx, sy, sc = _cell(value, "start", lattice, with_class)
    return Configuration(sx, sy, sc if sc is not None else 0)


def _parse_goals(value: Any, lattice: Lattice, with_class: bool) -> tuple[Goal, ...]:
    """The ``goals`` list: at least one cell, each with an optional class."""
    goals_raw = _list(value, "goals")
    if not goals_raw:
        raise ScenarioError("goals", "must list at least one goal")
    goals = []
    for i, g in enumerate(goals_raw):
        gx, gy, gc = _cell(g, f"goals[{i}]", lattice, with_class, class_optional=True)
        goals.append(Goal(gx, gy, gc))
    return tuple(goals)


def _parse_obstacles(value: Any, lattice: Lattice) -> np.ndarray:
    """The optional ``obstacles`` list as the C_obs grid."""
    obstacles = []
    for i, o in enumerate(_list(value or [], "obstacles")):
        ox, oy, _ = _cell(o, f"obstacles[{i}]", lattice, False)
        obstacles.append((ox, oy))
    return occupancy_grid(lattice, obstacles)


def _check_free(occupied: np.ndarray, start: Configuration, goals: tuple[Goal, ...]) -> None:
    """The start and every goal lie on free cells of C_obs."""
    if occupied[start.y, start.x]:
        raise StartOccupiedError("start", f"cell ({start.x}, {start.y}) is an obstacle")
    for i, g in enumerate(goals):
        if occupied[g.y, g.x]:
            raise ScenarioError(f"goals[{i}]", f"cell ({g.x}, {g.y}) is an obstacle")


def _parse_name(value: Any) -> str:
    if not isinstance(value, str):
        raise ScenarioError("name", f"must be a string, got {value!r}")
    return value


def parse_scenario(data: Any, base_dir: Path = Path("."), name: str = "scenario") -> Scenario:
    """Scenario from already-parsed YAML data.

    The sections are read in a fixed order (keys, lattice, primitives, depth, start,
    goals, obstacles, name, step_duration_s, moving_obstacles), so a file with several
    errors always reports the same one. A start on an obstacle, static or moving at step
    boundary 0, raises :class:`StartOccupiedError` (``START_OCCUPIED``).
    """
    data = _mapping(data, "scenario")
    _check_keys(data)
    lattice, classes = _parse_lattice(data["lattice"])
    primitives = _scenario_primitives(data, classes, base_dir)
    depth = _parse_depth(data["depth"])
    with_class = classes is not None
    start = _parse_start(data["start"], lattice, with_class)
    goals = _parse_goals(data["goals"], lattice, with_class)
    occupied = _parse_obstacles(data.get("obstacles"), lattice)
    _check_free(occupied, start, goals)
    scenario_name = _parse_name(data.get("name", name))
    step_duration_s = parse_step_duration(data.get("step_duration_s"))
    moving = parse_moving_obstacles(data.get("moving_obstacles"))
    scenario = Scenario(lattice, primitives, start, goals, depth, occupied, scenario_name,
                        moving_obstacles=moving, step_duration_s=step_duration_s)
    blocking = scenario.start_occupied_by()
    if blocking:
        raise StartOccupiedError("start", f"cell ({start.x}, {start.y}) is occupied by moving "
                                 f"obstacle {blocking[0]!r} at step boundary 0 (START_OCCUPIED)")
    return scenario


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file; raises :class:`ScenarioError` (one line) when malformed."""
    path = Path(path)
    try:
        data = _read_yaml(path)
        if data is None:
            raise ScenarioError("scenario", "file is empty")
        return parse_scenario(data, path.parent, path.stem)
    except ScenarioError as exc:
        raise exc.with_source(str(path)) from None
