"""State-lattice model: lattice dimensions, configurations and motion primitives.

A configuration is (x, y, class) where x in [0, width), y in [0, height) and
class indexes the third lattice dimension (velocity classes, headings, ...).
Configurations are encoded as compact integers ``x + width * (y + height * c)``
for table lookups, and as bit fields ``x | y << bx | c << (bx + by)`` for the
circuit registers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

#: Most configurations (cells x classes) of one lattice whose tables are built whole:
#: 7 codes of V/P/cost tables over 2^24 configurations take about 2 GB. Larger
#: worlds are planned window by window (``qlattice_planner.mapplan``).
MAX_CONFIGURATIONS = 1 << 24

#: Longest step of one primitive, in lattice cells along x or y (its swept cells
#: are enumerated one by one).
MAX_PRIMITIVE_STEP_CELLS = 1024

Cell = tuple[int, int]
#: A pose along a primitive: (x, y) in cells relative to the start cell's centre, yaw in radians.
Pose = tuple[float, float, float]


def bits_for(count: int) -> int:
    """Number of bits needed to hold values 0..count-1 (0 for count <= 1)."""
    return max(0, math.ceil(math.log2(count))) if count > 1 else 0


def default_swept_cells(dx: int, dy: int) -> tuple[Cell, ...]:
    """Cells swept by a straight move (dx, dy), relative to the start cell.

    With n = max(|dx|, |dy|) the cells are
    (floor(dx*k/n + 0.5), floor(dy*k/n + 0.5)) for k = 1..n; the start cell
    itself is not included, the end cell is.
    """
    n = max(abs(dx), abs(dy))
    return tuple(
        (math.floor(dx * k / n + 0.5), math.floor(dy * k / n + 0.5))
        for k in range(1, n + 1)
    )


def straight_poses(dx: int, dy: int) -> tuple[Pose, ...]:
    """Poses of a straight move: n = max(|dx|, |dy|) evenly spaced points after the start,
    the last one the end cell, all with the yaw of the displacement (empty for no move)."""
    n = max(abs(dx), abs(dy))
    if n == 0:
        return ()
    yaw = math.atan2(dy, dx)
    return tuple((dx * k / n, dy * k / n, yaw) for k in range(1, n + 1))


def _segment_cells(x0: float, y0: float, x1: float, y1: float, eps: float) -> set[Cell]:
    """Cells whose closed square [i - 1/2, i + 1/2]^2 (grown by ``eps``) meets the segment."""
    out: set[Cell] = set()
    half = 0.5 + eps
    for ix in range(math.floor(min(x0, x1) + 0.5 - eps), math.floor(max(x0, x1) + 0.5 + eps) + 1):
        for iy in range(math.floor(min(y0, y1) + 0.5 - eps), math.floor(max(y0, y1) + 0.5 + eps) + 1):
            # Liang-Barsky clip of the segment against the square
            lo, hi = 0.0, 1.0
            hit = True
            for p0, d, c in ((x0, x1 - x0, ix), (y0, y1 - y0, iy)):
                if d == 0.0:
                    if abs(p0 - c) > half:
                        hit = False
                        break
                    continue
                t_a, t_b = (c - half - p0) / d, (c + half - p0) / d
                lo, hi = max(lo, min(t_a, t_b)), min(hi, max(t_a, t_b))
                if lo > hi:
                    hit = False
                    break
            if hit:
                out.add((ix, iy))
    return out


def polyline_cells(points: Iterable[Sequence[float]], eps: float = 1e-9) -> tuple[Cell, ...]:
    """Every cell the polyline through ``points`` (cells, start first) touches, the start
    cell left out, in travel order (a cell touched twice is listed once).

    A cell counts when its closed square meets a segment, corners included: a move
    that passes exactly through a cell corner sweeps the cells on both sides (no
    corner cutting), so the straight segment between any two consecutive poses
    lies inside the swept cells.
    """
    pts = [(float(p[0]), float(p[1])) for p in points]
    if not pts:
        return ()
    start = (math.floor(pts[0][0] + 0.5), math.floor(pts[0][1] + 0.5))
    seen: dict[Cell, None] = {}
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        cells = _segment_cells(ax, ay, bx, by, eps)
        # travel order: by the projection of the cell centre on the segment
        dx, dy = bx - ax, by - ay
        for cell in sorted(cells, key=lambda c: (c[0] - ax) * dx + (c[1] - ay) * dy):
            if cell != start:
                seen.setdefault(cell, None)
    return tuple(seen)


@dataclass(frozen=True)
class Configuration:
    """One lattice configuration (x, y in cells, class index)."""

    x: int
    y: int
    c: int = 0


@dataclass(frozen=True)
class MotionPrimitive:
    """A motion from a start class to an end class.

    Attributes
    ----------
    dx, dy : int
        Displacement in lattice cells.
    start_class, end_class : int
        Class index before and after the motion.
    cells : tuple of (int, int)
        Swept cells relative to the start cell (the start cell excluded).
    cost : float
        Cost of the motion (default: Euclidean length in cells).
    poses : tuple of (float, float, float)
        The motion's own geometry: (x, y) in cells relative to the start cell's
        centre and yaw in radians, the start pose left out, the last one at
        (dx, dy) (the arcs of a Nav2 lattice file, an in-place rotation as poses
        at (0, 0); a straight segment by default, see :func:`straight_poses`).
    """

    dx: int
    dy: int
    start_class: int
    end_class: int
    cells: tuple[Cell, ...] = ()
    cost: float = 0.0
    poses: tuple[Pose, ...] = ()

    @property
    def is_null(self) -> bool:
        """True for the stay-put primitive."""
        return (self.dx == 0 and self.dy == 0 and not self.cells
                and self.start_class == self.end_class and self.cost == 0.0)

    @property
    def length_cells(self) -> float:
        """Euclidean length of the displacement, in cells."""
        return math.hypot(self.dx, self.dy)

    @staticmethod
    def null(class_index: int) -> MotionPrimitive:
        """The null primitive of a class: stays put, always valid, cost 0."""
        return MotionPrimitive(0, 0, class_index, class_index, (), 0.0)


@dataclass(frozen=True)
class Lattice:
    """Discrete C-space of ``width x height`` cells times named classes."""

    width: int
    height: int
    classes: tuple[str, ...] = ("default",)

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"lattice size must be positive, got {self.width}x{self.height}")
        if len(self.classes) < 1 or len(set(self.classes)) != len(self.classes):
            raise ValueError(f"lattice classes must be unique and non-empty: {self.classes}")
        if self.num_configurations > MAX_CONFIGURATIONS:
            raise ValueError(f"lattice of {self.width}x{self.height} cells x {self.num_classes} "
                             f"classes has {self.num_configurations:,} configurations, more than "
                             f"{MAX_CONFIGURATIONS:,} (plan large maps with --map)")

    @property
    def num_classes(self) -> int:
        return len(self.classes)

    @property
    def num_configurations(self) -> int:
        return self.width * self.height * self.num_classes

    @property
    def x_bits(self) -> int:
        return bits_for(self.width)

    @property
    def y_bits(self) -> int:
        return bits_for(self.height)

    @property
    def class_bits(self) -> int:
        return bits_for(self.num_classes)

    @property
    def config_bits(self) -> int:
        """Bits of the bit-field encoding of a configuration."""
        return self.x_bits + self.y_bits + self.class_bits

    def class_index(self, name: str) -> int:
        return self.classes.index(name)

    def contains(self, x: int, y: int) -> bool:
        return 0 <= x < self.width and 0 <= y < self.height

    def index(self, config: Configuration) -> int:
        """Compact integer of a configuration."""
        return config.x + self.width * (config.y + self.height * config.c)

    def configuration(self, index: int) -> Configuration:
        x = index % self.width
        rest = index // self.width
        return Configuration(x, rest % self.height, rest // self.height)

    def bitfield(self, config: Configuration) -> int:
        """Bit-field encoding used by the circuit's configuration register."""
        return config.x | (config.y << self.x_bits) | (config.c << (self.x_bits + self.y_bits))


