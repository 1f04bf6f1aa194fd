"""The gate-level oracle marks exactly the classical solution set and is clean.

The oracle is a classical reversible circuit between the Hadamards (its
relative-phase Toffolis a permutation times a diagonal), so it is run bit by
bit on every basis state of the primitive registers, with its phase, and
compared with an independent itertools enumeration (``helpers_lattice``).
"""

import itertools

import numpy as np
import pytest
from helpers_lattice import (
    PrimSpec,
    Spec,
    bits_per_step,
    build_scenario,
    lattice_specs,
    naive_solutions,
    naive_walk,
    pack,
)
from hypothesis import example, given, settings
from hypothesis import strategies as st

from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.lattice import Configuration, Lattice
from qlattice_planner.quantum.bitsim import run_oracle, simulate
from qlattice_planner.quantum.oracle import (
    MarkKind,
    StateEncoding,
    UpdateKind,
    build_oracle,
    goal_set_layout,
    layout_plan,
    oracle_layout,
)
from qlattice_planner.quantum.oracle.order import feasible_orders as _feasible_orders
from qlattice_planner.quantum.resources import circuit_resources, verify_oracle
from qlattice_planner.results import as_json
from qlattice_planner.scenario import Goal, Scenario, config_dir, load_primitive_file, load_scenario

NAV2_DIFF = config_dir() / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"


def _check(scenario, expected_indices):
    oracle = build_oracle(scenario)
    for relative in (True, False):  # the counted circuit and its exact-MCX twin
        qc = oracle.circuit(relative_phase=relative)
        ops = {inst.operation.name.split("_")[0] for inst in qc.data}
        assert ops <= {"x", "cx", "ccx", "mcx"} | ({"rccx", "rcccx"} if relative else set())
        check = run_oracle(qc, oracle.layout.prim_qubits, oracle.layout.phase)
        assert check.dirty_qubits == [] and check.phase_errors == 0
        assert sorted(np.flatnonzero(check.marked).tolist()) == sorted(expected_indices)
    return oracle


def test_reference_oracle_marks_the_16_solutions(paper):
    enum = enumerate_sequences(paper)
    _check(paper, enum.solution_indices.tolist())
    assert enum.num_solutions == 16


def test_reference_oracle_within_budget(paper):
    """Issue 16: at most 15 qubits and 450 CX (cx+u, level 1); the cost-bounded one too."""
    for bound in (None, 5.3):
        res = circuit_resources(paper, build_oracle(paper, bound))
        assert res["qubits"] <= 15
        assert res["oracle"]["cx"] <= 450
        names = list(res["registers"])
        assert names[:3] == ["p0", "p1", "p2"] and names[-1].startswith("phase")
    layout = oracle_layout(paper)
    assert layout.mark is MarkKind.MATCH and layout.folded and layout.acc is not None


@settings(max_examples=80, deadline=None)
@given(lattice_specs(max_depth=3))
def test_random_scenarios_oracle_matches_naive_enumeration(spec):
    scenario = build_scenario(spec)
    m = scenario.bits_per_step
    expected = [pack(codes, m) for codes in naive_solutions(spec)]
    _check(scenario, expected)


#: An out-of-place step 2 of a folded depth-5 oracle: conf holds 3 states (2 bits), conf3
#: 5 states (3 bits); one width for both left a conf qubit that no gate touched.
OUT_OF_PLACE_NARROWER_CONF = Spec(
    width=1, height=5, classes=["low", "high"],
    prims=[[PrimSpec(dx=0, dy=0, to=0, cells=None, cost=1.0),
            PrimSpec(dx=0, dy=-1, to=0, cells=None, cost=None),
            PrimSpec(dx=0, dy=2, to=1, cells=None, cost=None)],
           [PrimSpec(dx=0, dy=0, to=0, cells=None, cost=None),
            PrimSpec(dx=0, dy=0, to=0, cells=None, cost=None)]],
    start=(0, 0, 0), goals=[(0, 0, None)], depth=5, obstacles=set())


@example(spec=OUT_OF_PLACE_NARROWER_CONF)
@settings(max_examples=40, deadline=None)
@given(lattice_specs(max_depth=5, max_prims=3, max_side=5))
def test_random_deeper_scenarios(spec):
    scenario = build_scenario(spec)
    if scenario.search_space > 1 << 12:
        return
    m = scenario.bits_per_step
    expected = [pack(codes, m) for codes in naive_solutions(spec)]
    _check(scenario, expected)


