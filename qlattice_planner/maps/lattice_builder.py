"""Map -> lattice: threshold, inflate by the robot radius, downsample, window.

The rules, in order (all on numpy arrays, no per-cell Python loops):

1. **Threshold.** A map cell is occupied if its value is ``>= occupied_threshold``.
   Unknown cells (any negative value, -1 in OccupancyGrid) are occupied unless
   ``allow_unknown``, in which case they count as free.
2. **Inflate.** Every map cell whose centre lies within ``robot_radius_m``
   (Euclidean, centre to centre, inclusive) of an occupied cell's centre becomes
   occupied. 1e-9 cells are added to the radius, so 0.15 m on a 0.05 m map
   (2.9999999999999996 cells in floating point) reaches 3 cells.
3. **Downsample.** The lattice has the map's origin and ``lattice_resolution_m``
   cells (``>=`` the map resolution). It covers only *whole* lattice cells:
   ``floor(width * map_res / lattice_res)`` columns and likewise rows; a strip of
   map cells at the right/top edge too narrow for a whole lattice cell is
   dropped (never planned in, so never treated as free). A lattice cell is
   occupied if **any** map cell overlapping it (with positive area) is occupied;
   with a non-integer ratio, a map cell straddling two lattice cells counts for both.
4. **Traversal cost.** Map values from 1 to ``occupied_threshold - 1`` (a Nav2
   costmap's 1-98) are kept as a cost per lattice cell, normalised to 0..1 as
   ``value / (occupied_threshold - 1)``, the largest over the map cells the
   lattice cell overlaps (unknown cells allowed as free cost 0). A map with no
   such values (trinary map_server maps) gives no cost array. Primitive costs
   add ``cost_weight`` times the costs of their swept cells
   (``lattice.tables.build_tables``); weight 0 ignores them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from .map_server import MapError
from .model import MapData

__all__ = ["LatticeGrid", "MAP_TYPES", "NAV2_INSCRIBED_VALUE", "is_nav2_costmap", "lattice_grid",
           "map_to_occupied", "occupied_map_cells", "inflate_mask",
           "downsample_any", "downsample_max", "map_cell_costs", "reach_box", "window"]

#: Relative tolerance used to compare resolutions and snap ratios to integers.
RES_TOL = 1e-9
#: Tolerance, in map cells, added to the inflation radius.
RADIUS_TOL = 1e-9


@dataclass(frozen=True)
class LatticeGrid:
    """C_obs on the lattice grid, placed in the world.

    Attributes
    ----------
    occupied : ndarray of bool, shape (height, width)
        ``occupied[iy, ix]``; read-only (copy it to modify).
    lattice_resolution_m : float
        Edge length of a lattice cell, metres.
    origin_xy_m : tuple of float
        World position of the outer corner of lattice cell (0, 0).
    frame_id : str
    source_size : tuple of int
        (width, height) of the source map, in map cells.
    cell_cost : ndarray of float, shape (height, width), or None
        Traversal cost 0..1 of each lattice cell (rule 4); None when the map
        has none. Read-only.
    """

    occupied: np.ndarray = field(compare=False, repr=False)
    lattice_resolution_m: float
    origin_xy_m: tuple[float, float] = (0.0, 0.0)
    frame_id: str = "map"
    source_size: tuple[int, int] = (0, 0)
    cell_cost: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        occ = np.array(self.occupied, dtype=bool, copy=True)
        if occ.ndim != 2:
            raise MapError(f"LatticeGrid: occupied must be 2-D, got shape {occ.shape}")
        occ.setflags(write=False)
        object.__setattr__(self, "occupied", occ)
        if self.cell_cost is not None:
            cost = np.array(self.cell_cost, dtype=np.float64, copy=True)
            if cost.shape != occ.shape:
                raise MapError(f"LatticeGrid: cell_cost shape {cost.shape} != occupied shape "
                               f"{occ.shape}")
            if not np.all(np.isfinite(cost)) or cost.min(initial=0.0) < 0:
                raise MapError("LatticeGrid: cell_cost must be finite and >= 0")
            cost.setflags(write=False)
            object.__setattr__(self, "cell_cost", cost)
        res = self.lattice_resolution_m
        if not math.isfinite(res) or res <= 0:
            raise MapError(f"LatticeGrid: lattice_resolution_m must be positive, got {res!r}")

    @property
    def width(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def height(self) -> int:
        return int(self.occupied.shape[0])

    def contains(self, ix: int, iy: int) -> bool:
        return 0 <= ix < self.width and 0 <= iy < self.height

    def world_to_cell(self, x_m: float, y_m: float) -> tuple[int, int] | None:
        """Lattice cell holding a world point; None outside the grid (or not finite)."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            return None
        ix = math.floor((x_m - self.origin_xy_m[0]) / self.lattice_resolution_m)
        iy = math.floor((y_m - self.origin_xy_m[1]) / self.lattice_resolution_m)
        return (ix, iy) if self.contains(ix, iy) else None

    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """World position of a cell's centre: origin + (cell + 0.5) * resolution."""
        return (self.origin_xy_m[0] + (ix + 0.5) * self.lattice_resolution_m,
                self.origin_xy_m[1] + (iy + 0.5) * self.lattice_resolution_m)

    def is_occupied(self, ix: int, iy: int) -> bool:
        """Occupancy of a cell; cells outside the grid count as occupied."""
        return not self.contains(ix, iy) or bool(self.occupied[iy, ix])


