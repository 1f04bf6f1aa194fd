"""Moving obstacles on the spatiotemporal lattice (issue 17, phase 1): brute force against
``solutions``, A* and ``follow``; the null-wait semantics; the two obstacle forms; the step
tables' guards. The reference is ``helpers_moving``, written from the issue's semantics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_lattice import PrimSpec, Spec, lattice_specs, pack
from helpers_moving import (
    ObstacleSpec,
    line_offsets,
    load_moving_case,
    moving_cases,
    naive_timed_solutions,
    naive_timed_walk,
    occupied_during,
    start_blocked,
    write_moving_scenario,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import qlattice_planner.lattice.moving as moving_module
import qlattice_planner.lattice.spacetime as spacetime_module
from qlattice_planner.classical import astar, enumerate_sequences, unpack_codes
from qlattice_planner.lattice import Lattice, MovingObstacle, occupancy_during
from qlattice_planner.results import ErrorCode
from qlattice_planner.scenario import StartOccupiedError, load_scenario

SETTINGS = settings(max_examples=200, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ---------------------------------------------------------------- brute force

@pytest.mark.slow
@SETTINGS
@given(moving_cases(lattice_specs(max_depth=3, max_prims=5, max_side=5)))
def test_solutions_match_spatiotemporal_brute_force(tmp_path_factory, case):
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    naive = naive_timed_solutions(spec, obstacles)
    enum = enumerate_sequences(scenario)
    assert {tuple(s) for s in enum.solutions} == set(naive)
    m = scenario.bits_per_step
    for codes, cost in naive.items():
        assert math.isclose(enum.cost[pack(codes, m)], cost, abs_tol=1e-9)


@pytest.mark.slow
@SETTINGS
@given(moving_cases(lattice_specs(max_depth=3, max_prims=5, max_side=5)))
def test_astar_is_the_cheapest_timed_solution(tmp_path_factory, case):
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    naive = naive_timed_solutions(spec, obstacles)
    res = astar(scenario)
    assert res.found == bool(naive)
    if not naive:
        assert res.codes == [] and math.isinf(res.cost)
        return
    assert math.isclose(res.cost, min(naive.values()), abs_tol=1e-9)
    if not obstacles:  # the static A* (non-null primitives only)
        assert res.codes == []
        return
    assert tuple(res.codes) in naive and len(res.codes) == spec.depth
    assert math.isclose(naive[tuple(res.codes)], res.cost, abs_tol=1e-9)
    assert res.primitives == [c for c in res.codes if c != 0]
    # the configurations and their times follow from the codes
    walk, _ = naive_timed_walk(spec, obstacles, res.codes)
    moved = [0] + [k + 1 for k, c in enumerate(res.codes) if c != 0]
    assert res.arrival_steps == moved
    assert [(c.x, c.y, c.c) for c in res.configurations] == [walk[k] for k in moved]


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(moving_cases(lattice_specs(max_depth=3, max_prims=4, max_side=4)))
def test_follow_checks_every_step_in_time(tmp_path_factory, case):
    """Scenario.follow (what checks every measured sequence) agrees with the brute force on
    every sequence, and keeps the timing of the valid ones."""
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    m, d = scenario.bits_per_step, scenario.depth
    for index in range(scenario.search_space):
        codes = unpack_codes(index, m, d)
        traj = scenario.follow(codes)
        walk = naive_timed_walk(spec, obstacles, codes)
        assert (traj is None) == (walk is None), codes
        if traj is not None and obstacles:
            assert traj.step_codes == tuple(codes) == traj.identity
            assert traj.arrival_steps == (0,) + tuple(k + 1 for k, c in enumerate(codes) if c)
        elif traj is not None:
            assert traj.step_codes == () and traj.identity == traj.codes


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(moving_cases(lattice_specs(max_depth=3, max_prims=5, max_side=5)))
def test_occupancy_and_step_tables_from_the_definitions(tmp_path_factory, case):
    """The occupancy per step is the definitions' (cells outside dropped); V_k is the static
    V less every move whose cells meet that step's occupancy."""
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    occ = scenario.moving_occupancy(spec.depth)
    for k in range(spec.depth):
        expected = set().union(*(occupied_during(o, k) for o in obstacles)) if obstacles else set()
        inside = {(x, y) for x, y in expected if 0 <= x < spec.width and 0 <= y < spec.height}
        ys, xs = np.nonzero(occ[k])
        assert set(zip(xs.tolist(), ys.tolist())) == inside
        v_k = scenario.step_tables(k).valid
        assert not (v_k & ~scenario.static_tables.valid).any()  # moving obstacles only remove


def test_an_obstacle_always_outside_changes_nothing_but_the_timing(paper):
    """Far outside the lattice an obstacle occupies nothing: the 16 sequences stay valid,
    and each is now its own timed trajectory (12 paths in space)."""
    far = paper.with_changes(moving_obstacles=(MovingObstacle(cells=((-9, 0),), velocity=(0, 1)),))
    enum = enumerate_sequences(far)
    assert np.array_equal(enum.marked, enumerate_sequences(paper).marked)
    trajectories = {far.follow(s).identity for s in enum.solutions}
    spatial = {paper.follow(s).identity for s in enum.solutions}
    assert (len(trajectories), len(spatial)) == (16, 12)
    assert not far.time_tables.time_dependent


