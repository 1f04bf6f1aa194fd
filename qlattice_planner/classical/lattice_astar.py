"""Classical (x, y, class) lattice A* over a whole grid: the reference planner.

The same lattice, primitives, validity rule and costs as the Grover segments (a
primitive is valid where every swept cell and its end cell lie inside the grid
and are free, as in :func:`~qlattice_planner.lattice.build_tables`; it costs
its primitive cost plus ``cost_weight`` times the traversal costs of its swept
cells), no depth bound. It is the side-by-side reference of every whole-map
benchmark row and the node's second planner (``LatticeAStar``).

Efficiency: which primitives are valid in which cell is computed once per grid
with numpy, one bit mask per (class, cell) (:class:`SuccessorTable`), so an
expansion reads one mask and looks its successors up in a table; the open list
is a binary heap (``heapq``); the best cost of every state reached is kept in a
dict, and a state is expanded again only when it is reached cheaper (a
heuristic that is nearly consistent still gives the optimum).

The heuristic is ``max(euclid, grid)``: the Euclidean distance to the nearest
goal cell, and (optional) a grid cost-to-go in cells, each times the least
cost per cell of any moving primitive. The caller scales a grid estimate so
that it never exceeds a lattice path's length (e.g. a 16-connected distance
divided by its metric error, see :mod:`qlattice_planner.mapplan.costtogo`);
then the cost found is optimal up to the grid's discretisation, which the
tests check against the exact lattice Dijkstra.
"""

from __future__ import annotations

import array
import gc
import heapq
import importlib
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from ..lattice import Configuration, MotionPrimitive, PrimitiveSet

#: One primitive's move on the padded grid: (end offset, end class, base cost, primitive,
#: the offsets of its swept cells).
_Move = tuple[int, int, float, MotionPrimitive, tuple[int, ...]]


class LoopEngine(Enum):
    """Which implementation runs the search loop (both give the same path, cost and
    expansions, step for step)."""

    COMPILED = "compiled"   #: the C extension ``_latticesearch`` (setup.py builds it)
    PYTHON = "python"       #: :func:`_search`, heapq and dicts


try:   # optional: without a compiler the Python loop runs
    _latticesearch: Any = importlib.import_module(f"{__package__}._latticesearch")
except ImportError:   # pragma: no cover - the tests force the Python loop with ``engine``
    _latticesearch = None
#: The loop :func:`lattice_astar` runs unless told otherwise.
ENGINE = LoopEngine.COMPILED if _latticesearch is not None else LoopEngine.PYTHON


@dataclass(frozen=True)
class LatticePath:
    """Outcome of :func:`lattice_astar`.

    Attributes
    ----------
    found : bool
    cost : float
        Sum of the move costs (inf when not found).
    steps : list of (Configuration, MotionPrimitive)
        Each move with the configuration it starts from.
    end : Configuration or None
    expansions : int
    stopped : str
        Why the search stopped without a path ("" when it found one or proved
        there is none): ``max_expansions``, ``should_stop`` or ``deadline``.
    time_s : float
    """

    found: bool
    cost: float
    steps: list[tuple[Configuration, MotionPrimitive]] = field(default_factory=list)
    end: Configuration | None = None
    expansions: int = 0
    stopped: str = ""
    time_s: float = 0.0


