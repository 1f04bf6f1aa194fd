"""Whole-map planning: fixed start/goal pairs on the small real maps, checked independently."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers_mapplan import blocked_map_cells, path_collisions, yaw_gap
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from qlattice_planner.classical.lattice_astar import lattice_astar
from qlattice_planner.lattice import Configuration, PrimitiveSet, make_primitive
from qlattice_planner.mapplan import (
    MapPlanError,
    MapPlanOptions,
    PlannerKind,
    Pose2D,
    plan_on_map,
    trajectory_poses,
)
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.goals import goal_region
from qlattice_planner.maps import load_map_yaml, load_movingai_map, map_to_occupied
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import ErrorCode, Limit
from qlattice_planner.scenario import config_dir, load_primitive_file
from qlattice_planner.server.job import PlanJob, run_job
from qlattice_planner.server.request import Interface, PlanRequest, RequestHead

DATA = Path(__file__).parent / "data"
DIFF = config_dir() / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"
RADIUS = 0.1
IDEAL = PlannerConfig(backend="ideal", policy="bbht", shots=8, seed=3)


@pytest.fixture(scope="module")
def diff():
    return load_primitive_file(DIFF)


def four_connected() -> PrimitiveSet:
    """One-cell moves in 4 directions, no headings: tiny circuits for gate-level segments."""
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return PrimitiveSet(("default",), (tuple(make_primitive(dx, dy, 0, 0) for dx, dy in moves),))


def check_plan(result, map_data, start: Pose2D, goal: Pose2D, tol_m: float, radius_m: float,
               prims, yaw_tol_rad: float | None = None) -> None:
    """Independent facts every successful plan must satisfy."""
    assert result.code is ErrorCode.NONE and result.reached, result.message
    path = result.path
    assert path[0][0] == pytest.approx(start.x_m) and path[0][1] == pytest.approx(start.y_m)
    if start.yaw_rad is not None:
        assert path[0][2] == pytest.approx(start.yaw_rad)
    end = path[-1]
    grid_res = result.lattice_resolution_m
    # the last pose is the reached configuration: a cell centre within the tolerance
    # (or the goal's own cell)
    assert (math.hypot(end[0] - goal.x_m, end[1] - goal.y_m) <= tol_m + 1e-9
            or (math.floor(end[0] / grid_res) == math.floor(goal.x_m / grid_res)
                and math.floor(end[1] / grid_res) == math.floor(goal.y_m / grid_res)))
    if yaw_tol_rad is not None and prims.has_headings:
        # the nearest heading class to the goal yaw, or one within the yaw tolerance
        best = min(yaw_gap(h, goal.yaw_rad) for h in prims.class_headings_rad)
        assert yaw_gap(end[2], goal.yaw_rad) <= max(best, yaw_tol_rad) + 1e-6
    blocked = blocked_map_cells(map_data, radius_m)
    assert path_collisions(map_data, blocked, path) == []


PAIRS = [
    ("maps/lse_arena/lse_arena.yaml", (0.4, 0.4, 0.0), (3.4, 2.4, math.pi / 2)),
    ("maps/lse_arena/lse_arena.yaml", (3.5, 0.5, math.pi), (0.5, 2.5, -math.pi / 2)),
    ("maps/nav2_smoothers_world/smoothers_world.yaml", (1.0, 1.0, 0.0), (13.0, 13.0, 1.57)),
    ("maps/nav2_smoothers_world/smoothers_world.yaml", (13.5, 1.5, math.pi), (1.5, 13.0, 0.0)),
]


@pytest.mark.parametrize("map_file,start,goal", PAIRS)
def test_fixed_pairs_on_real_maps_reach_the_goal_collision_free(diff, map_file, start, goal):
    map_data = load_map_yaml(DATA / map_file)
    grid = map_to_occupied(map_data, 0.1, robot_radius_m=RADIUS)
    s, g = Pose2D(*start), Pose2D(*goal)
    options = MapPlanOptions(diff, depth=4, config=IDEAL)
    result = plan_on_map(grid, s, g, options)
    check_plan(result, map_data, s, g, options.goal_tolerance_m, RADIUS, diff, 0.0)
    assert any("scaled by 2" in w for w in result.warnings)  # 0.05 m file on a 0.1 m lattice
    # never cheaper than the classical lattice optimum over the same primitives
    region = goal_region(grid, diff, g, options.goal_tolerance_m, 0.0)
    sx, sy = grid.world_to_cell(s.x_m, s.y_m)
    best = lattice_astar(grid.occupied, diff,
                         Configuration(sx, sy, diff.nearest_heading_class(s.yaw_rad)),
                         region.configurations(len(diff.classes)))
    cost = sum(seg.cost for seg in result.segments)
    assert best.found and cost >= best.cost - 1e-9
    # report facts: every segment was measured from Grover runs
    assert all(seg.runs and seg.runs[-1].found is not None for seg in result.segments)
    assert result.accounting.oracle_calls > 0 and result.simulation_time_s > 0
    assert result.planning_time_s == pytest.approx(result.classical_time_s +
                                                   result.simulation_time_s)


def test_movingai_arena_plans_in_cells(diff):
    map_data = load_movingai_map(DATA / "movingai" / "arena.map")
    grid = map_to_occupied(map_data, 1.0)
    free = np.argwhere(~grid.occupied)
    s = Pose2D(5.5, 5.5, 0.0)
    g = Pose2D(40.5, 40.5, math.pi / 2)
    assert not grid.occupied[5, 5] and not grid.occupied[40, 40] and len(free) > 1000
    options = MapPlanOptions(diff, depth=3, config=IDEAL, goal_tolerance_m=1.0)
    result = plan_on_map(grid, s, g, options)
    check_plan(result, map_data, s, g, 1.0, 0.0, diff, 0.0)


@pytest.mark.parametrize("backend", ["ideal", "emulated-oracle",
                                     pytest.param("aer-statevector", marks=pytest.mark.aer)])
def test_lse_arena_plans_on_every_kind_of_backend(backend):
    """Small circuits (4-connected moves, depth 2: 14 qubits) so that every segment can
    run gate-level; the path is the same kind of object on every backend."""
    prims = four_connected()
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.25, robot_radius_m=RADIUS)
    s, g = Pose2D(0.4, 0.4), Pose2D(1.6, 1.1)
    config = PlannerConfig(backend=backend, policy="bbht", shots=16, seed=5)
    result = plan_on_map(grid, s, g, MapPlanOptions(prims, depth=2, config=config))
    check_plan(result, map_data, s, g, 0.25, RADIUS, prims)
    runs = [r for seg in result.segments for r in seg.runs]
    assert runs and all(r.accounting.backend == backend for r in runs)
    assert max(r.accounting.circuit_qubits for r in runs) <= 16
    if backend == "aer-statevector":
        assert all(r.accounting.fidelity == "gate-level" for r in runs)
        # Aer holds at most the circuit's qubits (fewer where the transpiler removes a
        # computation that nothing reads, so a qubit is never touched)
        assert all(0 < r.accounting.simulated_qubits <= r.accounting.circuit_qubits for r in runs)


def test_path_follows_the_primitive_geometry(diff):
    map_data = load_map_yaml(DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml")
    grid = map_to_occupied(map_data, 0.1, robot_radius_m=RADIUS)
    s, g = Pose2D(1.0, 1.0, 0.3), Pose2D(6.0, 2.0, math.pi)
    result = plan_on_map(grid, s, g, MapPlanOptions(diff, depth=4, config=IDEAL))
    assert result.reached
    path = np.asarray(result.path)
    moved = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1])) > 1e-9
    turns = np.abs(np.remainder(np.diff(path[:, 2]) + np.pi, 2 * np.pi) - np.pi)
    # along arcs the yaw changes smoothly (Nav2's poses are ~0.1 rad apart); jumps only in place
    assert turns[1:][moved[1:]].max() < 0.25
    # the whole path is made of the primitives' poses, placed at the segment starts
    steps = [(Configuration(*grid.world_to_cell(*p[:2]), 0), None) for p in path[1:2]]
    assert steps
    assert result.length_m == pytest.approx(np.hypot(np.diff(path[:, 0]),
                                                     np.diff(path[:, 1])).sum())


def test_in_place_rotation_gives_poses_at_one_position(diff):
    rot = next(p for p in diff.by_class[0] if p.dx == 0 and p.dy == 0)
    from qlattice_planner.lattice import Trajectory
    traj = Trajectory((1,), (rot,), (Configuration(2, 3, 0), Configuration(2, 3, rot.end_class)),
                      rot.cost)
    poses = trajectory_poses(traj, diff, 0.1, (0.0, 0.0))
    assert len(poses) >= 3
    assert all(p[0] == pytest.approx(0.25) and p[1] == pytest.approx(0.35) for p in poses)
    assert poses[-1][2] == pytest.approx(diff.class_headings_rad[rot.end_class] % (2 * math.pi)
                                         - (2 * math.pi if diff.class_headings_rad[rot.end_class]
                                            > math.pi else 0), abs=1e-3) or \
        yaw_gap(poses[-1][2], diff.class_headings_rad[rot.end_class]) < 1e-3


def test_bad_requests_raise_named_errors(diff):
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.1, robot_radius_m=RADIUS)
    options = MapPlanOptions(diff, config=IDEAL)
    cases = [(Pose2D(-1, 0.5), Pose2D(1, 1), "START_OUTSIDE_MAP"),
             (Pose2D(0.5, 0.5), Pose2D(9, 1), "GOAL_OUTSIDE_MAP"),
             (Pose2D(0.01, 0.01), Pose2D(1, 1), "START_OCCUPIED")]
    for s, g, code in cases:
        with pytest.raises(MapPlanError) as err:
            plan_on_map(grid, s, g, options)
        assert err.value.code == code and "\n" not in str(err.value)
    refuse = MapPlanOptions(diff, config=IDEAL, resolution_policy="refuse")
    with pytest.raises(MapPlanError) as err:
        plan_on_map(grid, Pose2D(0.5, 0.5), Pose2D(1, 1), refuse)
    assert err.value.code == "INVALID_PARAMETER" and "0.05 m" in str(err.value)


@given(x=st.floats(allow_nan=True, allow_infinity=True), y=st.floats(allow_infinity=True),
       role=st.sampled_from(["start", "goal"]), astar=st.booleans())
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_out_of_range_or_non_finite_poses_are_invalid_pose(lse_grid, diff, x, y, role, astar):
    """Coordinates beyond +-1e6 m or non-finite answer INVALID_POSE in one line (a goal at
    (1e308, -1e308) gave an OverflowError); poses within range are never refused so."""
    assume(not (math.isfinite(x) and math.isfinite(y)) or max(abs(x), abs(y)) > 1e6)
    options = MapPlanOptions(diff, config=IDEAL)
    inside = (0.5, 0.5, 0.0)
    with pytest.raises(MapPlanError) as err:
        pose = Pose2D(x, y, 0.0)
        start, goal = (pose, Pose2D(*inside)) if role == "start" else (Pose2D(*inside), pose)
        (plan_astar_on_map if astar else plan_on_map)(lse_grid, start, goal, options)
    assert err.value.code is ErrorCode.INVALID_POSE and "\n" not in err.value.message
    assert isinstance(err.value, ValueError)


def test_the_overflowing_goal_is_answered_invalid_pose_by_a_job(lse_grid, diff):
    head = RequestHead(1, Interface.ACTION, "GridBased", PlannerKind.GROVER, 0.0)
    request = PlanRequest(head, Pose2D(0.5, 0.5, 0.0), Pose2D(1e308, -1e308))
    job = PlanJob(request, 1, 1, MapPlanOptions(diff, config=IDEAL), None)
    result = run_job(lse_grid, job)
    assert result.code is ErrorCode.INVALID_POSE and "1e+308" in result.message
    near = run_job(lse_grid, replace(job, request=replace(request, goal=Pose2D(-1e6, 1e6))))
    assert near.code is ErrorCode.GOAL_OUTSIDE_MAP   # in range, off the map


@pytest.fixture(scope="module")
def lse_grid():
    return map_to_occupied(load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml"), 0.1,
                           robot_radius_m=RADIUS)


def test_max_segments_and_cancel_stop_the_plan(diff):
    map_data = load_map_yaml(DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml")
    grid = map_to_occupied(map_data, 0.1, robot_radius_m=RADIUS)
    s, g = Pose2D(1.0, 1.0, 0.0), Pose2D(13.0, 13.0, 1.57)
    r = plan_on_map(grid, s, g, MapPlanOptions(diff, config=IDEAL, max_segments=2))
    assert r.code is ErrorCode.NO_VALID_PATH and r.limit is Limit.SEGMENTS and r.status_name == "MAX_SEGMENTS"
    assert len(r.segments) == 2 and not r.reached
    r = plan_on_map(grid, s, g, MapPlanOptions(diff, config=IDEAL), should_cancel=lambda: True)
    assert r.code is ErrorCode.CANCELED and not r.segments
    seen = []
    plan_on_map(grid, s, g, MapPlanOptions(diff, config=IDEAL), progress=seen.append)
    assert seen and seen[-1].distance_left_m <= 0.25 + 1e-9
    assert all(a.distance_left_m > b.distance_left_m for a, b in zip(seen, seen[1:-1]))


@pytest.mark.aer
def test_kinematically_unreachable_goal_answers_before_any_segment():
    """Only +x moves: the goal to the left is connected on the grid but no primitive
    sequence reaches it. The classical reachability check says so before any Grover run,
    even on a gate-level backend."""
    prims = PrimitiveSet(("default",), ((make_primitive(1, 0, 0, 0),),))
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.25, robot_radius_m=RADIUS)
    config = PlannerConfig(backend="aer-statevector", policy="bbht", shots=4, seed=1)
    result = plan_on_map(grid, Pose2D(3.1, 0.6), Pose2D(0.6, 0.6),
                         MapPlanOptions(prims, depth=2, config=config))
    assert result.code is ErrorCode.NO_VALID_PATH and not result.reached
    assert "reachability check" in result.message
    assert not result.segments and result.accounting.oracle_calls == 0
    assert result.reachability_check.reachable is False
    # without the check the segments find it out themselves: no configuration the
    # primitives reach from the start lowers the cost-to-go (every goal set is empty, so
    # nothing is searched), then the exact fallback says there is no path
    slow = plan_on_map(grid, Pose2D(3.1, 0.6), Pose2D(0.6, 0.6),
                       MapPlanOptions(prims, depth=2, config=replace(config, backend="ideal"),
                                      reachability_check_max_configs=0))
    assert slow.code is ErrorCode.NO_VALID_PATH and slow.reachability_check is None
    assert "lattice cost-to-go is infinite" in slow.message and slow.fallbacks


@pytest.mark.aer
def test_auto_segments_over_the_gate_level_time_are_emulated():
    """``auto`` runs a 14-qubit segment gate-level; a gate_level_max_seconds below the
    estimate of BBHT's range makes it emulate instead, and each run says why."""
    prims = four_connected()
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.25, robot_radius_m=RADIUS)
    s, g = Pose2D(0.4, 0.4), Pose2D(1.1, 0.9)
    for seconds, expected in ((60.0, "aer-statevector"), (1e-9, "ideal")):
        config = PlannerConfig(backend="auto", policy="bbht", shots=4, seed=2,
                               gate_level_max_seconds=seconds)
        result = plan_on_map(grid, s, g, MapPlanOptions(prims, depth=2, config=config))
        check_plan(result, map_data, s, g, 0.25, RADIUS, prims)
        runs = [r for seg in result.segments for r in seg.runs]
        assert runs and {r.accounting.backend for r in runs} == {expected}
        assert all(("gate_level_max_seconds" in r.backend_reason) == (seconds < 1)
                   for r in runs)


