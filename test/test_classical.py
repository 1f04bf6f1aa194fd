"""Classical reference (enumeration, A*) against the paper's numbers and brute force."""

from __future__ import annotations

import math
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from helpers_lattice import (
    PrimSpec,
    Spec,
    bits_per_step,
    build_scenario,
    is_goal,
    lattice_specs,
    load_paper_spec,
    naive_solutions,
    naive_walk,
    pack,
    write_scenario,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.classical import astar, enumerate_sequences, pack_codes, unpack_codes
from qlattice_planner.scenario import load_scenario

CONFIG = Path(__file__).resolve().parents[1] / "config"
PAPER = CONFIG / "scenarios" / "paper.yaml"


@pytest.fixture(scope="module")
def paper_spec():
    return load_paper_spec(CONFIG)


# ``paper`` (the loaded reference scenario) is the session fixture of conftest.py.


# ---------------------------------------------------------------- paper scenario

def test_paper_search_space_and_count(paper):
    enum = enumerate_sequences(paper)
    assert (paper.bits_per_step, paper.depth) == (3, 3)
    assert enum.search_space == paper.search_space == 512
    assert enum.num_solutions == 16
    assert len(enum.solutions) == 16


def test_paper_trajectory_structure(paper):
    solutions = enumerate_sequences(paper).solutions
    by_primitives = Counter()
    for codes in solutions:
        nonnull = tuple(c for c in codes if c != 0)
        by_primitives[nonnull] += 1
    two = {k: v for k, v in by_primitives.items() if len(k) == 2}
    three = [k for k in by_primitives if len(k) == 3]
    # hand-derived: (0,2)->high then (1,3), or (1,2)->high then (0,3)
    assert set(two) == {(4, 3), (6, 1)}
    assert all(v == 3 for v in two.values())
    for pair in two:  # the null in each of the 3 places
        places = {codes.index(0) for codes in solutions
                  if 0 in codes and tuple(c for c in codes if c != 0) == pair}
        assert places == {0, 1, 2}
    assert len(three) == 10 and all(by_primitives[k] == 1 for k in three)
    assert not any(len(k) < 2 for k in by_primitives)
    assert [4, 0, 3] in solutions


def test_paper_matches_naive_brute_force(paper, paper_spec):
    naive = naive_solutions(paper_spec)
    assert len(naive) == 16
    enum = enumerate_sequences(paper)
    assert {tuple(s) for s in enum.solutions} == set(naive)
    for codes, cost in naive.items():
        i = pack(codes, 3)
        assert enum.marked[i]
        assert enum.cost[i] == pytest.approx(cost)


def test_paper_astar_is_cost_optimal(paper, paper_spec):
    res = astar(paper)
    assert res.found
    naive = naive_solutions(paper_spec)
    enum = enumerate_sequences(paper)
    best = min(naive.values())
    assert best == pytest.approx(2 + math.sqrt(10))  # (0,2) then (1,3), by hand
    assert res.cost == pytest.approx(best)
    assert res.cost == pytest.approx(enum.cost[enum.marked].min())
    assert res.primitives == [4, 3]
    assert [(c.x, c.y, c.c) for c in res.configurations] == [(0, 0, 0), (0, 2, 1), (1, 5, 1)]
    assert res.expansions >= 1


def test_pack_unpack_round_trip():
    assert unpack_codes(pack_codes([4, 0, 3], 3), 3, 3) == [4, 0, 3]
    assert pack_codes([4, 0, 3], 3) == 4 + (3 << 6)
    for i in range(512):
        assert pack_codes(unpack_codes(i, 3, 3), 3) == i
        assert pack(unpack_codes(i, 3, 3), 3) == i


# ---------------------------------------------------------------- property tests

def _scenario(spec: Spec, build: str, data):
    if build == "objects":
        return build_scenario(spec)
    separate = data.draw(st.booleans(), label="separate primitives file")
    null_goal = data.draw(st.booleans(), label="null goal class")
    with tempfile.TemporaryDirectory() as tmp:
        return load_scenario(write_scenario(spec, Path(tmp), separate, null_goal))


def _check_astar(spec: Spec, scenario, naive: dict):
    res = astar(scenario)
    assert res.found == bool(naive)
    if not naive:
        assert res.cost == math.inf and res.primitives == []
        return
    assert math.isclose(res.cost, min(naive.values()), rel_tol=1e-9, abs_tol=1e-9)
    # A*'s own trajectory is valid (independently), within the depth, and costs what it says
    assert len(res.primitives) <= spec.depth
    walk = naive_walk(spec, res.primitives)
    assert walk is not None and is_goal(spec, walk[0][-1])
    assert [(c.x, c.y, c.c) for c in res.configurations] == walk[0]
    assert math.isclose(walk[1], res.cost, rel_tol=1e-9, abs_tol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("build", ["objects", "yaml"])
@given(spec=lattice_specs(), data=st.data())
@settings(max_examples=100, deadline=None)
def test_enumeration_matches_naive_and_astar(build, spec, data):
    scenario = _scenario(spec, build, data)
    m = bits_per_step(spec)
    assert scenario.bits_per_step == m
    enum = enumerate_sequences(scenario)
    assert enum.search_space == 2 ** (m * spec.depth)

    naive = naive_solutions(spec)
    found = {tuple(s) for s in enum.solutions}
    # (b) every enumerated sequence passes the independent validator
    for codes in found:
        walk = naive_walk(spec, codes)
        assert walk is not None, codes
        assert is_goal(spec, walk[0][-1]), codes
    # (c) none is missed, and the indices and costs agree
    assert found == set(naive)
    assert enum.num_solutions == len(naive)
    for codes, cost in naive.items():
        i = pack(codes, m)
        assert enum.marked[i]
        assert math.isclose(enum.cost[i], cost, rel_tol=1e-9, abs_tol=1e-9)
    # (a) A* agrees on reachability and on the cheapest cost
    _check_astar(spec, scenario, naive)


@given(spec=lattice_specs(max_depth=4, max_prims=3))
@settings(max_examples=60, deadline=None)
def test_astar_max_steps_matches_naive(spec):
    """A* bounded to k <= d primitives agrees with brute force at depth k."""
    scenario = build_scenario(spec)
    for k in range(1, spec.depth + 1):
        sub = Spec(spec.width, spec.height, spec.classes, spec.prims, spec.start, spec.goals,
                   k, spec.obstacles)
        naive = naive_solutions(sub)
        res = astar(scenario, max_steps=k)
        assert res.found == bool(naive)
        if naive:
            assert math.isclose(res.cost, min(naive.values()), rel_tol=1e-9, abs_tol=1e-9)
            assert len(res.primitives) <= k


def test_astar_unreachable_reported():
    spec = Spec(3, 3, None, [[PrimSpec(1, 0, 0), PrimSpec(0, 1, 0)]], (0, 0, 0),
                [(2, 2, None)], 3, set())
    res = astar(build_scenario(spec))
    assert not res.found and res.cost == math.inf and res.primitives == []
    assert enumerate_sequences(build_scenario(spec)).num_solutions == 0
    spec.depth = 4
    assert astar(build_scenario(spec)).found
    num = enumerate_sequences(build_scenario(spec)).num_solutions
    assert num == len(naive_solutions(spec)) == 6  # R R U U in any order: C(4, 2)


def test_start_in_goal_costs_nothing():
    spec = Spec(2, 2, None, [[PrimSpec(1, 0, 0)]], (0, 0, 0), [(0, 0, None)], 2, set())
    res = astar(build_scenario(spec))
    assert res.found and res.cost == 0 and res.primitives == []
    naive = naive_solutions(spec)
    assert (0, 0) in naive and min(naive.values()) == 0


# ---------------------------------------------------------------- vectorisation

@pytest.mark.parametrize("wall", [False, True])
def test_enumerates_8_to_the_6(paper, paper_spec, wall):
    """262144 sequences (3 bits, depth 6); agrees with A* and with sampled naive checks."""
    obstacles = {(x, 4) for x in range(4)} if wall else {(1, 3), (2, 3), (0, 6)}
    spec = Spec(paper_spec.width, paper_spec.height, paper_spec.classes, paper_spec.prims,
                paper_spec.start, [(2, 7, None)], 6, obstacles)
    scenario = build_scenario(spec)
    assert scenario.search_space == 8 ** 6 == 262144
    enum = enumerate_sequences(scenario)
    assert enum.search_space == 262144
    res = astar(scenario)
    assert res.found == (enum.num_solutions > 0) == (not wall)
    if not wall:
        assert math.isclose(res.cost, float(enum.cost[enum.marked].min()), rel_tol=1e-9)
    # every marked sequence and a sample of the others, by the naive validator
    rng = np.random.default_rng(6)
    sample = np.union1d(enum.solution_indices, rng.choice(262144, size=3000, replace=False))
    for i in sample:
        codes = unpack_codes(int(i), 3, 6)
        walk = naive_walk(spec, codes)
        ok = walk is not None and is_goal(spec, walk[0][-1])
        assert ok == bool(enum.marked[i]), codes
        if ok:
            assert math.isclose(walk[1], enum.cost[i], rel_tol=1e-9, abs_tol=1e-9)
