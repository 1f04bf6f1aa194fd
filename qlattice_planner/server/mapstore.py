"""The current map and its lattice grid, built off the caller's thread.

Every map (and every change of the parameters that shape its lattice) gets a
new version. Building the grid (threshold, inflation, downsampling: 0.1 s on
a 3000x2248 map) runs on the store's own thread, so a node's executor never
waits for it; requests ask for the grid of the version they were made on. :attr:`MapStore.gate`
is held while a new version is made; the dispatcher holds it while it checks that
a result's map version is still current and reports it, so no map slips in
between.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from ..maps.lattice_builder import LatticeGrid, lattice_grid
from ..maps.map_server import MapError
from ..maps.model import MapData

#: Seconds between two checks of a waiting request's ``abort()`` (cancel, supersede, drain).
ABORT_POLL_S = 0.01


@dataclass(frozen=True)
class GridParameters:
    """What shapes the lattice grid of a map."""

    lattice_resolution_m: float   # at least the map resolution is used
    occupied_threshold: int
    allow_unknown: bool
    robot_radius_m: float
    map_type: str = "auto"        # occupancy | costmap | auto (maps.lattice_grid)


@dataclass(frozen=True)
class MapState:
    """One map version: the map, its grid (None while building or when invalid), why not.

    ``source`` converts a received message into the map on the store's thread (the map is
    None until then): a request that arrives meanwhile waits for this version."""

    version: int
    map_data: MapData | None
    params: GridParameters | None
    grid: LatticeGrid | None = None
    error: str | None = None
    build_time_s: float = 0.0
    source: Callable[[], MapData] | None = None

    @property
    def ready(self) -> bool:
        return self.grid is not None or self.error is not None


def build_grid(map_data: MapData, params: GridParameters) -> LatticeGrid:
    """The lattice grid of a map; MapError when the parameters do not fit it."""
    res = max(params.lattice_resolution_m, map_data.resolution_m)
    return lattice_grid(map_data, res, params.occupied_threshold, params.allow_unknown,
                        params.robot_radius_m, params.map_type)[0]


class MapStore:
    """Holds the latest map version; builds grids on a background thread.

    ``on_built(state)`` is called on that thread after each build (or failure).
    """

    def __init__(self, on_built: Callable[[MapState], None] | None = None) -> None:
        self._on_built = on_built
        self.gate = threading.RLock()
        self._cond = threading.Condition()
        self._state = MapState(0, None, None, error="no map received yet")
        self._todo: MapState | None = None
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name="qlattice-map-builder", daemon=True)
        self._thread.start()

    def current(self) -> MapState:
        with self._cond:
            return self._state

    def set_map(self, map_data: MapData | Callable[[], MapData] | None, params: GridParameters,
                error: str | None = None) -> int:
        """A new map (or a rejected one, with ``error``); returns its version. A callable
        makes the map on the store's thread (MapError: rejected with its message)."""
        source = map_data if callable(map_data) else None
        data = None if callable(map_data) else map_data
        with self.gate, self._cond:
            version = self._state.version + 1
            state = MapState(version, data, params, error=error, source=source)
            self._state = state
            self._todo = None if error is not None else state
            self._cond.notify_all()
        if error is not None and self._on_built is not None:
            self._on_built(state)
        return version

    def set_params(self, params: GridParameters) -> int | None:
        """Rebuild the current map with other grid parameters; its new version (None: no map)."""
        with self._cond:
            state = self._state
            map_data = state.map_data if state.map_data is not None else state.source
            if map_data is None or state.params == params:
                return None
        return self.set_map(map_data, params)

    def wait(self, version: int, deadline: float | None,
             abort: Callable[[], bool] = lambda: False) -> MapState:
        """The state once ``version`` is built (or superseded, or the deadline passed, or
        ``abort()`` turned true: polled every :data:`ABORT_POLL_S`)."""
        with self._cond:
            while True:
                state = self._state
                if state.version != version or state.ready or abort():
                    return state
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return state
                self._cond.wait(ABORT_POLL_S if left is None else min(left, ABORT_POLL_S))

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._todo is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                todo, self._todo = self._todo, None
            assert todo is not None  # the wait above ends with one unless stopping
            t0 = time.perf_counter()
            map_data = todo.map_data
            try:
                # set_map schedules a build only for a map without an error
                assert todo.params is not None
                if map_data is None:
                    assert todo.source is not None
                    map_data = todo.source()
                grid, error = build_grid(map_data, todo.params), None
            except MapError as exc:
                grid, error = None, str(exc)
            except Exception as exc:  # never dies on a map
                grid, error = None, f"internal error while building the lattice: {exc!r}"
            built = MapState(todo.version, map_data, todo.params, grid, error,
                             time.perf_counter() - t0)
            with self._cond:
                if self._state.version == todo.version:
                    self._state = built
                self._cond.notify_all()
            version = todo.version
            del todo  # no malloc_trim here: it stalls every thread's malloc (100 ms timer
            #           lateness measured); the node's pinned mmap threshold returns big arrays
            if self._on_built is not None and self.current().version == version:
                self._on_built(built)
