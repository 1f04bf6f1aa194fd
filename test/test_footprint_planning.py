"""Footprint polygons in the map planners, against independent checkers.

- the swept cells of a placed polygon (:func:`qlattice_planner.maps.swept.polygon_cells`)
  against brute force: every cell holding a point of the polygon (sampled densely on its
  edges and inside) is among them, and for an axis-aligned rectangle they are exactly the
  cells whose squares, grown by Nav2's half-cell outline margin, meet it (interval
  arithmetic); a cell blocked for the grid estimate has no free heading;
- whole plans of both planners (LatticeAStar and the Grover segments) against the costmap's
  own IsPathValid footprint check (``qlattice_planner.costmap.check_path``: map cells, centres
  inside the polygon plus the outline's Bresenham cells, separate code): a rectangle passes a
  gap a disc of its circumradius cannot, and on random maps no planned pose's footprint
  touches a lethal cell;
- the disc (``robot_radius``) stays the grid's inflation, the primitives untouched;
- smoothing with a polygon keeps every smoothed point farther than the circumscribed radius
  from every occupied cell (brute-force distances).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from qlattice_planner.cli.map_plan import default_options
from qlattice_planner.costmap import CostmapSettings, build_costmap, check_path, footprint_from_string
from qlattice_planner.mapplan import Pose2D, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.smoother import smooth_path
from qlattice_planner.maps import lattice_grid
from qlattice_planner.maps.model import MapData
from qlattice_planner.maps.swept import (
    centre_blocked,
    footprint_primitives,
    inscribed_radius_m,
    placed_polygon,
    polygon_cells,
)
from qlattice_planner.planning import PlannerConfig

RES = 0.05
RECT = ((0.3, 0.15), (0.3, -0.15), (-0.3, -0.15), (-0.3, 0.15))
RECT_TEXT = "[[0.3, 0.15], [0.3, -0.15], [-0.3, -0.15], [-0.3, 0.15]]"
CIRCUMRADIUS_M = math.hypot(0.3, 0.15)


def _options(**changes):
    return replace(default_options(config=PlannerConfig(seed=1)), **changes)


def _brute_cells(poly: np.ndarray, per_unit: int = 40) -> set[tuple[int, int]]:
    """Cells holding a point of the polygon: points on its edges every 1/per_unit cell and
    a grid of points inside it (even-odd by a ray cast written here)."""
    pts = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        k = max(1, int(math.ceil(np.hypot(*(b - a)) * per_unit)))
        pts += [a + (b - a) * t / k for t in range(k + 1)]
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    for x in np.arange(lo[0], hi[0], 1 / per_unit):
        for y in np.arange(lo[1], hi[1], 1 / per_unit):
            inside = False
            for i in range(n):
                (ax, ay), (bx, by) = poly[i], poly[(i + 1) % n]
                if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                    inside = not inside
            if inside:
                pts.append(np.array([x, y]))
    out = set()
    for p in pts:   # a point on a square's border belongs to both squares
        for i in {math.floor(p[0] + 0.5), math.ceil(p[0] - 0.5)}:
            for j in {math.floor(p[1] + 0.5), math.ceil(p[1] - 0.5)}:
                out.add((int(i), int(j)))
    return out


coords = st.floats(-4.0, 4.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(coords, coords), min_size=3, max_size=6))
def test_polygon_cells_hold_every_point_of_the_polygon(points):
    poly = np.array(points)
    assert _brute_cells(poly) <= polygon_cells(poly)


@settings(max_examples=60, deadline=None)
@given(coords, coords, st.floats(0.05, 3.0), st.floats(0.05, 3.0))
def test_polygon_cells_of_a_rectangle_are_the_grown_squares_it_meets(x0, y0, w, h):
    poly = np.array([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)])

    def meets(lo: float, hi: float) -> set[int]:  # squares [i - 1, i + 1] meeting [lo, hi]
        return set(range(math.ceil(lo - 1.0 - 1e-9), math.floor(hi + 1.0 + 1e-9) + 1))

    expected = {(i, j) for i in meets(x0, x0 + w) for j in meets(y0, y0 + h)}
    assert polygon_cells(poly) == expected


def test_footprint_primitives_hold_the_footprint_at_every_pose_and_keep_the_rest():
    prims = default_options().primitives
    wide = footprint_primitives(prims, RECT, RES)
    for p, q in zip(prims, wide):
        assert (q.dx, q.dy, q.start_class, q.end_class, q.cost, q.poses) == \
            (p.dx, p.dy, p.start_class, p.end_class, p.cost, p.poses)
        if p.is_null:
            assert q == p
            continue
        cells = set(q.cells) | {(0, 0)}
        assert set(p.cells) <= cells
        for pose in p.poses:
            assert polygon_cells(placed_polygon(RECT, pose, RES)) <= cells
        start = (0.0, 0.0, prims.class_headings_rad[p.start_class])
        assert polygon_cells(placed_polygon(RECT, start, RES)) <= cells


def test_inscribed_radius_is_the_centre_s_distance_to_the_nearest_edge():
    assert inscribed_radius_m(RECT) == pytest.approx(0.15)
    assert inscribed_radius_m(((1.0, 1.0), (2.0, 1.0), (2.0, 2.0))) == 0.0  # centre outside


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 4.0), st.floats(-math.pi, math.pi))
def test_a_centre_blocked_cell_has_no_free_heading(seed, radius_cells, yaw):
    """Brute force: blocked exactly where the centre is closer than the radius to an occupied
    square; there a polygon holding that disc overlaps an occupied cell at any yaw."""
    rng = np.random.default_rng(seed)
    occ = rng.random((9, 11)) < 0.1
    blocked = centre_blocked(occ, radius_cells)
    oy, ox = np.nonzero(occ)
    for y in range(9):
        for x in range(11):
            gaps = np.hypot(np.maximum(np.abs(ox - x) - 0.5, 0), np.maximum(np.abs(oy - y) - 0.5, 0))
            assert blocked[y, x] == (occ[y, x] or bool((gaps < radius_cells - 1e-9).any()))
    # a square of half side = the radius holds the disc
    r = radius_cells * RES
    square = ((r, r), (r, -r), (-r, -r), (-r, r))
    for y, x in zip(*np.nonzero(blocked)):
        cells = polygon_cells(placed_polygon(square, (float(x), float(y), yaw), RES))
        assert any(0 <= i < 11 and 0 <= j < 9 and occ[j, i] for i, j in cells)


def test_the_disc_keeps_the_primitives_and_the_polygon_its_radius():
    disc = _options(robot_radius_m=0.2)
    assert disc.primitives_on(RES) is disc.primitives
    assert disc.vehicle_radius_m == 0.2 and disc.footprint_clearance_m == 0.0
    rect = _options(footprint_m=RECT)
    assert rect.vehicle_radius_m == pytest.approx(CIRCUMRADIUS_M)
    assert rect.footprint_clearance_m == pytest.approx(CIRCUMRADIUS_M)
    assert rect.primitives_on(RES) is footprint_primitives(rect.primitives, RECT, RES)


@pytest.mark.parametrize("bad", [((0.0, 0.0), (1.0, 0.0)), ((0.0, 0.0), (1.0, math.nan), (0.0, 1.0))])
def test_a_bad_footprint_is_refused_in_one_line(bad):
    with pytest.raises(ValueError, match="footprint") as err:
        _options(footprint_m=bad)
    assert "\n" not in str(err.value)


def _gap_map() -> MapData:
    """5 x 3 m, a wall across at x 2.4..2.65 m with one 0.5 m gap (y 1.25..1.75 m)."""
    occ = np.zeros((60, 100), dtype=np.int8)
    occ[:, 48:53] = 100
    occ[25:35, 48:53] = 0
    occ[0, :] = occ[-1, :] = 100
    return MapData(occupancy=occ, resolution_m=RES, origin_xy_m=(0.0, 0.0))


def _checker(data: MapData):
    fp = footprint_from_string(RECT_TEXT)
    cm = build_costmap(data, CostmapSettings(fp, plugins=("static_layer",)))
    return lambda path: check_path(cm, [tuple(p) for p in path], fp, False)


@pytest.mark.parametrize("planner", [plan_astar_on_map, plan_on_map])
def test_a_rectangle_passes_a_gap_its_circumradius_disc_cannot(planner):
    data = _gap_map()
    start, goal = Pose2D(1.025, 1.525, 0.0), Pose2D(4.025, 1.525, 0.0)
    disc_grid, _ = lattice_grid(data, RES, robot_radius_m=CIRCUMRADIUS_M)
    disc = planner(disc_grid, start, goal, _options(robot_radius_m=CIRCUMRADIUS_M))
    assert not disc.reached
    grid, _ = lattice_grid(data, RES, robot_radius_m=0.0)
    for smooth in (False, True):
        rect = planner(grid, start, goal, _options(footprint_m=RECT, robot_radius_m=0.0,
                                                   smooth=smooth))
        assert rect.reached, rect.message
        crossing = [p for p in rect.path if 2.4 <= p[0] <= 2.65]
        assert crossing and all(1.25 < p[1] < 1.75 for p in crossing)
        validity = _checker(data)(rect.path)
        assert validity.is_valid, validity.reason


def _random_map(seed: int) -> MapData:
    rng = np.random.default_rng(seed)
    occ = np.zeros((50, 70), dtype=np.int8)
    for _ in range(int(rng.integers(3, 9))):
        x, y = int(rng.integers(0, 66)), int(rng.integers(0, 46))
        occ[y:y + int(rng.integers(2, 14)), x:x + int(rng.integers(2, 14))] = 100
    return MapData(occupancy=occ, resolution_m=RES, origin_xy_m=(0.0, 0.0))


def _random_pair(grid, prims, rng):
    """Start and goal where the footprint is free at any yaw (cells centred more than its
    circumradius from every obstacle), at heading-class yaws."""
    free = np.argwhere(~grid.occupied)
    headings = prims.class_headings_rad
    (y1, x1), (y2, x2) = free[rng.integers(len(free))], free[rng.integers(len(free))]
    return (Pose2D(*grid.cell_center(int(x1), int(y1)), headings[int(rng.integers(len(headings)))]),
            Pose2D(*grid.cell_center(int(x2), int(y2)), headings[int(rng.integers(len(headings)))]))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.booleans())
@example(2796, False)   # an edge's Bresenham cells beyond the polygon (OUTLINE_MARGIN_CELLS)
def test_no_planned_pose_touches_lethal_on_random_maps_lattice_astar(seed, smooth):
    _no_lethal(plan_astar_on_map, seed, smooth)


@pytest.mark.slow
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000))
def test_no_planned_pose_touches_lethal_on_random_maps_grover(seed):
    _no_lethal(plan_on_map, seed, True)


def _no_lethal(planner, seed: int, smooth: bool) -> None:
    data = _random_map(seed)
    grid, _ = lattice_grid(data, RES, robot_radius_m=0.0)
    options = _options(footprint_m=RECT, robot_radius_m=0.0, smooth=smooth, timeout_s=20.0)
    clear, _ = lattice_grid(data, RES, robot_radius_m=CIRCUMRADIUS_M)
    start, goal = _random_pair(clear, options.primitives, np.random.default_rng(seed))
    result = planner(grid, start, goal, options)
    if result.reached:
        validity = _checker(data)(result.path)
        assert validity.is_valid, validity.reason


def test_smoothing_with_a_polygon_keeps_the_circumradius_from_occupied_cells():
    occ = np.zeros((40, 80), dtype=bool)
    occ[:6, 30:34] = True
    occ[34:, 50:54] = True
    grid, _ = lattice_grid(MapData(occupancy=np.where(occ, 100, 0).astype(np.int8),
                                   resolution_m=RES), RES)
    xs = np.linspace(0.3, 3.7, 60)
    ys = 1.0 + 0.25 * np.sin(xs * 7)  # a wiggle that smoothing straightens
    poses = [(float(x), float(y), 0.0) for x, y in zip(xs, ys)]
    clearance = 0.3
    smoothed, report = smooth_path(poses, grid, clearance_m=clearance)
    assert report.smoothed_pieces >= 1
    oy, ox = np.nonzero(occ)
    for x, y, _ in smoothed:   # distance to the nearest point of every occupied square
        dx = np.maximum(np.abs(x - (ox + 0.5) * RES) - RES / 2, 0.0)
        dy = np.maximum(np.abs(y - (oy + 0.5) * RES) - RES / 2, 0.0)
        assert np.hypot(dx, dy).min() > clearance


def test_cli_astar_plans_with_a_footprint_through_the_gap(tmp_path, capsys):
    """``astar --map --footprint``: the rectangle passes the gap, every pose valid by the
    costmap's check; a bad footprint is one line and exit 2."""
    import json

    from qlattice_planner.cli import main
    from qlattice_planner.maps import save_map_yaml
    data = _gap_map()
    save_map_yaml(data, tmp_path / "gap.yaml")
    common = ["--map", str(tmp_path / "gap.yaml"), "--start", "1.025,1.525,0",
              "--goal", "4.025,1.525,0", "--lattice-resolution", "0.05", "--json"]
    assert main(["astar", *common, "--footprint", RECT_TEXT]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["reached"]
    assert _checker(data)(result["path"]).is_valid
    assert main(["astar", *common, "--robot-radius", f"{CIRCUMRADIUS_M:.4f}"]) in (0, 1)
    assert not json.loads(capsys.readouterr().out)["reached"]
    assert main(["astar", *common, "--footprint", "[[0, 0], [1, 0]]"]) == 2
    err = capsys.readouterr().err
    assert "--footprint" in err and "at least 3" in err and err.count("\n") == 1


@pytest.mark.slow
def test_moving_obstacles_keep_the_polygon_s_circumradius_from_the_robot(capsys):
    """``astar --map --footprint`` among the crossing carts of ``config/moving``: the robot's
    centre stays farther than the polygon's circumradius from every obstacle's footprint at
    every time (``helpers_metric.clearance``, the obstacles from the file), so the polygon
    never meets one."""
    import json
    from pathlib import Path

    import yaml
    from helpers_metric import clearance

    from qlattice_planner.cli import main
    root = Path(__file__).resolve().parents[1]
    crossing = root / "config" / "moving" / "lse_crossing.yaml"
    small = "[[0.15, 0.08], [0.15, -0.08], [-0.15, -0.08], [-0.15, 0.08]]"
    rc = main(["astar", "--map", str(root / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml"),
               "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57", "--footprint", small,
               "--timeout", "0", "--moving-obstacles", str(crossing), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["status"] == "FOUND", out["message"]
    timed = [(t, p[0], p[1]) for t, p in zip(out["path_times_s"], out["path"])]
    best, when = clearance(yaml.safe_load(crossing.read_text())["moving_obstacles"], timed,
                           samples_per_s=200)
    assert best > math.hypot(0.15, 0.08), (best, when)


def test_the_planners_disc_is_the_costmap_s_unless_the_deprecated_alias_is_set():
    from qlattice_planner.costmap.footprint import planner_disc
    assert planner_disc(0.22, 0.1, 0.1).radius_m == 0.22          # alias at its default
    assert planner_disc(0.22, 0.1, 0.1).note == ""
    assert planner_disc(0.22, 0.22, 0.1).note == ""               # set, but equal
    disc = planner_disc(0.22, 0.3, 0.1)                           # set to another value
    assert disc.radius_m == 0.3
    assert "deprecated" in disc.note and "global_costmap.robot_radius" in disc.note
    assert "\n" not in disc.note