def _check_finite_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MapError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise MapError(f"{name} must be positive and finite, got {value!r}")
    return value


def occupied_map_cells(map_data: MapData, occupied_threshold: int = 65,
                       allow_unknown: bool = False) -> np.ndarray:
    """Boolean [height, width] of map cells that count as occupied (rule 1)."""
    if isinstance(occupied_threshold, bool) or \
            not isinstance(occupied_threshold, (int, np.integer)):
        raise MapError(f"occupied_threshold must be an integer 0..100, got {occupied_threshold!r}")
    if not 0 <= occupied_threshold <= 100:
        raise MapError(f"occupied_threshold must be in 0..100, got {occupied_threshold}")
    grid = np.asarray(map_data.occupancy)
    if grid.ndim != 2 or grid.size == 0:
        raise MapError(f"map occupancy must be a non-empty 2-D array, got shape {grid.shape}")
    if not np.issubdtype(grid.dtype, np.integer):
        raise MapError(f"map occupancy must be integers, got dtype {grid.dtype}")
    occupied = grid >= occupied_threshold
    if not allow_unknown:
        occupied |= grid < 0
    return occupied


def _disk_half_widths(radius_cells: float) -> list[int]:
    """half[dy] = largest dx with dx^2 + dy^2 <= (r + tol)^2, for dy = 0..floor(r + tol)."""
    r = radius_cells + RADIUS_TOL
    r2 = r * r
    half = []
    for dy in range(math.floor(r) + 1):
        w = math.isqrt(max(0, math.floor(r2 - dy * dy)))
        while (w + 1) ** 2 + dy * dy <= r2:  # exact int-vs-float comparisons
            w += 1
        while w > 0 and w * w + dy * dy > r2:
            w -= 1
        half.append(w)
    return half


