"""Read Nav2 Smac State Lattice primitive files (JSON) as heading-class primitive sets.

Nav2's ``lattice_primitives`` generator writes ``lattice_metadata``
(``grid_resolution`` in metres, ``num_of_headings``, ...) and ``primitives``,
each with ``start_angle_index``, ``end_angle_index``, ``trajectory_length``
(metres) and ``poses``: [x, y, yaw] in metres relative to the start, the start
pose itself left out. Here every heading is a lattice class (``h0``, ``h1``,
...); a primitive's end pose must lie on a cell, its poses are kept (in cells)
as its geometry, its swept cells are every cell that the polyline from the
start through its poses touches (corners included, so the straight segment
between two consecutive poses never leaves them), and its cost is its length
in cells. An in-place rotation (``trajectory_length`` 0) costs its turn angle
at :data:`ROTATION_COST_CELLS_PER_RAD`, so that every primitive costs something
(cost-to-go descent then always finds a cheaper next configuration). The
file's ``grid_resolution`` is kept on the primitive set: on a lattice of
another resolution the cells stay and the geometry scales (a warning or a
refusal by the caller, see ``PrimitiveSet.resolution_mismatch``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..lattice import (
    MAX_PRIMITIVE_STEP_CELLS,
    MotionPrimitive,
    Pose,
    PrimitiveSet,
    make_primitive,
    polyline_cells,
)
from .errors import ScenarioError
from .values import read_number as _number

#: How far (in cells) an end pose may be from a cell centre.
CELL_TOLERANCE = 0.05
#: Cost of turning in place, in cells per radian of heading change.
ROTATION_COST_CELLS_PER_RAD = 1.0


def heading_class_names(num_headings: int) -> tuple[str, ...]:
    return tuple(f"h{i}" for i in range(num_headings))


def _heading(meta: dict[str, Any], index: int, headings: int) -> float:
    """Heading of a class: the file's ``heading_angles`` entry, else index * 2 pi / n."""
    angles = meta.get("heading_angles")
    if isinstance(angles, list) and len(angles) == headings and \
            isinstance(angles[index], (int, float)) and math.isfinite(angles[index]):
        return float(angles[index])
    return 2 * math.pi * index / headings


@dataclass(frozen=True)
class _Metadata:
    """The checked ``lattice_metadata`` of a file: its raw object, resolution and headings."""

    raw: dict[str, Any]
    resolution_m: float
    headings: int


def _read_metadata(data: Any) -> _Metadata:
    """The file's top level and ``lattice_metadata``; ``primitives`` a non-empty list."""
    if not isinstance(data, dict) or "lattice_metadata" not in data or "primitives" not in data:
        raise ScenarioError("lattice_metadata", "a Nav2 lattice file needs lattice_metadata and "
                            "primitives")
    meta = data["lattice_metadata"]
    if not isinstance(meta, dict):
        raise ScenarioError("lattice_metadata", "must be an object")
    res = _number(meta.get("grid_resolution"), "lattice_metadata.grid_resolution")
    if res <= 0:
        raise ScenarioError("lattice_metadata.grid_resolution", f"must be > 0, got {res}")
    headings = meta.get("num_of_headings")
    if isinstance(headings, bool) or not isinstance(headings, int) or headings < 1:
        raise ScenarioError("lattice_metadata.num_of_headings",
                            f"must be an integer >= 1, got {headings!r}")
    if not isinstance(data["primitives"], list) or not data["primitives"]:
        raise ScenarioError("primitives", "must be a non-empty list")
    return _Metadata(meta, res, headings)


