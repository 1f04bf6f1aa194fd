"""Moving obstacles and the cells they occupy during each time step.

Time on the spatiotemporal lattice is the step index: every primitive, the null
one included, takes one step. An obstacle is known at the step boundaries
0, 1, 2, ... in one of two forms:

- **velocity**: its cells at boundary 0 and a constant integer velocity (vx, vy)
  in cells per step, so its cells at boundary b are the cells at 0 plus b·v;
- **schedule**: its cells at boundaries 0, 1, ..., L; the last entry holds
  afterwards (an empty entry: no cells at that boundary).

During step k (from boundary k to k+1) it occupies its cells at boundaries k and
k+1 and, for the velocity form, the straight-line cells between them: per cell,
the offsets floor(v·j/n + 1/2), j = 1..n-1, n = max(|vx|, |vy|), the rounding of
the primitives' default swept cells (:func:`.model.default_swept_cells`). Cells
outside the lattice occupy nothing, so an obstacle may enter or leave it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .model import MAX_PRIMITIVE_STEP_CELLS, Cell, Lattice, default_swept_cells

#: Fastest obstacle, in cells per step along an axis (as long as the longest primitive).
MAX_VELOCITY_CELLS = MAX_PRIMITIVE_STEP_CELLS
#: Most (step, cell) points one occupancy build may draw (2^26: about 1 GB of int64 pairs).
MAX_OCCUPANCY_POINTS = 1 << 26


def _cells(values: Iterable[Sequence[int]], what: str) -> tuple[Cell, ...]:
    out = []
    for cell in values:
        x, y = cell
        if isinstance(x, bool) or isinstance(y, bool):
            raise ValueError(f"{what}: cells must be integer pairs, got {tuple(cell)!r}")
        out.append((int(x), int(y)))
    return tuple(out)


@dataclass(frozen=True)
class MovingObstacle:
    """An obstacle known at every step boundary (velocity or schedule form).

    Attributes
    ----------
    cells : tuple of (int, int)
        Velocity form: its cells at boundary 0. Empty in the schedule form.
    velocity : (int, int) or None
        Velocity form: cells per step along x and y. None in the schedule form.
    schedule : tuple of tuple of (int, int)
        Schedule form: its cells at boundaries 0, 1, ..., the last holding afterwards.
    name : str
    """

    cells: tuple[Cell, ...] = ()
    velocity: Cell | None = None
    schedule: tuple[tuple[Cell, ...], ...] = ()
    name: str = ""

    def __post_init__(self) -> None:
        if (self.velocity is None) == (not self.schedule):
            raise ValueError("a moving obstacle needs cells and a velocity, or a schedule "
                             "(exactly one of the two forms)")
        if self.velocity is not None:
            if not self.cells:
                raise ValueError("the velocity form needs at least one cell at boundary 0")
            vx, vy = _cells([self.velocity], "velocity")[0]
            if max(abs(vx), abs(vy)) > MAX_VELOCITY_CELLS:
                raise ValueError(f"velocity ({vx}, {vy}) is faster than {MAX_VELOCITY_CELLS} "
                                 "cells per step along an axis")
            object.__setattr__(self, "velocity", (vx, vy))
            object.__setattr__(self, "cells", _cells(self.cells, "cells"))
        else:
            if self.cells:
                raise ValueError("the schedule form lists its cells in the schedule, not in cells")
            object.__setattr__(self, "schedule",
                               tuple(_cells(entry, f"schedule[{b}]")
                                     for b, entry in enumerate(self.schedule)))

    @property
    def form(self) -> str:
        """``"velocity"`` or ``"schedule"``."""
        return "velocity" if self.velocity is not None else "schedule"

    def cells_at(self, boundary: int) -> tuple[Cell, ...]:
        """Its cells at step boundary ``boundary`` (>= 0), inside the lattice or not."""
        if boundary < 0:
            raise ValueError(f"step boundaries start at 0, got {boundary}")
        if self.velocity is None:
            return self.schedule[min(boundary, len(self.schedule) - 1)]
        vx, vy = self.velocity
        return tuple((x + boundary * vx, y + boundary * vy) for x, y in self.cells)

    @property
    def step_offsets(self) -> tuple[Cell, ...]:
        """Velocity form: the offsets from a cell's boundary-k position that it occupies
        during step k: (0, 0), the straight-line cells, and v itself. Empty for a schedule."""
        if self.velocity is None:
            return ()
        return ((0, 0),) + default_swept_cells(*self.velocity)

    def cells_during(self, step: int) -> frozenset[Cell]:
        """Every cell it occupies during step ``step`` (inside the lattice or not)."""
        if self.velocity is None:
            return frozenset(self.cells_at(step)) | frozenset(self.cells_at(step + 1))
        return frozenset((x + ox, y + oy) for x, y in self.cells_at(step)
                         for ox, oy in self.step_offsets)

    def _points(self, num_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(step, x, y) of every cell occupied during steps 0..num_steps-1 (numpy)."""
        if self.velocity is not None:
            base = np.asarray(self.cells, dtype=np.int64).reshape(-1, 2)
            offsets = np.asarray(self.step_offsets, dtype=np.int64)
            steps = np.arange(num_steps, dtype=np.int64)
            velocity = np.asarray(self.velocity, dtype=np.int64)
            pts = (base[None, :, None, :] + steps[:, None, None, None] * velocity
                   + offsets[None, None, :, :])
            k = np.broadcast_to(steps[:, None, None], pts.shape[:3])
            return k.ravel(), pts[..., 0].ravel(), pts[..., 1].ravel()
        ks, xs, ys = [], [], []
        for boundary in range(num_steps + 1):
            cells = np.asarray(self.cells_at(boundary), dtype=np.int64).reshape(-1, 2)
            # the cells at boundary b are occupied during steps b - 1 and b
            for step in (boundary - 1, boundary):
                if 0 <= step < num_steps and len(cells):
                    ks.append(np.full(len(cells), step, dtype=np.int64))
                    xs.append(cells[:, 0])
                    ys.append(cells[:, 1])
        if not ks:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty, empty
        return np.concatenate(ks), np.concatenate(xs), np.concatenate(ys)

    def num_points(self, num_steps: int) -> int:
        """How many (step, cell) points :func:`occupancy_during` draws for it."""
        if self.velocity is not None:
            return num_steps * len(self.cells) * len(self.step_offsets)
        return 2 * sum(len(self.cells_at(b)) for b in range(num_steps + 1))