def test_without_moving_obstacles_every_step_reads_the_static_tables(paper):
    assert all(paper.step_tables(k) is paper.static_tables for k in range(paper.depth))
    assert paper.tables is paper.static_tables
    assert paper.follow([4, 0, 3]).step_codes == ()  # one trajectory for every null position


# ---------------------------------------------------------------- null-wait semantics

#: A 3x3 column, no classes: code 1 moves up one cell. Start (1, 0), goal (1, 2).
COLUMN = Spec(3, 3, None, [[PrimSpec(0, 1, 0)]], (1, 0, 0), [(1, 2, None)], 3)


def _column(tmp_path, obstacle: ObstacleSpec, depth: int):
    spec = Spec(**{**COLUMN.__dict__, "depth": depth})
    return spec, load_scenario(write_moving_scenario(spec, [obstacle], tmp_path))


@pytest.mark.parametrize("form", ["velocity", "schedule"])
def test_waiting_in_a_cell_the_obstacle_crosses_is_invalid(tmp_path, form):
    """The car crosses row 1 left to right, at (1, 1) during steps 1 and 2. Moving up at once
    and waiting at (1, 1) collides (waiting is not free); so does leaving (1, 1) as the car
    arrives, since the vehicle occupies its cell at the start of a step. Within 4 steps
    nothing is valid; with 5, waiting at the start for three steps is."""
    car = (ObstacleSpec(cells=[(-1, 1)], velocity=(1, 0)) if form == "velocity" else
           ObstacleSpec(schedule=[[(-1, 1)], [(0, 1)], [(1, 1)], [(2, 1)], [(3, 1)]]))
    spec, scenario = _column(tmp_path, car, depth=4)
    for codes in ([1, 0, 1, 0], [1, 0, 0, 1], [1, 1, 0, 0], [0, 0, 1, 1]):
        assert scenario.follow(codes) is None and naive_timed_walk(spec, [car], codes) is None
    assert enumerate_sequences(scenario).num_solutions == 0 == len(naive_timed_solutions(spec, [car]))
    assert not astar(scenario).found
    spec, longer = _column(tmp_path, car, depth=5)
    assert {tuple(s) for s in enumerate_sequences(longer).solutions} == {(0, 0, 0, 1, 1)}
    best = astar(longer)
    assert best.codes == [0, 0, 0, 1, 1] and best.arrival_steps == [0, 4, 5]


def test_waiting_for_the_obstacle_to_pass_is_valid(tmp_path):
    """The car passes (1, 1) during steps 0 and 1: waiting at the start for two steps and then
    moving up is valid; moving up earlier is not."""
    car = ObstacleSpec(cells=[(0, 1)], velocity=(1, 0))
    spec, scenario = _column(tmp_path, car, depth=4)
    assert scenario.follow([0, 0, 1, 1]) is not None
    assert scenario.follow([1, 1, 0, 0]) is None and scenario.follow([0, 1, 1, 0]) is None
    assert {tuple(s) for s in enumerate_sequences(scenario).solutions} == {(0, 0, 1, 1)}
    assert astar(scenario).codes == [0, 0, 1, 1]
    # without the car every null position is valid: 6 sequences, one path in space
    static = scenario.with_changes(moving_obstacles=())
    assert enumerate_sequences(static).num_solutions == 6


def test_a_start_cell_entered_after_boundary_0_is_no_path_not_start_occupied(tmp_path):
    """The car reaches the start cell at boundary 1: during step 0 every code, the wait
    included, meets it, so nothing is valid; the start itself was free at boundary 0."""
    car = ObstacleSpec(cells=[(0, 0)], velocity=(1, 0))
    spec, scenario = _column(tmp_path, car, depth=3)
    assert scenario.start_occupied_by() == []
    assert enumerate_sequences(scenario).num_solutions == 0
    assert not astar(scenario).found


@pytest.mark.parametrize("obstacle", [ObstacleSpec(cells=[(1, 0)], velocity=(0, 1)),
                                      ObstacleSpec(schedule=[[(1, 0), (2, 2)], [(0, 0)]])])
def test_start_occupied_at_boundary_0_is_start_occupied(tmp_path, obstacle):
    obstacle.name = "truck"
    with pytest.raises(StartOccupiedError) as info:
        _column(tmp_path, obstacle, depth=2)
    assert info.value.code is ErrorCode.START_OCCUPIED
    assert info.value.key == "start" and "'truck'" in str(info.value)
    assert "START_OCCUPIED" in str(info.value) and "\n" not in str(info.value)
    assert start_blocked(COLUMN, [obstacle])


# ---------------------------------------------------------------- the two forms

@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(-3, 6), st.integers(-3, 6)), min_size=1, max_size=3),
       st.tuples(st.integers(-1, 1), st.integers(-1, 1)), st.integers(1, 5))
