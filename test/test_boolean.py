"""ESOP synthesis with don't-cares: the cover is exact on the care set."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.quantum.boolean import (
    ConflictingSamplesError,
    Cube,
    esop_cost,
    evaluate_esop,
    mcx_cost,
    synthesize,
    synthesize_samples,
)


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


def _trivial_bound(ones: int, zeros: int, n: int) -> int:
    """Cost of the cheaper of two covers anyone can write: one n-literal cube per
    1-sample, or the constant cube XOR one n-literal cube per 0-sample."""
    return min(ones, zeros + 1) * mcx_cost(n) if ones else 0


@settings(max_examples=60, deadline=None)
@given(partial_functions())
def test_cover_is_no_dearer_than_the_trivial_covers(fc):
    truth, care = fc
    n = truth.size.bit_length() - 1
    cubes = synthesize(truth, care)
    ones = int(np.count_nonzero(truth & care))
    assert esop_cost(cubes) <= _trivial_bound(ones, int(np.count_nonzero(~truth & care)), n)


@st.composite
def sparse_functions(draw):
    """Wide functions known on a few inputs only, as the oracle's are."""
    n = draw(st.integers(1, 40))
    count = draw(st.integers(1, min(60, 1 << n)))
    inputs = draw(st.lists(st.integers(0, (1 << n) - 1), min_size=count, max_size=count,
                           unique=True))
    values = draw(st.lists(st.booleans(), min_size=count, max_size=count))
    return np.array(inputs, dtype=np.int64), np.array(values, dtype=bool), n


@settings(max_examples=150, deadline=None)
@given(sparse_functions(), st.randoms(use_true_random=False))
def test_sparse_wide_functions_are_covered_on_their_samples(fn, rnd):
    inputs, values, n = fn
    order = list(range(n))
    rnd.shuffle(order)
    cubes = synthesize_samples(inputs, values, n, variable_order=tuple(order))
    assert np.array_equal(evaluate_esop(cubes, inputs), values)
    assert all(0 <= v < n and val in (0, 1) for c in cubes for v, val in c.literals)
    ones = int(values.sum())
    assert esop_cost(cubes) <= _trivial_bound(ones, values.size - ones, n)


def test_samples_may_repeat_but_not_conflict():
    inputs = np.array([3, 5, 3, 9])
    cubes = synthesize_samples(inputs, np.array([True, False, True, False]), 4)
    assert evaluate_esop(cubes, np.array([3, 5, 9])).tolist() == [True, False, False]
    with pytest.raises(ConflictingSamplesError, match="both values"):
        synthesize_samples(inputs, np.array([True, False, False, False]), 4)
    with pytest.raises(ValueError, match=r"inputs must lie in \[0, 2\*\*3\)"):
        synthesize_samples(np.array([8]), np.array([True]), 3)
    with pytest.raises(ValueError, match="2 inputs but 1 values"):
        synthesize_samples(np.array([1, 2]), np.array([True]), 3)
    with pytest.raises(ValueError, match=r"variable_order \[2, 0\] is not a permutation of 0..2"):
        synthesize_samples(np.array([1, 2]), np.array([True, False]), 3, variable_order=(2, 0))


def test_complement_cover_when_f_is_mostly_one():
    # f = NOT (x0 AND x1 AND x2) on all 8 inputs: X gate XOR one 3-control cube.
    inputs = np.arange(8)
    cubes = synthesize(inputs != 7)
    assert esop_cost(cubes) == mcx_cost(0) + mcx_cost(3)
    assert np.array_equal(evaluate_esop(cubes, inputs), inputs != 7)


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
