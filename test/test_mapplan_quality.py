"""What a Nav2 user checks in a whole-map path, with the defaults: collision-free after
smoothing (an independent checker on the map itself), no loops, the goal heading, the
time budget; and the map handling (robot radius, a Nav2 costmap's own inflation)."""

import math
from pathlib import Path

import numpy as np
import pytest
from helpers_mapplan import blocked_map_cells, path_collisions, path_revisits, yaw_gap

from qlattice_planner.cli.map_plan import default_grid, default_options
from qlattice_planner.mapplan import Pose2D, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.smoother import pieces, smooth_path
from qlattice_planner.maps import is_nav2_costmap, lattice_grid, load_map_yaml, map_to_occupied
from qlattice_planner.maps.model import MapData
from qlattice_planner.params import default
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.scenario import config_dir, load_primitive_file

DATA = Path(__file__).parent / "data"
SMOOTHERS = DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml"
LSE = DATA / "maps" / "lse_arena" / "lse_arena.yaml"


def defaults(**changes):
    options = default_options(config=PlannerConfig(seed=1), **changes)
    return options


def warm_up() -> None:
    """Plan a one-cell problem on the gate-level backend once, as the node's planning
    processes do before their first job: the first gate-level estimate imports Qiskit's
    transpiler plugins (1.4 s of CPU, over 10 s at load 16 on 2 cores), which is no part of
    a plan's time budget."""
    from qlattice_planner.lattice import Configuration, Lattice, MotionPrimitive, PrimitiveSet
    from qlattice_planner.planning import plan
    from qlattice_planner.scenario import Goal, Scenario
    prims = PrimitiveSet(("default",), ((MotionPrimitive(1, 0, 0, 0, ((1, 0),), 1.0),),))
    scenario = Scenario(Lattice(2, 1), prims, Configuration(0, 0, 0), (Goal(1, 0),), 1,
                        np.zeros((1, 2), dtype=bool), "warm-up")
    plan(scenario, PlannerConfig(backend="aer-statevector", device="CPU", seed=0))


def random_pairs(grid, n, seed, lo_m, hi_m):
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid.occupied)
    res = grid.lattice_resolution_m
    out = []
    while len(out) < n:
        (y1, x1), (y2, x2) = free[rng.integers(len(free))], free[rng.integers(len(free))]
        if lo_m <= math.hypot(x2 - x1, y2 - y1) * res <= hi_m:
            out.append((Pose2D((x1 + 0.5) * res, (y1 + 0.5) * res, float(rng.uniform(-3, 3))),
                        Pose2D((x2 + 0.5) * res, (y2 + 0.5) * res, float(rng.uniform(-3, 3)))))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["grover", "astar"])
def test_default_paths_are_collision_free_loop_free_and_arrive_at_the_goal_heading(planner):
    """Both planners with every default (robot_radius 0.1 m, smoothing on, 5 s budget) on
    random pairs: the smoothed path never comes within the robot radius of a map
    obstacle (brute force on the map cells), never loops, ends at the goal heading."""
    data = load_map_yaml(SMOOTHERS)
    grid, _ = default_grid(data)
    options = defaults()
    blocked = blocked_map_cells(data, float(default("robot_radius")))
    fn = plan_on_map if planner == "grover" else plan_astar_on_map
    warm_up()
    prims = options.primitives
    half_bin = max(yaw_gap(a, b) for a, b in zip(prims.class_headings_rad,
                                                 prims.class_headings_rad[1:])) / 2
    for s, g in random_pairs(grid, 6, 5, 1.5, 12.0):
        result = fn(grid, s, g, options)
        assert result.reached, result.message
        assert result.planning_time_s < options.timeout_s
        assert path_collisions(data, blocked, result.path) == []
        assert path_revisits(result.path) == []
        assert result.path[0][:2] == pytest.approx([s.x_m, s.y_m])
        assert math.hypot(result.path[-1][0] - g.x_m, result.path[-1][1] - g.y_m) <= 0.25 + 0.1
        assert yaw_gap(result.path[-1][2], g.yaw_rad) <= half_bin + 1e-6
        assert result.smoothing is not None and \
            result.smoothing.length_after_m <= result.smoothing.length_before_m + 1e-9


