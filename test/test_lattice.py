"""Lattice model invariants, checked against hand-computed values and the naive validator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers_lattice import build_scenario, expected_cells, lattice_specs, naive_step, prim_cells, prim_cost
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.lattice import (
    Configuration,
    Lattice,
    MotionPrimitive,
    PrimitiveSet,
    bits_for,
    build_tables,
    default_swept_cells,
    follow,
    make_primitive,
    occupancy_grid,
)

# ---------------------------------------------------------------- swept cells and cost

@pytest.mark.parametrize("dx, dy, cells", [
    (1, 2, [(1, 1), (1, 2)]),            # the example
    (-1, 2, [(0, 1), (-1, 2)]),
    (0, 3, [(0, 1), (0, 2), (0, 3)]),
    (2, -1, [(1, 0), (2, -1)]),
    (-2, -1, [(-1, 0), (-2, -1)]),
    (3, 1, [(1, 0), (2, 1), (3, 1)]),
    (1, 1, [(1, 1)]),
    (-3, 0, [(-1, 0), (-2, 0), (-3, 0)]),
    (0, 0, []),
])
def test_default_swept_cells_hand_computed(dx, dy, cells):
    assert list(default_swept_cells(dx, dy)) == cells


def test_default_swept_cells_formula():
    for dx in range(-7, 8):
        for dy in range(-7, 8):
            if (dx, dy) == (0, 0):
                continue
            got = list(default_swept_cells(dx, dy))
            assert got == expected_cells(dx, dy), (dx, dy)
            assert len(got) == max(abs(dx), abs(dy))
            assert got[-1] == (dx, dy)  # the end cell is swept


def test_make_primitive_defaults():
    for dx in range(-3, 4):
        for dy in range(-3, 4):
            p = make_primitive(dx, dy, 0, 1)
            assert p.cost == pytest.approx(math.sqrt(dx * dx + dy * dy), abs=0, rel=1e-15)
            assert list(p.cells) == expected_cells(dx, dy)
            assert (p.dx, p.dy, p.start_class, p.end_class) == (dx, dy, 0, 1)


def test_make_primitive_explicit_cells_and_cost():
    p = make_primitive(1, 2, 0, 1, cells=[(1, 1), (1, 2)], cost=2.5)
    assert p.cells == ((1, 1), (1, 2)) and p.cost == 2.5
    # the end cell is always swept, even when the listed cells omit it
    q = make_primitive(2, 0, 0, 0, cells=[(1, 1)])
    assert set(q.cells) == {(1, 1), (2, 0)}
    assert q.cost == 2.0


def test_null_primitive():
    n = MotionPrimitive.null(1)
    assert n.is_null and (n.dx, n.dy, n.cells, n.cost) == (0, 0, (), 0.0)
    assert n.start_class == n.end_class == 1
    assert not make_primitive(1, 0, 0, 0).is_null


# ---------------------------------------------------------------- bits and encodings

@pytest.mark.parametrize("count, bits", [(0, 0), (1, 0), (2, 1), (3, 2), (4, 2), (5, 3),
                                         (8, 3), (9, 4), (16, 4), (17, 5)])
def test_bits_for(count, bits):
    assert bits_for(count) == bits


@pytest.mark.parametrize("n_prims, bits", [(1, 1), (2, 2), (3, 2), (4, 3), (6, 3), (7, 3),
                                           (8, 4), (15, 4), (16, 5)])
def test_bits_per_step(n_prims, bits):
    """Codes 0..n must fit: the null plus n primitives."""
    prims = PrimitiveSet(("a", "b"), (
        tuple(make_primitive(k + 1, 0, 0, 0) for k in range(n_prims)),
        (make_primitive(0, 1, 1, 0),),
    ))
    assert prims.bits_per_step == bits
    assert prims.num_codes == 2 ** bits
    assert prims.max_primitives == n_prims


def test_configuration_index_hand_computed():
    lat = Lattice(3, 5, ("a", "b", "c"))
    assert (lat.x_bits, lat.y_bits, lat.class_bits, lat.config_bits) == (2, 3, 2, 7)
    assert lat.num_configurations == 45
    conf = Configuration(2, 4, 2)
    assert lat.index(conf) == 2 + 3 * (4 + 5 * 2) == 44
    assert lat.bitfield(conf) == 2 | (4 << 2) | (2 << 5) == 82
    paper = Lattice(4, 8, ("low", "high"))
    assert (paper.x_bits, paper.y_bits, paper.class_bits, paper.config_bits) == (2, 3, 1, 6)
    assert paper.index(Configuration(1, 5, 1)) == 53


@given(st.integers(1, 9), st.integers(1, 9), st.integers(1, 5))
@settings(max_examples=60, deadline=None)
def test_configuration_encodings_round_trip(width, height, n_classes):
    lat = Lattice(width, height, tuple(f"c{i}" for i in range(n_classes)))
    seen_index, seen_bits = set(), set()
    for c in range(n_classes):
        for y in range(height):
            for x in range(width):
                conf = Configuration(x, y, c)
                i = lat.index(conf)
                assert 0 <= i < lat.num_configurations
                assert lat.configuration(i) == conf
                b = lat.bitfield(conf)
                assert 0 <= b < 2 ** lat.config_bits
                # decode the bit field by hand
                xb, yb = lat.x_bits, lat.y_bits
                decoded = (b & ((1 << xb) - 1), (b >> xb) & ((1 << yb) - 1), b >> (xb + yb))
                assert decoded == (x, y, c)
                seen_index.add(i)
                seen_bits.add(b)
    assert seen_index == set(range(lat.num_configurations))
    assert len(seen_bits) == lat.num_configurations


def test_occupancy_grid_is_y_x():
    lat = Lattice(3, 2)
    occ = occupancy_grid(lat, [(2, 1), (0, 0)])
    assert occ.shape == (2, 3)
    assert occ[1, 2] and occ[0, 0] and occ.sum() == 2
    assert occupancy_grid(lat, []).sum() == 0


# ---------------------------------------------------------------- tables

def _small_scenario():
    lat = Lattice(3, 4, ("low", "high"))
    prims = PrimitiveSet(lat.classes, (
        (make_primitive(0, 1, 0, 0), make_primitive(1, 2, 0, 1)),
        (make_primitive(0, 2, 1, 1), make_primitive(-1, 1, 1, 0), make_primitive(2, 0, 1, 1)),
    ))
    return lat, prims, occupancy_grid(lat, [(1, 1), (2, 3)])


def test_tables_hand_checked():
    lat, prims, occ = _small_scenario()
    t = build_tables(lat, prims, occ)
    assert t.valid.shape == (4, lat.num_configurations) == t.next.shape == t.cost.shape
    s = lat.index(Configuration(0, 0, 0))
    # (0,1) up from (0,0): free
    assert t.valid[1, s] and t.next[1, s] == lat.index(Configuration(0, 1, 0)) and t.cost[1, s] == 1
    # (1,2) from (0,0) sweeps (1,1): an obstacle
    assert not t.valid[2, s] and t.next[2, s] == s and t.cost[2, s] == 0
    s = lat.index(Configuration(1, 2, 0))
    assert not t.valid[2, s]  # sweeps (2,3), an obstacle (and it is the end cell)
    s = lat.index(Configuration(0, 1, 0))
    assert t.valid[2, s] and t.next[2, s] == lat.index(Configuration(1, 3, 1))
    assert t.cost[2, s] == pytest.approx(math.sqrt(5))
    s = lat.index(Configuration(0, 2, 0))
    assert not t.valid[2, s]  # ends at y = 4, outside the 4-high lattice
    s = lat.index(Configuration(2, 0, 1))
    assert not t.valid[3, s]  # (2,0)+(2,0) leaves the 3-wide lattice
    assert not t.valid[2, s]  # (-1,1) ends on the obstacle (1,1)
    assert t.valid[1, s] and t.next[1, s] == lat.index(Configuration(2, 2, 1)) and t.cost[1, s] == 2


def test_null_always_valid_and_unused_codes_never():
    lat, prims, occ = _small_scenario()
    t = build_tables(lat, prims, occ)
    n = lat.num_configurations
    assert t.valid[0].all()  # even on obstacle configurations
    assert (t.next[0] == np.arange(n)).all() and (t.cost[0] == 0).all()
    low = slice(0, 12)
    assert not t.valid[3, low].any()  # class low has codes 1..2 only
    for code in range(t.num_codes):
        for c in range(lat.num_classes):
            if code > len(prims.by_class[c]):
                assert not t.valid[code, c * 12:(c + 1) * 12].any()
    assert prims.primitive(0, 3) is None and prims.primitive(1, 0).is_null


@given(lattice_specs(max_depth=1))
@settings(max_examples=100, deadline=None)
def test_tables_agree_with_follow_and_naive_step(spec):
    scenario = build_scenario(spec)
    lat, prims, occ = scenario.lattice, scenario.primitives, scenario.occupied
    t = build_tables(lat, prims, occ)
    # the tables cover exactly 2**m codes
    assert t.num_codes == 2 ** max(1, max(len(p) for p in spec.prims).bit_length())
    for s in range(lat.num_configurations):
        conf = lat.configuration(s)
        for code in range(t.num_codes):
            traj = follow(lat, prims, occ, conf, [code])
            assert bool(t.valid[code, s]) == (traj is not None), (conf, code)
            if traj is not None:
                end = traj.configurations[-1]
                assert t.next[code, s] == lat.index(end)
                assert t.cost[code, s] == pytest.approx(traj.cost)
            if (conf.x, conf.y) in spec.obstacles:
                continue  # never occupied by a trajectory; the naive model does not cover it
            naive = naive_step(spec, (conf.x, conf.y, conf.c), code)
            assert bool(t.valid[code, s]) == (naive is not None), (conf, code)
            if naive is None:
                assert t.next[code, s] == s and t.cost[code, s] == 0
                continue
            (nx, ny, nc), cost = naive
            assert t.next[code, s] == lat.index(Configuration(nx, ny, nc))
            assert t.cost[code, s] == pytest.approx(cost)
            end = traj.configurations[-1]
            assert (end.x, end.y, end.c) == (nx, ny, nc)
            assert traj.cost == pytest.approx(cost)
            assert traj.codes == (() if code == 0 else (code,))


@given(lattice_specs())
@settings(max_examples=60, deadline=None)
def test_loaded_primitives_match_spec(spec):
    """Default cells and costs of every primitive equal the spec's own formulas."""
    scenario = build_scenario(spec)
    for c, lst in enumerate(spec.prims):
        for j, p in enumerate(lst, start=1):
            prim = scenario.primitives.primitive(c, j)
            assert (prim.dx, prim.dy, prim.start_class, prim.end_class) == (p.dx, p.dy, c, p.to)
            want = prim_cells(p)
            if (p.dx, p.dy) != (0, 0) and (p.dx, p.dy) not in want:
                want = want + [(p.dx, p.dy)]
            assert list(prim.cells) == want
            assert prim.cost == pytest.approx(prim_cost(p))


def test_scenario_follow_counts_traversal_costs_of_adopted_tables():
    """A trajectory decoded by a scenario with cost-weighted tables costs its primitives'
    lengths plus cost_weight times the costs of the cells it sweeps (hand-computed)."""
    from qlattice_planner.scenario import Goal, Scenario

    lat, prims, occ = _small_scenario()
    cell_cost = np.zeros(occ.shape)
    cell_cost[1, 0] = 0.5   # swept by (0,1) from (0,0): its end cell
    tables = build_tables(lat, prims, occ, cell_cost, cost_weight=4.0)
    scen = Scenario(lat, prims, Configuration(0, 0, 0), (Goal(1, 3, None),), 2, occ)
    plain = scen.follow((1, 2))
    weighted = Scenario(lat, prims, Configuration(0, 0, 0), (Goal(1, 3, None),), 2,
                        occ).use_tables(tables).follow((1, 2))
    assert plain.cost == pytest.approx(1 + math.sqrt(5))
    assert weighted.cost == pytest.approx(1 + math.sqrt(5) + 4.0 * 0.5)
    assert weighted.configurations == plain.configurations