def _heading_index(value: Any, key: str, headings: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < headings:
        raise ScenarioError(key, f"must be a heading index 0..{headings - 1}, got {value!r}")
    return value


def _poses_in_cells(poses: Any, key: str, res: float) -> list[Pose]:
    """A primitive's ``poses`` ([x, y, yaw], metres) as (x, y, yaw) in cells."""
    if not isinstance(poses, list) or not poses:
        raise ScenarioError(f"{key}.poses", "must be a non-empty list of [x, y, yaw]")
    geometry: list[Pose] = []
    for j, pose in enumerate(poses):
        if not isinstance(pose, list) or len(pose) != 3:
            raise ScenarioError(f"{key}.poses[{j}]", f"must be [x, y, yaw], got {pose!r}")
        x = _number(pose[0], f"{key}.poses[{j}]") / res
        y = _number(pose[1], f"{key}.poses[{j}]") / res
        geometry.append((x, y, _number(pose[2], f"{key}.poses[{j}]")))
    return geometry


def _end_cell(end_pose: Pose, key: str, res: float) -> tuple[int, int]:
    """The cell offset of the end pose, which must lie on a cell within the step limit."""
    ex, ey = end_pose[0], end_pose[1]
    dx, dy = round(ex), round(ey)
    if abs(ex - dx) > CELL_TOLERANCE or abs(ey - dy) > CELL_TOLERANCE:
        raise ScenarioError(f"{key}.poses", f"end pose ({ex:.3f}, {ey:.3f}) cells is not on a "
                            "lattice cell")
    if max(abs(dx), abs(dy)) > MAX_PRIMITIVE_STEP_CELLS:
        raise ScenarioError(key, f"ends {dx}, {dy} cells away, more than "
                            f"{MAX_PRIMITIVE_STEP_CELLS} at grid_resolution {res} m")
    return dx, dy


def _parse_primitive(prim: Any, key: str, meta: _Metadata) -> MotionPrimitive:
    """One entry of ``primitives``: its end snapped onto its cell, its cells swept by the
    polyline, its cost its length in cells (a turn in place: its angle)."""
    if not isinstance(prim, dict):
        raise ScenarioError(key, "must be an object")
    start = _heading_index(prim.get("start_angle_index"), f"{key}.start_angle_index",
                           meta.headings)
    end = _heading_index(prim.get("end_angle_index"), f"{key}.end_angle_index", meta.headings)
    res = meta.resolution_m
    geometry = _poses_in_cells(prim.get("poses"), key, res)
    dx, dy = _end_cell(geometry[-1], key, res)
    geometry[-1] = (float(dx), float(dy), geometry[-1][2])  # snapped onto the end cell
    cells = polyline_cells([(0.0, 0.0)] + [(x, y) for x, y, _ in geometry])
    length = prim.get("trajectory_length")
    cost = (_number(length, f"{key}.trajectory_length") / res if length is not None
            else math.hypot(dx, dy))
    if dx == 0 and dy == 0 and start == end:
        raise ScenarioError(key, "stays in place without turning (duplicates the null primitive)")
    if dx == 0 and dy == 0 and cost <= 0:
        turn = abs(math.remainder(geometry[-1][2] - _heading(meta.raw, start, meta.headings),
                                  2 * math.pi))
        cost = turn * ROTATION_COST_CELLS_PER_RAD
    return make_primitive(dx, dy, start, end, cells, max(cost, 0.0), geometry)


def _class_headings(meta: _Metadata) -> tuple[float, ...]:
    """Every class's heading: the file's ``heading_angles`` when all are valid, else i * 2 pi / n."""
    angles = meta.raw.get("heading_angles")
    n = meta.headings
    if not (isinstance(angles, list) and len(angles) == n
            and all(isinstance(a, (int, float)) and math.isfinite(a) for a in angles)):
        angles = [2 * math.pi * i / n for i in range(n)]
    return tuple(float(a) for a in angles)


def parse_nav2_lattice(data: Any) -> PrimitiveSet:
    """Primitive set from the parsed JSON of a Nav2 lattice file."""
    meta = _read_metadata(data)
    by_class: list[list[MotionPrimitive]] = [[] for _ in range(meta.headings)]
    for i, entry in enumerate(data["primitives"]):
        prim = _parse_primitive(entry, f"primitives[{i}]", meta)
        by_class[prim.start_class].append(prim)
    return PrimitiveSet(heading_class_names(meta.headings), tuple(tuple(p) for p in by_class),
                        class_headings_rad=_class_headings(meta),
                        grid_resolution_m=meta.resolution_m)


def load_nav2_lattice(path: str | Path) -> PrimitiveSet:
    """Read a Nav2 lattice JSON file; ScenarioError (one line, with the file) when malformed."""
    path = Path(path)
    try:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ScenarioError("file", f"cannot read {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise ScenarioError("file", f"not UTF-8 text (byte {exc.start})") from None
        except json.JSONDecodeError as exc:
            raise ScenarioError("json", f"{exc.msg} at line {exc.lineno}") from None
        return parse_nav2_lattice(data)
    except ScenarioError as exc:
        raise exc.with_source(str(path)) from None
