"""Classical cost-to-go h: the grid distance to the goal region, searched from the goal.

Two estimates, both classical and reported as such:

- the grid cost-to-go: 16-connected over the free lattice cells (the moves
  (1, 0), (1, 1) and (2, 1) and their mirror images, lengths 1, sqrt(2) and
  sqrt(5) in cells; plus ``cost_weight`` times the mean traversal cost of the
  two end cells), a move only when every cell its straight segment passes
  through is free (no corner cutting). Its metric overestimates a straight
  line by at most :data:`METRIC_ERROR` (2.7 %; 8-connected: 8.2 %), so it does
  not bend paths toward the grid axes. It knows nothing of headings or turning
  radii: the Grover segments supply the kinematics.
  A request (:func:`goal_directed_cost_to_go`, :func:`request_cost_to_go`) searches
  only the cells its plan can need: an A* from the goal cells toward the start,
  keyed by the distance plus the moves' free-space distance to the start
  (:func:`free_space_distance`), continued past the start to
  ``CORRIDOR_FACTOR * h(start) + CORRIDOR_MARGIN_CELLS``: an ellipse-like corridor
  around the route instead of the whole map. It runs in compiled code (the C
  extension ``_gridsearch``, built by setup.py; no dependency) and polls the
  request's stop token every :data:`STOP_POLL_CELLS` cells; without the extension
  scipy's Dijkstra computes the same distances on the same cells
  (:class:`SearchEngine`, tested equal), but cannot be stopped midway.
  :func:`grid_cost_to_go` is the whole-grid Dijkstra (scipy), for references.
- :func:`lattice_cost_to_go`: the exact cost-to-go over (x, y, class) with the
  lattice's own primitives, by Dijkstra on the reversed move graph. It solves
  the whole problem classically, so it is only the fallback for a dead end of
  the grid estimate (``MapPlanOptions.lattice_fallback``) and the local
  potential of the final approach (:mod:`~qlattice_planner.mapplan.planner`).

The scipy searches are multi-source from every goal cell (configuration) and give
``inf`` where the goal is unreachable; their graph of a map is built once and kept
while its occupancy array lives.
"""

from __future__ import annotations

import importlib
import math
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from ..lattice import PrimitiveSet
from .motions import MoveTable

if TYPE_CHECKING:
    # scipy ships no type information: the matrix is an untyped (Any) object to mypy
    from scipy.sparse import csr_matrix

#: (dx, dy, cells passed on the way) of the grid moves, one of each mirror pair.
_MOVES_8 = ((1, 0, ()), (0, 1, ()), (1, 1, ((1, 0), (0, 1))), (1, -1, ((1, 0), (0, -1))))
_MOVES_16 = _MOVES_8 + ((2, 1, ((1, 0), (1, 1))), (1, 2, ((0, 1), (1, 1))),
                        (2, -1, ((1, 0), (1, -1))), (1, -2, ((0, -1), (1, -1))))
#: Largest ratio of the grid distance to the straight-line distance over open ground.
METRIC_ERROR = {8: math.hypot(1.0, math.sqrt(2.0) - 1.0),
                16: math.hypot(1.0, math.sqrt(5.0) - 2.0)}
#: Built graphs: key -> (weak reference to the occupancy array, CSR matrix).
_GRAPHS: dict[tuple[object, ...], tuple[weakref.ref[np.ndarray], csr_matrix]] = {}


def _move_ok(free: np.ndarray, dx: int, dy: int,
             via: tuple[tuple[int, int], ...]) -> np.ndarray:
    """bool (height, width): the move (dx, dy) from this cell ends inside, on a free
    cell, and every cell of ``via`` (offsets from this cell) is free too."""
    h, w = free.shape
    pad = 2
    fp = np.zeros((h + 2 * pad, w + 2 * pad), dtype=bool)
    fp[pad:pad + h, pad:pad + w] = free

    def at(cx: int, cy: int) -> np.ndarray:
        return fp[pad + cy:pad + cy + h, pad + cx:pad + cx + w]

    ok: np.ndarray = free & at(dx, dy)
    for cx, cy in via:  # no corner cutting: the cells the segment passes through
        ok = ok & at(cx, cy)
    return ok


