"""Issue 16: the oracle as counted, exported to OpenQASM and re-simulated from the file;
fault-tolerant estimates from Microsoft's resource estimator (skipped without it)."""

import json
import math

import numpy as np
import pytest
from qiskit import QuantumCircuit
from qiskit.quantum_info import Statevector

from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.quantum import fault_tolerant as ft
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.quantum.resources import (
    counted_circuit,
    export_qasm,
    load_qasm,
    oracle_resources,
)
from qlattice_planner.results import as_json
from qlattice_planner.scenario import Goal
from qlattice_planner.studies.costs import count_solutions, plan_cost

needs_estimator = pytest.mark.skipif(not ft.available(),
                                     reason="the resource estimator (qdk) is not installed")


def _oracle_statevector(circuit: QuantumCircuit, prim_names, phase_name) -> np.ndarray:
    """|s> on the primitive registers, |-> on the kickback qubit, the circuit applied; the
    amplitudes over (primitive index, phase qubit), every other qubit projected on 0."""
    regs = {r.name: r for r in circuit.qregs}
    prims = [circuit.find_bit(q).index for name in prim_names for q in regs[name]]
    phase = circuit.find_bit(regs[phase_name][0]).index
    prep = QuantumCircuit(circuit.num_qubits)
    prep.h(prims)
    prep.x(phase)
    prep.h(phase)
    state = Statevector(prep).evolve(circuit).data
    n = len(prims)
    idx = np.arange(1 << n)
    out = np.zeros((1 << n, 2), dtype=complex)
    for ph in (0, 1):
        basis = np.zeros_like(idx)
        for i, q in enumerate(prims):
            basis |= ((idx >> i) & 1) << q
        basis |= ph << phase
        out[:, ph] = state[basis]
    rest = np.abs(state) ** 2
    return out, float(rest.sum() - (np.abs(out) ** 2).sum())


@pytest.mark.slow
@pytest.mark.parametrize("version,suffix", [(2, ".qasm"), (3, ".qasm3")])
@pytest.mark.parametrize("depth,bound", [(3, None), (3, 5.3), (2, None)])
def test_exported_qasm_reloads_and_its_statevector_is_the_oracle(paper, tmp_path, version, suffix,
                                                                depth, bound):
    """Written exactly as counted, read back by Qiskit's own parsers, simulated by
    statevector: (-1)^f(x) |x> |->, every work qubit back to 0, f = the classical
    solutions (cost-bounded too)."""
    if version == 3:
        pytest.importorskip("qiskit_qasm3_import")
    scenario = paper.with_changes(depth=depth)
    oracle = build_oracle(scenario, bound)
    path = tmp_path / f"oracle{suffix}"
    assert export_qasm(oracle, path) == version
    loaded = load_qasm(path.read_text())
    counted = counted_circuit(oracle.circuit())
    assert loaded.count_ops() == counted.count_ops() and loaded.num_qubits == oracle.num_qubits
    names = [r.name for r in loaded.qregs]
    d = scenario.depth
    assert names[:d] == [f"p{k}" for k in range(d)]
    phase_name = next(n for n in names if n.startswith("phase"))
    amp, leak = _oracle_statevector(loaded, names[:d], phase_name)
    enum = enumerate_sequences(scenario)
    marked = enum.marked
    if bound is not None:
        marked = marked & (enum.cost < bound - 1e-9)
    n = scenario.search_space
    sign = np.where(marked, -1.0, 1.0)
    minus = np.array([1.0, -1.0]) / math.sqrt(2)
    expected = sign[:, None] * minus[None, :] / math.sqrt(n)
    phase = amp.ravel() @ expected.ravel().conj()   # a global phase is allowed
    assert abs(abs(phase) - 1.0) < 1e-9 and leak < 1e-9
    np.testing.assert_allclose(amp, expected * phase, atol=1e-9)


def test_resources_are_typed_and_name_what_they_count(paper):
    r = oracle_resources(paper)
    assert r.qubits == 13 and dict(r.registers)["phase"] == 1 and r.mark == "match"
    assert 0 < r.oracle.cx <= 450 and r.iteration.cx > r.oracle.cx
    assert json.loads(json.dumps(as_json(r)))["oracle"]["cx"] == r.oracle.cx


@pytest.mark.parametrize("depth,goal,bound", [(3, (1, 5), None), (3, (1, 5), 5.3),
                                              (4, (2, 7), None), (2, (0, 4), None)])
def test_solutions_are_counted_without_enumerating(paper, depth, goal, bound):
    s = paper.with_changes(depth=depth, goals=(Goal(*goal),))
    enum = enumerate_sequences(s)
    marked = enum.marked if bound is None else enum.marked & (enum.cost < bound - 1e-9)
    assert count_solutions(s, bound) == int(marked.sum())


def test_plan_cost_without_the_estimator_says_so(paper):
    cost = plan_cost(paper, fault_tolerant=False)
    assert cost.fault_tolerant is None and "not estimated" in cost.fault_tolerant_note
    assert cost.calls.num_solutions == 16 and abs(cost.calls.bbht - 3.388) < 1e-3
    assert cost.calls.random == 32.0


@needs_estimator
def test_fault_tolerant_estimate_counts_the_circuit_as_given(paper):
    """The estimator's T count is the Clifford+T circuit's own (t + tdg, 4 per Toffoli
    as T states), no rotations; the search is BBHT's expected calls of iterations."""
    oracle = build_oracle(paper)
    ct = ft.clifford_t(oracle.circuit())
    ops = ct.count_ops()
    cost = plan_cost(paper, ft.Assumptions(), oracle)
    call = cost.fault_tolerant.oracle_call
    assert call.t_count == ops.get("t", 0) + ops.get("tdg", 0)
    assert call.toffoli_count == ops.get("ccx", 0) and call.counts.rotation_count == 0
    assert call.t_states == call.t_count + 4 * call.toffoli_count
    assert call.counts.num_qubits == oracle.num_qubits <= call.logical_qubits
    search = cost.fault_tolerant.search
    k = cost.fault_tolerant.search_calls
    assert k == math.ceil(cost.calls.bbht)
    assert search.counts.t_count == k * cost.fault_tolerant.iteration.counts.t_count
    assert search.runtime_s > cost.fault_tolerant.iteration.runtime_s > 0
    assert call.physical_qubits > call.logical_qubits and call.code_distance >= 3


@needs_estimator
def test_better_qubits_need_fewer_physical_qubits(paper):
    oracle = build_oracle(paper)
    worse = ft.estimate_circuit(oracle.circuit(), ft.Assumptions("qubit_gate_ns_e3"), "x")
    better = ft.estimate_circuit(oracle.circuit(), ft.Assumptions("qubit_gate_ns_e4"), "x")
    assert better.physical_qubits < worse.physical_qubits
    assert better.code_distance < worse.code_distance
    with pytest.raises(ValueError, match="qubit model"):
        ft.Assumptions("qubit_gate_ps_e9")
    with pytest.raises(ValueError, match="resource estimator"):
        ft.estimate_circuit(oracle.circuit(), ft.Assumptions(qec_scheme="floquet_code"), "x")