def test_velocity_form_equals_its_schedule(cells, velocity, steps):
    """At most one cell per step along each axis there are no straight-line cells between
    boundaries, so the velocity form is exactly the schedule of its boundary cells."""
    lattice = Lattice(4, 4)
    vx, vy = velocity
    schedule = tuple(tuple((x + b * vx, y + b * vy) for x, y in cells) for b in range(steps + 1))
    fast = occupancy_during(lattice, [MovingObstacle(cells=tuple(cells), velocity=velocity)], steps)
    timed = occupancy_during(lattice, [MovingObstacle(schedule=schedule)], steps)
    assert np.array_equal(fast, timed)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(-4, 8), st.integers(-4, 8)), min_size=1, max_size=3),
       st.tuples(st.integers(-4, 4), st.integers(-4, 4)), st.integers(1, 4))
def test_velocity_form_is_its_schedule_plus_the_straight_line_cells(cells, velocity, steps):
    lattice = Lattice(5, 5)
    vx, vy = velocity
    schedule = tuple(tuple((x + b * vx, y + b * vy) for x, y in cells) for b in range(steps + 1))
    fast = occupancy_during(lattice, [MovingObstacle(cells=tuple(cells), velocity=velocity)], steps)
    timed = occupancy_during(lattice, [MovingObstacle(schedule=schedule)], steps)
    line = np.zeros_like(fast)
    for k in range(steps):
        for x, y in cells:
            for ox, oy in line_offsets(vx, vy):
                px, py = x + k * vx + ox, y + k * vy + oy
                if 0 <= px < 5 and 0 <= py < 5:
                    line[k, py, px] = True
    assert np.array_equal(fast, timed | line)


def test_a_fast_obstacle_blocks_the_cells_between_its_boundaries(tmp_path):
    """A car at 2 cells per step from (-1, 1) is at (1, 1) at boundary 1: during step 0 it
    also passes (0, 1), which only the velocity form's straight-line cell says."""
    spec = Spec(3, 3, None, [[PrimSpec(0, 1, 0)]], (0, 0, 0), [(0, 1, None)], 1)
    fast = ObstacleSpec(cells=[(-1, 1)], velocity=(2, 0))
    as_schedule = ObstacleSpec(schedule=[[(-1, 1)], [(1, 1)], [(3, 1)]])
    assert line_offsets(2, 0) == [(1, 0)]
    assert naive_timed_solutions(spec, [fast]) == {}
    assert naive_timed_solutions(spec, [as_schedule]) == {(1,): 1.0}
    for obstacle, expected in ((fast, 0), (as_schedule, 1)):
        path = write_moving_scenario(spec, [obstacle], tmp_path, name=f"n{expected}")
        assert enumerate_sequences(load_scenario(path)).num_solutions == expected


def test_obstacles_leave_the_lattice(tmp_path):
    """Once outside, an obstacle occupies nothing; a schedule's last entry holds."""
    lattice = Lattice(3, 3)
    leaving = MovingObstacle(cells=((1, 1),), velocity=(2, 0))
    occ = occupancy_during(lattice, [leaving], 4)
    assert occ[0].sum() == 2 and occ[0, 1, 1] and occ[0, 1, 2]  # (3, 1) is outside
    assert not occ[1:].any()
    parked = MovingObstacle(schedule=(((0, 0),), ((0, 1),)))
    occ = occupancy_during(lattice, [parked], 4)
    assert occ[0, 0, 0] and occ[0, 1, 0] and occ[1:, 1, 0].all() and not occ[1:, 0, 0].any()


# ---------------------------------------------------------------- guards

def test_step_table_size_guard(monkeypatch, paper):
    monkeypatch.setattr(spacetime_module, "MAX_STEP_TABLE_ENTRIES", 1000)
    car = paper.with_changes(moving_obstacles=(MovingObstacle(cells=((0, 3),), velocity=(1, 0)),))
    with pytest.raises(ValueError, match=r"step tables of 3 steps x 8 codes x 64 configurations "
                                         r"have 1,536 entries, more than 1,000"):
        enumerate_sequences(car)


def test_occupancy_size_guard(monkeypatch):
    monkeypatch.setattr(moving_module, "MAX_OCCUPANCY_POINTS", 10)
    car = MovingObstacle(cells=((0, 0), (1, 0)), velocity=(3, 0))
    with pytest.raises(ValueError, match="occupy 24 .step, cell. points over 3 steps"):
        occupancy_during(Lattice(4, 4), [car], 3)


@pytest.mark.parametrize("kwargs, match", [
    ({}, "exactly one of the two forms"),
    ({"cells": ((0, 0),), "velocity": (1, 0), "schedule": (((0, 0),),)}, "exactly one"),
    ({"velocity": (1, 0)}, "at least one cell"),
    ({"cells": ((0, 0),), "velocity": (2000, 0)}, "faster than 1024"),
    ({"cells": ((0, 0),), "schedule": (((0, 0),),)}, "not in cells"),
])
def test_moving_obstacle_invariants(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MovingObstacle(**kwargs)