def _grid_graph(occupied: np.ndarray, cell_cost: np.ndarray | None, cost_weight: float,
                connectivity: int) -> csr_matrix:
    """The CSR graph of the grid moves (cached per occupancy array), built row by row
    from one (cells, moves) table: no sort, no coo conversion."""
    from scipy.sparse import csr_matrix
    key = (id(occupied), id(cell_cost), float(cost_weight), connectivity)
    if (cached := _cached_graph(key, occupied)) is not None:
        return cached
    free = ~np.asarray(occupied, dtype=bool)
    h, w = free.shape
    n = h * w
    moves: list[tuple[int, int, tuple[tuple[int, int], ...]]] = []
    for dx, dy, via in (_MOVES_16 if connectivity == 16 else _MOVES_8):
        moves.append((dx, dy, via))
        moves.append((-dx, -dy, tuple((-cx, -cy) for cx, cy in via)))
    ok = np.stack([_move_ok(free, dx, dy, via).ravel() for dx, dy, via in moves], axis=1)
    offsets = np.array([dy * w + dx for dx, dy, _ in moves], dtype=np.int32)
    lengths = np.array([math.hypot(dx, dy) for dx, dy, _ in moves])
    index_type = np.int32 if n < 2**31 - 64 else np.int64
    cells = np.arange(n, dtype=index_type)[:, None]
    indices = (cells + offsets.astype(index_type)[None, :])[ok]   # row-major: sorted by source
    data = np.broadcast_to(lengths[None, :], ok.shape)[ok]
    flat_cost = None if cell_cost is None or cost_weight <= 0 else np.asarray(cell_cost).ravel()
    if flat_cost is not None:
        rows = np.broadcast_to(cells, ok.shape)[ok]
        data = data + cost_weight * data * 0.5 * (flat_cost[rows] + flat_cost[indices])
    indptr = np.zeros(n + 1, dtype=index_type)
    np.cumsum(ok.sum(axis=1), out=indptr[1:])
    graph = csr_matrix((data, indices, indptr), shape=(n, n))
    _cache(key, occupied, graph)
    return graph


def grid_cost_to_go(occupied: np.ndarray, goal_cells: np.ndarray,
                    cell_cost: np.ndarray | None = None, cost_weight: float = 0.0,
                    connectivity: int = 16, limit: float = math.inf) -> np.ndarray:
    """h[y, x] in cells: the grid distance to the nearest goal cell (module docstring).

    Parameters
    ----------
    occupied : bool (height, width)
    goal_cells : bool (height, width)
        Sources (h = 0); occupied ones are ignored.
    connectivity : 8 or 16
    limit : float
        Stop at this distance (cells); farther cells get inf.
    """
    return grid_cost_to_go_paths(occupied, goal_cells, cell_cost, cost_weight, connectivity,
                                 limit)[0]


