"""A* over the state lattice with a bound on the number of primitives.

Uses the same primitives and validity tables (V) as the quantum oracle, so
its answer is the classical reference: the cheapest trajectory with at most
d non-null primitives that ends in a goal, or "unreachable within d".
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from ..lattice import Configuration
from ..scenario import Scenario


@dataclass(frozen=True)
class SearchResult:
    """Outcome of a classical search.

    Attributes
    ----------
    found : bool
    cost : float
        Total cost (inf when not found).
    primitives : list of int
        Non-null primitive codes, in order.
    configurations : list of Configuration
        Start, then the configuration after each primitive.
    expansions : int
        Number of (configuration, steps) states expanded.
    """

    found: bool
    cost: float
    primitives: list[int] = field(default_factory=list)
    configurations: list[Configuration] = field(default_factory=list)
    expansions: int = 0


def _heuristic(scenario: Scenario) -> np.ndarray:
    """Admissible cost-to-go per configuration: distance to the nearest goal
    cell times the smallest cost per cell of displacement of any primitive."""
    lat = scenario.lattice
    ratios = [p.cost / p.length_cells for p in scenario.primitives if p.length_cells > 0]
    ratio = min(ratios) if ratios else 0.0
    idx = np.arange(lat.num_configurations)
    xs = idx % lat.width
    ys = (idx // lat.width) % lat.height
    gx = np.array([g.x for g in scenario.goals], dtype=float)
    gy = np.array([g.y for g in scenario.goals], dtype=float)
    dist = np.hypot(xs[:, None] - gx[None, :], ys[:, None] - gy[None, :]).min(axis=1)
    return ratio * dist


def astar(scenario: Scenario, max_steps: int | None = None) -> SearchResult:
    """Cheapest goal-reaching trajectory of at most ``max_steps`` (default d) primitives."""
    steps_limit = scenario.depth if max_steps is None else max_steps
    tables = scenario.tables
    goal = scenario.goal_mask
    h = _heuristic(scenario)
    n_codes = tables.num_codes
    start = scenario.start_index
    best: dict[tuple[int, int], float] = {(start, 0): 0.0}
    parent: dict[tuple[int, int], tuple[tuple[int, int], int]] = {}
    heap = [(h[start], 0.0, 0, start)]
    expansions = 0
    closed: set[tuple[int, int]] = set()
    while heap:
        _, g, steps, s = heapq.heappop(heap)
        key = (s, steps)
        if key in closed or g > best.get(key, math.inf):
            continue
        closed.add(key)
        if goal[s]:
            return _result(scenario, key, parent, g, expansions)
        expansions += 1
        if steps == steps_limit:
            continue
        for code in range(1, n_codes):
            if not tables.valid[code, s]:
                continue
            nxt = int(tables.next[code, s])
            ng = g + float(tables.cost[code, s])
            nkey = (nxt, steps + 1)
            if ng < best.get(nkey, math.inf) and nkey not in closed:
                best[nkey] = ng
                parent[nkey] = (key, code)
                heapq.heappush(heap, (ng + h[nxt], ng, steps + 1, nxt))
    return SearchResult(found=False, cost=math.inf, expansions=expansions)


def _result(scenario: Scenario, key, parent, cost: float, expansions: int) -> SearchResult:
    codes: list[int] = []
    states = [key[0]]
    while key in parent:
        key, code = parent[key]
        codes.append(code)
        states.append(key[0])
    codes.reverse()
    states.reverse()
    lat = scenario.lattice
    return SearchResult(True, cost, codes, [lat.configuration(s) for s in states], expansions)
