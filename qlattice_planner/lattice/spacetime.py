"""The spatiotemporal lattice's tables: one validity table V_k per time step.

With a fixed duration per step, time is the step index, so the configuration
register and the transition table P stay as they are (no extra qubits); only
V depends on the step. During step k the vehicle occupies its cell at boundary
k and the swept cells of the primitive it follows (the null primitive: its
cell, so waiting is not free), and a move is valid in step k when it is valid
on the static C_obs (:func:`.tables.build_tables`) and none of those cells is
occupied by a moving obstacle during step k (:func:`.moving.occupancy_during`).

These tables are the one source of validity with time: ``Scenario.follow``,
the enumeration, A* and the oracle read them (``Scenario.step_tables(k)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Lattice, PrimitiveSet
from .tables import LatticeTables

#: Most entries (steps x codes x configurations) of one set of step tables built whole:
#: 2^28 booleans, 256 MiB.
MAX_STEP_TABLE_ENTRIES = 1 << 28


@dataclass(frozen=True)
class StepTables:
    """V per step over the static P and cost tables.

    Attributes
    ----------
    static : LatticeTables
        V on the static C_obs, P (``next``) and ``cost``: the same in every step.
    valid : ndarray of bool, shape (num_steps, num_codes, num_configurations)
        ``valid[k, j, s]``: code j is valid at configuration s during step k.
        Without moving obstacles a read-only broadcast of ``static.valid``.
    occupancy : ndarray of bool, shape (num_steps, height, width)
        Cells occupied by moving obstacles during each step.
    """

    static: LatticeTables
    valid: np.ndarray
    occupancy: np.ndarray

    @property
    def num_steps(self) -> int:
        return int(self.valid.shape[0])

    @property
    def time_dependent(self) -> bool:
        """False when every step has the static V (no moving obstacle touches the lattice)."""
        return bool(self.occupancy.any())

    def valid_at(self, step: int) -> np.ndarray:
        """V_k, shape (num_codes, num_configurations)."""
        if not 0 <= step < self.num_steps:
            raise IndexError(f"step {step} outside 0..{self.num_steps - 1}")
        valid: np.ndarray = self.valid[step]
        return valid

    def at(self, step: int) -> LatticeTables:
        """The tables of step ``step``: V_k with the static P and cost (the static tables
        themselves when nothing moves)."""
        valid = self.valid_at(step)
        if not self.time_dependent:
            return self.static
        return LatticeTables(valid=valid, next=self.static.next, cost=self.static.cost)


def build_step_tables(lattice: Lattice, primitives: PrimitiveSet, static: LatticeTables,
                      occupancy: np.ndarray) -> StepTables:
    """V_k for every step k of ``occupancy`` (numpy, all steps at once).

    Parameters
    ----------
    static : LatticeTables
        :func:`.tables.build_tables` of the static C_obs (or adopted ones).
    occupancy : ndarray of bool, shape (num_steps, height, width)
        Cells occupied by moving obstacles during each step.

    Raises ValueError when the tables would hold more than
    :data:`MAX_STEP_TABLE_ENTRIES` entries.
    """
    occupancy = np.asarray(occupancy, dtype=bool)
    w, h = lattice.width, lattice.height
    if occupancy.ndim != 3 or occupancy.shape[1:] != (h, w):
        raise ValueError(f"occupancy shape {occupancy.shape} != (steps, height, width) "
                         f"(steps, {h}, {w})")
    steps = occupancy.shape[0]
    if not occupancy.any():
        return StepTables(static, np.broadcast_to(static.valid, (steps,) + static.valid.shape),
                          occupancy)
    entries = steps * static.valid.size
    if entries > MAX_STEP_TABLE_ENTRIES:
        raise ValueError(f"step tables of {steps} steps x {static.valid.shape[0]} codes x "
                         f"{static.valid.shape[1]:,} configurations have {entries:,} entries, "
                         f"more than {MAX_STEP_TABLE_ENTRIES:,}")
    cells_per_class = w * h
    # free during each step, padded with free cells: leaving the lattice is static V's business
    pad = max(1, primitives.max_step_cells)
    free_pad = np.ones((steps, h + 2 * pad, w + 2 * pad), dtype=bool)
    free_pad[:, pad:pad + h, pad:pad + w] = ~occupancy
    free_at: dict[tuple[int, int], np.ndarray] = {}

    def free_shifted(cx: int, cy: int) -> np.ndarray:
        """free_shifted(cx, cy)[k, y * w + x]: cell (x + cx, y + cy) is free during step k."""
        if (cx, cy) not in free_at:
            free_at[(cx, cy)] = free_pad[:, pad + cy:pad + cy + h,
                                         pad + cx:pad + cx + w].reshape(steps, -1)
        return free_at[(cx, cy)]

    valid = np.repeat(static.valid[None, :, :], steps, axis=0)
    here = free_shifted(0, 0)  # the vehicle's own cell at boundary k
    for c in range(lattice.num_classes):
        block = slice(c * cells_per_class, (c + 1) * cells_per_class)
        valid[:, 0, block] &= here  # the null primitive: waiting in its cell
        for code, prim in enumerate(primitives.by_class[c], start=1):
            ok = here.copy()
            for cx, cy in prim.cells:
                ok &= free_shifted(cx, cy)
            valid[:, code, block] &= ok
    valid.setflags(write=False)
    return StepTables(static, valid, occupancy)