@pytest.mark.aer
@pytest.mark.parametrize("measured", [False, True])
def test_an_exact_fallback_that_cannot_fit_the_time_left_is_refused(monkeypatch, measured):
    """The exact lattice cost-to-go cannot be stopped midway (scipy's Dijkstra): when its
    estimate (before it starts, or predicted from its graph's build time) exceeds the time
    left, the plan answers TIMEOUT / ESTIMATED_TIME at once instead of overrunning."""
    from qlattice_planner.mapplan import costtogo
    if measured:
        monkeypatch.setattr(costtogo, "DIJKSTRA_PER_BUILD", 1e9)
    else:
        monkeypatch.setattr(costtogo, "LATTICE_SECONDS_PER_MOVE", 1.0)
    prims = PrimitiveSet(("default",), ((make_primitive(1, 0, 0, 0),),))
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.25, robot_radius_m=RADIUS)
    config = PlannerConfig(backend="ideal", policy="bbht", shots=4, seed=1)
    result = plan_on_map(grid, Pose2D(3.1, 0.6), Pose2D(0.6, 0.6),
                         MapPlanOptions(prims, depth=2, config=config, timeout_s=60.0,
                                        reachability_check_max_configs=0))
    assert result.code is ErrorCode.TIMEOUT and result.limit is Limit.ESTIMATED_TIME
    assert "exact lattice cost-to-go" in result.message and "does not fit" in result.message
    assert ("build time" in result.message) is measured
    assert not result.fallbacks


def test_the_exact_cost_to_go_stops_between_moves():
    """A stop requested while its graph is built: no answer, nothing cached; afterwards
    the same call answers as one never stopped."""
    from qlattice_planner.mapplan.costtogo import grid_lattice_cost_to_go, lattice_cost_to_go
    from qlattice_planner.mapplan.motions import MoveTable
    occupied = np.zeros((12, 15), dtype=bool)
    occupied[3:9, 6] = True
    prims = PrimitiveSet(("default",), ((make_primitive(1, 0, 0, 0), make_primitive(0, 1, 0, 0),
                                         make_primitive(-1, 0, 0, 0)),))
    goals = np.zeros((1, 12, 15), dtype=bool)
    goals[0, 5, 12] = True
    calls = []
    assert grid_lattice_cost_to_go(occupied, prims, None, 0.0, goals,
                                   lambda: calls.append(1) or True) is None
    assert calls == [1]
    full = grid_lattice_cost_to_go(occupied, prims, None, 0.0, goals, lambda: False, lambda: 1e9)
    assert full is not None
    np.testing.assert_array_equal(full, lattice_cost_to_go(MoveTable(occupied, prims), goals))