def test_smoother_never_moves_a_path_into_an_obstacle_and_keeps_turns_in_place():
    """A zig-zag polyline through a corridor: smoothed, every sampled point stays on free
    lattice cells; the ends and a turn in place keep their poses."""
    occ = np.ones((20, 40), dtype=bool)
    occ[8:12, 2:38] = False          # a corridor 4 cells wide
    grid = map_to_occupied(MapData(np.where(occ, 100, 0).astype(np.int8), 0.1), 0.1)
    xs = np.linspace(0.35, 3.65, 34)
    ys = 1.0 + 0.03 * np.where(np.arange(34) % 2 == 0, 1, -1)    # weaving, never reversing
    path = [(x, y, 0.0) for x, y in zip(xs, ys)]
    path[17:17] = [(xs[16], ys[16], 0.5)]           # a turn in place in the middle
    smoothed, report = smooth_path(path, grid)
    assert report.smoothed_pieces >= 1 and report.length_after_m < report.length_before_m
    assert smoothed[0] == pytest.approx(path[0]) and smoothed[-1][:2] == pytest.approx(path[-1][:2])
    # the pivot (two poses at one position) stays where it was: the pieces end there
    assert pieces(np.asarray(path)) == [(0, 16), (16, 17), (17, 34)]
    pivot = [float(v) for v in path[16][:2]]
    assert list(smoothed[16][:2]) == pytest.approx(pivot)
    assert list(smoothed[17][:2]) == pytest.approx(pivot)
    pts = np.asarray(smoothed)[:, :2]
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        for t in np.linspace(0, 1, 9):
            x, y = ax + t * (bx - ax), ay + t * (by - ay)
            assert not grid.occupied[int(y // 0.1), int(x // 0.1)]
    # a path squeezed against the wall: smoothing toward the wall stops before it
    tight = [(0.35 + 0.1 * i, 0.82 + 0.02 * (i % 2), 0.0) for i in range(30)]
    out, rep = smooth_path(tight, grid)
    for x, y, _ in out:
        assert not grid.occupied[int(y // 0.1), int(x // 0.1)]


def test_smoother_polls_the_stop_token_and_leaves_a_free_path():
    """A stop token answered true after a few polls ends the smoothing inside the first
    piece: interrupted, fewer iterations than a full smoothing, the second piece exactly as
    the planner gave it, every pose on a free cell; a token that stays false changes
    nothing."""
    occ = np.ones((20, 40), dtype=bool)
    occ[8:12, 2:38] = False
    grid = map_to_occupied(MapData(np.where(occ, 100, 0).astype(np.int8), 0.1), 0.1)
    xs = np.linspace(0.35, 3.65, 34)
    ys = 1.0 + 0.03 * np.where(np.arange(34) % 2 == 0, 1, -1)
    path = [(x, y, 0.0) for x, y in zip(xs, ys)]
    path[17:17] = [(xs[16], ys[16], 0.5)]           # two pieces: a turn in place between
    full, full_report = smooth_path(path, grid)
    polls = []

    def stop() -> bool:
        polls.append(1)
        return len(polls) > 3

    out, report = smooth_path(path, grid, should_stop=stop)
    assert report.interrupted and not full_report.interrupted
    assert report.smoothed_pieces == 1 and report.iterations < full_report.iterations
    assert [list(p) for p in out[17:]] == [list(map(float, p)) for p in path[17:]]
    for x, y, _ in out:
        assert not grid.occupied[int(y // 0.1), int(x // 0.1)]
    same, same_report = smooth_path(path, grid, should_stop=lambda: False)
    assert same == full and same_report == full_report


def nav2_costmap_values(occ: np.ndarray, res: float) -> np.ndarray:
    """OccupancyGrid values of a Nav2 costmap (inflation 0.55 m, inscribed 0.2 m, scaling
    3), computed by brute force over the obstacle cells."""
    out = np.zeros(occ.shape, dtype=np.int8)
    obst = np.argwhere(occ)
    for y, x in np.ndindex(occ.shape):
        d = np.min(np.hypot(obst[:, 0] - y, obst[:, 1] - x)) * res
        if d == 0:
            out[y, x] = 100
        elif d <= 0.2:
            out[y, x] = 99
        elif d <= 0.55:
            cost = int(252 * math.exp(-3.0 * (d - 0.2)))
            out[y, x] = 1 + (97 * (cost - 1)) // 251 if cost >= 1 else 0
    return out


def test_a_nav2_costmap_is_used_with_its_own_inflation():
    occ = np.zeros((30, 30), dtype=bool)
    occ[10:20, 14:16] = True
    values = nav2_costmap_values(occ, 0.05)
    costmap = MapData(values, 0.05)
    trinary = MapData(np.where(occ, 100, 0).astype(np.int8), 0.05)
    assert is_nav2_costmap(costmap) and not is_nav2_costmap(trinary)
    grid, note = lattice_grid(costmap, 0.05, 65, False, 0.3)
    assert "not applied again" in note
    # blocked exactly where the costmap says inscribed or lethal: no second inflation
    assert np.array_equal(grid.occupied, values >= 99)
    assert grid.cell_cost is not None and grid.cell_cost.max() <= 1.0
    # the same map as an occupancy grid is inflated by the robot radius
    plain, note = lattice_grid(costmap, 0.05, 65, False, 0.3, "occupancy")
    assert note == "" and plain.occupied.sum() > grid.occupied.sum()
    inflated, _ = lattice_grid(trinary, 0.05, 65, False, 0.3)
    assert inflated.occupied.sum() > occ.sum()


def test_the_default_robot_radius_keeps_paths_off_the_walls():
    """robot_radius defaults to Nav2 costmap_2d's 0.1 m: the default grid is the map
    inflated by it, and a path keeps that clearance from every map obstacle."""
    assert default("robot_radius") == pytest.approx(0.1)
    data = load_map_yaml(LSE)
    grid, notes = default_grid(data)
    assert notes == [] and np.array_equal(grid.occupied, map_to_occupied(
        data, max(default("lattice_resolution"), data.resolution_m), robot_radius_m=0.1).occupied)
    result = plan_on_map(grid, Pose2D(0.5, 0.5, 0.0), Pose2D(3.4, 2.4, 1.57), defaults())
    assert result.reached
    assert path_collisions(data, blocked_map_cells(data, 0.1), result.path) == []


def test_final_approach_reaches_the_goal_heading_with_forward_only_primitives():
    """A car (Nav2's ackermann lattice: no turns in place) asked to arrive facing back the
    way it came: the final approach descends the exact lattice cost-to-go near the goal and
    arrives at the goal heading; the result says that classical input was used."""
    ack = load_primitive_file(config_dir() / "primitives" / "nav2" /
                              "5cm_resolution_0.5m_turning_radius_ackermann.json")
    data = MapData(np.zeros((120, 120), dtype=np.int8), 0.05)
    grid = map_to_occupied(data, 0.1)
    options = defaults(primitives=ack)
    for goal in (Pose2D(4.0, 3.0, math.pi), Pose2D(3.0, 4.5, -1.5), Pose2D(1.0, 3.0, math.pi)):
        result = plan_on_map(grid, Pose2D(1.0, 3.0, 0.0), goal, options)
        assert result.reached, result.message
        assert result.final_yaw_error_rad <= math.radians(12)
        assert any("final approach" in c for c in result.classical_inputs)
        # no detour: about the lattice optimum (a car turning around loops by necessity)
        best = plan_astar_on_map(grid, Pose2D(1.0, 3.0, 0.0), goal, options)
        assert result.length_m <= 1.1 * best.length_m
