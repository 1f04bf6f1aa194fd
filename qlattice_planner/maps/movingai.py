"""Moving AI Lab grid benchmarks: ``.map`` grids and ``.map.scen`` problem lists.

Format (movingai.com/benchmarks/formats.html): a ``.map`` file has the header
lines ``type octile``, ``height H``, ``width W``, ``map``, then H rows of W
characters. ``.``, ``G`` (ground) and ``S`` (swamp) are passable here; ``@``,
``O`` (out of bounds), ``T`` (trees) and ``W`` (water) are not.

A ``.scen`` file starts with ``version 1`` and has one problem a line, tab
separated: bucket, map, map width, map height, start x, start y, goal x, goal y,
optimal length. x is the column and y the row, **with y = 0 the top row**.

:class:`MapData` has row 0 at the bottom, so scenario (x, y) is map cell
``(x, height - 1 - y)``; :func:`scenario_to_cell` and :func:`cell_to_scenario`
convert. Cells are 1 x 1 (resolution 1.0, origin (0, 0)): occupancy 0 for a
passable cell, 100 for a blocked one.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import numpy as np

from .map_server import MapError
from .model import MapData

__all__ = ["PASSABLE", "IMPASSABLE", "MovingAIProblem", "load_movingai_map", "load_scenarios",
           "scenario_to_cell", "cell_to_scenario"]

#: Terrain characters that can be entered.
PASSABLE = frozenset(".GS")
#: Terrain characters that cannot be entered.
IMPASSABLE = frozenset("@OTW")


def scenario_to_cell(x: int, y: int, map_height: int) -> tuple[int, int]:
    """Scenario (x, y) (y = 0 top row) to MapData cell indices (mx, my) (my = 0 bottom row)."""
    return int(x), int(map_height) - 1 - int(y)


def cell_to_scenario(mx: int, my: int, map_height: int) -> tuple[int, int]:
    """MapData cell indices (mx, my) to scenario (x, y); inverse of :func:`scenario_to_cell`."""
    return int(mx), int(map_height) - 1 - int(my)


@dataclass(frozen=True)
class MovingAIProblem:
    """One line of a ``.map.scen`` file (coordinates in the file's convention, y = 0 top)."""

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float

    @property
    def map_basename(self) -> str:
        """File name of the map (the scen column often holds ``maps/dao/arena.map``)."""
        return PurePosixPath(self.map_name.replace("\\", "/")).name

    @property
    def start_cell(self) -> tuple[int, int]:
        """Start as MapData cell indices (mx, my)."""
        return scenario_to_cell(*self.start, self.height)

    @property
    def goal_cell(self) -> tuple[int, int]:
        """Goal as MapData cell indices (mx, my)."""
        return scenario_to_cell(*self.goal, self.height)


def _read_lines(path: Path, what: str) -> list[str]:
    try:
        text = path.read_text(encoding="ascii")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise MapError(f"{what} '{path}': cannot read ({' '.join(str(reason).split())})") from None
    return text.splitlines()


def _read_header(lines: list[str], where: str) -> tuple[dict[str, str], int]:
    """The header's ``key value`` lines (keys lower case) and the index of the first grid row."""
    header: dict[str, str] = {}
    for i, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0].lower() == "map" and len(words) == 1:
            return header, i + 1
        if len(words) != 2:
            raise MapError(f"{where}: line {i + 1}: bad header line {line!r}")
        header[words[0].lower()] = words[1]
    raise MapError(f"{where}: no 'map' line ending the header")


def _grid_size(header: dict[str, str], where: str) -> tuple[int, int]:
    """(width, height) of an ``octile`` header."""
    if header.get("type", "octile") != "octile":
        raise MapError(f"{where}: 'type' must be octile, got {header['type']!r}")
    size = {}
    for key in ("height", "width"):
        try:
            size[key] = int(header[key])
        except KeyError:
            raise MapError(f"{where}: missing header line '{key}'") from None
        except ValueError:
            raise MapError(f"{where}: '{key}' must be an integer, got {header[key]!r}") from None
        if size[key] < 1:
            raise MapError(f"{where}: '{key}' must be positive, got {size[key]}")
    return size["width"], size["height"]


