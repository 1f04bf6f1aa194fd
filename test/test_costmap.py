"""The global costmap core against independent facts.

The static and inflation layers are checked cell by cell against a straightforward
re-implementation of nav2_costmap_2d's formulas written here (per cell, brute-force nearest
obstacle over every obstacle cell; no shared code with ``qlattice_planner.costmap``); the
OccupancyGrid translation against values worked out by hand from Nav2's table; footprints
against geometry; IsPathValid against hand-made maps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.costmap import (
    CostmapError,
    CostmapSettings,
    FootprintError,
    InflationSettings,
    StaticLayerSettings,
    build_costmap,
    check_path,
    costmap_plugins,
    costs_to_occupancy,
    footprint_from_radius,
    footprint_from_string,
    inflation_layer,
    occupancy_to_costs,
    static_layer,
)
from qlattice_planner.maps import MapData

# ------------------------------------------------------------------ independent reference


def reference_static(value: int, s: StaticLayerSettings) -> int:
    """StaticLayer::interpretValue for one OccupancyGrid value, literally."""
    v = value & 0xFF
    if v == s.unknown_cost_value:
        return 255 if s.track_unknown_space else 0
    if v >= s.lethal_cost_threshold:
        return 254
    if s.trinary_costmap:
        return 0
    return int(v / s.lethal_cost_threshold * 254)


def reference_inflation(costs: np.ndarray, res: float, inscribed: float,
                        s: InflationSettings) -> np.ndarray:
    """Each cell: brute-force distance (cells) to the nearest source, Nav2's cost formula."""
    h, w = costs.shape
    src = [(y, x) for y in range(h) for x in range(w)
           if costs[y, x] == 254 or (s.inflate_around_unknown and costs[y, x] == 255)]
    out = costs.copy()
    reach = math.ceil(s.inflation_radius_m / res)
    if not src or reach == 0:  # Nav2 returns at once for a zero cell radius
        return out
    for y in range(h):
        for x in range(w):
            d = min(math.sqrt((x - sx) ** 2 + (y - sy) ** 2) for sy, sx in src)
            if d > reach:
                continue
            if d == 0:
                c = 254
            elif d * res <= inscribed:
                c = 253
            else:
                c = int(252 * math.exp(-s.cost_scaling_factor * (d * res - inscribed)))
            old = int(costs[y, x])
            if old == 255:
                takes = c > 0 if s.inflate_unknown else c >= 253
                out[y, x] = c if takes else 255
            else:
                out[y, x] = max(old, c)
    return out


# ------------------------------------------------------------------ translation table

def test_translation_table_is_nav2s():
    costs = np.array([0, 1, 2, 128, 251, 252, 253, 254, 255], dtype=np.uint8)
    # 1 + 97 * (c - 1) // 251: c=2 -> 1, c=128 -> 1 + 12319 // 251 = 50, c=251 -> 1 + 24250 // 251 = 97
    assert costs_to_occupancy(costs).tolist() == [0, 1, 1, 50, 97, 98, 99, 100, -1]
    every = costs_to_occupancy(np.arange(256, dtype=np.uint8)).astype(int)
    assert set(every[1:253]) == set(range(1, 99)) and (np.diff(every[1:253]) >= 0).all()


def test_published_values_read_back_to_the_highest_cost_of_each():
    values = np.arange(-1, 101, dtype=np.int8)
    back = occupancy_to_costs(values)
    assert (costs_to_occupancy(back) == values).all()
    assert back[values == 98][0] == 252 and back[values == 0][0] == 0
    with pytest.raises(ValueError, match="-1..100"):
        occupancy_to_costs(np.array([101]))


# ------------------------------------------------------------------ static layer

@given(st.integers(-1, 100), st.booleans(), st.integers(0, 100), st.booleans(),
       st.sampled_from([255, 100, 0]))
def test_static_layer_is_interpret_value(value, track, threshold, trinary, unknown):
    s = StaticLayerSettings(track, threshold, unknown, trinary)
    got = static_layer(np.array([[value]], dtype=np.int8), s)
    assert int(got[0, 0]) == reference_static(value, s)


# ------------------------------------------------------------------ inflation layer

