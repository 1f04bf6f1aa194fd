"""The cost-to-go a plan's segments descend: the grid estimate, the final approach, the
exact lattice one (all classical, each reported).

- ``grid``: the 16-connected grid cost-to-go h[y, x] (:mod:`.costtogo`); a
  segment end's terminal cost adds, on heading lattices, the turn still needed
  toward the grid path :data:`LOOKAHEAD_MOVES` moves ahead
  (:data:`ALIGNMENT_CELLS_PER_RAD`).
- ``approach``: once the plan is within ``final_approach_m`` of the goal, the
  exact (x, y, heading) cost-to-go over the primitives in a box around the goal
  (:func:`approach_cost_to_go`): the last segments arrive at the goal heading
  on the lattice's own cheapest approach instead of passing the goal and turning
  back. The rest of the way is still guided by the grid estimate alone.
- ``lattice``: the exact cost-to-go over the whole map, the fallback for a dead
  end of the grid estimate.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..lattice import Configuration, PrimitiveSet
from ..maps.lattice_builder import LatticeGrid
from .costtogo import lattice_cost_to_go, path_directions
from .goals import GoalRegion
from .kinds import PotentialKind
from .motions import MoveTable
from .segment import Window

#: Weight of the heading misalignment of a segment end (cells per radian).
ALIGNMENT_CELLS_PER_RAD = 1.0
#: Grid moves looked ahead along the grid path for the heading a segment end should have.
LOOKAHEAD_MOVES = 8


@dataclass(frozen=True)
class LocalCostToGo:
    """The exact cost-to-go h[c, y, x] of a box of the grid (inf outside it)."""

    offset: tuple[int, int]
    h: np.ndarray
    time_s: float

    def at(self, conf: Configuration) -> float:
        ox, oy = self.offset
        x, y = conf.x - ox, conf.y - oy
        _, bh, bw = self.h.shape
        return float(self.h[conf.c, y, x]) if 0 <= x < bw and 0 <= y < bh else math.inf

    def part(self, offset: tuple[int, int], height: int, width: int) -> np.ndarray:
        """(classes, height, width) of a window at ``offset``; inf outside the box."""
        out = np.full((self.h.shape[0], height, width), np.inf)
        ox, oy = offset
        bx, by = self.offset
        _, bh, bw = self.h.shape
        x0, y0 = max(ox, bx), max(oy, by)
        x1, y1 = min(ox + width, bx + bw), min(oy + height, by + bh)
        if x0 < x1 and y0 < y1:
            out[:, y0 - oy:y1 - oy, x0 - ox:x1 - ox] = self.h[:, y0 - by:y1 - by, x0 - bx:x1 - bx]
        return out


def approach_cost_to_go(grid: LatticeGrid, primitives: PrimitiveSet, region: GoalRegion,
                        cost_weight: float, half_size: int) -> LocalCostToGo:
    """The exact lattice cost-to-go into the goal region over the box of ``half_size``
    cells around the goal cell (moves may not leave the box)."""
    t0 = time.perf_counter()
    gx, gy = region.goal_cell
    x0, y0 = max(0, gx - half_size), max(0, gy - half_size)
    x1, y1 = min(grid.width, gx + half_size + 1), min(grid.height, gy + half_size + 1)
    cost = None if grid.cell_cost is None else grid.cell_cost[y0:y1, x0:x1]
    moves = MoveTable(grid.occupied[y0:y1, x0:x1], primitives, cost, cost_weight)
    goals = region.configurations(len(primitives.classes))[:, y0:y1, x0:x1]
    h = lattice_cost_to_go(moves, goals)
    return LocalCostToGo((x0, y0), h, time.perf_counter() - t0)


@dataclass(frozen=True, eq=False)
class Potential:
    """The cost-to-go in use (module docstring): the grid estimate h[y, x] with each cell's
    next cell on its grid path, and, once adopted, the final approach's ``local`` and the
    exact ``lattice_h`` over (c, y, x), which then answers everywhere. A plan that adopts one
    holds the new Potential :meth:`with_local` / :meth:`with_lattice` return."""

    grid_h: np.ndarray
    next_cell: np.ndarray
    lattice_h: np.ndarray | None = None
    local: LocalCostToGo | None = None

    def with_local(self, local: LocalCostToGo) -> Potential:
        """This potential with the final approach's exact cost-to-go near the goal."""
        return replace(self, local=local)

    def with_lattice(self, lattice_h: np.ndarray) -> Potential:
        """This potential with the exact lattice cost-to-go over the whole map."""
        return replace(self, lattice_h=lattice_h)

    @property
    def kind(self) -> PotentialKind:
        if self.lattice_h is not None:
            return PotentialKind.LATTICE
        return PotentialKind.GRID if self.local is None else PotentialKind.APPROACH

    def alignment(self, primitives: PrimitiveSet, win: Window) -> np.ndarray | None:
        """(classes, h, w) of each class heading's angle to the direction of the grid
        path toward the goal, :data:`LOOKAHEAD_MOVES` moves ahead (rad, 0 where it
        does not move); None without headings or with an exact cost-to-go."""
        if not primitives.has_headings or self.kind is not PotentialKind.GRID:
            return None
        ox, oy = win.offset
        ys, xs = np.mgrid[oy:oy + win.grid.height, ox:ox + win.grid.width]
        ahead = path_directions(self.next_cell, self.grid_h.shape[1], xs.ravel(), ys.ravel(),
                                LOOKAHEAD_MOVES).reshape(xs.shape)
        headings = np.asarray(primitives.class_headings_rad)[:, None, None]
        gap = np.abs(np.remainder(headings - ahead[None] + np.pi, 2 * np.pi) - np.pi)
        return np.where(np.isnan(gap), 0.0, gap)

    def at(self, conf: Configuration) -> float:
        if self.lattice_h is not None:
            return float(self.lattice_h[conf.c, conf.y, conf.x])
        if self.local is not None:
            return self.local.at(conf)
        return float(self.grid_h[conf.y, conf.x])

    def window(self, win: Window, num_classes: int) -> np.ndarray:
        """(classes, height, width) of the window."""
        ox, oy = win.offset
        h, w = win.grid.height, win.grid.width
        if self.lattice_h is not None:
            return self.lattice_h[:, oy:oy + h, ox:ox + w]
        if self.local is not None:
            return self.local.part(win.offset, h, w)
        return np.broadcast_to(self.grid_h[oy:oy + h, ox:ox + w], (num_classes, h, w))


def terminal_costs(potential: Potential, primitives: PrimitiveSet, win: Window,
                   goal_cells: np.ndarray, goal_yaw: float | None,
                   goal_classes: tuple[int, ...]) -> np.ndarray:
    """T of every window configuration: the cost-to-go, plus with the grid estimate on
    heading lattices the turn still needed toward the grid path, and on goal cells
    the turn to the nearest goal class (at :data:`ALIGNMENT_CELLS_PER_RAD`)."""
    terminal = np.array(potential.window(win, len(primitives.classes)), dtype=np.float64)
    align = potential.alignment(primitives, win)
    if align is None:
        return terminal
    terminal += ALIGNMENT_CELLS_PER_RAD * align * ~goal_cells[None]
    if goal_yaw is not None and goal_cells.any():
        gap = np.array([min(primitives.heading_gap_rad(c, primitives.class_headings_rad[g])
                            for g in goal_classes) for c in range(len(primitives.classes))])
        terminal += ALIGNMENT_CELLS_PER_RAD * gap[:, None, None] * goal_cells[None]
    return terminal
