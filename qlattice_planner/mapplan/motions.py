"""Where each primitive can be applied on a whole map grid (classical, numpy).

- :class:`MoveTable`: one boolean array per (class, code) over the lattice
  cells, for the exact (x, y, heading) cost-to-go;
- :func:`successor_table`: the lattice A*'s per-cell bit masks of valid
  primitives (:class:`~qlattice_planner.classical.lattice_astar.SuccessorTable`),
  built once per grid; a segment reads its reach from it (:func:`reach`: the
  configurations d primitives reach and the box they sweep, the segment's window)
  and the V/P tables of those configurations (:func:`reach_tables`).

All follow the rule of ``lattice.tables.build_tables``: every swept cell and the
end cell inside the grid and free.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..classical.lattice_astar import SuccessorTable
from ..lattice import Configuration, LatticeTables, MotionPrimitive, PrimitiveSet
from ..maps.lattice_builder import LatticeGrid
from ..maps.swept import centre_blocked, inscribed_radius_m


@dataclass(frozen=True)
class Move:
    """One primitive and the cells where it is valid."""

    code: int
    primitive: MotionPrimitive
    valid: np.ndarray      #: bool (height, width): applicable with its start in that cell
    cost: np.ndarray       #: float (height, width): its cost there (base + weighted cell costs)


@dataclass(frozen=True)
class MoveTable:
    """Every primitive's validity over a grid.

    Attributes
    ----------
    occupied : ndarray of bool (height, width)
    primitives : PrimitiveSet
    cell_cost : ndarray or None
    cost_weight : float
    """

    occupied: np.ndarray
    primitives: PrimitiveSet
    cell_cost: np.ndarray | None = None
    cost_weight: float = 0.0

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @cached_property
    def by_class(self) -> tuple[tuple[Move, ...], ...]:
        """``by_class[c]``: the moves of class c, codes 1..n."""
        return tuple(tuple(self._move(code, p) for code, p in enumerate(prims, start=1))
                     for prims in self.primitives.by_class)

    def _move(self, code: int, prim: MotionPrimitive) -> Move:
        h, w = self.occupied.shape
        free = ~self.occupied
        ok = np.ones((h, w), dtype=bool)
        extra = np.zeros((h, w), dtype=np.float64)
        cell_cost = self.cell_cost if self.cost_weight > 0 else None  # weighted costs
        for cx, cy in tuple(prim.cells) + ((prim.dx, prim.dy),):
            shifted = np.zeros((h, w), dtype=bool)
            # shifted[y, x] = free[y + cy, x + cx] where inside
            ys = slice(max(0, -cy), min(h, h - cy))
            xs = slice(max(0, -cx), min(w, w - cx))
            ys2 = slice(max(0, cy), min(h, h + cy))
            xs2 = slice(max(0, cx), min(w, w + cx))
            if ys.start < ys.stop and xs.start < xs.stop:
                shifted[ys, xs] = free[ys2, xs2]
                if cell_cost is not None and (cx, cy) in prim.cells:
                    extra[ys, xs] += cell_cost[ys2, xs2]
            ok &= shifted
        cost = np.where(ok, prim.cost + self.cost_weight * extra, 0.0)
        return Move(code, prim, ok, cost)


#: Successor tables per grid: (id of the occupancy array, primitives, weight, id of the cell
#: costs) -> (weak reference to the occupancy array, table).
_TABLES: dict[tuple[object, ...], tuple[weakref.ref[np.ndarray], SuccessorTable]] = {}


def successor_table(grid: LatticeGrid, primitives: PrimitiveSet,
                    cost_weight: float = 0.0) -> SuccessorTable:
    """The grid's :class:`SuccessorTable` for these primitives, built once per grid (the
    lattice A*, the segments' reach and window tables all read it)."""
    # the primitives by content (a frozen dataclass): the node's planning process receives
    # them pickled with every job, so an id would miss (and could be reused by another set)
    key = (id(grid.occupied), primitives, float(cost_weight), id(grid.cell_cost))
    hit = _TABLES.get(key)
    if hit is not None and hit[0]() is grid.occupied:
        return hit[1]
    table = SuccessorTable(grid.occupied, primitives, grid.cell_cost, cost_weight)
    _TABLES[key] = (weakref.ref(grid.occupied), table)
    weakref.finalize(grid.occupied, _TABLES.pop, key, None)
    return table