maps = st.integers(4, 14).flatmap(lambda w: st.integers(4, 12).flatmap(
    lambda h: st.lists(st.sampled_from([0, 0, 0, 0, 0, 254, 255]), min_size=w * h,
                       max_size=w * h).map(lambda v: np.array(v, dtype=np.uint8).reshape(h, w))))


@settings(max_examples=60, deadline=None)
@given(maps, st.sampled_from([0.05, 0.1, 0.25]), st.floats(0.0, 0.5), st.floats(0.0, 1.0),
       st.floats(0.1, 20.0), st.booleans(), st.booleans())
def test_inflation_layer_cell_by_cell(costs, res, inscribed, radius, scaling, unknown, around):
    s = InflationSettings(radius, scaling, unknown, around)
    got = inflation_layer(costs, res, inscribed, s)
    assert got.dtype == np.uint8
    assert (got == reference_inflation(costs, res, inscribed, s)).all()


def test_inflation_profile_of_one_obstacle_by_hand():
    costs = np.zeros((1, 13), dtype=np.uint8)
    costs[0, 0] = 254
    got = inflation_layer(costs, 0.1, 0.2, InflationSettings(0.5, 2.0))
    # d = 1, 2 cells: <= 0.2 m inscribed; d = 3: 252 exp(-0.2) = 206.3; d = 4: 252 exp(-0.4) =
    # 168.9; d = 5: 252 exp(-0.6) =
    # 138.3; d = 6 is beyond ceil(0.5 / 0.1) = 5 cells
    assert got[0, :7].tolist() == [254, 253, 253, 206, 168, 138, 0]


def test_costmap_of_a_map_and_a_costmap_read_back():
    occ = np.zeros((30, 40), dtype=np.int8)
    occ[15, 20], occ[0:3, 0:3] = 100, -1
    s = CostmapSettings(footprint_from_radius(0.2), static=StaticLayerSettings(
        track_unknown_space=True), inflation=InflationSettings(0.6, 3.0))
    cm = build_costmap(MapData(occ, 0.05, (1.0, -2.0)), s)
    assert cm.costs[15, 20] == 254 and cm.costs[15, 23] == 253 and cm.costs[1, 1] == 255
    # 4 cells = 0.2 m is beyond the inscribed radius of Nav2's 16-gon of radius 0.2 m
    # (0.2 cos(pi / 16) = 0.196 m): 252 exp(-3 (0.2 - 0.196)) = 249
    assert cm.costs[15, 24] == 249
    assert not cm.from_costmap and cm.origin_xy_m == (1.0, -2.0)
    published = cm.as_map_data()
    again = build_costmap(published, s)  # a costmap's topic as the map: read back, not re-inflated
    assert again.from_costmap and (costs_to_occupancy(again.costs) == published.occupancy).all()
    no_inflation = build_costmap(MapData(occ, 0.05), CostmapSettings(
        footprint_from_radius(0.2), plugins=("static_layer",)))
    assert set(np.unique(no_inflation.costs).tolist()) == {0, 254}


def test_plugins_are_checked():
    assert costmap_plugins(["static_layer", "inflation_layer"]) == ("static_layer",
                                                                   "inflation_layer")
    for bad in (["obstacle_layer"], ["inflation_layer", "static_layer"], [],
                ["static_layer", "static_layer"]):
        with pytest.raises(CostmapError):
            costmap_plugins(bad)


def test_world_to_map_is_nav2s():
    cm = build_costmap(MapData(np.zeros((4, 5), np.int8), 0.5, (-1.0, 0.0)),
                       CostmapSettings(footprint_from_radius(0.1)))
    assert cm.world_to_map(-1.0, 0.0) == (0, 0) and cm.world_to_map(1.49, 1.99) == (4, 3)
    assert cm.world_to_map(1.5, 1.0) is None and cm.world_to_map(-1.01, 0.5) is None


# ------------------------------------------------------------------ footprints