def test_new_obstacles_change_tables_not_design(paper):
    blocked = paper.with_changes(occupied=paper.occupied.copy())
    blocked.occupied[2, 0] = True  # cell (0, 2): kills both 2-primitive starts via (0,2)
    enum = enumerate_sequences(blocked)
    assert 0 < enum.num_solutions < 16
    oracle = _check(blocked, enum.solution_indices.tolist())
    assert [n for n, _ in oracle.register_names][:3] == ["p0", "p1", "p2"]


def test_unreachable_goal_marks_nothing(paper):
    far = paper.with_changes(goals=(Goal(3, 7),), depth=2)
    assert enumerate_sequences(far).num_solutions == 0
    _check(far, [])


def test_verify_report(paper):
    report = verify_oracle(paper)
    assert report.ok and report.marked == 16 and report.dirty_qubits == ()
    assert report.phase_errors == 0 and as_json(report)["ok"] is True


def test_bitsim_detects_a_dirty_qubit():
    from qiskit import QuantumCircuit
    qc = QuantumCircuit(3)
    qc.cx(0, 2)
    qc.x(1)  # never undone
    state = np.zeros((3, 2), dtype=bool)
    state[0] = [False, True]
    out = simulate(qc, state)
    assert out[2].tolist() == [False, True] and out[1].all()
    check = run_oracle(qc, [0], 2)
    assert check.dirty_qubits == [1] and check.marked.tolist() == [False, True]


def test_bitsim_rejects_non_classical_gates():
    from qiskit import QuantumCircuit
    qc = QuantumCircuit(1)
    qc.h(0)
    with pytest.raises(ValueError, match="not a classical reversible gate"):
        simulate(qc, np.zeros((1, 1), dtype=bool))


def test_depth_one_and_single_configuration_lattices(tmp_path):
    path = tmp_path / "one.yaml"
    path.write_text("lattice: {width: 1, height: 3}\n"
                    "primitives: [{dx: 0, dy: 1}, {dx: 0, dy: 2}]\n"
                    "start: [0, 0]\ngoals: [[0, 2]]\ndepth: 1\n")
    s = load_scenario(path)
    _check(s, [2])
    _check(s.with_changes(depth=3), enumerate_sequences(s.with_changes(depth=3)).solution_indices.tolist())


def _check_cost_bounded(spec, scenario, bound: float) -> None:
    """The oracle below ``bound`` marks exactly the naive solutions cheaper than it, clean."""
    m = scenario.bits_per_step
    expected = [pack(codes, m) for codes, cost in naive_solutions(spec).items()
                if cost < bound - 1e-9]
    oracle = build_oracle(scenario, cost_below=bound)
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == []
    assert sorted(np.flatnonzero(check.marked).tolist()) == sorted(expected)


@settings(max_examples=60, deadline=None)
@given(lattice_specs(max_depth=3), st.floats(0.0, 8.0))
def test_cost_bounded_oracle_matches_naive_enumeration(spec, bound):
    """Grover adaptive search's oracle marks exactly the solutions cheaper than the bound."""
    scenario = build_scenario(spec)
    _check_cost_bounded(spec, scenario, bound)


@settings(max_examples=25, deadline=None)
@given(lattice_specs(max_depth=4, max_prims=3, max_side=5), st.floats(0.0, 8.0))
def test_deeper_cost_bounded_oracle_matches_naive_enumeration(spec, bound):
    """Budget classes merge prefixes, so these oracles relabel codes or go out of place."""
    scenario = build_scenario(spec)
    if scenario.search_space > 1 << 12:
        return
    _check_cost_bounded(spec, scenario, bound)


def _naive_reach(spec, k: int) -> set:
    """Configurations reached by the valid prefixes of k codes (naive walk)."""
    m = bits_per_step(spec)
    return {naive_walk(spec, codes)[0][-1] for codes in itertools.product(range(1 << m), repeat=k)
            if naive_walk(spec, codes) is not None}


def _naive_prefix(spec, k: int, conf) -> tuple[int, ...]:
    m = bits_per_step(spec)
    return next(codes for codes in itertools.product(range(1 << m), repeat=k)
                if naive_walk(spec, codes) is not None and naive_walk(spec, codes)[0][-1] == conf)