@dataclass(frozen=True)
class Reach:
    """What ``depth`` primitives can do from one configuration on the whole grid.

    Attributes
    ----------
    box : (x0, y0, x1, y1)
        Inclusive bounding box of the start cell and of every cell swept by a valid
        move from a configuration reachable before the last step: a window of
        this box holds every valid sequence, exactly as the primitives' reach box
        does, with fewer configurations.
    levels : list of (xs, ys, cs) arrays
        Distinct configurations reachable after 0..depth steps (null steps keep
        a configuration, so a sequence ends in any level).
    moves : list of (xs, ys, cs, ok) arrays
        The distinct configurations before the steps 0..depth-1 and which
        primitive slots are valid there (bool, states x slots).
    """

    box: tuple[int, int, int, int]
    levels: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
    moves: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def reach(table: SuccessorTable, start: Configuration, depth: int) -> Reach:
    """Breadth-first over valid moves, ``depth`` levels, each level a few numpy steps."""
    xs, ys = np.array([start.x]), np.array([start.y])
    cs = np.array([start.c], dtype=np.int64)
    box = [start.x, start.y, start.x, start.y]
    levels = [(xs, ys, cs)]
    moves = []
    n_cells = table.width * table.height
    for _ in range(depth):
        ok = table.move_mask((ys + table.pad) * table.stride + xs + table.pad, cs)
        moves.append((xs, ys, cs, ok))
        if not ok.any():
            break
        rows, slots = np.nonzero(ok)
        c = cs[rows]
        mbox = table.move_box[c, slots]
        box = [min(box[0], int((xs[rows] + mbox[:, 0]).min())),
               min(box[1], int((ys[rows] + mbox[:, 1]).min())),
               max(box[2], int((xs[rows] + mbox[:, 2]).max())),
               max(box[3], int((ys[rows] + mbox[:, 3]).max()))]
        tx = xs[rows] + table.move_dx[c, slots]
        ty = ys[rows] + table.move_dy[c, slots]
        tc = table.move_end[c, slots]
        key = np.unique(tc * n_cells + ty * table.width + tx)
        cs, rest = np.divmod(key, n_cells)
        ys, xs = np.divmod(rest, table.width)
        levels.append((xs, ys, cs))
    return Reach((box[0], box[1], box[2], box[3]), levels, moves)


def reach_tables(table: SuccessorTable, got: Reach, offset: tuple[int, int], width: int,
                 height: int, primitives: PrimitiveSet) -> LatticeTables:
    """The V/P/cost tables of a segment's window, filled for the configurations its
    sequences can be in before a step (from the successor table); every other
    configuration of the window is never reached by a valid prefix, a don't-care of
    the oracle, and gets only the null code. On those configurations they equal
    :func:`~qlattice_planner.lattice.build_tables` of the window (the tests check it)."""
    ox, oy = offset
    n_cells = width * height
    n_conf = n_cells * len(primitives.classes)
    n_codes = primitives.num_codes
    valid = np.zeros((n_codes, n_conf), dtype=bool)
    nxt = np.tile(np.arange(n_conf, dtype=np.int64), (n_codes, 1))
    cost = np.zeros((n_codes, n_conf), dtype=np.float64)
    valid[0, :] = True
    weighted = table.cost_flat_array
    for xs, ys, cs, ok in got.moves:
        rows, slots = np.nonzero(ok)
        c = cs[rows]
        wx, wy = xs[rows] - ox, ys[rows] - oy
        conf = wx + width * (wy + height * c)
        codes = slots + 1
        valid[codes, conf] = True
        nxt[codes, conf] = (wx + table.move_dx[c, slots]
                            + width * (wy + table.move_dy[c, slots] + height * table.move_end[c, slots]))
        move_cost = table.move_cost[c, slots].copy()
        if weighted is not None:
            gidx = (ys[rows] + table.pad) * table.stride + xs[rows] + table.pad
            for i, (ci, k) in enumerate(zip(c.tolist(), slots.tolist())):
                prim = primitives.by_class[ci][k]
                move_cost[i] += table.cost_weight * sum(
                    weighted[gidx[i] + cy * table.stride + cx] for cx, cy in prim.cells)
        cost[codes, conf] = move_cost
    return LatticeTables(valid=valid, next=nxt, cost=cost)


#: Grid estimates' occupancy per grid and footprint: (id of the occupancy array, polygon) ->
#: (weak reference to the array, the blocked cells).
_ESTIMATES: dict[tuple[object, ...], tuple[weakref.ref[np.ndarray], np.ndarray]] = {}


def estimate_occupied(grid: LatticeGrid, footprint_m: tuple[tuple[float, float], ...]) -> np.ndarray:
    """The occupancy the grid cost-to-go (the 8-connected estimate both planners descend or
    search with) runs on: the grid's for the disc (inflated already); with a footprint
    polygon also every cell whose centre is closer than the polygon's inscribed radius to
    an occupied cell (:func:`~qlattice_planner.maps.swept.centre_blocked`: no heading fits
    there), so the estimate does not lead into passages only a point fits and stays a lower
    bound. One array per grid and polygon (the cost-to-go caches by it)."""
    if not footprint_m:
        return grid.occupied
    key = (id(grid.occupied), footprint_m)
    hit = _ESTIMATES.get(key)
    if hit is not None and hit[0]() is grid.occupied:
        return hit[1]
    blocked = centre_blocked(grid.occupied, inscribed_radius_m(footprint_m)
                             / grid.lattice_resolution_m)
    blocked.setflags(write=False)
    _ESTIMATES[key] = (weakref.ref(grid.occupied), blocked)
    weakref.finalize(grid.occupied, _ESTIMATES.pop, key, None)
    return blocked