def test_footprint_string_and_radii():
    fp = footprint_from_string("[[0.5, 0.2], [0.5, -0.2], [-0.5, -0.2], [-0.5, 0.2]]")
    assert fp.inscribed_radius_m == pytest.approx(0.2)
    assert fp.circumscribed_radius_m == pytest.approx(math.hypot(0.5, 0.2))
    padded = footprint_from_string("[[0.5, 0.2], [0.5, -0.2], [-0.5, -0.2], [-0.5, 0.2]]", 0.01)
    assert padded.points_m[0] == pytest.approx((0.51, 0.21)) and not padded.is_disc
    disc = footprint_from_radius(0.3)
    assert disc.is_disc and len(disc.points_m) == 16
    assert disc.inscribed_radius_m == pytest.approx(0.3 * math.cos(math.pi / 16))
    for bad, words in (("[[1, 2], [3, 4]]", "at least 3"), ("[[1, 2, 3]]", "pairs"),
                       ("[1, 2", "form"), ('[["a", 1], [1, 1], [2, 2]]', "pairs")):
        with pytest.raises(FootprintError, match=words):
            footprint_from_string(bad)


# ------------------------------------------------------------------ IsPathValid

def _corridor_map() -> MapData:
    """10 m x 3 m at 0.05 m; a wall at x = 5 m with a 0.5 m gap from y = 1.25 to 1.75 m."""
    occ = np.zeros((60, 200), dtype=np.int8)
    occ[:, 100] = 100
    occ[25:35, 100] = 0
    occ[0:5, 150:160] = -1
    return MapData(occ, 0.05)


def _straight(y: float, yaw: float = 0.0) -> list[tuple[float, float, float]]:
    return [(0.5 + 0.05 * i, y, yaw) for i in range(180)]


def test_rectangle_through_a_gap_a_disc_of_its_circumradius_does_not_pass():
    rect = footprint_from_string("[[0.4, 0.15], [0.4, -0.15], [-0.4, -0.15], [-0.4, 0.15]]")
    disc = footprint_from_radius(rect.circumscribed_radius_m)
    settings_rect = CostmapSettings(rect, plugins=("static_layer",))
    cm = build_costmap(_corridor_map(), settings_rect)
    path = _straight(1.5)
    assert check_path(cm, path, rect, allow_unknown=False).is_valid
    # the disc: its centre passes through the gap, but the costmap inflated for it is
    # inscribed (253) in the gap's middle: a 0.43 m disc cannot go through a 0.5 m gap
    cm_disc = build_costmap(_corridor_map(), CostmapSettings(disc, inflation=InflationSettings(
        0.6, 3.0)))
    answer = check_path(cm_disc, path, disc, allow_unknown=False)
    assert not answer.is_valid and answer.invalid_pose_indices
    xs = [path[i][0] for i in answer.invalid_pose_indices]
    assert min(xs) > 5.0 - disc.radius_m - 0.1 and max(xs) < 5.05 + disc.radius_m + 0.1
    # the rectangle turned across the gap (yaw 90 degrees) touches the wall
    crossing = check_path(cm, _straight(1.5, math.pi / 2), rect, allow_unknown=False)
    assert not crossing.is_valid and "lethal" in crossing.reason


def test_path_validity_unknown_empty_and_start_at_the_robot():
    rect = footprint_from_string("[[0.2, 0.1], [0.2, -0.1], [-0.2, -0.1], [-0.2, 0.1]]")
    cm = build_costmap(_corridor_map(), CostmapSettings(rect, static=StaticLayerSettings(
        track_unknown_space=True), plugins=("static_layer",)))
    through_unknown = [(7.0 + 0.05 * i, 0.15, 0.0) for i in range(40)]
    assert check_path(cm, through_unknown, rect, allow_unknown=True).is_valid
    answer = check_path(cm, through_unknown, rect, allow_unknown=False)
    assert not answer.is_valid and "unknown" in answer.reason
    empty = check_path(cm, [], rect, allow_unknown=True)
    assert not empty.is_valid and empty.invalid_pose_indices == ()
    wall = _straight(0.5)  # crosses the wall at x = 5 m
    full = check_path(cm, wall, rect, allow_unknown=True)
    assert not full.is_valid
    passed = check_path(cm, wall, rect, allow_unknown=True, robot_xy_m=(6.0, 0.5))
    assert passed.is_valid and passed.first_checked_index == 110
    outside = check_path(cm, [(0.1, 1.5, 0.0)], rect, allow_unknown=True)  # a vertex off the map
    assert not outside.is_valid