_BLOCKED_CODES = np.frombuffer("".join(sorted(IMPASSABLE)).encode(), np.uint8)
_PASSABLE_CODES = np.frombuffer("".join(sorted(PASSABLE)).encode(), np.uint8)


def _terrain_row(row: str, width: int, line_no: int, where: str) -> np.ndarray:
    """One grid row as occupancy (0 passable, 100 blocked); MapError on a bad length or terrain."""
    if len(row) != width:
        raise MapError(f"{where}: line {line_no}: {len(row)} characters, width is {width}")
    chars = np.frombuffer(row.encode("ascii"), dtype=np.uint8)
    blocked = np.isin(chars, _BLOCKED_CODES)
    bad = ~(blocked | np.isin(chars, _PASSABLE_CODES))
    if bad.any():
        x = int(np.argmax(bad))
        raise MapError(f"{where}: line {line_no}, column {x}: unknown terrain {row[x]!r}")
    return np.where(blocked, 100, 0)


def _read_grid(lines: list[str], row0: int, width: int, height: int, where: str) -> np.ndarray:
    """The ``height`` rows from line ``row0`` on, bottom row first; nothing but blanks after."""
    rows = [line.rstrip() for line in lines[row0:row0 + height]]
    if len(rows) < height:
        raise MapError(f"{where}: {len(rows)} grid rows, header says {height}")
    grid = np.empty((height, width), dtype=np.int8)
    for y, row in enumerate(rows):
        grid[height - 1 - y] = _terrain_row(row, width, row0 + y + 1, where)
    for line in lines[row0 + height:]:
        if line.strip():
            raise MapError(f"{where}: more grid rows than the header's height {height}")
    return grid


def load_movingai_map(path: str | os.PathLike, frame_id: str = "map") -> MapData:
    """Load a Moving AI ``.map`` file (resolution 1.0, origin (0, 0), rows flipped)."""
    path = Path(path)
    where = f"Moving AI map '{path}'"
    lines = _read_lines(path, "Moving AI map")
    header, row0 = _read_header(lines, where)
    width, height = _grid_size(header, where)
    grid = _read_grid(lines, row0, width, height, where)
    return MapData(occupancy=grid, resolution_m=1.0, origin_xy_m=(0.0, 0.0), frame_id=frame_id)


def load_scenarios(path: str | os.PathLike) -> list[MovingAIProblem]:
    """Load a Moving AI ``.map.scen`` file (version 1 format)."""
    path = Path(path)
    where = f"Moving AI scenarios '{path}'"
    lines = _read_lines(path, "Moving AI scenarios")
    problems: list[MovingAIProblem] = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        if i == 0 and line.split()[0].lower() == "version":
            words = line.split()
            if len(words) != 2 or words[1] not in ("1", "1.0"):
                raise MapError(f"{where}: unsupported {line.strip()!r} (only version 1)")
            continue
        fields = line.split("\t")
        if len(fields) != 9:
            fields = line.split()
        if len(fields) != 9:
            raise MapError(f"{where}: line {i + 1}: expected 9 columns, got {len(fields)}")
        try:
            bucket, width, height, sx, sy, gx, gy = (int(fields[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            length = float(fields[8])
        except ValueError:
            raise MapError(f"{where}: line {i + 1}: non-numeric column in "
                           f"{line.strip()!r}") from None
        if width < 1 or height < 1 or not math.isfinite(length) or length < 0:
            raise MapError(f"{where}: line {i + 1}: bad size or length in {line.strip()!r}")
        for name, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < width and 0 <= y < height):
                raise MapError(f"{where}: line {i + 1}: {name} ({x}, {y}) outside "
                               f"{width}x{height}")
        problems.append(MovingAIProblem(bucket, fields[1].strip(), width, height, (sx, sy),
                                        (gx, gy), length))
    return problems
