"""Validity and transition tables of a lattice (the V and P of the oracle).

The tables cover every (code, configuration) pair at once and are built with
numpy, because the circuit's V and P operations are generated from exactly
these tables and the node rebuilds them on every new map.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .model import Cell, Lattice, PrimitiveSet


@dataclass(frozen=True)
class LatticeTables:
    """Per-code tables over compact configuration indices.

    Attributes
    ----------
    valid : ndarray of bool, shape (num_codes, num_configurations)
        ``valid[j, s]``: primitive code j can be applied at configuration s
        (all swept cells inside the lattice and free). Code 0 is always valid,
        unused codes never.
    next : ndarray of int64, same shape
        Configuration reached; equals s where the move is invalid.
    cost : ndarray of float, same shape
        Cost of the move (0 where invalid).
    """

    valid: np.ndarray
    next: np.ndarray
    cost: np.ndarray

    @property
    def num_codes(self) -> int:
        return int(self.valid.shape[0])


def occupancy_grid(lattice: Lattice, obstacles: Iterable[Cell]) -> np.ndarray:
    """Boolean array ``occupied[y, x]`` from an iterable of (x, y) cells."""
    occupied = np.zeros((lattice.height, lattice.width), dtype=bool)
    cells = np.asarray(list(obstacles), dtype=np.int64).reshape(-1, 2)
    if len(cells):
        occupied[cells[:, 1], cells[:, 0]] = True
    return occupied


def build_tables(lattice: Lattice, primitives: PrimitiveSet,
                 occupied: np.ndarray, cell_cost: np.ndarray | None = None,
                 cost_weight: float = 0.0) -> LatticeTables:
    """Build validity, transition and cost tables for every configuration.

    Parameters
    ----------
    lattice : Lattice
    primitives : PrimitiveSet
    occupied : ndarray of bool, shape (height, width)
        C_obs as a grid.
    cell_cost : ndarray of float, shape (height, width), optional
        Traversal cost of each cell (e.g. a Nav2 costmap's values, 0..1).
    cost_weight : float
        A valid move costs its primitive's cost plus ``cost_weight`` times the
        sum of ``cell_cost`` over its swept cells; 0 (the default) ignores
        ``cell_cost``.
    """
    if occupied.shape != (lattice.height, lattice.width):
        raise ValueError(f"occupancy shape {occupied.shape} != (height, width) "
                         f"({lattice.height}, {lattice.width})")
    if not np.isfinite(cost_weight) or cost_weight < 0:
        raise ValueError(f"cost_weight must be finite and >= 0, got {cost_weight!r}")
    # the cell costs that count: None when unweighted (no costs, or weight 0)
    weights = cell_cost if cell_cost is not None and cost_weight > 0 else None
    if weights is not None and np.shape(weights) != occupied.shape:
        raise ValueError(f"cell_cost shape {np.shape(weights)} != occupancy shape "
                         f"{occupied.shape}")
    w, h = lattice.width, lattice.height
    cells_per_class = w * h
    ys, xs = np.divmod(np.arange(cells_per_class), w)
    n_codes = primitives.num_codes
    n_conf = lattice.num_configurations
    valid = np.zeros((n_codes, n_conf), dtype=bool)
    nxt = np.tile(np.arange(n_conf, dtype=np.int64), (n_codes, 1))
    cost = np.zeros((n_codes, n_conf), dtype=np.float64)
    valid[0, :] = True
    # C_obs padded with blocked cells, so "inside and free" at an offset is one slice
    pad = max(1, primitives.max_step_cells)
    free_pad = np.zeros((h + 2 * pad, w + 2 * pad), dtype=bool)
    free_pad[pad:pad + h, pad:pad + w] = ~np.asarray(occupied, dtype=bool)
    inside_pad = np.zeros_like(free_pad)
    inside_pad[pad:pad + h, pad:pad + w] = True
    cost_pad = None
    if weights is not None:
        cost_pad = np.zeros(free_pad.shape)
        cost_pad[pad:pad + h, pad:pad + w] = weights
    free_at: dict[tuple[int, int], np.ndarray] = {}

    def free_shifted(cx: int, cy: int) -> np.ndarray:
        """free_shifted(cx, cy)[y * w + x]: cell (x + cx, y + cy) is inside and free."""
        if (cx, cy) not in free_at:
            free_at[(cx, cy)] = free_pad[pad + cy:pad + cy + h, pad + cx:pad + cx + w].ravel()
        return free_at[(cx, cy)]

    for c in range(lattice.num_classes):
        block = slice(c * cells_per_class, (c + 1) * cells_per_class)
        for code, prim in enumerate(primitives.by_class[c], start=1):
            ok = inside_pad[pad + prim.dy:pad + prim.dy + h, pad + prim.dx:pad + prim.dx + w].flatten()
            for cx, cy in prim.cells:
                ok &= free_shifted(cx, cy)
            extra: float | np.ndarray = 0.0
            if cost_pad is not None:
                extra = np.zeros(cells_per_class)
                for cx, cy in prim.cells:
                    extra += cost_pad[pad + cy:pad + cy + h, pad + cx:pad + cx + w].ravel()
            valid[code, block] = ok
            target = xs + prim.dx + w * (ys + prim.dy + h * prim.end_class)
            nxt[code, block] = np.where(ok, target, nxt[code, block])
            cost[code, block] = np.where(ok, prim.cost + cost_weight * extra, 0.0)
    return LatticeTables(valid=valid, next=nxt, cost=cost)
