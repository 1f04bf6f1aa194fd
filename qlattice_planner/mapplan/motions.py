"""Where each primitive can be applied on a whole map grid (classical, numpy).

One boolean array per (class, code) over the lattice cells; the exact
(x, y, heading) cost-to-go, the classical lattice A* and the tests read it. It
follows the same rule as ``lattice.tables.build_tables`` (every swept cell and
the end cell inside the grid and free) without the large transition tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..lattice import MotionPrimitive, PrimitiveSet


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
