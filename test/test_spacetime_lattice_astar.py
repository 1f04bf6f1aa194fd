"""The classical spatiotemporal lattice A* (whole maps) against the timed brute force of
``helpers_moving``: the cheapest trajectory of at most d steps arriving in the goal."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from helpers_lattice import bits_per_step, is_goal, lattice_specs
from helpers_moving import moving_cases, naive_timed_walk, write_moving_scenario
from hypothesis import HealthCheck, given, settings

from qlattice_planner.classical.spacetime_astar import spacetime_lattice_astar
from qlattice_planner.scenario import load_scenario


def naive_best(spec, obstacles) -> float:
    best = math.inf
    codes_n = 1 << bits_per_step(spec)
    for j in range(spec.depth + 1):
        for codes in itertools.product(range(codes_n), repeat=j):
            walk = naive_timed_walk(spec, obstacles, codes)
            if walk is not None and is_goal(spec, walk[0][-1]):
                best = min(best, walk[1])
    return best


@pytest.mark.slow
@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(moving_cases(lattice_specs(max_depth=3, max_prims=4, max_side=5)))
def test_spacetime_lattice_astar_is_the_cheapest_timed_arrival(tmp_path_factory, case):
    spec, obstacles = case
    sc = load_scenario(write_moving_scenario(spec, obstacles, tmp_path_factory.mktemp("st")))
    lat = sc.lattice
    occ = sc.moving_occupancy(sc.depth)
    goal = sc.goal_mask.reshape(lat.num_classes, lat.height, lat.width)
    static = np.zeros((lat.height, lat.width), dtype=bool)
    for x, y in sc.obstacles:
        static[y, x] = True
    got = spacetime_lattice_astar(static, sc.primitives, sc.start, goal, lambda k: occ[k],
                                  np.zeros((lat.height, lat.width)), sc.depth)
    expected = naive_best(spec, obstacles)
    if not math.isfinite(expected):
        assert not got.found
        return
    assert got.found and math.isclose(got.cost, expected, abs_tol=1e-9), (got, expected)
    # the path it returns is itself valid in space-time and arrives where it says
    codes = []
    for conf, prim in got.steps:
        codes.append(0 if prim.is_null else 1 + sc.primitives.by_class[conf.c].index(prim))
    walk = naive_timed_walk(spec, obstacles, codes)
    assert walk is not None and is_goal(spec, walk[0][-1]) and got.arrival_step == len(codes)