@dataclass(frozen=True, eq=False)
class StepOccupancy:
    """Moving obstacles given as the cells they occupy during each step (e.g. obstacles in
    metres rasterised onto a whole-map window, :func:`qlattice_planner.maps.moving.rasterise`).

    ``during[k, y, x]`` on the lattice it was made for; steps after the last hold the last.
    Its cells at boundary b are taken as those of the step starting there (for b = 0: the
    start check), which is what the vehicle's own cell is checked against in that step.
    """

    during: np.ndarray
    name: str = "moving obstacles (rasterised)"
    velocity = None
    cells: tuple[Cell, ...] = ()

    def __post_init__(self) -> None:
        occ = np.array(self.during, dtype=bool, copy=True)
        if occ.ndim != 3 or occ.shape[0] < 1:
            raise ValueError(f"StepOccupancy needs (steps >= 1, height, width), got {occ.shape}")
        occ.setflags(write=False)
        object.__setattr__(self, "during", occ)

    @property
    def form(self) -> str:
        return "occupancy"

    def _step(self, k: int) -> np.ndarray:
        step: np.ndarray = self.during[min(max(k, 0), self.during.shape[0] - 1)]
        return step

    def cells_at(self, boundary: int) -> tuple[Cell, ...]:
        ys, xs = np.nonzero(self._step(boundary))
        return tuple(zip(xs.tolist(), ys.tolist()))

    def cells_during(self, step: int) -> frozenset[Cell]:
        return frozenset(self.cells_at(step))

    def _points(self, num_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ks, xs, ys = [], [], []
        for k in range(num_steps):
            y, x = np.nonzero(self._step(k))
            ks.append(np.full(len(x), k, dtype=np.int64))
            xs.append(x.astype(np.int64))
            ys.append(y.astype(np.int64))
        if not ks:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty, empty
        return np.concatenate(ks), np.concatenate(xs), np.concatenate(ys)

    def num_points(self, num_steps: int) -> int:
        return int(sum(np.count_nonzero(self._step(k)) for k in range(num_steps)))


def occupancy_during(lattice: Lattice, obstacles: Iterable[MovingObstacle | StepOccupancy],
                     num_steps: int) -> np.ndarray:
    """``occupied[k, y, x]``: some moving obstacle occupies cell (x, y) during step k.

    Built with numpy from every obstacle's (step, cell) points; points outside
    the lattice are dropped. Raises ValueError above :data:`MAX_OCCUPANCY_POINTS`.
    """
    if num_steps < 0:
        raise ValueError(f"num_steps must be >= 0, got {num_steps}")
    obstacles = tuple(obstacles)
    points = sum(o.num_points(num_steps) for o in obstacles)
    if points > MAX_OCCUPANCY_POINTS:
        raise ValueError(f"the moving obstacles occupy {points:,} (step, cell) points over "
                         f"{num_steps} steps, more than {MAX_OCCUPANCY_POINTS:,}")
    occupied = np.zeros((num_steps, lattice.height, lattice.width), dtype=bool)
    for obstacle in obstacles:
        k, x, y = obstacle._points(num_steps)
        inside = (x >= 0) & (x < lattice.width) & (y >= 0) & (y < lattice.height)
        occupied[k[inside], y[inside], x[inside]] = True
    return occupied