def grid_cost_to_go_paths(occupied: np.ndarray, goal_cells: np.ndarray,
                          cell_cost: np.ndarray | None = None, cost_weight: float = 0.0,
                          connectivity: int = 16, limit: float = math.inf
                          ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`grid_cost_to_go` and, per cell, the flat index of the next cell on its
    shortest grid path to the goal (-1 at goal cells and where h is inf)."""
    from scipy.sparse.csgraph import dijkstra
    if connectivity not in METRIC_ERROR:
        raise ValueError(f"connectivity must be 8 or 16, got {connectivity!r}")
    occupied = np.asarray(occupied, dtype=bool)
    h, w = occupied.shape
    sources = np.flatnonzero((np.asarray(goal_cells, dtype=bool) & ~occupied).ravel())
    if len(sources) == 0:
        return np.full((h, w), np.inf), np.full(h * w, -1, dtype=np.int64)
    graph = _grid_graph(occupied, cell_cost, cost_weight, connectivity)
    dist, pred = dijkstra(graph, directed=True, indices=sources, min_only=True, limit=limit,
                          return_predecessors=True)[:2]
    pred = np.asarray(pred, dtype=np.int64)
    pred[pred < 0] = -1
    return np.asarray(dist, dtype=np.float64).reshape(h, w), pred


#: A request's search goes on past the start until its key (g plus the free-space distance
#: to the start) exceeds this multiple of the start's distance plus
#: :data:`CORRIDOR_MARGIN_CELLS`: every cell of a path from the start to the goal up to 20 %
#: plus 4 m (at 0.1 m cells) longer than the grid optimum is settled with its exact distance
#: (an ellipse-like corridor around the route). The segments treat a cell beyond as no way
#: (h = inf), so theirs is wide: at 1.0 a Grover plan on the smoothers map left the
#: corridor and ran out of time (test_mapplan_quality's pairs).
CORRIDOR_FACTOR = 1.2
CORRIDOR_MARGIN_CELLS = 40.0
#: The lattice A*'s corridor: beyond it the A* reads a lower bound
#: (:meth:`RequestCostToGo.lower_bound`), so it stays optimal with the narrowest one.
ASTAR_CORRIDOR_FACTOR = 1.0
#: The scipy fallback's first Dijkstra stops at this multiple of the straight-line distance
#: (plus the margin); a longer detour runs it again to the corridor's bound.
FALLBACK_LIMIT_FACTOR = 1.5
#: Cells settled between two polls of ``should_stop`` (well under a millisecond compiled).
STOP_POLL_CELLS = 4096

try:   # the compiled search (setup.py builds it; optional): else the numpy/scipy one below
    _gridsearch: Any = importlib.import_module(f"{__package__}._gridsearch")
except ImportError:   # pragma: no cover - the tests force the fallback with ``engine``
    _gridsearch = None


class SearchEngine(Enum):
    """Which implementation computed a request's cost-to-go (both give the same distances)."""

    COMPILED = "compiled"   #: the C extension ``_gridsearch``: goal-directed, polls the stop
    SCIPY = "scipy"         #: scipy's Dijkstra from the goal, filtered to the same cells


@dataclass(frozen=True)
class RequestCostToGo:
    """The grid cost-to-go of one request (:func:`request_cost_to_go`).

    Attributes
    ----------
    h : float (height, width)
        Exact grid distance (cells) to the goal region on every settled cell, inf
        elsewhere: a cell is settled when ``h + m(cell - start) <= bound``, m the grid
        moves' free-space distance (:func:`free_space_distance`).
    next_cell : int64 (height * width)
        Flat index of the next cell toward the goal (-1 at goal and unsettled cells).
    start : (x, y)
    bound : float
        inf when every cell connected to the goal is settled.
    stopped : bool
        ``should_stop`` answered true: h is incomplete (the start may be inf).
    settled : int
    engine : SearchEngine
    """

    h: np.ndarray
    next_cell: np.ndarray
    start: tuple[int, int]
    bound: float
    stopped: bool
    settled: int
    engine: SearchEngine
    connectivity: int = 16
    #: :meth:`lower_bound` as the compiled search wrote it (None: computed with numpy)
    lower: np.ndarray | None = None

    def lower_bound(self) -> np.ndarray:
        """h where settled, elsewhere ``max(bound - m(cell - start), 0)``: a lower bound of
        the grid distance everywhere (an unsettled cell has h + m(cell - start) > bound),
        the lattice A*'s heuristic."""
        if self.lower is not None:
            return self.lower
        if not math.isfinite(self.bound) or self.stopped:
            return self.h
        outside = np.maximum(self.bound - free_space_distance(self.h.shape, self.start,
                                                               self.connectivity), 0.0)
        return np.where(np.isfinite(self.h), self.h, outside)


#: The implementation :func:`goal_directed_cost_to_go` uses (tests switch it).
ENGINE = SearchEngine.COMPILED if _gridsearch is not None else SearchEngine.SCIPY


def goal_directed_cost_to_go(occupied: np.ndarray, goal_cells: np.ndarray,
                             start: tuple[int, int], cell_cost: np.ndarray | None = None,
                             cost_weight: float = 0.0,
                             should_stop: Callable[[], bool] | None = None,
                             connectivity: int = 16,
                             engine: SearchEngine | None = None,
                             corridor_factor: float | None = None,
                             with_lower_bound: bool = False) -> RequestCostToGo:
    """The grid cost-to-go of the cells a plan from ``start`` can need (module docstring):
    an A* from the goal cells toward the start (key g + |cell - start|, consistent since a
    move costs at least its length), continued after the start until the key exceeds
    ``corridor_factor * h(start) + CORRIDOR_MARGIN_CELLS`` (default
    :data:`CORRIDOR_FACTOR`). Compiled, it polls
    ``should_stop`` every :data:`STOP_POLL_CELLS` settled cells; the scipy fallback polls it
    before and after its Dijkstra, which cannot be interrupted. ``with_lower_bound``: the
    compiled search also writes :meth:`RequestCostToGo.lower_bound` (no numpy pass over
    the grid)."""
    occupied = np.asarray(occupied, dtype=bool)
    if connectivity not in METRIC_ERROR:
        raise ValueError(f"connectivity must be 8 or 16, got {connectivity!r}")
    hh, ww = occupied.shape
    sx, sy = start
    sources = np.flatnonzero((np.asarray(goal_cells, dtype=bool) & ~occupied).ravel())
    engine = ENGINE if engine is None else engine
    factor = CORRIDOR_FACTOR if corridor_factor is None else float(corridor_factor)
    if engine is SearchEngine.COMPILED and _gridsearch is not None:
        free = np.ascontiguousarray(~occupied, dtype=np.uint8)
        cost = None
        if cell_cost is not None and cost_weight > 0:
            cost = np.ascontiguousarray(cell_cost, dtype=np.float64)
        dist = np.empty(hh * ww, dtype=np.float64)
        nxt = np.empty(hh * ww, dtype=np.int64)
        lower = np.empty(hh * ww, dtype=np.float64) if with_lower_bound else None
        status, last_f, settled = _gridsearch.search(
            free, hh, ww, cost, float(cost_weight), connectivity,
            sources.astype(np.int64), sy * ww + sx, factor, CORRIDOR_MARGIN_CELLS,
            should_stop, STOP_POLL_CELLS, dist, nxt, lower)
        return RequestCostToGo(dist.reshape(hh, ww), nxt, (sx, sy), float(last_f), bool(status),
                               int(settled), SearchEngine.COMPILED, connectivity,
                               None if lower is None else lower.reshape(hh, ww))
    return _scipy_request(occupied, sources, (sx, sy), cell_cost, cost_weight, should_stop,
                          connectivity, factor)


def _scipy_request(occupied: np.ndarray, sources: np.ndarray, start: tuple[int, int],
                   cell_cost: np.ndarray | None, cost_weight: float,
                   should_stop: Callable[[], bool] | None, connectivity: int, factor: float
                   ) -> RequestCostToGo:
    """:func:`goal_directed_cost_to_go` by scipy's Dijkstra: the whole component of the
    goal, then only the cells the compiled search settles are kept."""
    hh, ww = occupied.shape
    sx, sy = start
    empty = RequestCostToGo(np.full((hh, ww), np.inf), np.full(hh * ww, -1, dtype=np.int64),
                            start, math.inf, False, 0, SearchEngine.SCIPY)
    if len(sources) == 0:
        return empty
    if should_stop is not None and should_stop():
        return RequestCostToGo(empty.h, empty.next_cell, start, math.inf, True, 0,
                               SearchEngine.SCIPY)
    goal = np.zeros(hh * ww, dtype=bool)
    goal[sources] = True
    gy, gx = np.divmod(sources, ww)
    # first within a disc that holds the corridor of a route up to 1.5 x the straight line
    limit = FALLBACK_LIMIT_FACTOR * float(np.hypot(gx - sx, gy - sy).min()) \
        + CORRIDOR_MARGIN_CELLS
    h, nxt = grid_cost_to_go_paths(occupied, goal.reshape(hh, ww), cell_cost, cost_weight,
                                   connectivity, limit)
    h0 = float(h[sy, sx])
    bound = factor * h0 + CORRIDOR_MARGIN_CELLS
    if not bound <= limit and not (should_stop is not None and should_stop()):
        h, nxt = grid_cost_to_go_paths(occupied, goal.reshape(hh, ww), cell_cost, cost_weight,
                                       connectivity, bound)
        h0 = float(h[sy, sx])
        bound = factor * h0 + CORRIDOR_MARGIN_CELLS
    stopped = bool(should_stop is not None and should_stop())
    if math.isfinite(bound):
        keep = h + free_space_distance((hh, ww), start, connectivity) <= bound
        h = np.where(keep, h, np.inf)
        nxt = np.where(keep.ravel(), nxt, -1)
    settled = int(np.isfinite(h).sum())
    return RequestCostToGo(h, nxt, start, bound, stopped, settled, SearchEngine.SCIPY,
                           connectivity)


def free_space_distance(shape: tuple[int, int], start: tuple[int, int],
                        connectivity: int = 16) -> np.ndarray:
    """float (height, width): the grid distance from ``start`` to every cell on a map without
    obstacles (the moves' polygonal norm; the compiled search's heuristic). A move costs at
    least its length, so it never exceeds the grid distance."""
    hh, ww = shape
    sx, sy = start
    ys, xs = np.ogrid[0:hh, 0:ww]
    a, b = np.abs(xs - sx).astype(np.float64), np.abs(ys - sy).astype(np.float64)
    a, b = np.maximum(a, b), np.minimum(a, b)
    if connectivity == 8:
        return np.asarray((a - b) + b * math.sqrt(2.0), dtype=np.float64)
    s5, s2 = math.sqrt(5.0), math.sqrt(2.0)
    return np.asarray(np.where(2.0 * b <= a, b * s5 + (a - 2.0 * b),
                               (a - b) * s5 + (2.0 * b - a) * s2), dtype=np.float64)


def request_cost_to_go(occupied: np.ndarray, goal_cells: np.ndarray, start: tuple[int, int],
                       cell_cost: np.ndarray | None = None, cost_weight: float = 0.0,
                       should_stop: Callable[[], bool] | None = None
                       ) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`goal_directed_cost_to_go` as h (inf where not settled), the next cells and the
    bound (inf when every cell was settled). When ``should_stop`` stopped it, h may be inf at
    the start: the caller polls the token again before reading it."""
    got = goal_directed_cost_to_go(occupied, goal_cells, start, cell_cost, cost_weight,
                                   should_stop)
    return got.h, got.next_cell, got.bound


def path_directions(next_cell: np.ndarray, width: int, xs: np.ndarray, ys: np.ndarray,
                    steps: int) -> np.ndarray:
    """Angle (rad) from each cell (xs, ys) to the cell ``steps`` moves ahead on its
    shortest grid path to the goal (:func:`grid_cost_to_go_paths`); NaN where the
    path does not move (goal cells, unreachable cells)."""
    start = ys * width + xs
    at = start.copy()
    for _ in range(steps):
        ahead = next_cell[at]
        at = np.where(ahead >= 0, ahead, at)
    ay, ax = np.divmod(at, width)
    angle: np.ndarray = np.arctan2(ay - ys, ax - xs).astype(np.float64)
    angle[at == start] = np.nan
    return angle


def lattice_cost_to_go(moves: MoveTable, goal_configs: np.ndarray) -> np.ndarray:
    """h[c, y, x]: cheapest primitive sequence from (x, y, c) into a goal configuration.

    ``goal_configs`` is bool (classes, height, width); costs are the moves' costs.
    """
    graph = _lattice_graph(moves)
    assert graph is not None   # no stop callback: always built
    return _distances(graph, goal_configs, len(moves.primitives.classes), moves.shape)


def _distances(graph: csr_matrix, goal_configs: np.ndarray, n_classes: int,
               shape: tuple[int, int]) -> np.ndarray:
    """scipy's Dijkstra over the reversed move graph from every goal configuration."""
    from scipy.sparse.csgraph import dijkstra
    h, w = shape
    sources = np.flatnonzero(np.asarray(goal_configs, dtype=bool).ravel())
    if len(sources) == 0:
        return np.full((n_classes, h, w), np.inf)
    dist = dijkstra(graph, directed=True, indices=sources, min_only=True)
    return np.asarray(dist, dtype=np.float64).reshape(n_classes, h, w)


#: CPU seconds per move of the exact lattice cost-to-go (the reversed move graph built and
#: scipy's Dijkstra over it): 24.3 s for the 73 M moves of ``100by100_20`` at 0.1 m with 16
#: headings (1000 x 1000 cells), measured at load 2. A switch to it is refused when this
#: estimate exceeds the time left.
LATTICE_SECONDS_PER_MOVE = 0.33e-6

#: scipy's Dijkstra over the graph took 0.64 of the graph's build time in that measurement:
#: the build time measured now (at this load) predicts the search that follows it.
DIJKSTRA_PER_BUILD = 0.64


def _lattice_key(occupied: np.ndarray, primitives: PrimitiveSet, cell_cost: np.ndarray | None,
                 cost_weight: float) -> tuple[object, ...]:
    # the primitives by content: a planning process receives them pickled with every job
    return ("lattice", id(occupied), primitives, id(cell_cost), float(cost_weight))


def _cached_graph(key: tuple[object, ...], occupied: np.ndarray) -> csr_matrix | None:
    hit = _GRAPHS.get(key)
    return hit[1] if hit is not None and hit[0]() is occupied else None


def lattice_moves(occupied: np.ndarray, primitives: PrimitiveSet) -> int:
    """An upper bound on the moves of the exact lattice cost-to-go: every free cell times
    the primitives leaving all its classes."""
    return int(np.count_nonzero(~np.asarray(occupied, dtype=bool))) \
        * sum(len(p) for p in primitives.by_class)


def lattice_seconds_estimate(occupied: np.ndarray, primitives: PrimitiveSet,
                             cell_cost: np.ndarray | None, cost_weight: float) -> float:
    """What :func:`grid_lattice_cost_to_go` with these arguments is estimated to take
    (CPU s) before it runs; 0 when its graph is already built."""
    key = _lattice_key(occupied, primitives, cell_cost, cost_weight)
    if _cached_graph(key, occupied) is not None:
        return 0.0
    return lattice_moves(occupied, primitives) * LATTICE_SECONDS_PER_MOVE


def grid_lattice_cost_to_go(occupied: np.ndarray, primitives: PrimitiveSet, cell_cost: np.ndarray | None,
                            cost_weight: float, goal_configs: np.ndarray,
                            should_stop: Callable[[], bool] | None = None,
                            seconds_left: Callable[[], float] | None = None
                            ) -> np.ndarray | None:
    """:func:`lattice_cost_to_go` of a whole grid, its reversed move graph built once per
    occupancy array (the reachability check and the final approach of every request
    on that map reuse it).

    ``should_stop`` is polled between the graph's moves; before the Dijkstra (which cannot
    be stopped midway) ``seconds_left`` is compared with the search's estimate from the
    build time just measured. None: stopped, or the search would not fit.
    """
    key = _lattice_key(occupied, primitives, cell_cost, cost_weight)
    graph = _cached_graph(key, occupied)
    if graph is None:
        tb = time.process_time()
        graph = _lattice_graph(MoveTable(occupied, primitives, cell_cost, cost_weight),
                               should_stop)
        if graph is None:
            return None
        build_s = time.process_time() - tb
        _cache(key, occupied, graph)
        if seconds_left is not None and DIJKSTRA_PER_BUILD * build_s > seconds_left():
            return None
    return _distances(graph, goal_configs, len(primitives.classes), np.shape(occupied))


def _cache(key: tuple[object, ...], occupied: np.ndarray, graph: csr_matrix) -> None:
    try:
        _GRAPHS[key] = (weakref.ref(occupied), graph)
        weakref.finalize(occupied, _GRAPHS.pop, key, None)
    except TypeError:  # not weak-referenceable: not cached
        _GRAPHS.pop(key, None)


def _lattice_graph(moves: MoveTable, should_stop: Callable[[], bool] | None = None
                   ) -> csr_matrix | None:
    """The reversed move graph over (class, y, x): an edge from each move's end to its
    start, weighted by its cost (Dijkstra from the goals walks moves backwards); None when
    ``should_stop`` answered true between two moves."""
    from scipy.sparse import coo_matrix
    h, w = moves.shape
    n_cells = h * w
    rows, cols, weights = [], [], []
    for c, class_moves in enumerate(moves.by_class):
        for move in class_moves:
            if should_stop is not None and should_stop():
                return None
            ys, xs = np.nonzero(move.valid)
            src = c * n_cells + ys * w + xs
            p = move.primitive
            dst = p.end_class * n_cells + (ys + p.dy) * w + (xs + p.dx)
            keep = src != dst
            rows.append(dst[keep])
            cols.append(src[keep])
            # csgraph drops explicit zeros; a tiny weight keeps zero-cost moves (turns in place)
            weights.append(np.maximum(move.cost[ys, xs][keep], 1e-12))
    n = len(moves.by_class) * n_cells
    if not rows:
        return coo_matrix((n, n)).tocsr()
    rows_a, cols_a, wgt_a = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    # two primitives between the same configurations: keep the cheaper (coo would add them)
    key = rows_a.astype(np.int64) * n + cols_a
    order = np.lexsort((wgt_a, key))
    key, wgt_a = key[order], wgt_a[order]
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    key, wgt_a = key[first], wgt_a[first]
    return coo_matrix((wgt_a, (key // n, key % n)), shape=(n, n)).tocsr()