@dataclass(frozen=True)
class PrimitiveSet:
    """Motion primitives per start class; codes 1..n in file order, 0 is null.

    Attributes
    ----------
    classes : tuple of str
        Class names, in index order.
    by_class : tuple of tuple of MotionPrimitive
        ``by_class[c][j - 1]`` is the primitive of code j from class c.
    speeds_mps : tuple of float
        Nominal speed of each class in metres per second; used to time
        trajectories (a primitive takes its length over the mean of its start
        and end class speeds).
    class_headings_rad : tuple of float
        Heading of each class, when the classes are headings (Nav2 lattice
        files); empty otherwise.
    grid_resolution_m : float or None
        Cell size the primitives were designed for (a Nav2 file's
        ``grid_resolution``); None when they are given in cells for any
        resolution (YAML primitive files). On a lattice of another resolution
        the cells stay the same and the metric geometry scales with it (see
        :meth:`resolution_mismatch`).
    """

    classes: tuple[str, ...]
    by_class: tuple[tuple[MotionPrimitive, ...], ...]
    speeds_mps: tuple[float, ...] = field(default=())
    class_headings_rad: tuple[float, ...] = field(default=())
    grid_resolution_m: float | None = None

    def __post_init__(self) -> None:
        if len(self.by_class) != len(self.classes):
            raise ValueError("one primitive list per class is required")
        for c, prims in enumerate(self.by_class):
            for p in prims:
                if p.start_class != c:
                    raise ValueError(f"primitive {p} listed under class {self.classes[c]}")
        if not self.speeds_mps:
            object.__setattr__(self, "speeds_mps", (1.0,) * len(self.classes))
        if self.class_headings_rad and len(self.class_headings_rad) != len(self.classes):
            raise ValueError("one heading per class is required")

    @property
    def has_headings(self) -> bool:
        return bool(self.class_headings_rad)

    def resolution_mismatch(self, lattice_resolution_m: float, rel_tol: float = 1e-6) -> str:
        """"" when the primitives fit the lattice resolution, else a sentence saying how
        their geometry is scaled (cells kept, metres and turning radii times the ratio)."""
        if self.grid_resolution_m is None:
            return ""
        ratio = lattice_resolution_m / self.grid_resolution_m
        if abs(ratio - 1.0) <= rel_tol:
            return ""
        return (f"primitives made for {self.grid_resolution_m:g} m cells run on a "
                f"{lattice_resolution_m:g} m lattice: their geometry is scaled by {ratio:.4g} "
                f"(same cells, every length and turning radius x {ratio:.4g})")

    def heading_gap_rad(self, class_index: int, yaw_rad: float) -> float:
        """|yaw - heading of the class| wrapped to [0, pi]; 0 without headings."""
        if not self.class_headings_rad:
            return 0.0
        return abs(math.remainder(yaw_rad - self.class_headings_rad[class_index], 2 * math.pi))

    def nearest_heading_class(self, yaw_rad: float) -> int | None:
        """Class whose heading is closest to ``yaw_rad``; None without headings."""
        if not self.class_headings_rad:
            return None
        def gap(h: float) -> float:
            return abs(math.remainder(yaw_rad - h, 2 * math.pi))
        return min(range(len(self.class_headings_rad)), key=lambda i: gap(self.class_headings_rad[i]))

    @property
    def max_step_cells(self) -> int:
        """Largest per-axis offset (cells) one primitive moves or sweeps."""
        step = 0
        for prim in self:
            step = max(step, abs(prim.dx), abs(prim.dy))
            for cx, cy in prim.cells:
                step = max(step, abs(cx), abs(cy))
        return step

    @property
    def max_primitives(self) -> int:
        return max(len(p) for p in self.by_class)

    @property
    def bits_per_step(self) -> int:
        """Qubits of one step's primitive register (codes 0..n fit in it)."""
        return max(1, bits_for(self.max_primitives + 1))

    @property
    def num_codes(self) -> int:
        return 1 << self.bits_per_step

    def primitive(self, class_index: int, code: int) -> MotionPrimitive | None:
        """Primitive of a code from a class; None for an unused code."""
        if code == 0:
            return MotionPrimitive.null(class_index)
        prims = self.by_class[class_index]
        return prims[code - 1] if 1 <= code <= len(prims) else None

    def __iter__(self) -> Iterator[MotionPrimitive]:
        for prims in self.by_class:
            yield from prims