def inflate_mask(mask: np.ndarray, radius_cells: float) -> np.ndarray:
    """Mark every cell within ``radius_cells`` (Euclidean, centre to centre) of a True cell.

    Inclusive, with a tolerance: offset (dx, dy) is inside iff
    ``dx**2 + dy**2 <= (radius_cells + 1e-9)**2``, so 0.15 m / 0.05 m
    (2.9999999999999996) is 3 cells. A disk dilation done as one row-wise prefix
    sum (a horizontal run of half width w(dy) per disk row) and 2r+1 shifted ORs.
    """
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise MapError(f"mask must be 2-D, got shape {mask.shape}")
    if not math.isfinite(radius_cells) or radius_cells < 0:
        raise MapError(f"inflation radius must be finite and >= 0, got {radius_cells!r}")
    out = mask.copy()
    if radius_cells + RADIUS_TOL < 1.0 or not mask.any():
        return out
    height, width = mask.shape
    half = _disk_half_widths(radius_cells)
    pad = max(half)
    # prefix[:, j] = number of True cells in padded columns < j (padding = `pad` zeros each side)
    counts_dtype = np.int32 if width + 2 * pad < 2**31 else np.int64
    prefix = np.zeros((height, width + 2 * pad + 1), dtype=counts_dtype)
    np.cumsum(mask, axis=1, dtype=counts_dtype, out=prefix[:, pad + 1:pad + 1 + width])
    prefix[:, pad + 1 + width:] = prefix[:, pad + width:pad + 1 + width]
    runs: dict[int, np.ndarray] = {}
    for w in set(half):
        hi = prefix[:, pad + w + 1:pad + w + 1 + width]
        lo = prefix[:, pad - w:pad - w + width]
        runs[w] = hi > lo  # any True in columns [x - w, x + w]
    out |= runs[half[0]]
    for dy in range(1, len(half)):
        if dy >= height:
            break
        run = runs[half[dy]]
        out[dy:] |= run[:-dy]   # an obstacle dy rows below
        out[:-dy] |= run[dy:]   # an obstacle dy rows above
    return out


