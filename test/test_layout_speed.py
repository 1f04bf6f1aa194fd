"""The fast paths of the oracle layout give the answers of the slow ones (issue 23.6/23.9).

- :func:`feasible_orders` skips its second, guided search when the first one ended
  within its budget, and keeps answers by the content of its inputs: checked against
  both searches run as before (:func:`_two_phase_reference`, written from the rule of
  the module doc with the module's own search steps), with random budgets.
- the relabelling of merged codes and the packing of varying bits, vectorised, equal
  the sample-by-sample and bit-by-bit rules they replace (written out here).
- :func:`goal_set_layout` reads the accept table at the states before the last step from
  the scenario's tables instead of building the goal set's machine: checked against
  :func:`oracle_layout` of the goal set (which builds it), with and without moving
  obstacles.
"""

from __future__ import annotations

import numpy as np
from helpers_lattice import build_scenario, lattice_specs
from helpers_moving import moving_cases, write_moving_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qlattice_planner.quantum.oracle import goal_set_layout, layout_plan, oracle_layout
from qlattice_planner.quantum.oracle import layout as layout_mod
from qlattice_planner.quantum.oracle import order as order_mod
from qlattice_planner.scenario import Goal, load_scenario


def _two_phase_reference(word: np.ndarray, target: np.ndarray, max_orders: int,
                         budget: int) -> list[tuple[int, ...]]:
    """Both searches as the order search ran them before: lowest bit first with the
    distinctness test, then, when that found nothing, guided by the collision constraints."""
    diff = word ^ target
    changing = int(np.bitwise_or.reduce(diff)) if diff.size else 0
    bits = [b for b in range(changing.bit_length()) if changing >> b & 1]

    def collides(mask: int) -> bool:
        moved = word ^ (diff & mask)
        return len(set(moved.tolist())) != len(moved)

    found, _ = order_mod._order_search(changing, bits, lambda mask: bits, collides, {0: True},
                                       max_orders, budget)
    if found or word.size > order_mod._MAX_CONSTRAINT_SAMPLES:
        return found
    low, high = order_mod._collision_constraints(word, target, changing)

    def guided(mask: int) -> list[int]:
        open_high = high[(high & mask) == 0]
        return sorted(bits, key=lambda b: (-int(np.count_nonzero(open_high >> b & 1)), b))

    def violates(mask: int) -> bool:
        return bool((((low & ~mask) == 0) & ((high & mask) == 0)).any())

    return order_mod._order_search(changing, bits, guided, violates, {0: True}, max_orders,
                                   budget)[0]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), bits=st.integers(2, 6), size=st.integers(2, 40),
       max_orders=st.sampled_from([1, 2, 10**6]), budget=st.integers(0, 80))
def test_feasible_orders_equal_both_searches_run_in_full(data, bits, size, max_orders, budget):
    size = min(size, 1 << bits)
    word = np.array(data.draw(st.permutations(range(1 << bits)))[:size], dtype=np.int64)
    target = np.array(data.draw(st.permutations(range(1 << bits)))[:size], dtype=np.int64)
    want = _two_phase_reference(word, target, max_orders, budget)
    order_mod.clear_order_cache()
    assert order_mod.feasible_orders(word, target, max_orders, budget) == want
    # the kept answer (same content, new arrays) is the same; another budget is its own key
    assert order_mod.feasible_orders(word.copy(), target.copy(), max_orders, budget) == want
    assert order_mod.feasible_orders(word, target, max_orders, budget + 1) == \
        _two_phase_reference(word, target, max_orders, budget + 1)


def test_order_cache_is_bounded():
    order_mod.clear_order_cache()
    word = np.array([1, 2], dtype=np.int64)
    for k in range(order_mod.ORDER_CACHE_SIZE + 25):
        order_mod.feasible_orders(word, word[::-1].copy(), 1, k)
    assert len(order_mod._ORDER_CACHE) == order_mod.ORDER_CACHE_SIZE


def _goals_of(scenario, rng):
    lat = scenario.lattice
    mask = rng.random(lat.num_configurations) < rng.choice([0.05, 0.3, 0.8])
    goals = tuple(Goal(c.x, c.y, c.c) for c in map(lat.configuration, np.flatnonzero(mask).tolist()))
    return goals or (Goal(scenario.start.x, scenario.start.y, scenario.start.c),)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(moving_cases(lattice_specs(max_depth=4, max_prims=3, max_side=4)), st.integers(0, 2**32 - 1))
def test_goal_set_layout_with_moving_obstacles_is_the_goal_sets_own(tmp_path_factory, case, seed):
    spec, obstacles = case
    scenario = load_scenario(write_moving_scenario(spec, obstacles, tmp_path_factory.mktemp("gl")))
    placeholder = scenario.with_changes(
        goals=(Goal(scenario.start.x, scenario.start.y, scenario.start.c),))
    target = scenario.with_changes(goals=_goals_of(scenario, np.random.default_rng(seed)))
    assert goal_set_layout(layout_plan(placeholder), target) == oracle_layout(target)


@settings(max_examples=60, deadline=None)
@given(lattice_specs(max_depth=6, max_prims=4, max_side=5), st.integers(0, 2**32 - 1))
def test_goal_set_layout_reuses_one_plan_for_many_goal_sets(spec, seed):
    """One window plan, several goal sets in turn (as a segment tries its ladder): each
    layout is that goal set's own."""
    scenario = build_scenario(spec)
    plan = layout_plan(scenario.with_changes(
        goals=(Goal(scenario.start.x, scenario.start.y, scenario.start.c),)))
    rng = np.random.default_rng(seed)
    for _ in range(3):
        target = scenario.with_changes(goals=_goals_of(scenario, rng))
        assert goal_set_layout(plan, target) == oracle_layout(target)


def _relabelled_one_by_one(next_enc, codes, m):
    g = codes.copy()
    used: dict[int, set[int]] = {}
    clashes = []
    for i, (n, c) in enumerate(zip(next_enc.tolist(), codes.tolist())):
        taken = used.setdefault(n, set())
        if c in taken:
            clashes.append(i)
        else:
            taken.add(c)
    for i in clashes:
        taken = used[int(next_enc[i])]
        free = next((v for v in range(1 << m) if v not in taken), None)
        if free is None:
            return None
        taken.add(free)
        g[i] = free
    return g


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 3), st.lists(st.tuples(st.integers(0, 6), st.integers(0, 7)), max_size=40))
def test_relabelled_codes_equal_the_sample_by_sample_rule(m, samples):
    nxt = np.array([n for n, _ in samples], dtype=np.int64)
    codes = np.array([c % (1 << m) for _, c in samples], dtype=np.int64)
    want = _relabelled_one_by_one(nxt, codes, m)
    got = layout_mod._relabelled_codes(nxt, codes, m)
    assert (got is None) == (want is None)
    if want is not None:
        assert got.tolist() == want.tolist()


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 2**12 - 1), max_size=30), st.lists(st.integers(0, 2**12 - 1),
                                                                   max_size=30))
def test_pack_varying_equals_the_bit_by_bit_rule(held, values):
    held_a, values_a = np.array(held, dtype=np.int64), np.array(values, dtype=np.int64)
    varying = [b for b in range(12)
               if held_a.size and ((held_a >> b) & 1).min() != ((held_a >> b) & 1).max()]
    want = np.zeros_like(values_a)
    for i, b in enumerate(varying):
        want |= ((values_a >> b) & 1) << i
    got, width = layout_mod._pack_varying(values_a, held_a, 12)
    assert width == len(varying) and got.tolist() == want.tolist()
