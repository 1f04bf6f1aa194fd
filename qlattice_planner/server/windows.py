"""Planning windows kept by their content, so that per-grid caches hit again.

On a big map a leg is planned on a window of the lattice grid around its start and
goal (:func:`.job.planning_window`). Each window is a new :class:`LatticeGrid` (a copy
of its cells), and what is built once per grid (the successor table, the cost graphs,
the lattice A*'s per-map work) is kept by the identity of the grid's arrays: a new
object for the same window misses all of it and builds it again. A request for the
same start and goal boxes (a robot re-planning while it waits, a client re-sending a
goal) asks for the same window again.

:class:`WindowCache` returns the grid it made before for a window of the same content:
the key is a digest of the parent grid's cells and cell costs (computed once per parent
grid, kept by its identity while it lives) with the window's placement (its cells of
interest and size), so two parents with
equal content share their windows, and a changed map (a new grid of other content)
never reuses an old window. It keeps the last :data:`WINDOW_CACHE_SIZE` windows; the
caches of a window dropped from it go with its arrays (they are weakly keyed).
"""

from __future__ import annotations

import hashlib
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from ..maps.lattice_builder import LatticeGrid

#: Windows kept (each holds its cells and, while kept, the per-grid caches built on it).
WINDOW_CACHE_SIZE = 2


def grid_digest(grid: LatticeGrid) -> bytes:
    """A digest of everything a window of ``grid`` is cut from: its cells, cell costs,
    resolution, origin, frame and source size."""
    h = hashlib.blake2b(digest_size=20)
    meta = (grid.width, grid.height, grid.lattice_resolution_m, tuple(grid.origin_xy_m),
            grid.frame_id, tuple(grid.source_size), grid.cell_cost is not None)
    h.update(repr(meta).encode())
    h.update(np.packbits(np.ascontiguousarray(grid.occupied)).tobytes())
    if grid.cell_cost is not None:
        h.update(np.ascontiguousarray(grid.cell_cost, dtype=np.float64).tobytes())
    return h.digest()


class WindowCache:
    """The last windows cut, keyed by their parent's content digest and their placement."""

    def __init__(self, size: int = WINDOW_CACHE_SIZE) -> None:
        self.size = size
        self._windows: OrderedDict[tuple[bytes, tuple[int, ...]],
                                   tuple[LatticeGrid, tuple[int, int]]] = OrderedDict()
        #: parent grid digests by the identity of the parent's cell array (weakly held)
        self._digests: dict[int, tuple[weakref.ref[np.ndarray], bytes]] = {}
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def digest(self, grid: LatticeGrid) -> bytes:
        """:func:`grid_digest` of a parent grid, computed once while it lives."""
        held = self._digests.get(id(grid.occupied))
        if held is not None and held[0]() is grid.occupied:
            return held[1]
        digest = grid_digest(grid)
        self._digests[id(grid.occupied)] = (weakref.ref(grid.occupied), digest)
        weakref.finalize(grid.occupied, self._digests.pop, id(grid.occupied), None)
        return digest

    def window(self, grid: LatticeGrid, placement: tuple[int, ...],
               cut: Callable[[], tuple[LatticeGrid, tuple[int, int]]]
               ) -> tuple[LatticeGrid, tuple[int, int]]:
        """The window of ``grid`` that ``cut()`` makes, ``placement`` (the integers that,
        with the parent, decide the window: its cells of interest and size) naming it: the
        one made before for the same content, else ``cut()``'s."""
        key = (self.digest(grid), tuple(int(v) for v in placement))
        with self._lock:
            hit = self._windows.get(key)
            if hit is not None:
                self._windows.move_to_end(key)
                self.hits += 1
                return hit
        made = cut()
        with self._lock:
            self.misses += 1
            self._windows[key] = made
            while len(self._windows) > self.size:
                self._windows.popitem(last=False)
        return made

    def clear(self) -> None:
        with self._lock:
            self._windows.clear()


#: The planning process's windows (:func:`.job.planning_window`).
WINDOWS = WindowCache()

__all__ = ["WINDOWS", "WINDOW_CACHE_SIZE", "WindowCache", "grid_digest"]