def _naive_mark(spec) -> MarkKind:
    """MATCH when from every configuration reached before the last step at most one code
    ends the trajectory in a goal."""
    if spec.depth == 1:
        return MarkKind.DIRECT
    m, d = bits_per_step(spec), spec.depth
    solutions = naive_solutions(spec)
    for conf in _naive_reach(spec, d - 1):
        prefix = _naive_prefix(spec, d - 1, conf)
        if sum(prefix + (c,) in solutions for c in range(1 << m)) > 1:
            return MarkKind.LOOKAHEAD
    return MarkKind.MATCH


def _naive_flag_steps(spec, last: int) -> set[int]:
    """Steps 0..last where some code is invalid after some valid prefix (naive walk)."""
    m = bits_per_step(spec)
    steps = set()
    for k in range(last + 1):
        for prefix in itertools.product(range(1 << m), repeat=k):
            if naive_walk(spec, prefix) is not None and any(
                    naive_walk(spec, prefix + (code,)) is None for code in range(1 << m)):
                steps.add(k)
                break
    return steps


def _config_bits(spec) -> int:
    return sum(max(0, (n - 1).bit_length()) for n in (spec.width, spec.height, spec.num_classes))


def _naive_conf_bits(spec, steps) -> tuple[int, int]:
    """(varying bit-field bits, ceil(log2) of the most configurations) over the
    configurations reached before the given steps (what conf holds)."""
    bx, by = ((n - 1).bit_length() for n in (spec.width, spec.height))
    held, most = set(), 0
    for k in steps:
        reach = _naive_reach(spec, k)
        most = max(most, len(reach))
        held |= {x | (y << bx) | (c << (bx + by)) for x, y, c in reach}
    varying = sum(1 for b in range(_config_bits(spec)) if len({(v >> b) & 1 for v in held}) == 2)
    return varying, (most - 1).bit_length()


def _register_runs(layout, read: int) -> list[range]:
    """The steps 2..read whose states each conf register holds (split after every
    out-of-place update)."""
    cuts = [k for k, u in enumerate(layout.updates, start=2) if u is UpdateKind.OUT_OF_PLACE]
    return [range(lo, hi + 1) for lo, hi in zip([2] + [k + 1 for k in cuts], cuts + [read])]


@example(spec=OUT_OF_PLACE_NARROWER_CONF, bound=None)
@settings(max_examples=60, deadline=None)
@given(lattice_specs(max_depth=5, max_prims=3, max_side=5), st.none() | st.floats(0.0, 8.0))
def test_layout_without_synthesis_is_the_built_oracles(spec, bound):
    scenario = build_scenario(spec)
    if scenario.search_space > 1 << 12:
        return
    layout = oracle_layout(scenario, cost_below=bound)
    oracle = build_oracle(scenario, cost_below=bound)
    assert layout == oracle.layout
    assert layout.num_qubits == oracle.num_qubits == oracle.circuit().num_qubits
    # The register formula of oracle_layout's docstring.
    d, m = spec.depth, bits_per_step(spec)
    conf_bits = sum(len(reg) for reg in layout.conf_registers)
    assert layout.num_qubits == (d * m + conf_bits + len(layout.flags)
                                 + (layout.mark is MarkKind.MATCH and layout.folded) + 1)
    assert (layout.acc is not None) == (layout.mark is MarkKind.MATCH and layout.folded)
    if d <= 3:
        assert layout.folded == (d == 3)
    if d >= 4 and not layout.folded:
        assert layout.updates[-1] is not UpdateKind.OUT_OF_PLACE
    read = d - 2 if layout.folded else d - 1   # the state the mark reads
    assert len(layout.updates) == max(0, read - 2)
    assert (layout.encoding is None) == (read < 2)
    if bound is None:
        assert layout.mark is _naive_mark(spec)
        last_flag = d - 3 if layout.folded and layout.mark is MarkKind.LOOKAHEAD else d - 2
        assert set(layout.flag_steps) == _naive_flag_steps(spec, last_flag)
        if read >= 2:
            # the encoding is chosen over all of conf's steps, each register's width over
            # the states it holds
            varying, numbered = _naive_conf_bits(spec, range(2, read + 1))
            assert (layout.encoding is StateEncoding.NUMBERED) == (numbered < varying)
            for run in _register_runs(layout, read):
                varying, numbered = _naive_conf_bits(spec, run)
                assert all(len(layout.state_qubits[k]) == (
                    numbered if layout.encoding is StateEncoding.NUMBERED else varying)
                    for k in run)
    # no idle qubit: every conf qubit is read or written by some gate
    used = {q for g in oracle.gates for q in (*g.controls, g.target)}
    for reg in layout.conf_registers:
        assert set(reg) <= used


