"""ESOP synthesis with don't-cares: the cover is exact on the care set."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.quantum.boolean import Cube, esop_cost, evaluate_esop, mcx_cost, synthesize


@st.composite
def partial_functions(draw):
    n = draw(st.integers(0, 8))
    size = 1 << n
    truth = np.array(draw(st.lists(st.booleans(), min_size=size, max_size=size)))
    care = np.array(draw(st.lists(st.booleans(), min_size=size, max_size=size)))
    return truth, care


@settings(max_examples=150, deadline=None)
@given(partial_functions())
def test_cover_matches_on_care_set(fc):
    truth, care = fc
    cubes = synthesize(truth, care)
    got = evaluate_esop(cubes, np.arange(truth.size))
    assert np.array_equal(got[care], truth[care])


@settings(max_examples=60, deadline=None)
@given(partial_functions())
def test_cubes_are_disjoint(fc):
    truth, care = fc
    cubes = synthesize(truth, care)
    inputs = np.arange(truth.size)
    cover = np.zeros(truth.size, dtype=int)
    for c in cubes:
        cover += c.evaluate(inputs)
    assert cover.max(initial=0) <= 1


def test_constant_and_single_literal_functions():
    assert synthesize(np.zeros(8, dtype=bool)) == []
    assert synthesize(np.ones(8, dtype=bool)) == [Cube(())]
    x1 = (np.arange(8) >> 1) & 1 == 1
    assert synthesize(x1) == [Cube(((1, 1),))]


def test_dont_cares_shrink_the_cover():
    # f = x0 AND x1 AND x2, but only inputs with x1 = x2 = 1 occur: f = x0 there.
    inputs = np.arange(8)
    truth = inputs == 7
    care = ((inputs >> 1) & 3) == 3
    full = synthesize(truth)
    partial = synthesize(truth, care)
    assert esop_cost(partial) < esop_cost(full)
    assert partial == [Cube(((0, 1),))]


def test_mcx_cost_grows_with_controls():
    costs = [mcx_cost(k) for k in range(12)]
    assert costs == sorted(costs) and costs[0] == 0 and costs[1] == 1
