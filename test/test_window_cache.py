"""Planning windows kept by content (issue 23.6): the same window again is the same grid
object, so the per-grid caches (successor table) hit; a window is always equal to the
one :func:`window` cuts afresh, whatever was kept (checked cell by cell)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.mapplan import Pose2D
from qlattice_planner.mapplan.motions import successor_table
from qlattice_planner.maps.lattice_builder import LatticeGrid, window
from qlattice_planner.params import config_dir, default
from qlattice_planner.scenario import load_primitive_file
from qlattice_planner.server.job import planning_window
from qlattice_planner.server.windows import WINDOWS, WindowCache


def _grid(seed: int, size: int = 120, costs: bool = True) -> LatticeGrid:
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < 0.1
    cost = rng.random((size, size)) if costs else None
    return LatticeGrid(occ, 0.1, (1.5, -2.0), "map", (size, size), cost)


def _same(a: tuple[LatticeGrid, tuple[int, int]], b: tuple[LatticeGrid, tuple[int, int]]) -> bool:
    (ga, oa), (gb, ob) = a, b
    costs_equal = (ga.cell_cost is None and gb.cell_cost is None) or (
        ga.cell_cost is not None and gb.cell_cost is not None
        and np.array_equal(ga.cell_cost, gb.cell_cost))
    return (oa == ob and ga == gb and np.array_equal(ga.occupied, gb.occupied) and costs_equal)


def test_the_same_window_again_is_the_same_grid_and_its_successor_table_is_reused():
    WINDOWS.clear()
    grid = _grid(1)
    start, goal = Pose2D(3.05, 2.05), Pose2D(5.05, 1.05)
    first = planning_window(grid, start, goal, 10)
    again = planning_window(grid, start, goal, 10)
    assert first is not None and again is not None
    assert again[0] is first[0]
    prims = load_primitive_file(config_dir() / default("primitives_file"))
    assert successor_table(again[0], prims) is successor_table(first[0], prims)
    # a parent of equal content (a new map message with the same cells) shares it
    copy = LatticeGrid(grid.occupied.copy(), 0.1, (1.5, -2.0), "map", (120, 120),
                       None if grid.cell_cost is None else grid.cell_cost.copy())
    assert planning_window(copy, start, goal, 10)[0] is first[0]


def test_a_changed_map_or_placement_gets_its_own_window():
    WINDOWS.clear()
    grid = _grid(2)
    start, goal = Pose2D(3.05, 2.05), Pose2D(5.05, 1.05)
    first = planning_window(grid, start, goal, 10)
    occ = grid.occupied.copy()
    occ[40, 40] = not occ[40, 40]
    changed = LatticeGrid(occ, 0.1, (1.5, -2.0), "map", (120, 120), grid.cell_cost)
    other = planning_window(changed, start, goal, 10)
    assert other[0] is not first[0]
    a, b = changed.world_to_cell(start.x_m, start.y_m), changed.world_to_cell(goal.x_m, goal.y_m)
    w, h = abs(a[0] - b[0]) + 21, abs(a[1] - b[1]) + 21
    assert _same(other, window(changed, [a, b], w, h))
    moved = planning_window(grid, Pose2D(3.15, 2.05), goal, 10)
    assert moved[0] is not first[0]


def test_the_cache_is_bounded_and_counts():
    cache = WindowCache(size=2)
    grid = _grid(3)
    cuts = []

    def cut(k):
        def make():
            cuts.append(k)
            return window(grid, [(10 + k, 10)], 20, 20)
        return make

    a = cache.window(grid, (k := 0,), cut(k))
    cache.window(grid, (1,), cut(1))
    assert cache.window(grid, (0,), cut(0)) is a
    cache.window(grid, (2,), cut(2))        # evicts (1,), the least recently used
    cache.window(grid, (1,), cut(1))        # cut again
    assert cuts == [0, 1, 2, 1]
    assert (cache.hits, cache.misses) == (1, 4)
    assert len(cache._windows) == 2


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.tuples(st.integers(0, 59), st.integers(0, 59),
                                                     st.integers(0, 59), st.integers(0, 59),
                                                     st.integers(1, 30)),
                                           min_size=1, max_size=8),
       st.booleans())
def test_kept_windows_equal_fresh_cuts(seed, requests, costs):
    """Whatever sequence of requests (repeats included), each window is cell for cell the
    one cut afresh from the grid."""
    WINDOWS.clear()
    grid = _grid(seed, 60, costs)
    for ax, ay, bx, by, margin in requests:
        start = Pose2D(1.5 + (ax + 0.5) * 0.1, -2.0 + (ay + 0.5) * 0.1)
        goal = Pose2D(1.5 + (bx + 0.5) * 0.1, -2.0 + (by + 0.5) * 0.1)
        got = planning_window(grid, start, goal, margin)
        a, b = grid.world_to_cell(start.x_m, start.y_m), grid.world_to_cell(goal.x_m, goal.y_m)
        w = min(abs(a[0] - b[0]) + 1 + 2 * margin, grid.width)
        h = min(abs(a[1] - b[1]) + 1 + 2 * margin, grid.height)
        if w >= grid.width and h >= grid.height:
            assert got is None
            continue
        assert got is not None and _same(got, window(grid, [a, b], w, h))
