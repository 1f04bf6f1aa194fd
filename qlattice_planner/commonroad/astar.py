"""Classical A* over the road lattice in space and time.

A state is (station cell, lateral cell, speed class, lattice step k); its successors are
the moves valid in step k (:meth:`~.lattice.RoadLattice.valid_moves`, traffic at
CommonRoad's own time steps); a move costs its duration plus its comfort term
(:data:`~.lattice.MOVE_COMFORT`), so the cost is CommonRoad's JB1 (time) up to the
tie-break. The heuristic is ``duration x`` :meth:`~.lattice.RoadLattice.steps_to_goal`, a
lower bound of the time still needed (every move costs at least its duration), so the
first goal state popped is the cheapest trajectory within the horizon. A move that meets
the goal at one of its own time steps (:meth:`~.lattice.RoadLattice.moves_reach_goal`:
goal time windows narrower than a primitive) reaches a goal state too; the trajectory is
cut there. The start itself never counts (a solution needs a state after the initial one). Ties of f go to the
larger cost so far (the deeper state).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..vehicle import MoveKind
from .lattice import MOVES, RoadLattice

#: Most expansions of one search.
MAX_EXPANSIONS = 200_000

State = tuple[int, int, int, int]


@dataclass(frozen=True)
class RoadStep:
    """One executed lattice step: the configuration it starts from, the move, the step k."""

    config: tuple[int, int, int]
    move: MoveKind
    step: int


@dataclass(frozen=True)
class AStarOutcome:
    """What one A* search returned: the steps (empty when none found) and why it stopped."""

    steps: tuple[RoadStep, ...]
    cost: float
    expansions: int
    time_s: float
    stopped: str      # "" (found or exhausted), "timeout", "max_expansions"

    @property
    def found(self) -> bool:
        return bool(self.steps) or (self.cost == 0.0)


def road_astar(lattice: RoadLattice, start: tuple[int, int, int], first_step: int = 0,
               deadline: float | None = None,
               should_stop: Callable[[], bool] | None = None,
               max_expansions: int = MAX_EXPANSIONS) -> AStarOutcome:
    """The cheapest trajectory from ``start`` at lattice step ``first_step`` to a goal state."""
    t0 = time.perf_counter()
    dur = lattice.spec.duration_s
    s0: State = (*start, first_step)
    best: dict[State, float] = {s0: 0.0}
    parent: dict[State, tuple[State, MoveKind]] = {}
    tie = itertools.count()
    heap = [(dur * lattice.steps_to_goal(start, first_step), -0.0, next(tie), s0)]
    #: states entered by a move that met the goal during its step (the trajectory ends there)
    arrived: set[State] = set()
    expansions = 0
    while heap:
        _, neg_g, _, s = heapq.heappop(heap)
        g = -neg_g
        if g > best.get(s, math.inf) + 1e-12:
            continue
        config, k = s[:3], s[3]
        if s in arrived or (k > 0 and lattice.at_goal(np.array([config]), k)[0]):
            return AStarOutcome(_unwind(parent, s), g, expansions, time.perf_counter() - t0, "")
        expansions += 1
        if expansions > max_expansions:
            return AStarOutcome((), math.inf, expansions, time.perf_counter() - t0,
                                "max_expansions")
        if expansions % 64 == 0 and ((deadline is not None and time.perf_counter() > deadline)
                                     or (should_stop is not None and should_stop())):
            return AStarOutcome((), math.inf, expansions, time.perf_counter() - t0, "timeout")
        ok = lattice.valid_moves(np.array([config]), k)[0]
        targets = lattice.move_targets(np.array([config]))[0]
        reach = lattice.moves_reach_goal(np.array([config]), k)[0] if ok.any() else ok
        for mv in np.nonzero(ok)[0]:
            kind = MOVES[int(mv)]
            nxt: State = (int(targets[mv, 0]), int(targets[mv, 1]), int(targets[mv, 2]), k + 1)
            ng = g + lattice.move_cost(kind)
            if ng < best.get(nxt, math.inf) - 1e-12:
                best[nxt] = ng
                parent[nxt] = (s, kind)
                if reach[mv]:
                    arrived.add(nxt)
                h = 0.0 if reach[mv] else dur * lattice.steps_to_goal(nxt[:3], k + 1)
                heapq.heappush(heap, (ng + h, -ng, next(tie), nxt))
    return AStarOutcome((), math.inf, expansions, time.perf_counter() - t0, "")


def _unwind(parent: dict[State, tuple[State, MoveKind]], s: State) -> tuple[RoadStep, ...]:
    steps = []
    while s in parent:
        prev, kind = parent[s]
        steps.append(RoadStep(prev[:3], kind, prev[3]))
        s = prev
    return tuple(reversed(steps))


__all__ = ["AStarOutcome", "MAX_EXPANSIONS", "RoadStep", "road_astar"]
