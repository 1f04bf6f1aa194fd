"""Moving obstacles in metres: the parser's one-line errors and the per-step rasteriser,
checked against the independent reference of test/helpers_metric.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_metric import clearance, footprint_distance, pose_at
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from qlattice_planner.maps import LatticeGrid
from qlattice_planner.maps.moving import (
    MAX_SAMPLES_PER_STEP,
    Footprint,
    MetricObstacle,
    MovingObstacleError,
    horizon_s,
    inflation_m,
    parse_moving_obstacles,
    rasterise,
    unrasterisable,
)

RES = 0.5
GRID = LatticeGrid(np.zeros((10, 12), dtype=bool), RES, (-1.0, -0.5))
REF_SAMPLES = 96


def reference_distance(entry: dict, k: int, dt: float, px: float, py: float) -> float:
    best = math.inf
    for j in range(REF_SAMPLES + 1):
        pose = pose_at(entry, (k + j / REF_SAMPLES) * dt)
        if pose is not None:
            best = min(best, footprint_distance(entry, pose, px, py))
    return best


def _rate(entry: dict) -> float:
    """An upper bound of how fast a footprint point moves (m/s), from the entry alone."""
    reach = (float(entry["radius"]) if "radius" in entry
             else math.hypot(*entry["size"]) / 2 if "size" in entry
             else max(math.hypot(*p) for p in entry["footprint"]))
    if "path" in entry:
        p = entry["path"]
        dts = float(entry["time_step_s"])
        speed = max((math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(p, p[1:])), default=0)
        turn = 2 * math.pi if len(p[0]) == 2 else max(
            (abs(math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))) for a, b in zip(p, p[1:])),
            default=0)
        return (speed + reach * turn) / dts
    return math.hypot(*entry.get("velocity", [0, 0]))


coord = st.floats(-2.0, 7.0, allow_nan=False).map(lambda v: round(v, 2))
speed = st.floats(-3.0, 3.0, allow_nan=False).map(lambda v: round(v, 2))
shape = st.one_of(
    st.fixed_dictionaries({"shape": st.just("box"),
                           "size": st.tuples(st.floats(0.2, 2.5), st.floats(0.2, 1.5)).map(list)}),
    st.fixed_dictionaries({"radius": st.floats(0.1, 1.0)}),
    st.fixed_dictionaries({"footprint": st.just([[0.6, 0.0], [-0.4, 0.5], [-0.4, -0.5]])}),
)
velocity_entry = st.builds(lambda s, x, y, vx, vy, t, yaw: {**s, "position": [x, y], "velocity": [vx, vy],
                                                          "start_time_s": t, **yaw},
                           shape, coord, coord, speed, speed, st.sampled_from([0.0, 0.0, 0.7, -1.0]),
                           st.sampled_from([{}, {"yaw_rad": 0.4}]))
path_entry = st.builds(lambda s, pts, ts, t: {**s, "path": pts, "time_step_s": ts, "start_time_s": t},
                       shape, st.lists(st.tuples(coord, coord).map(list), min_size=1, max_size=5),
                       st.sampled_from([0.4, 1.0, 1.5]), st.sampled_from([0.0, 0.5, -0.5]))


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=[Phase.explicit, Phase.reuse, Phase.generate])
@given(entries=st.lists(st.one_of(velocity_entry, path_entry), min_size=1, max_size=2),
       robot_radius=st.sampled_from([0.0, 0.2, 0.45]), dt=st.sampled_from([0.5, 1.0]),
       first=st.sampled_from([0, 2]))
def test_rasteriser_is_conservative_and_tight(entries, robot_radius, dt, first):
    """Every cell a vehicle disc centred in it could touch the footprint from is occupied, and
    every occupied cell is within the stated inflation (plus reference sampling) of it."""
    obstacles = parse_moving_obstacles({"moving_obstacles": entries})
    steps = 2
    occ = rasterise(GRID, obstacles, robot_radius, dt, steps, first_step=first)
    must = robot_radius + RES * math.sqrt(2) / 2
    infl = inflation_m(GRID, robot_radius)
    for k in range(steps):
        for iy in range(GRID.height):
            for ix in range(GRID.width):
                cx, cy = GRID.cell_center(ix, iy)
                dists = [reference_distance(e, first + k, dt, cx, cy) for e in entries]
                slack = [_rate(e) * dt / REF_SAMPLES for e in entries]
                if min(dists) <= must:
                    assert occ[k, iy, ix], (k, ix, iy, dists, must)
                if occ[k, iy, ix]:
                    assert any(d <= infl + s + 1e-9 for d, s in zip(dists, slack)), \
                        (k, ix, iy, dists, infl)


def test_hand_case_box_crossing():
    """A 2 m x 1 m box at (0, 2) moving +x at 2 m/s on a 0.5 m grid, no robot radius."""
    grid = LatticeGrid(np.zeros((8, 16), dtype=bool), 0.5)
    obs = parse_moving_obstacles([{"size": [2.0, 1.0], "position": [1.0, 2.0], "velocity": [2.0, 0.0]}])
    occ = rasterise(grid, obs, 0.0, 1.0, 3)
    infl = inflation_m(grid, 0.0)
    assert infl == pytest.approx(0.5 * math.sqrt(2) / 2 + 0.0625)
    rows = np.nonzero(occ[0].any(axis=1))[0]
    cols = np.nonzero(occ[0].any(axis=0))[0]
    # during step 0 the box spans x in [0, 4] and y in [1.5, 2.5]; the cells whose centre is
    # within 0.416 m: x centres 0.25..4.25 (cols 0..8), y centres 1.25..2.75 (rows 2..5)
    assert (cols.min(), cols.max()) == (0, 8) and (rows.min(), rows.max()) == (2, 5)
    # during step 2 it spans x in [4, 8]: centres 3.75..8.25 (cols 7..15 of 16)
    assert not occ[2, :, :7].any() and occ[2, 4, 7:16].all()


def test_velocity_form_absent_before_start_and_path_holds_last_pose():
    grid = LatticeGrid(np.zeros((6, 6), dtype=bool), 1.0)
    late = parse_moving_obstacles([{"radius": 0.3, "position": [2.5, 2.5], "start_time_s": 2.0}])
    occ = rasterise(grid, late, 0.0, 1.0, 4)
    # absent in step 0, there from the boundary 2 on (a boundary belongs to both of its steps)
    assert not occ[0].any() and occ[1, 2, 2] and occ[2, 2, 2] and occ[3, 2, 2]
    held = parse_moving_obstacles([{"radius": 0.3, "path": [[0.5, 0.5], [2.5, 0.5]], "time_step_s": 1.0}])
    occ = rasterise(grid, held, 0.0, 1.0, 5)
    assert all(occ[k, 0, 2] for k in (1, 2, 3, 4)) and not occ[4, 0, 0]
    assert horizon_s(held) == 1.0 and horizon_s(late) == math.inf and horizon_s(()) == 0.0


def test_absolute_step_offset():
    """Steps first_step.. of a rasterisation are the same as the tail of one from step 0."""
    obs = parse_moving_obstacles([{"size": [1.0, 0.6], "position": [-1.0, 1.0], "velocity": [1.3, 0.4]}])
    whole = rasterise(GRID, obs, 0.2, 0.8, 6)
    tail = rasterise(GRID, obs, 0.2, 0.8, 3, first_step=3)
    assert np.array_equal(whole[3:], tail)


@pytest.mark.parametrize("data, key", [
    ({"moving_obstacles": [{"size": [1, 1], "position": [0, 0], "colour": 1}]}, "moving_obstacles[0].colour"),
    ({"moving_obstacles": [{"position": [0, 0]}]}, "moving_obstacles[0].size"),
    ({"moving_obstacles": [{"size": [1, -1], "position": [0, 0]}]}, "moving_obstacles[0].size"),
    ({"moving_obstacles": [{"radius": 0, "position": [0, 0]}]}, "moving_obstacles[0].radius"),
    ({"moving_obstacles": [{"radius": 1, "size": [1, 1], "position": [0, 0]}]}, "moving_obstacles[0].size"),
    ({"moving_obstacles": [{"shape": "star", "position": [0, 0]}]}, "moving_obstacles[0].shape"),
    ({"moving_obstacles": [{"radius": 1}]}, "moving_obstacles[0].position"),
    ({"moving_obstacles": [{"radius": 1, "position": [0]}]}, "moving_obstacles[0].position"),
    ({"moving_obstacles": [{"radius": 1, "position": [0, 0], "velocity": [1, "a"]}]},
     "moving_obstacles[0].velocity[1]"),
    ({"moving_obstacles": [{"radius": 1, "position": [0, 0], "start_time_s": float("nan")}]},
     "moving_obstacles[0].start_time_s"),
    ({"moving_obstacles": [{"radius": 1, "path": [[0, 0], [1, 1]]}]}, "moving_obstacles[0].time_step_s"),
    ({"moving_obstacles": [{"radius": 1, "path": [[0, 0], [1, 1]], "time_step_s": 0}]},
     "moving_obstacles[0].time_step_s"),
    ({"moving_obstacles": [{"radius": 1, "path": []}]}, "moving_obstacles[0].path"),
    ({"moving_obstacles": [{"radius": 1, "path": [[0, 0], [1, 1, 0]], "time_step_s": 1}]},
     "moving_obstacles[0].path"),
    ({"moving_obstacles": [{"radius": 1, "path": [[0, 0]], "velocity": [1, 0]}]},
     "moving_obstacles[0].velocity"),
    ({"moving_obstacles": [{"radius": 1, "position": [0, 0], "time_step_s": 1}]},
     "moving_obstacles[0].time_step_s"),
    ({"moving_obstacles": [{"footprint": [[0, 0], [1, 0]], "position": [0, 0]}]},
     "moving_obstacles[0].footprint"),
    ({"moving_obstacles": [3]}, "moving_obstacles[0]"),
    ({"moving_obstacles": [{"radius": 1, "position": [0, 0], "name": 5}]}, "moving_obstacles[0].name"),
    ({"obstacles": []}, "obstacles"),
    ({"moving_obstacles": {"a": 1}}, "moving_obstacles"),
])
def test_malformed_entries_name_the_key(data, key):
    with pytest.raises(MovingObstacleError) as err:
        parse_moving_obstacles(data, "cars.yaml")
    message = str(err.value)
    assert "\n" not in message and key in message, message


def test_reference_clearance_of_a_timed_path():
    entry = {"radius": 0.5, "position": [0.0, 0.0], "velocity": [1.0, 0.0]}
    best, when = clearance([entry], [(0.0, 3.0, 0.0), (2.0, 3.0, 0.0)], samples_per_s=100)
    assert best == pytest.approx(0.5) and when == pytest.approx(2.0)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 40.0 * MAX_SAMPLES_PER_STEP * RES / 4), st.floats(0.0, 20.0),
       st.floats(0.05, 2.0), st.sampled_from(["box", "disc"]))
def test_unrasterisable_says_exactly_when_rasterise_refuses(speed, turn, dt, shape):
    """The screen a receiver of predictions drops obstacles by agrees with the rasteriser:
    an obstacle it passes is rasterised, one it refuses makes rasterise raise (so dropping
    it is what keeps a request alive); the reason names the speed."""
    footprint = Footprint.box(1.0, 0.5) if shape == "box" else Footprint.disc(0.4)
    poses = np.array([[0.0, 0.0, 0.0], [speed * dt, 0.0, turn * dt]])
    obstacle = MetricObstacle("fast", footprint, poses, 0.0, dt, None)
    reason = unrasterisable(obstacle, GRID.lattice_resolution_m, dt)
    try:
        rasterise(GRID, [obstacle], 0.1, dt, 1)
        refused = ""
    except MovingObstacleError as exc:
        refused = str(exc)
    assert bool(reason) == bool(refused), (reason, refused)
    assert not reason or "samples per" in reason


@pytest.mark.parametrize("obstacle, needle", [
    (MetricObstacle("big", Footprint.box(1e30, 1e30), np.zeros((1, 3))), "footprint reaching"),
    (MetricObstacle("far", Footprint.disc(0.5), np.array([[2e6, 0.0, 0.0]])), "beyond 1e+06 m"),
    (MetricObstacle("nan", Footprint.disc(0.5), np.array([[np.nan, 0.0, 0.0]])), "not finite"),
])
def test_unrasterisable_poses_and_footprints(obstacle, needle):
    assert needle in unrasterisable(obstacle, None, None)
    assert needle in unrasterisable(obstacle, RES, 1.0)


def test_a_fine_obstacle_passes_the_screen():
    ok = MetricObstacle("car", Footprint.box(4.5, 1.8), np.array([[0, 0, 0], [15.0, 0, 0]]), 0.0, 1.0)
    assert unrasterisable(ok, 0.05, 1.0) == "" and unrasterisable(ok, None, None) == ""