def _block_bounds(n_map: int, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi) map-cell ranges overlapping each whole lattice cell along one axis."""
    n_lat = math.floor(n_map / ratio + RES_TOL)
    edges = np.round(np.arange(n_lat + 1) * ratio, 9)
    lo = np.floor(edges[:-1]).astype(np.int64)
    hi = np.minimum(np.ceil(edges[1:]).astype(np.int64), n_map)
    return lo, hi


def downsample_any(mask: np.ndarray, ratio: float) -> np.ndarray:
    """Lattice-cell occupancy: True where any overlapped map cell is True (rule 3).

    ``ratio`` = lattice resolution / map resolution (>= 1); a ratio within 1e-9 of
    an integer is treated as that integer.
    """
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise MapError(f"mask must be 2-D, got shape {mask.shape}")
    if not math.isfinite(ratio) or ratio < 1.0 - RES_TOL:
        raise MapError(f"downsampling ratio must be >= 1, got {ratio!r}")
    nearest = round(ratio)
    if abs(ratio - nearest) <= RES_TOL * max(1.0, ratio):
        k = int(nearest)
        h, w = mask.shape[0] // k, mask.shape[1] // k
        if k == 1:
            return mask.copy()
        return np.any(mask[:h * k, :w * k].reshape(h, k, w, k), axis=(1, 3))
    ylo, yhi = _block_bounds(mask.shape[0], ratio)
    xlo, xhi = _block_bounds(mask.shape[1], ratio)
    # any over column blocks, via row-wise prefix counts, then the same over rows
    cx = np.zeros((mask.shape[0], mask.shape[1] + 1), dtype=np.int64)
    np.cumsum(mask, axis=1, out=cx[:, 1:])
    cols = (cx[:, xhi] - cx[:, xlo]) > 0
    cy = np.zeros((cols.shape[0] + 1, cols.shape[1]), dtype=np.int64)
    np.cumsum(cols, axis=0, out=cy[1:])
    return (cy[yhi] - cy[ylo]) > 0


def downsample_max(values: np.ndarray, ratio: float) -> np.ndarray:
    """Per lattice cell, the largest value of the map cells it overlaps (as rule 3)."""
    values = np.asarray(values, dtype=np.float64)
    nearest = round(ratio)
    if abs(ratio - nearest) <= RES_TOL * max(1.0, ratio):
        k = int(nearest)
        h, w = values.shape[0] // k, values.shape[1] // k
        return values[:h * k, :w * k].reshape(h, k, w, k).max(axis=(1, 3))
    ylo, yhi = _block_bounds(values.shape[0], ratio)
    xlo, xhi = _block_bounds(values.shape[1], ratio)
    cols = np.stack([values[:, a:b].max(axis=1) for a, b in zip(xlo, xhi)], axis=1)
    return np.stack([cols[a:b].max(axis=0) for a, b in zip(ylo, yhi)], axis=0)


def map_cell_costs(map_data: MapData, occupied_threshold: int) -> np.ndarray | None:
    """Map-cell traversal costs 0..1 (rule 4), or None when the map holds none."""
    grid = np.asarray(map_data.occupancy)
    soft = (grid >= 1) & (grid < occupied_threshold)
    if occupied_threshold <= 1 or not soft.any():
        return None
    return np.where(soft, grid.astype(np.float64) / (occupied_threshold - 1), 0.0)


def map_to_occupied(map_data: MapData, lattice_resolution_m: float, occupied_threshold: int = 65,
                    allow_unknown: bool = False, robot_radius_m: float = 0.0) -> LatticeGrid:
    """The lattice C_obs of a map: threshold, inflate, downsample (see the module doc).

    Raises
    ------
    MapError
        For a bad resolution, a lattice finer than the map, a threshold outside
        0..100, a negative radius, or a map smaller than one lattice cell.
    """
    map_res = _check_finite_positive("map resolution_m", map_data.resolution_m)
    lat_res = _check_finite_positive("lattice_resolution_m", lattice_resolution_m)
    if lat_res < map_res * (1.0 - RES_TOL) - RES_TOL:
        raise MapError(f"lattice_resolution_m ({lat_res}) must be >= the map resolution "
                       f"({map_res})")
    if isinstance(robot_radius_m, bool) or \
            not isinstance(robot_radius_m, (int, float, np.integer, np.floating)) or \
            not math.isfinite(robot_radius_m) or robot_radius_m < 0:
        raise MapError(f"robot_radius_m must be a finite number >= 0, got {robot_radius_m!r}")
    ox, oy = (float(v) for v in map_data.origin_xy_m)
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise MapError(f"map origin must be finite, got {map_data.origin_xy_m!r}")
    occupied = occupied_map_cells(map_data, occupied_threshold, allow_unknown)
    occupied = inflate_mask(occupied, float(robot_radius_m) / map_res)
    ratio = max(1.0, lat_res / map_res)
    lattice = downsample_any(occupied, ratio)
    if lattice.size == 0:
        raise MapError(f"map of {map_data.width}x{map_data.height} cells at {map_res} m is "
                       f"smaller than one lattice cell of {lat_res} m")
    costs = map_cell_costs(map_data, occupied_threshold)
    cell_cost = None if costs is None else downsample_max(costs, ratio)
    return LatticeGrid(lattice, lat_res, (ox, oy), map_data.frame_id,
                       (map_data.width, map_data.height), cell_cost)


#: How a map's values are read: ``occupancy`` (a map_server map: threshold and inflate by
#: the robot radius), ``costmap`` (a Nav2 costmap, inflated already), ``auto`` (tell them
#: apart by :func:`is_nav2_costmap`).
MAP_TYPES = ("auto", "occupancy", "costmap")
#: OccupancyGrid value of Nav2's INSCRIBED_INFLATED_OBSTACLE (cost 253; lethal 254 is 100),
#: as Nav2's Costmap2DPublisher translates costs.
NAV2_INSCRIBED_VALUE = 99


def is_nav2_costmap(map_data: MapData) -> bool:
    """Whether a map carries a Nav2 costmap's values: the inscribed value 99 and an
    inflation gradient (values 1..98) both occur. A map_server trinary map has only
    0, 100 and -1."""
    values = np.asarray(map_data.occupancy)
    return bool((values == NAV2_INSCRIBED_VALUE).any()
                and ((values >= 1) & (values < NAV2_INSCRIBED_VALUE)).any())


def lattice_grid(map_data: MapData, lattice_resolution_m: float, occupied_threshold: int = 65,
                 allow_unknown: bool = False, robot_radius_m: float = 0.0,
                 map_type: str = "auto") -> tuple[LatticeGrid, str]:
    """The lattice grid of a map read as its type says, and a note ("" when nothing
    was decided for the user).

    A Nav2 costmap (``costmap``, or ``auto`` and :func:`is_nav2_costmap`) is inflated
    already: its inscribed and lethal cells (>= 99) block, 1..98 are traversal costs,
    and the robot radius is not applied a second time. Any other map is thresholded
    at ``occupied_threshold`` and inflated by ``robot_radius_m``
    (:func:`map_to_occupied`).
    """
    if map_type not in MAP_TYPES:
        raise MapError(f"map_type {map_type!r} is not one of {', '.join(MAP_TYPES)}")
    costmap = map_type == "costmap" or (map_type == "auto" and is_nav2_costmap(map_data))
    if not costmap:
        return map_to_occupied(map_data, lattice_resolution_m, occupied_threshold, allow_unknown,
                               robot_radius_m), ""
    grid = map_to_occupied(map_data, lattice_resolution_m, NAV2_INSCRIBED_VALUE, allow_unknown, 0.0)
    how = "map_type costmap" if map_type == "costmap" else "Nav2 costmap values (auto)"
    return grid, (f"{how}: inflated already; cells >= {NAV2_INSCRIBED_VALUE} (inscribed, lethal) "
                  f"block, robot_radius {robot_radius_m:g} m not applied again")


def reach_box(grid: LatticeGrid, start: tuple[int, int], depth: int,
              step: int) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1), inclusive: the cells within ``depth * step`` of ``start`` (per
    axis), clipped to the grid; a trajectory of ``depth`` primitives that each move or
    sweep at most ``step`` cells per axis never leaves it."""
    r = depth * step
    sx, sy = start
    return (max(0, sx - r), max(0, sy - r), min(grid.width - 1, sx + r),
            min(grid.height - 1, sy + r))


