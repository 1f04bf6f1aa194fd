"""A* over the state lattice with a bound on the number of primitives.

Uses the same primitives and validity tables (V) as the quantum oracle, so
its answer is the classical reference: the cheapest trajectory with at most
d non-null primitives that ends in a goal, or "unreachable within d".

With moving obstacles the search is spatiotemporal: a state is (configuration,
step), every code including the null one (a wait of one step) moves to the next
step, and step k's moves are checked in V_k (``Scenario.step_tables``). A
trajectory is the whole sequence of d steps, so one that reaches a goal early
must be able to wait there until step d, as every sequence the enumeration
marks does. Waiting costs nothing, so the static heuristic stays admissible.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from ..lattice import Configuration, LatticeTables
from ..scenario import Scenario

#: A search state: (configuration index, step).
_Key = tuple[int, int]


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
    codes : list of int
        The spatiotemporal search only: the code of every step 0..d-1, waits (0)
        included; empty otherwise.
    arrival_steps : list of int
        The spatiotemporal search only: the step boundary at which each of
        ``configurations`` is reached (0 for the start); empty otherwise.
    successors : int
        Valid non-null primitives applied from the expanded states that still had a
        step left (the search's branching: ``successors / branching_expansions``).
    branching_expansions : int
        Expanded states that still had a step left.
    """

    found: bool
    cost: float
    primitives: list[int] = field(default_factory=list)
    configurations: list[Configuration] = field(default_factory=list)
    expansions: int = 0
    codes: list[int] = field(default_factory=list)
    arrival_steps: list[int] = field(default_factory=list)
    successors: int = 0
    branching_expansions: int = 0

    @property
    def mean_branching(self) -> float:
        """Mean valid successors per expanded state (0 when none branched)."""
        return self.successors / self.branching_expansions if self.branching_expansions else 0.0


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
    h: np.ndarray = ratio * dist
    return h


def heuristic(scenario: Scenario) -> np.ndarray:
    """The admissible cost-to-go per configuration that :func:`astar` uses."""
    return _heuristic(scenario)


def astar(scenario: Scenario, max_steps: int | None = None,
          h: np.ndarray | None = None) -> SearchResult:
    """Cheapest goal-reaching trajectory of at most ``max_steps`` (default d) primitives;
    with moving obstacles, of exactly ``max_steps`` time steps (:func:`spacetime_astar`).
    ``h`` is the heuristic (``_heuristic``) when computed already (e.g. to time the search alone)."""
    steps_limit = scenario.depth if max_steps is None else max_steps
    if scenario.moving_obstacles:
        return spacetime_astar(scenario, steps_limit)
    tables = scenario.tables
    goal = scenario.goal_mask
    h = _heuristic(scenario) if h is None else h
    n_codes = tables.num_codes
    start = scenario.start_index
    best: dict[tuple[int, int], float] = {(start, 0): 0.0}
    parent: dict[tuple[int, int], tuple[tuple[int, int], int]] = {}
    heap = [(h[start], 0.0, 0, start)]
    expansions = successors = branching = 0
    closed: set[tuple[int, int]] = set()
    while heap:
        _, g, steps, s = heapq.heappop(heap)
        key = (s, steps)
        if key in closed or g > best.get(key, math.inf):
            continue
        closed.add(key)
        if goal[s]:
            return _result(scenario, key, parent, g, expansions, successors, branching)
        expansions += 1
        if steps == steps_limit:
            continue
        branching += 1
        for code in range(1, n_codes):
            if not tables.valid[code, s]:
                continue
            successors += 1
            nxt = int(tables.next[code, s])
            ng = g + float(tables.cost[code, s])
            nkey = (nxt, steps + 1)
            if ng < best.get(nkey, math.inf) and nkey not in closed:
                best[nkey] = ng
                parent[nkey] = (key, code)
                heapq.heappush(heap, (ng + h[nxt], ng, steps + 1, nxt))
    return SearchResult(found=False, cost=math.inf, expansions=expansions, successors=successors,
                        branching_expansions=branching)


def _result(scenario: Scenario, key: _Key, parent: dict[_Key, tuple[_Key, int]], cost: float,
            expansions: int, successors: int, branching: int) -> SearchResult:
    codes: list[int] = []
    states = [key[0]]
    while key in parent:
        key, code = parent[key]
        codes.append(code)
        states.append(key[0])
    codes.reverse()
    states.reverse()
    lat = scenario.lattice
    return SearchResult(True, cost, codes, [lat.configuration(s) for s in states], expansions,
                        successors=successors, branching_expansions=branching)


def spacetime_astar(scenario: Scenario, num_steps: int | None = None) -> SearchResult:
    """Cheapest valid sequence of ``num_steps`` (default d) time steps that ends in a goal.

    States are (configuration, step k); from step k every code valid in V_k leads to
    step k + 1 (the null one to the same configuration, at cost 0). A state (s, k) with
    s a goal is a solution when waiting at s is valid in every step k..num_steps-1 (the
    rest of the sequence is nulls, cost 0); it is expanded like any other state otherwise.
    """
    steps_limit = scenario.depth if num_steps is None else num_steps
    tables = scenario.time_tables_over(steps_limit)
    static = tables.static
    goal = scenario.goal_mask
    h = _heuristic(scenario)
    # wait_ok[k, s]: the null is valid at s in every step k..steps_limit-1
    wait_ok = np.ones((steps_limit + 1, scenario.lattice.num_configurations), dtype=bool)
    for k in range(steps_limit - 1, -1, -1):
        wait_ok[k] = wait_ok[k + 1] & tables.valid[k, 0]
    start = scenario.start_index
    best: dict[tuple[int, int], float] = {(start, 0): 0.0}
    parent: dict[tuple[int, int], tuple[tuple[int, int], int]] = {}
    heap = [(h[start], 0.0, 0, start)]
    expansions = 0
    closed: set[tuple[int, int]] = set()
    while heap:
        _, g, k, s = heapq.heappop(heap)
        key = (s, k)
        if key in closed or g > best.get(key, math.inf):
            continue
        closed.add(key)
        if goal[s] and wait_ok[k, s]:
            return _timed_result(scenario, key, parent, g, expansions, steps_limit, static)
        expansions += 1
        if k == steps_limit:
            continue
        valid = tables.valid[k]
        for code in np.flatnonzero(valid[:, s]).tolist():
            nxt = int(static.next[code, s])
            ng = g + float(static.cost[code, s])
            nkey = (nxt, k + 1)
            if ng < best.get(nkey, math.inf) and nkey not in closed:
                best[nkey] = ng
                parent[nkey] = (key, code)
                heapq.heappush(heap, (ng + h[nxt], ng, k + 1, nxt))
    return SearchResult(found=False, cost=math.inf, expansions=expansions)


def _timed_result(scenario: Scenario, key: _Key, parent: dict[_Key, tuple[_Key, int]],
                  cost: float, expansions: int, num_steps: int,
                  tables: LatticeTables) -> SearchResult:
    """The result of a spatiotemporal search: codes of every step, waits included (the
    steps after the arrival too: waits at the goal)."""
    codes = [0] * num_steps
    while key in parent:
        key, code = parent[key]
        codes[key[1]] = code
    state = scenario.start_index
    states, reached = [state], [0]
    for k, code in enumerate(codes):
        if code != 0:
            state = int(tables.next[code, state])
            states.append(state)
            reached.append(k + 1)
    lat = scenario.lattice
    return SearchResult(True, cost, [c for c in codes if c != 0],
                        [lat.configuration(s) for s in states], expansions, codes, reached)
