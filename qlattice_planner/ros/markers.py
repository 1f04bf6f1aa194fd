"""The node's lattice markers: built once per map version, the trajectory added per plan.

Big maps get no per-cell markers beyond :data:`~.conversions.MAX_POINT_MARKERS`
points (RViz shows the map itself), so a 25-million-cell map costs no Python
objects here; the cache holds the current version only.
"""

from __future__ import annotations

from rclpy.time import Time
from visualization_msgs.msg import Marker, MarkerArray

from ..server.mapstore import MapState
from .conversions import lattice_markers, with_trajectory


class MapMarkers:
    """(map version, its lattice markers, lattice resolution) of the current map."""

    def __init__(self) -> None:
        self._cached: tuple[int, MarkerArray, float] | None = None

    def clear(self) -> None:
        self._cached = None

    def on_map(self, state: MapState, node, frame: str, pub) -> None:
        """On the map thread: log the map, publish its markers (or clear them for a bad map)."""
        log = node.get_logger()
        stamp: Time = node.get_clock().now()
        if state.grid is None:
            log.error(f"invalid map: {state.error}; goals fail with INVALID_MAP until a valid "
                      "map arrives")
            clear = Marker(action=Marker.DELETEALL)
            clear.header.frame_id = frame
            clear.header.stamp = stamp.to_msg()
            self._cached = None
            node._publish(pub, MarkerArray(markers=[clear]))
            return
        grid, m = state.grid, state.map_data
        assert m is not None  # a grid is only ever built from a map
        log.info(f"map {m.width}x{m.height} @ {m.resolution_m:g} m -> lattice {grid.width}x"
                 f"{grid.height} @ {grid.lattice_resolution_m:g} m, {int(grid.occupied.sum())} "
                 f"occupied cells, in {1e3 * state.build_time_s:.1f} ms (version {state.version})")
        self._cached = None  # the old version's markers go before the new ones are built
        markers = lattice_markers(grid, frame, stamp.nanoseconds)
        self._cached = (state.version, markers, grid.lattice_resolution_m)
        node._publish(pub, markers)

    def on_path(self, version: int, path, maps, frame: str, stamp_ns: int, pub, node) -> None:
        cached = self._cached
        if cached is not None and cached[0] == version:
            node._publish(pub, with_trajectory(cached[1], path, cached[2]))
            return
        state = maps.current() if maps is not None else None  # markers not built yet
        if state is not None and state.grid is not None and state.version == version:
            node._publish(pub, lattice_markers(state.grid, frame, stamp_ns, path=path))