@settings(max_examples=60, deadline=None)
@given(lattice_specs(max_depth=5, max_prims=3, max_side=5), st.integers(0, 2**32 - 1))
def test_goal_set_layout_from_a_placeholder_plan_is_the_goal_sets_own(spec, seed):
    """A segment's width is that of the goal set searched: the layout re-derived from the
    plan of the window's placeholder scenario (goal = start) equals oracle_layout of the
    goal set's scenario, and the built oracle's width (issue 23.9)."""
    scenario = build_scenario(spec)
    lat = scenario.lattice
    placeholder = scenario.with_changes(
        goals=(Goal(scenario.start.x, scenario.start.y, scenario.start.c),))
    rng = np.random.default_rng(seed)
    mask = rng.random(lat.num_configurations) < rng.choice([0.05, 0.3, 0.8])
    goals = tuple(Goal(c.x, c.y, c.c) for c in map(lat.configuration, np.flatnonzero(mask).tolist())) or \
        placeholder.goals
    target = scenario.with_changes(goals=goals)
    layout = goal_set_layout(layout_plan(placeholder), target)
    assert layout == oracle_layout(target)
    if target.search_space <= 1 << 10:
        assert layout.num_qubits == build_oracle(target).num_qubits


def test_three_prefixes_into_one_state_need_an_out_of_place_register():
    """1 cell, classes low/high/mid; mid -> low and low -> low: after step 1 the states mid
    and low both lead to low, with codes 0 and 1 (m = 1): three valid samples share a next
    state, more than the 2 code values can tell apart. At depth 5 the update of step 2
    goes out of place into conf3, and the one of step 3 would too, so the mark folds the
    last two steps instead of a third register."""
    spec = Spec(1, 1, ["low", "high", "mid"],
                [[PrimSpec(0, 0, 0, None, 1.0)], [], [PrimSpec(0, 0, 0, None, None)]],
                (0, 0, 2), [(0, 0, None)], 5)
    scenario = build_scenario(spec)
    layout = oracle_layout(scenario)
    assert layout.updates == (UpdateKind.OUT_OF_PLACE,) and layout.folded
    assert [name for name, _ in layout.registers] == ["p0", "p1", "p2", "p3", "p4", "conf",
                                                      "phase", "conf3"]
    oracle = _check(scenario, [pack(c, 1) for c in naive_solutions(spec)])
    assert oracle.layout == layout


def test_order_search_rule():
    # A transposition of 00 and 11 that fixes 01 and 10: no bit can go first.
    word, target = np.array([0, 3, 1, 2]), np.array([3, 0, 1, 2])
    assert _feasible_orders(word, target, 8) == []
    # A swap of 01 and 10: both orders work, lowest bit first comes first.
    word, target = np.array([1, 2]), np.array([2, 1])
    assert _feasible_orders(word, target, 8) == [(0, 1), (1, 0)]
    assert _feasible_orders(word, target, 8, check_budget=0) == []
    # 6, 7, 3 -> 7, 5, 1: flipping bit 0 first makes 6 and 7 collide. With two tests allowed,
    # lowest-first spends one on {0} and runs out; the search guided by the collision
    # constraints (6 and 7 differ in bit 0 alone, their targets in bit 1 alone) starts with 1.
    word, target = np.array([6, 7, 3]), np.array([7, 5, 1])
    assert _feasible_orders(word, target, 1, check_budget=2) == [(1, 0)]
    assert _feasible_orders(word, target, 1) == [(1, 0)]