def make_primitive(dx: int, dy: int, start_class: int, end_class: int,
                   cells: Sequence[Cell] | None = None,
                   cost: float | None = None,
                   poses: Sequence[Pose] | None = None) -> MotionPrimitive:
    """Primitive with the default swept cells, cost and (straight) poses filled in."""
    if max(abs(int(dx)), abs(int(dy))) > MAX_PRIMITIVE_STEP_CELLS:
        raise ValueError(f"primitive ({dx}, {dy}) is longer than {MAX_PRIMITIVE_STEP_CELLS} "
                         f"cells along an axis")
    if cells is not None and len(cells) > 4 * MAX_PRIMITIVE_STEP_CELLS:
        raise ValueError(f"primitive ({dx}, {dy}) lists {len(cells)} swept cells, more than "
                         f"{4 * MAX_PRIMITIVE_STEP_CELLS}")
    swept = tuple((int(a), int(b)) for a, b in cells) if cells is not None else default_swept_cells(dx, dy)
    if (dx, dy) != (0, 0) and (dx, dy) not in swept:
        swept += ((int(dx), int(dy)),)  # the end cell is always swept
    geometry = (tuple((float(x), float(y), float(t)) for x, y, t in poses) if poses is not None
                else straight_poses(int(dx), int(dy)))
    return MotionPrimitive(int(dx), int(dy), start_class, end_class, swept,
                           float(math.hypot(dx, dy) if cost is None else cost), geometry)