def window(grid: LatticeGrid, cells_of_interest: Iterable[tuple[int, int]], width: int,
           height: int) -> tuple[LatticeGrid, tuple[int, int]]:
    """The ``width x height`` sub-grid holding all cells of interest, as centred as possible.

    The window is clipped to the grid: it never extends past it, and a grid smaller
    than the requested size gives a window of the grid's size along that axis.
    Returns the window (its origin moved so world coordinates still agree) and its
    offset (ox, oy): window cell (ix, iy) is grid cell (ix + ox, iy + oy).

    Raises
    ------
    MapError
        If no cells are given, a cell lies outside the grid, a size is below 1,
        or the cells span more than the window.
    """
    cells = [(int(c[0]), int(c[1])) for c in cells_of_interest]
    if not cells:
        raise MapError("window: no cells of interest given")
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise MapError(f"window: {name} must be a positive integer, got {value!r}")
    for ix, iy in cells:
        if not grid.contains(ix, iy):
            raise MapError(f"window: cell ({ix}, {iy}) is outside the "
                           f"{grid.width}x{grid.height} grid")
    w, h = min(int(width), grid.width), min(int(height), grid.height)
    offset = []
    for axis, size, total in ((0, w, grid.width), (1, h, grid.height)):
        lo = min(c[axis] for c in cells)
        hi = max(c[axis] for c in cells)
        span = hi - lo + 1
        if span > size:
            raise MapError(f"window: cells of interest span {span} cells in "
                           f"{'x' if axis == 0 else 'y'}, more than the window's {size}")
        start = lo - (size - span) // 2
        offset.append(min(max(start, 0), total - size))
    ox, oy = offset
    res = grid.lattice_resolution_m
    sub = LatticeGrid(grid.occupied[oy:oy + h, ox:ox + w], res,
                      (grid.origin_xy_m[0] + ox * res, grid.origin_xy_m[1] + oy * res),
                      grid.frame_id, grid.source_size,
                      None if grid.cell_cost is None else grid.cell_cost[oy:oy + h, ox:ox + w])
    return sub, (ox, oy)
