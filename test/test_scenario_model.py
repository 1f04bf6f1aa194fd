"""Scenario stays immutable and a trajectory's cost is computed in one place."""

from __future__ import annotations

import numpy as np
import pytest
from helpers_lattice import build_scenario, lattice_specs, naive_walk
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.lattice import build_tables


@settings(max_examples=40, deadline=None)
@given(lattice_specs(max_depth=3), st.integers(0, 2**32 - 1), st.booleans())
def test_adopted_tables_leave_the_scenario_alone_and_set_the_cost(spec, seed, built_first):
    """use_tables returns a new scenario; the original keeps its own tables. follow()
    charges the tables' cost whether or not they were built before (it charged the
    primitives' own cost until then)."""
    scenario = build_scenario(spec)
    if built_first:
        _ = scenario.static_tables
    rng = np.random.default_rng(seed)
    cell_cost = rng.random(scenario.occupied.shape)
    weighted = build_tables(scenario.lattice, scenario.primitives, scenario.occupied,
                            cell_cost, 2.0)
    adopted = scenario.use_tables(weighted)
    assert adopted is not scenario and adopted.static_tables is weighted
    assert scenario.static_tables is not weighted
    codes = [int(c) for c in rng.integers(0, scenario.primitives.num_codes, spec.depth)]
    plain, costed = scenario.follow(codes), adopted.follow(codes)
    walk = naive_walk(spec, codes)
    assert (plain is None) == (costed is None) == (walk is None)
    if walk is None:
        return
    assert plain.cost == pytest.approx(walk[1])        # the primitives' costs, independently
    expected = sum(float(weighted.cost[c, scenario.lattice.index(conf)])
                   for c, conf in zip(costed.codes, costed.configurations[:-1]))
    assert costed.cost == pytest.approx(expected)
    assert adopted.total_cost(costed) == pytest.approx(costed.cost)
