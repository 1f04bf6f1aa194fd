"""Properties of whole-map planning against independent references (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qlattice_planner.classical.lattice_astar import lattice_astar
from qlattice_planner.lattice import (
    Configuration,
    Lattice,
    PrimitiveSet,
    build_tables,
    make_primitive,
    polyline_cells,
)
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.goals import goal_region
from qlattice_planner.maps import map_to_occupied
from qlattice_planner.maps.model import MapData
from qlattice_planner.maps.moving import Footprint, MetricObstacle
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import ErrorCode

HEADINGS = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2)


def four_heading_diff() -> PrimitiveSet:
    """Headings +x, +y, -x, -y: one cell forward, a turn in place either way (cost 1)."""
    fwd = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    by_class = []
    for c, (dx, dy) in enumerate(fwd):
        left, right = (c + 1) % 4, (c - 1) % 4
        by_class.append((make_primitive(dx, dy, c, c),
                         make_primitive(0, 0, c, left, (), 1.0, [(0.0, 0.0, HEADINGS[left])]),
                         make_primitive(0, 0, c, right, (), 1.0, [(0.0, 0.0, HEADINGS[right])])))
    return PrimitiveSet(tuple(f"h{i}" for i in range(4)), tuple(by_class),
                        class_headings_rad=HEADINGS)


@st.composite
def problems(draw):
    w, h = draw(st.integers(6, 12)), draw(st.integers(6, 12))
    cells = draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))
    density = draw(st.sampled_from([0.0, 0.15, 0.3]))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    occ = (rng.random((h, w)) < density) & np.array(cells).reshape(h, w)
    free = np.argwhere(~occ)
    if len(free) < 2:
        occ[:] = False
        free = np.argwhere(~occ)
    i, j = draw(st.integers(0, len(free) - 1)), draw(st.integers(0, len(free) - 1))
    start = (int(free[i][1]), int(free[i][0]), draw(st.sampled_from(HEADINGS)))
    goal_yaw = draw(st.none() | st.sampled_from(HEADINGS))
    goal = (int(free[j][1]), int(free[j][0]), goal_yaw)
    return occ, start, goal, draw(st.integers(0, 1000))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_planner_reaches_whenever_lattice_astar_does_and_is_never_cheaper(problem):
    occ, start, goal, seed = problem
    prims = four_heading_diff()
    grid = map_to_occupied(MapData(np.where(occ, 100, 0).astype(np.int8), 1.0), 1.0)
    s = Pose2D(start[0] + 0.5, start[1] + 0.5, start[2])
    g = Pose2D(goal[0] + 0.5, goal[1] + 0.5, goal[2])
    options = MapPlanOptions(prims, depth=3, goal_tolerance_m=0.0, max_segments=300,
                             config=PlannerConfig(backend="ideal", policy="bbht", shots=4,
                                                  seed=seed))
    result = plan_on_map(grid, s, g, options)
    region = goal_region(grid, prims, g, 0.0, 0.0)
    best = lattice_astar(grid.occupied, prims,
                         Configuration(start[0], start[1], prims.nearest_heading_class(start[2])),
                         region.configurations(4))
    if best.found:
        assert result.code is ErrorCode.NONE and result.reached, result.message
        cost = sum(seg.cost for seg in result.segments)
        assert cost >= best.cost - 1e-9
        last = result.path[-1]
        assert math.floor(last[0]) == goal[0] and math.floor(last[1]) == goal[1]
    else:
        assert not result.reached


@given(st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), min_size=1, max_size=5))
def test_polyline_cells_cover_every_point_of_the_polyline(points):
    pts = [(0.0, 0.0)] + points
    cells = set(polyline_cells(pts)) | {(0, 0)}
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        for k in range(41):
            x, y = ax + (bx - ax) * k / 40, ay + (by - ay) * k / 40
            # the cell holding the point (either one on an exact boundary)
            assert (math.floor(x + 0.5), math.floor(y + 0.5)) in cells


def test_cost_weight_adds_the_swept_cells_costs():
    prims = PrimitiveSet(("default",), ((make_primitive(2, 1, 0, 0),
                                         make_primitive(0, 1, 0, 0)),))
    lat = Lattice(5, 4)
    occupied = np.zeros((4, 5), dtype=bool)
    cell_cost = np.arange(20, dtype=float).reshape(4, 5) / 20.0
    plain = build_tables(lat, prims, occupied)
    weighted = build_tables(lat, prims, occupied, cell_cost, 2.5)
    assert np.array_equal(plain.valid, weighted.valid)
    for code, prim in enumerate(prims.by_class[0], start=1):
        for s in np.flatnonzero(plain.valid[code]):
            x, y = s % 5, s // 5
            swept = sum(cell_cost[y + cy, x + cx] for cx, cy in prim.cells)
            assert weighted.cost[code, s] == pytest.approx(prim.cost + 2.5 * swept)


def test_costmap_values_below_the_threshold_become_cell_costs():
    occ = np.zeros((4, 6), dtype=np.int8)
    occ[1, 2] = 40
    occ[3, 5] = 100
    grid = map_to_occupied(MapData(occ, 0.5), 1.0, occupied_threshold=65)
    assert grid.cell_cost is not None and grid.cell_cost.shape == (2, 3)
    assert grid.cell_cost[0, 1] == pytest.approx(40 / 64)
    assert grid.occupied[1, 2] and grid.cell_cost[1, 0] == 0.0
    trinary = map_to_occupied(MapData(np.where(occ > 50, 100, 0).astype(np.int8), 0.5), 1.0)
    assert trinary.cell_cost is None


def _repeats(path) -> list[int]:
    """Indices i where pose i + 1 equals pose i (position and yaw)."""
    return [i for i, (a, b) in enumerate(zip(path, path[1:]))
            if math.hypot(a[0] - b[0], a[1] - b[1]) < 1e-9
            and abs(math.remainder(a[2] - b[2], 2 * math.pi)) < 1e-9]


def _check_path_shape(result, step_s: float) -> None:
    """No consecutive duplicate poses but for waits (the later one stamped at a step's end),
    one time per pose, strictly increasing but in a plan of no step."""
    times = result.path_times_s
    assert len(times) == len(result.path) and times[0] == 0.0
    repeats = _repeats(result.path)
    if not result.moving_obstacles:
        assert repeats == [], repeats
    for i in repeats:
        k = times[i + 1] / step_s
        assert abs(k - round(k)) < 1e-9, (i, times[i], times[i + 1])
    if result.path_steps:
        assert all(b > a for a, b in zip(times, times[1:])), times


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems(), st.floats(0.05, 0.95), st.floats(0.05, 0.95), st.booleans(), st.booleans(),
       st.booleans())
def test_paths_repeat_a_pose_only_for_a_wait_with_increasing_stamps(problem, fx, fy, smooth,
                                                                    astar, moving):
    """Static plans have no consecutive duplicate poses; timed plans (moving obstacles)
    repeat one only for a wait; stamps increase strictly (issue 23.10). The start pose lies
    anywhere in its cell, not only at its centre."""
    occ, start, goal, seed = problem
    prims = four_heading_diff()
    grid = map_to_occupied(MapData(np.where(occ, 100, 0).astype(np.int8), 1.0), 1.0)
    s = Pose2D(start[0] + fx, start[1] + fy, start[2])
    g = Pose2D(goal[0] + 0.5, goal[1] + 0.5, goal[2])
    far = MetricObstacle("far", Footprint.disc(0.3), np.array([[0.5, 0.5, 0.0]]),
                         velocity_mps=(0.0, 0.0))
    blocked = bool(occ[0, 0]) or (start[0], start[1]) == (0, 0) or (goal[0], goal[1]) == (0, 0)
    obstacles = (far,) if moving and not blocked else ()
    options = MapPlanOptions(prims, depth=3, goal_tolerance_m=0.0, max_segments=300,
                             smooth=smooth, moving_obstacles=obstacles, step_duration_s=0.5,
                             config=PlannerConfig(backend="ideal", policy="bbht", shots=4,
                                                  seed=seed))
    result = (plan_astar_on_map if astar else plan_on_map)(grid, s, g, options)
    _check_path_shape(result, 0.5)
