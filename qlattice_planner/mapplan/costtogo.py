"""Classical cost-to-go h: one Dijkstra from the goal over the whole lattice grid.

Two estimates, both classical and reported as such:

- :func:`grid_cost_to_go`: 16-connected over the free lattice cells (the moves
  (1, 0), (1, 1) and (2, 1) and their mirror images, lengths 1, sqrt(2) and
  sqrt(5) in cells; plus ``cost_weight`` times the mean traversal cost of the
  two end cells), a move only when every cell its straight segment passes
  through is free (no corner cutting). Its metric overestimates a straight
  line by at most :data:`METRIC_ERROR` (2.7 %; 8-connected: 8.2 %), so it does
  not bend paths toward the grid axes. It knows nothing of headings or turning
  radii: the Grover segments supply the kinematics.
- :func:`lattice_cost_to_go`: the exact cost-to-go over (x, y, class) with the
  lattice's own primitives, by Dijkstra on the reversed move graph. It solves
  the whole problem classically, so it is only the fallback for a dead end of
  the grid estimate (``MapPlanOptions.lattice_fallback``) and the local
  potential of the final approach (:mod:`~qlattice_planner.mapplan.planner`).

Both use scipy's compiled Dijkstra (``scipy.sparse.csgraph``), multi-source from
every goal cell (configuration), and give ``inf`` where the goal is unreachable.
The grid graph of a map is built once and kept while its occupancy array lives
(the node plans many requests on one map), so a request pays for the Dijkstra only.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from .motions import MoveTable

#: (dx, dy, cells passed on the way) of the grid moves, one of each mirror pair.
_MOVES_8 = ((1, 0, ()), (0, 1, ()), (1, 1, ((1, 0), (0, 1))), (1, -1, ((1, 0), (0, -1))))
_MOVES_16 = _MOVES_8 + ((2, 1, ((1, 0), (1, 1))), (1, 2, ((0, 1), (1, 1))),
                        (2, -1, ((1, 0), (1, -1))), (1, -2, ((0, -1), (1, -1))))
#: Largest ratio of the grid distance to the straight-line distance over open ground.
METRIC_ERROR = {8: math.hypot(1.0, math.sqrt(2.0) - 1.0),
                16: math.hypot(1.0, math.sqrt(5.0) - 2.0)}
#: Built graphs: key -> (weak reference to the occupancy array, CSR matrix).
_GRAPHS: dict[tuple, tuple[Any, Any]] = {}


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

    ok = free & at(dx, dy)
    for cx, cy in via:  # no corner cutting: the cells the segment passes through
        ok = ok & at(cx, cy)
    return ok


def _grid_graph(occupied: np.ndarray, cell_cost: np.ndarray | None, cost_weight: float,
                connectivity: int):
    """The CSR graph of the grid moves (cached per occupancy array), built row by row
    from one (cells, moves) table: no sort, no coo conversion."""
    from scipy.sparse import csr_matrix
    key = (id(occupied), id(cell_cost), float(cost_weight), connectivity)
    hit = _GRAPHS.get(key)
    if hit is not None and hit[0]() is occupied:
        return hit[1]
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


#: A request's Dijkstra stops at this multiple of the start's straight-line distance to the
#: goal region, plus :data:`LIMIT_MARGIN_CELLS`; run again without a limit when the start
#: lies beyond it (a long detour). Cells beyond the limit have h >= limit.
LIMIT_FACTOR = 1.5
LIMIT_MARGIN_CELLS = 40.0


def request_cost_to_go(occupied: np.ndarray, goal_cells: np.ndarray, start: tuple[int, int],
                       cell_cost: np.ndarray | None = None, cost_weight: float = 0.0
                       ) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`grid_cost_to_go_paths` for one request: bounded to the cells a plan from
    ``start`` can need (a Dijkstra settles a disc of the limit's radius around the
    goal, not the whole map), and unbounded when the start is beyond the bound.
    Returns h (inf beyond the limit), the next cells and the limit (inf when none)."""
    goal = np.asarray(goal_cells, dtype=bool) & ~np.asarray(occupied, dtype=bool)
    sx, sy = start
    gy, gx = np.nonzero(goal)
    if len(gx):
        euclid = float(np.hypot(gx - sx, gy - sy).min())
        limit = LIMIT_FACTOR * euclid + LIMIT_MARGIN_CELLS
        h, nxt = grid_cost_to_go_paths(occupied, goal, cell_cost, cost_weight, limit=limit)
        if math.isfinite(h[sy, sx]):
            return h, nxt, limit
    h, nxt = grid_cost_to_go_paths(occupied, goal, cell_cost, cost_weight)
    return h, nxt, math.inf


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
    angle = np.arctan2(ay - ys, ax - xs).astype(np.float64)
    angle[at == start] = np.nan
    return angle


def lattice_cost_to_go(moves: MoveTable, goal_configs: np.ndarray) -> np.ndarray:
    """h[c, y, x]: cheapest primitive sequence from (x, y, c) into a goal configuration.

    ``goal_configs`` is bool (classes, height, width); costs are the moves' costs.
    """
    from scipy.sparse.csgraph import dijkstra
    h, w = moves.shape
    n_classes = len(moves.primitives.classes)
    graph = _lattice_graph(moves)
    sources = np.flatnonzero(np.asarray(goal_configs, dtype=bool).ravel())
    if len(sources) == 0:
        return np.full((n_classes, h, w), np.inf)
    dist = dijkstra(graph, directed=True, indices=sources, min_only=True)
    return np.asarray(dist, dtype=np.float64).reshape(n_classes, h, w)


def grid_lattice_cost_to_go(occupied: np.ndarray, primitives, cell_cost: np.ndarray | None,
                            cost_weight: float, goal_configs: np.ndarray) -> np.ndarray:
    """:func:`lattice_cost_to_go` of a whole grid, its reversed move graph built once per
    occupancy array (the reachability check and the final approach of every request
    on that map reuse it)."""
    # the primitives by content: a planning process receives them pickled with every job
    key = ("lattice", id(occupied), primitives, id(cell_cost), float(cost_weight))
    hit = _GRAPHS.get(key)
    if hit is None or hit[0]() is not occupied:
        moves = MoveTable(occupied, primitives, cell_cost, cost_weight)
        _cache(key, occupied, _lattice_graph(moves))
    from scipy.sparse.csgraph import dijkstra
    graph = _GRAPHS[key][1]
    h, w = np.shape(occupied)
    n_classes = len(primitives.classes)
    sources = np.flatnonzero(np.asarray(goal_configs, dtype=bool).ravel())
    if len(sources) == 0:
        return np.full((n_classes, h, w), np.inf)
    dist = dijkstra(graph, directed=True, indices=sources, min_only=True)
    return np.asarray(dist, dtype=np.float64).reshape(n_classes, h, w)


def _cache(key: tuple, occupied: np.ndarray, graph) -> None:
    try:
        _GRAPHS[key] = (weakref.ref(occupied), graph)
        weakref.finalize(occupied, _GRAPHS.pop, key, None)
    except TypeError:  # not weak-referenceable: not cached
        _GRAPHS.pop(key, None)


def _lattice_graph(moves: MoveTable):
    """The reversed move graph over (class, y, x): an edge from each move's end to its
    start, weighted by its cost (Dijkstra from the goals walks moves backwards)."""
    from scipy.sparse import coo_matrix
    h, w = moves.shape
    n_cells = h * w
    rows, cols, weights = [], [], []
    for c, class_moves in enumerate(moves.by_class):
        for move in class_moves:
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
