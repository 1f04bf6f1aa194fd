"""Classical spatiotemporal lattice A* over a whole grid among moving obstacles.

The whole-map reference of the spatiotemporal Grover segments: a state is
(x, y, class, step k); from it every primitive valid on the static grid (every
swept cell and the end cell inside and free, as :func:`~qlattice_planner.lattice.build_tables`)
whose start cell and swept cells are free during step k (the moving obstacles'
occupancy of that step, :func:`~qlattice_planner.maps.moving.rasterise`) leads to
step k + 1, and so does waiting (cost 0) when the vehicle's own cell is free
during step k: the semantics of :mod:`qlattice_planner.lattice.spacetime`. The
first state popped in the goal region ends the search (an arrival, the plan's end);
ties of f go to the larger cost so far (the deeper state), then the earlier step.
The heuristic is a static cost-to-go given by the caller (admissible: moving
obstacles only remove moves and waits cost nothing), so the cost is optimal over
trajectories of at most ``max_steps`` steps.

The occupancy of step k is asked for (``occupied_during(k)``) when the search first
reaches step k, so only the steps it needs are rasterised.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..lattice import Cell, Configuration, MotionPrimitive, PrimitiveSet

#: A search state: (x, y, class, step).
_State = tuple[int, int, int, int]
#: Per class: each moving primitive with the cells it must find free (its swept cells,
#: the end included, the start excluded).
_ClassMoves = list[list[tuple[MotionPrimitive, tuple[Cell, ...]]]]


@dataclass(frozen=True)
class TimedLatticePath:
    """Outcome of :func:`spacetime_lattice_astar`.

    ``steps`` lists every step (a wait is the class's null primitive) with the
    configuration it starts from; ``arrival_step`` is the step boundary of the end.
    """

    found: bool
    cost: float
    steps: list[tuple[Configuration, MotionPrimitive]] = field(default_factory=list)
    end: Configuration | None = None
    arrival_step: int = 0
    expansions: int = 0
    stopped: str = ""
    time_s: float = 0.0

    @property
    def waits(self) -> int:
        return sum(1 for _, p in self.steps if p.is_null)


def _static_moves(occupied: np.ndarray, primitives: PrimitiveSet) -> _ClassMoves:
    """Per class: the primitives with their swept cells (start excluded) and end offset."""
    out: _ClassMoves = []
    for c in range(len(primitives.classes)):
        moves: list[tuple[MotionPrimitive, tuple[Cell, ...]]] = []
        for prim in primitives.by_class[c]:
            if prim.is_null:
                continue
            cells = tuple(prim.cells) + ((prim.dx, prim.dy),) \
                if (prim.dx, prim.dy) not in prim.cells else tuple(prim.cells)
            moves.append((prim, cells))
        out.append(moves)
    return out


class _Moves:
    """The successors of a state: waits and the primitives valid statically and in time."""

    def __init__(self, occupied: np.ndarray, primitives: PrimitiveSet,
                 occupied_during: Callable[[int], np.ndarray], cell_cost: np.ndarray | None,
                 cost_weight: float) -> None:
        self.free = ~np.asarray(occupied, dtype=bool)
        self.h, self.w = self.free.shape
        self.moves = _static_moves(occupied, primitives)
        self.occupied_during = occupied_during
        self.cell_cost = cell_cost if cost_weight else None
        self.cost_weight = cost_weight
        self._occ: dict[int, np.ndarray] = {}

    def occ(self, k: int) -> np.ndarray:
        if k not in self._occ:
            self._occ[k] = np.asarray(self.occupied_during(k), dtype=bool)
        return self._occ[k]

    def _inside_free(self, x: int, y: int, cells: tuple[Cell, ...]) -> bool:
        for cx, cy in cells:
            px, py = x + cx, y + cy
            if not (0 <= px < self.w and 0 <= py < self.h) or not self.free[py, px]:
                return False
        return True

    def _cost(self, x: int, y: int, prim: MotionPrimitive) -> float:
        if self.cell_cost is None:
            return prim.cost
        return prim.cost + self.cost_weight * sum(float(self.cell_cost[y + cy, x + cx])
                                                  for cx, cy in prim.cells)

    def of(self, x: int, y: int, c: int, k: int) -> list[tuple[_State, float, MotionPrimitive]]:
        busy = self.occ(k)
        if busy[y, x]:  # the vehicle's own cell at boundary k is taken during step k
            return []
        out = [((x, y, c, k + 1), 0.0, MotionPrimitive.null(c))]
        for prim, cells in self.moves[c]:
            if self._inside_free(x, y, cells) and not any(busy[y + cy, x + cx]
                                                          for cx, cy in cells):
                out.append(((x + prim.dx, y + prim.dy, prim.end_class, k + 1),
                            self._cost(x, y, prim), prim))
        return out


def spacetime_lattice_astar(occupied: np.ndarray, primitives: PrimitiveSet,
                            start: Configuration, goal: np.ndarray,
                            occupied_during: Callable[[int], np.ndarray],
                            heuristic: np.ndarray, max_steps: int,
                            cell_cost: np.ndarray | None = None, cost_weight: float = 0.0,
                            max_expansions: int = 2_000_000,
                            should_stop: Callable[[], bool] | None = None) -> TimedLatticePath:
    """The cheapest timed trajectory from ``start`` into ``goal`` (bool (classes, h, w)).

    ``heuristic`` is (classes, h, w) or (h, w), admissible for the primitive costs
    (inf: the goal is unreachable from there); ``occupied_during(k)`` the (h, w)
    moving-obstacle occupancy of step k.
    """
    t0 = time.perf_counter()
    heur = heuristic if heuristic.ndim == 3 else np.broadcast_to(heuristic, goal.shape)
    moves = _Moves(occupied, primitives, occupied_during, cell_cost, cost_weight)
    s0 = (start.x, start.y, start.c, 0)
    best = {s0: 0.0}
    parent: dict[_State, tuple[_State, MotionPrimitive]] = {}
    h0 = float(heur[start.c, start.y, start.x])
    heap = [(h0, -0.0, 0, s0)] if math.isfinite(h0) else []
    expansions = 0
    while heap:
        _, neg_g, _, s = heapq.heappop(heap)
        g = -neg_g
        if g > best.get(s, math.inf) + 1e-12:
            continue
        x, y, c, k = s
        if goal[c, y, x]:
            return _unwind(parent, s, g, expansions, time.perf_counter() - t0)
        expansions += 1
        stop = ("max_expansions" if expansions > max_expansions else
                "should_stop" if should_stop is not None and expansions % 512 == 0
                and should_stop() else "")
        if stop:
            return TimedLatticePath(False, math.inf, expansions=expansions, stopped=stop,
                                    time_s=time.perf_counter() - t0)
        if k >= max_steps:
            continue
        for nxt, cost, prim in moves.of(x, y, c, k):
            ng, hh = g + cost, float(heur[nxt[2], nxt[1], nxt[0]])
            if ng < best.get(nxt, math.inf) - 1e-12 and math.isfinite(hh):
                best[nxt] = ng
                parent[nxt] = (s, prim)
                heapq.heappush(heap, (ng + hh, -ng, nxt[3], nxt))
    return TimedLatticePath(False, math.inf, expansions=expansions, time_s=time.perf_counter() - t0)


def _unwind(parent: dict[_State, tuple[_State, MotionPrimitive]], s: _State, cost: float,
            expansions: int, elapsed: float) -> TimedLatticePath:
    steps: list[tuple[Configuration, MotionPrimitive]] = []
    end = s
    while s in parent:
        prev, prim = parent[s]
        steps.append((Configuration(prev[0], prev[1], prev[2]), prim))
        s = prev
    steps.reverse()
    return TimedLatticePath(True, cost, steps, Configuration(end[0], end[1], end[2]), end[3],
                            expansions, "", elapsed)
