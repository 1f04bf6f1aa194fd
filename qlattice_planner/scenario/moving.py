"""The scenario keys of the spatiotemporal lattice: ``moving_obstacles`` and ``step_duration_s``.

::

    step_duration_s: 0.5               # every primitive, the null one included, takes one step
    moving_obstacles:
      - {name: car, cells: [[-1, 3], [-2, 3]], velocity: [1, 0]}   # cells per step
      - {schedule: [[[3, 6]], [[3, 5]], [[2, 5]]]}                 # cells at boundaries 0, 1, 2, ...

Cells may lie outside the lattice (an obstacle entering or leaving it occupies
nothing there). Every error is a one-line :class:`ScenarioError` naming the key.
"""

from __future__ import annotations

from typing import Any

from ..lattice import MAX_VELOCITY_CELLS, Cell, MovingObstacle
from .errors import ScenarioError
from .model import DEFAULT_STEP_DURATION_S
from .values import read_int, read_list, read_mapping, read_number

KEY = "moving_obstacles"
#: Keys of one entry of ``moving_obstacles``.
ENTRY_KEYS = frozenset({"name", "cells", "velocity", "schedule"})


def _pair(value: Any, key: str, what: str) -> tuple[int, int]:
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(key, f"must be {what}, got {value!r}")
    return read_int(value[0], key), read_int(value[1], key)


def _cell_list(value: Any, key: str, allow_empty: bool) -> tuple[Cell, ...]:
    cells = tuple(_pair(c, f"{key}[{j}]", "[x, y]")
                  for j, c in enumerate(read_list(value, key)))
    if not cells and not allow_empty:
        raise ScenarioError(key, "must list at least one cell")
    return cells


def _velocity(value: Any, key: str) -> tuple[int, int]:
    v = _pair(value, key, "[vx, vy] (integer cells per step)")
    if max(abs(v[0]), abs(v[1])) > MAX_VELOCITY_CELLS:
        raise ScenarioError(key, f"{list(v)} is faster than {MAX_VELOCITY_CELLS} cells per "
                            "step along an axis")
    return v


def _entry(value: Any, i: int, names: dict[str, int]) -> MovingObstacle:
    key = f"{KEY}[{i}]"
    e = read_mapping(value, key)
    unknown = set(e) - ENTRY_KEYS
    if unknown:
        raise ScenarioError(key, f"unknown keys {sorted(unknown)} (known: "
                            f"{', '.join(sorted(ENTRY_KEYS))})")
    name = e.get("name", key)
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{key}.name", f"must be a non-empty string, got {name!r}")
    if name in names:
        raise ScenarioError(f"{key}.name", f"{name!r} is the name of {KEY}[{names[name]}] too")
    names[name] = i
    timed = "schedule" in e
    if timed and ("cells" in e or "velocity" in e):
        raise ScenarioError(key, "give either cells and velocity, or a schedule, not both")
    if timed:
        entries = read_list(e["schedule"], f"{key}.schedule")
        if not entries:
            raise ScenarioError(f"{key}.schedule", "must list the cells at step boundary 0 "
                                "at least")
        schedule = tuple(_cell_list(cells, f"{key}.schedule[{b}]", allow_empty=True)
                         for b, cells in enumerate(entries))
        return MovingObstacle(schedule=schedule, name=name)
    if "cells" not in e and "velocity" not in e:
        raise ScenarioError(key, "needs cells and velocity, or a schedule")
    for req, other in (("cells", "velocity"), ("velocity", "cells")):
        if req not in e:
            raise ScenarioError(f"{key}.{req}", f"is required with {other}")
    cells = _cell_list(e["cells"], f"{key}.cells", allow_empty=False)
    return MovingObstacle(cells=cells, velocity=_velocity(e["velocity"], f"{key}.velocity"),
                          name=name)


def parse_moving_obstacles(value: Any) -> tuple[MovingObstacle, ...]:
    """The optional ``moving_obstacles`` list (None or absent: none)."""
    if value is None:
        return ()
    names: dict[str, int] = {}
    return tuple(_entry(entry, i, names) for i, entry in enumerate(read_list(value, KEY)))


def parse_step_duration(value: Any) -> float:
    """The optional ``step_duration_s`` (seconds, > 0; absent: 1 s)."""
    if value is None:
        return DEFAULT_STEP_DURATION_S
    duration = read_number(value, "step_duration_s")
    if duration <= 0:
        raise ScenarioError("step_duration_s", f"must be > 0, got {value!r}")
    return duration
