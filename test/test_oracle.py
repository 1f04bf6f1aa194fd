"""The gate-level oracle marks exactly the classical solution set and is clean.

The oracle is a classical reversible circuit between the Hadamards, so it is
run bit by bit on every basis state of the primitive registers and compared
with an independent itertools enumeration (``helpers_lattice``).
"""

import numpy as np
import pytest
from helpers_lattice import build_scenario, lattice_specs, naive_solutions, pack
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.quantum.bitsim import run_oracle, simulate
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.quantum.resources import circuit_resources, verify_oracle
from qlattice_planner.scenario import Goal, load_scenario


def _check(scenario, expected_indices):
    oracle = build_oracle(scenario)
    qc = oracle.circuit()
    ops = {inst.operation.name.split("_")[0] for inst in qc.data}
    assert ops <= {"x", "cx", "ccx", "mcx"}
    check = run_oracle(qc, oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == []
    assert sorted(np.flatnonzero(check.marked).tolist()) == sorted(expected_indices)
    return oracle


def test_reference_oracle_marks_the_16_solutions(paper):
    enum = enumerate_sequences(paper)
    _check(paper, enum.solution_indices.tolist())
    assert enum.num_solutions == 16


def test_reference_oracle_within_budget(paper):
    res = circuit_resources(paper)
    assert res["qubits"] <= 21
    assert res["oracle"]["cx"] <= 2000
    names = set(res["registers"])
    assert {"p0", "p1", "p2", "conf", "phase"} <= names


@settings(max_examples=80, deadline=None)
@given(lattice_specs(max_depth=3))
def test_random_scenarios_oracle_matches_naive_enumeration(spec):
    scenario = build_scenario(spec)
    m = scenario.bits_per_step
    expected = [pack(codes, m) for codes in naive_solutions(spec)]
    _check(scenario, expected)


@settings(max_examples=25, deadline=None)
@given(lattice_specs(max_depth=4, max_prims=3, max_side=5))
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
    assert report["ok"] and report["marked"] == 16 and report["dirty_qubits"] == []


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


@settings(max_examples=60, deadline=None)
@given(lattice_specs(max_depth=3), st.floats(0.0, 8.0))
def test_cost_bounded_oracle_matches_naive_enumeration(spec, bound):
    """Grover adaptive search's oracle marks exactly the solutions cheaper than the bound."""
    scenario = build_scenario(spec)
    m = scenario.bits_per_step
    expected = [pack(codes, m) for codes, cost in naive_solutions(spec).items()
                if cost < bound - 1e-9]
    oracle = build_oracle(scenario, cost_below=bound)
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == []
    assert sorted(np.flatnonzero(check.marked).tolist()) == sorted(expected)