class SuccessorTable:
    """Where every primitive is valid, as one bit mask per (class, cell), built once per
    grid with numpy (every primitive is one AND of its swept cells' shifted free masks).

    ``valid[c][i]`` has bit k set when primitive k of class c is valid at the cell
    of flat index i, with cells on a padded grid (a border of ``pad`` blocked
    cells): (x, y) is ``(y + pad) * stride + x + pad``. An expansion reads one
    mask and looks its successors up in a table, so it costs no numpy call.
    """

    def __init__(self, occupied: np.ndarray, primitives: PrimitiveSet,
                 cell_cost: np.ndarray | None = None, cost_weight: float = 0.0) -> None:
        occ = np.asarray(occupied, dtype=bool)
        self.height: int
        self.width: int
        self.height, self.width = occ.shape
        self.primitives = primitives
        self.pad = pad = max(1, primitives.max_step_cells)
        self.stride: int
        self.stride = stride = self.width + 2 * pad
        free = np.zeros((self.height + 2 * pad, stride), dtype=bool)
        free[pad:pad + self.height, pad:pad + self.width] = ~occ
        self.free = free.ravel()
        self.cost_flat: list[float] | None = None
        #: the weighted cell costs on the padded grid (None without weights)
        self.cost_flat_array: np.ndarray | None = None
        if cell_cost is not None and cost_weight > 0:
            cost_pad = np.zeros(free.shape)
            cost_pad[pad:pad + self.height, pad:pad + self.width] = cell_cost
            self.cost_flat_array = cost_pad.ravel()
            self.cost_flat = self.cost_flat_array.tolist()
        self.cost_weight = float(cost_weight)
        n = self.free.size
        inside = np.zeros(free.shape, dtype=bool)
        inside[pad:pad + self.height, pad:pad + self.width] = True
        inside = inside.ravel()
        widest = max((len(p) for p in primitives.by_class), default=0)
        dtype = np.uint8 if widest <= 8 else np.uint16 if widest <= 16 else np.uint32
        self._dtype = dtype
        # per class: its bit masks over the padded cells, as bytes or an array of ints
        self.valid: list[bytes | array.array[int]] = []
        #: (classes, cells) bit masks, for vectorised reads
        self.bits = np.zeros((len(primitives.by_class), n), dtype=dtype)
        #: per (class, primitive slot): dx, dy, end class, base cost, cell/end extent
        k_max = max(widest, 1)
        shape = (len(primitives.by_class), k_max)
        self.move_dx = np.zeros(shape, dtype=np.int64)
        self.move_dy = np.zeros(shape, dtype=np.int64)
        self.move_end = np.zeros(shape, dtype=np.int64)
        self.move_cost = np.zeros(shape, dtype=np.float64)
        self.move_box = np.zeros(shape + (4,), dtype=np.int64)
        self._compiled: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: per class and primitive: (min dx, min dy, max dx, max dy) of its cells and end
        self.extents: list[list[tuple[int, int, int, int]]] = []
        #: per class and mask: the (end offset, end class, base cost, primitive, cell offsets)
        #: of the primitives whose bit is set
        self.moves: list[Any] = []
        for c, prims in enumerate(primitives.by_class):
            bits = self.bits[c]
            entries: list[_Move] = []
            for k, p in enumerate(prims):
                # build_tables' rule: every swept cell free, the end cell inside the grid
                ok = np.empty_like(inside)
                _and_shifted(ok, inside, p.dy * stride + p.dx, first=True)
                for cx, cy in p.cells:
                    _and_shifted(ok, self.free, cy * stride + cx)
                bits |= (ok.view(np.uint8).astype(dtype) << k)
                self.move_dx[c, k], self.move_dy[c, k] = p.dx, p.dy
                self.move_end[c, k], self.move_cost[c, k] = p.end_class, p.cost
                self.move_box[c, k] = _extent(p)
                entries.append((p.dy * stride + p.dx, p.end_class, float(p.cost), p,
                                tuple(cy * stride + cx for cx, cy in p.cells)))
            self.valid.append(bits.tobytes() if dtype == np.uint8 else
                              array.array({np.uint16: "H", np.uint32: "I"}[dtype], bits.tobytes()))
            self.extents.append([_extent(p) for p in prims])
            self.moves.append([tuple(e for k, e in enumerate(entries) if m >> k & 1)
                               for m in range(1 << len(prims))] if len(prims) <= 12 else [])
            if len(prims) > 12:  # too many for a table of masks: decoded bit by bit
                self.moves[-1] = _MaskDecoder(entries)

    def compiled_moves(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The compiled loop's view of the moves, built once: per (class, slot) the end
        offset on the padded grid, and the swept cells' offsets (CSR: pointers, offsets)."""
        if self._compiled is None:
            offsets = self.move_dy * self.stride + self.move_dx
            n_classes, slots = self.move_dx.shape
            ptr, off = [0], []
            for c in range(n_classes):
                prims = self.primitives.by_class[c]
                for k in range(slots):
                    if k < len(prims):
                        off += [cy * self.stride + cx for cx, cy in prims[k].cells]
                    ptr.append(len(off))
            self._compiled = (np.ascontiguousarray(offsets, dtype=np.int64),
                              np.array(ptr, dtype=np.int64), np.array(off, dtype=np.int64))
        return self._compiled

    def index(self, x: int, y: int) -> int:
        return (y + self.pad) * self.stride + x + self.pad

    def valid_bits(self, c: int) -> np.ndarray:
        """The bit masks of class c over the padded cells."""
        bits: np.ndarray = self.bits[c]
        return bits

    def move_mask(self, index: np.ndarray, classes: np.ndarray) -> np.ndarray:
        """bool (states, slots): primitive slot k of each state's class is valid there."""
        bits = self.bits[classes, index].astype(np.int64)
        mask: np.ndarray = ((bits[:, None] >> np.arange(self.move_dx.shape[1])[None, :]) & 1) == 1
        return mask

    def cell(self, index: int) -> tuple[int, int]:
        y, x = divmod(index, self.stride)
        return x - self.pad, y - self.pad

    def successors(self, index: int, c: int) -> list[tuple[int, int, float, MotionPrimitive]]:
        """(cell index, class, cost, primitive) of every primitive valid at (index, c)."""
        out = []
        costs = self.cost_flat
        for off, c2, base, prim, cells in self.moves[c][self.valid[c][index]]:
            if costs is not None:
                base += self.cost_weight * sum(costs[index + o] for o in cells)
            out.append((index + off, c2, base, prim))
        return out


def _and_shifted(ok: np.ndarray, mask: np.ndarray, offset: int, first: bool = False) -> None:
    """``ok[i] &= mask[i + offset]`` in place, False where ``i + offset`` leaves the array
    (a cell of the padded grid whose move would leave it; no copy, unlike ``np.roll``).
    ``first``: ``ok`` is overwritten with the shifted mask instead."""
    n = ok.size
    if abs(offset) >= n:
        ok[:] = False
        return
    if offset >= 0:
        src, dst, rest = mask[offset:], ok[:n - offset], ok[n - offset:]
    else:
        src, dst, rest = mask[:n + offset], ok[-offset:], ok[:-offset]
    if first:
        dst[:] = src
    else:
        np.logical_and(dst, src, out=dst)
    rest[:] = False


def _extent(prim: MotionPrimitive) -> tuple[int, int, int, int]:
    """(min dx, min dy, max dx, max dy) of a primitive's swept cells, end and start."""
    cells = tuple(prim.cells) + ((prim.dx, prim.dy), (0, 0))
    xs, ys = [c[0] for c in cells], [c[1] for c in cells]
    return min(xs), min(ys), max(xs), max(ys)


class _MaskDecoder:
    """The successor entries of a bit mask, for classes with too many primitives for a table."""

    def __init__(self, entries: list[_Move]) -> None:
        self.entries = entries

    def __getitem__(self, mask: int) -> tuple[_Move, ...]:
        return tuple(e for k, e in enumerate(self.entries) if mask >> k & 1)


def cost_per_cell(primitives: PrimitiveSet) -> float:
    """The least cost per cell of displacement of any moving primitive (heuristic scale)."""
    ratios = [p.cost / p.length_cells for p in primitives if p.length_cells > 0]
    return min(ratios) if ratios else 0.0


def euclidean_to_goal(goal_cells: np.ndarray) -> np.ndarray:
    """Distance (cells) from every cell centre to the nearest goal cell centre."""
    from scipy.ndimage import distance_transform_edt
    goal_cells = np.asarray(goal_cells, dtype=bool)
    if not goal_cells.any():
        return np.full(goal_cells.shape, np.inf)
    return np.asarray(distance_transform_edt(~goal_cells), dtype=np.float64)


#: Expansions between two polls of ``should_stop`` and the deadline (a few milliseconds).
STOP_POLL_EXPANSIONS = 200
#: Seconds to free the search's bookkeeping, per state reached (its cost entry, parent
#: and heap tuples): 0.2-0.6 us measured on the shared 2-core machine at load 3-5, with
#: margin. A loaded machine slows freeing as much as searching, and freeing took
#: 4-9 % of the search time so far: the margin is the larger of the two estimates,
#: FREE_S_PER_STATE per state and FREE_SHARE of the search time. A search with a
#: deadline stops that long before it, so that the answer, freed memory included,
#: comes within the deadline.
FREE_S_PER_STATE = 1.2e-6
FREE_SHARE = 0.15


def lattice_astar(occupied: np.ndarray | SuccessorTable, primitives: PrimitiveSet | None,
                  start: Configuration, goal_configs: np.ndarray, *,
                  heuristic: np.ndarray | None = None, cell_cost: np.ndarray | None = None,
                  cost_weight: float = 0.0, max_expansions: int = 5_000_000,
                  should_stop: Callable[[], bool] | None = None,
                  deadline: float | None = None,
                  goal_classes: Sequence[int] | None = None,
                  euclidean_floor: bool = True,
                  engine: LoopEngine | None = None) -> LatticePath:
    """Cheapest primitive sequence from ``start`` into ``goal_configs`` (classes, h, w).

    Parameters
    ----------
    occupied : bool (height, width) or SuccessorTable
        C_obs of the lattice grid, or a table built on it before (reused).
    primitives : PrimitiveSet (None when a table is given)
    goal_configs : bool (classes, height, width), or (height, width) with ``goal_classes``
    heuristic : float (height, width), optional
        A lower bound of the cost-to-go in cells (scaled by the caller); the
        Euclidean distance to the goal is used where it is larger.
    goal_classes : sequence of int, optional
        With (height, width) goal cells: the goal configurations are those cells in
        each of these classes (no (classes, height, width) array to build and scan).
    euclidean_floor : bool
        False: the heuristic is a lower bound everywhere already (e.g. the grid
        cost-to-go's :meth:`~qlattice_planner.mapplan.costtogo.RequestCostToGo.lower_bound`),
        so the Euclidean distance transform of the whole grid is skipped.
    should_stop : callable, optional
        Polled before and after the heuristic is built and every
        :data:`STOP_POLL_EXPANSIONS` expansions (timeouts, cancels): a stop answers
        within a fraction of a second, however large the grid.
    deadline : float, optional
        ``time.perf_counter()`` by which the answer must be back: polled like
        ``should_stop``, counting the time to free what the search holds
        (:data:`FREE_S_PER_STATE`); ``stopped == "deadline"`` then.
    engine : LoopEngine, optional
        The loop to run (default :data:`ENGINE`: compiled when built).
    """
    t0 = time.perf_counter()
    table = occupied if isinstance(occupied, SuccessorTable) else \
        SuccessorTable(occupied, primitives, cell_cost, cost_weight)  # type: ignore[arg-type]
    goal_configs = np.asarray(goal_configs, dtype=bool)
    if goal_classes is not None:
        goal_cells = goal_configs
        gys, gxs = np.nonzero(goal_cells)
        goal_list = [(c, y, x) for c in goal_classes for y, x in zip(gys.tolist(), gxs.tolist())]
    else:
        goal_cells = np.asarray(goal_configs.any(axis=0), dtype=bool)
        goal_list = list(zip(*(a.tolist() for a in np.nonzero(goal_configs))))
    if not goal_list or table.free[table.index(start.x, start.y)] == 0:
        return LatticePath(False, math.inf, time_s=time.perf_counter() - t0)
    early = _stop_reason(should_stop, deadline, 0)
    if early:
        return LatticePath(False, math.inf, stopped=early, time_s=time.perf_counter() - t0)
    ratio = cost_per_cell(table.primitives)
    if heuristic is None:
        lower = euclidean_to_goal(goal_cells)
    else:
        lower = np.where(np.isfinite(heuristic), heuristic, np.inf)
        if euclidean_floor:
            lower = np.maximum(euclidean_to_goal(goal_cells), lower)
    h_pad = np.full((table.height + 2 * table.pad, table.stride), np.inf)
    h_pad[table.pad:table.pad + table.height, table.pad:table.pad + table.width] = lower * ratio
    n_cells = h_pad.size
    early = _stop_reason(should_stop, deadline, 0)
    if early:
        return LatticePath(False, math.inf, stopped=early, time_s=time.perf_counter() - t0)
    if (ENGINE if engine is None else engine) is LoopEngine.COMPILED and _latticesearch is not None:
        return _compiled_search(table, start, goal_list, h_pad.ravel(), max_expansions,
                                should_stop, deadline, t0)
    h_flat = h_pad.ravel().tolist()
    goals = {c * n_cells + table.index(x, y) for c, y, x in goal_list}
    # the open list and the cost dict hold only tuples of numbers (no reference cycles):
    # the cyclic collector's full passes over them are pure pauses, so it rests meanwhile
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _search(table, start, goals, h_flat, n_cells, max_expansions,
                       lambda held, searched_s: _stop_reason(should_stop, deadline, held,
                                                             searched_s), t0)
    finally:
        if collecting:
            gc.enable()


def _compiled_search(table: SuccessorTable, start: Configuration,
                     goal_list: list[tuple[int, int, int]], h_flat: np.ndarray,
                     max_expansions: int, should_stop: Callable[[], bool] | None,
                     deadline: float | None, t0: float) -> LatticePath:
    """:func:`_search` in C (``_latticesearch``): the same loop on the table's arrays."""
    n_cells = h_flat.size
    offsets, cell_ptr, cell_off = table.compiled_moves()
    n_classes, slots = table.move_dx.shape
    goal = np.zeros(n_classes * n_cells, dtype=np.uint8)
    goal[[c * n_cells + table.index(x, y) for c, y, x in goal_list]] = 1
    s0 = start.c * n_cells + table.index(start.x, start.y)
    started = time.perf_counter()

    def stop(held: int) -> str:
        return _stop_reason(should_stop, deadline, held, time.perf_counter() - started)

    found, cost, expansions, stopped, chain = _latticesearch.search(
        table.bits, table.bits.itemsize, n_classes, n_cells, slots, offsets, table.move_end,
        table.move_cost, cell_ptr, cell_off, table.cost_flat_array, table.cost_weight,
        h_flat, goal, s0, max_expansions, stop, STOP_POLL_EXPANSIONS)
    if found < 0:
        return LatticePath(False, math.inf, expansions=expansions, stopped=stopped,
                           time_s=time.perf_counter() - t0)

    def conf(state: int) -> Configuration:
        c, i = divmod(state, n_cells)
        x, y = table.cell(i)
        return Configuration(x, y, c)

    by_class = table.primitives.by_class
    steps = [(conf(prev), by_class[prev // n_cells][slot]) for prev, slot in reversed(chain)]
    return LatticePath(True, cost, steps, conf(found), expansions,
                       time_s=time.perf_counter() - t0)


def _stop_reason(should_stop: Callable[[], bool] | None, deadline: float | None,
                 held: int, searched_s: float = 0.0) -> str:
    """Why to stop now ("" to go on), holding ``held`` states after ``searched_s`` of
    search (the time to free them counts, :data:`FREE_S_PER_STATE`)."""
    if should_stop is not None and should_stop():
        return "should_stop"
    if deadline is not None:
        freeing = max(held * FREE_S_PER_STATE, FREE_SHARE * searched_s)
        if time.perf_counter() + freeing > deadline:
            return "deadline"
    return ""


def _search(table: SuccessorTable, start: Configuration, goals: set[int], h_flat: list[float],
            n_cells: int, max_expansions: int, stop: Callable[[int, float], str],
            t0: float) -> LatticePath:
    started = time.perf_counter()
    s0 = start.c * n_cells + table.index(start.x, start.y)
    best = {s0: 0.0}
    parent: dict[int, tuple[int, MotionPrimitive]] = {}
    heap = [(h_flat[s0 % n_cells], 0.0, s0)]
    valid, moves, costs, weight = table.valid, table.moves, table.cost_flat, table.cost_weight
    push, pop = heapq.heappush, heapq.heappop
    expansions = 0
    stopped = ""
    while heap:
        _, neg_g, s = pop(heap)
        g = -neg_g
        if g > best[s] + 1e-12:  # a stale entry: s was reached cheaper since
            continue
        if s in goals:
            return _unwind(table, s, parent, g, expansions, n_cells, t0)
        expansions += 1
        if expansions > max_expansions:
            stopped = "max_expansions"
            break
        if expansions % STOP_POLL_EXPANSIONS == 0:
            stopped = stop(len(best), time.perf_counter() - started)
            if stopped:
                break
        c, i = divmod(s, n_cells)
        for off, c2, cost, prim, cells in moves[c][valid[c][i]]:
            if costs is not None:
                cost += weight * sum(costs[i + o] for o in cells)
            j = i + off
            t = c2 * n_cells + j
            ng = g + cost
            if ng < best.get(t, math.inf) - 1e-12:
                best[t] = ng
                parent[t] = (s, prim)
                push(heap, (ng + h_flat[j], -ng, t))
    return LatticePath(False, math.inf, expansions=expansions, stopped=stopped,
                       time_s=time.perf_counter() - t0)


def _unwind(table: SuccessorTable, s: int, parent: dict[int, tuple[int, MotionPrimitive]],
            cost: float, expansions: int, n_cells: int, t0: float) -> LatticePath:
    def conf(state: int) -> Configuration:
        c, i = divmod(state, n_cells)
        x, y = table.cell(i)
        return Configuration(x, y, c)

    steps = []
    end = conf(s)
    while s in parent:
        prev, prim = parent[s]
        steps.append((conf(prev), prim))
        s = prev
    steps.reverse()
    return LatticePath(True, cost, steps, end, expansions, time_s=time.perf_counter() - t0)