def _nav2_window(depth: int, size: int, start_class: int, goal_offset: tuple[int, int]):
    """A size x size window of the Nav2 diff lattice (16 headings), start in the middle,
    a block and a wall as obstacles, the goals a 5 x 5 patch of cells in any heading."""
    prims = load_primitive_file(NAV2_DIFF)
    occupied = np.zeros((size, size), dtype=bool)
    c = size // 2
    occupied[c + 3:c + 6, c - 2:c + 4] = True
    occupied[c - 7, max(0, c - 7):c + 7] = True
    gx, gy = c + goal_offset[0], c + goal_offset[1]
    goals = tuple(Goal(gx + dx, gy + dy) for dx in range(-2, 3) for dy in range(-2, 3)
                  if not occupied[gy + dy, gx + dx])
    return Scenario(Lattice(size, size, prims.classes), prims, Configuration(c, c, start_class),
                    goals, depth, occupied, f"nav2-diff-window-d{depth}")


@pytest.mark.parametrize("depth,size,start_class,goal_offset,qubits", [
    (2, 31, 0, (8, 3), 7),
    (3, 31, 0, (8, 3), 10),
    (3, 31, 6, (-6, 6), 11),
    (3, 31, 9, (-8, -5), 11),
    (4, 21, 0, (6, 2), 19),
])
def test_nav2_heading_window_oracle_matches_classical_enumeration(depth, size, start_class,
                                                                  goal_offset, qubits):
    """Windows of Nav2's 16-heading lattice: many goal codes per state (LOOKAHEAD), at
    depth 4 the states before step 2 numbered in conf (fewer bits than the bit-field)."""
    scenario = _nav2_window(depth, size, start_class, goal_offset)
    enum = enumerate_sequences(scenario)
    assert enum.num_solutions > 0
    layout = oracle_layout(scenario)
    oracle = _check(scenario, enum.solution_indices.tolist())
    assert oracle.layout == layout
    assert layout.num_qubits == qubits
    if depth == 4:
        assert layout.encoding is StateEncoding.NUMBERED
        assert len(layout.conf_registers[0]) < scenario.lattice.config_bits


def test_nav2_heading_window_cost_bounded_oracle():
    """Grover adaptive search's oracle on a heading lattice: only the cheaper solutions."""
    scenario = _nav2_window(3, 31, 6, (-6, 6))
    enum = enumerate_sequences(scenario)
    costs = np.unique(np.round(enum.cost[enum.marked], 9))
    bound = float(costs[len(costs) // 2])
    expected = np.flatnonzero(enum.marked & (enum.cost < bound - 1e-9))
    assert 0 < expected.size < enum.num_solutions
    oracle = build_oracle(scenario, cost_below=bound)
    assert oracle.layout == oracle_layout(scenario, cost_below=bound)
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == []
    assert np.flatnonzero(check.marked).tolist() == expected.tolist()


@settings(max_examples=40, deadline=None)
@given(lattice_specs(max_depth=3), st.floats(0.0, 10.0), st.integers(0, 2**32 - 1))
def test_cost_bounded_oracle_with_terminal_cost(spec, bound, seed):
    """With a terminal cost (a segment's cost-to-go), Grover adaptive search's oracle
    marks exactly the solutions whose cost + terminal(end) is below the bound; +inf
    ends are never marked."""
    scenario = build_scenario(spec)
    lattice = scenario.lattice
    rng = np.random.default_rng(seed)
    terminal = np.round(rng.uniform(0.0, 4.0, lattice.num_configurations), 1)
    terminal[rng.random(lattice.num_configurations) < 0.2] = np.inf
    scenario = scenario.with_changes(terminal_cost=terminal)
    m = scenario.bits_per_step
    expected = []
    for codes, cost in naive_solutions(spec).items():
        x, y, c = naive_walk(spec, codes)[0][-1]
        if cost + terminal[lattice.index(Configuration(x, y, c))] < bound - 1e-9:
            expected.append(pack(codes, m))
    oracle = build_oracle(scenario, cost_below=bound)
    assert oracle.layout == oracle_layout(scenario, cost_below=bound)
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == []
    assert sorted(np.flatnonzero(check.marked).tolist()) == sorted(expected)
    enum = enumerate_sequences(scenario)
    marked = enum.marked & (enum.total_cost(scenario) < bound - 1e-9)
    assert sorted(np.flatnonzero(marked).tolist()) == sorted(expected)


def test_terminal_cost_is_checked(paper):
    n = paper.lattice.num_configurations
    with pytest.raises(ValueError, match="one value per configuration"):
        paper.with_changes(terminal_cost=np.zeros(n + 1))
    with pytest.raises(ValueError, match="NaN"):
        paper.with_changes(terminal_cost=np.full(n, np.nan))
