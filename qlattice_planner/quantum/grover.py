"""Grover circuits: state preparation, oracle O, diffuser D, measurement.

The measured classical register ``meas`` holds the primitive registers with
bit i = primitive qubit i, so a measured integer is the sequence index of
:mod:`qlattice_planner.classical.enumerate` (step 0 in the lowest bits).
"""

from __future__ import annotations

import numpy as np
from qiskit import ClassicalRegister, QuantumCircuit
from qiskit.circuit import CircuitInstruction
from qiskit.circuit.library import DiagonalGate, MCXGate

from .oracle import Oracle


def diffuser(num_qubits: int) -> QuantumCircuit:
    """Standard Grover diffuser 2|s><s| - I (up to global phase) on n qubits."""
    qc = QuantumCircuit(num_qubits, name="diffuser")
    qubits = list(range(num_qubits))
    qc.h(qubits)
    qc.x(qubits)
    if num_qubits == 1:
        qc.z(0)
    else:
        qc.h(num_qubits - 1)
        qc.append(MCXGate(num_qubits - 1), qubits)
        qc.h(num_qubits - 1)
    qc.x(qubits)
    qc.h(qubits)
    return qc


def grover_iteration(oracle: Oracle) -> QuantumCircuit:
    """One Grover iteration O then D on the oracle's full width."""
    qc = oracle.circuit().copy_empty_like(name="grover_iteration")
    qc.compose(oracle.circuit(), inplace=True)
    qc.compose(diffuser(len(oracle.layout.prim_qubits)), qubits=oracle.layout.prim_qubits,
               inplace=True)
    return qc


def grover_circuit(oracle: Oracle, iterations: int, measure: bool = True,
                   save_each: bool = False) -> QuantumCircuit:
    """Full gate-level circuit: |s> on the primitives, |-> on the phase qubit,
    ``iterations`` times O then D, then measure the primitive registers.

    With ``save_each`` the circuit saves the primitive registers' exact
    probabilities after each iteration (labels ``t0``, ``t1``, ...; Aer only)
    instead of measuring, so one simulation yields a whole t-sweep.
    """
    layout = oracle.layout
    qc = oracle.circuit().copy_empty_like(name=f"grover_t{iterations}")
    return _repeat(qc, grover_iteration(oracle), layout.prim_qubits, layout.phase, iterations,
                   measure, save_each)


def _repeat(qc: QuantumCircuit, iteration: QuantumCircuit, prims: list[int], phase: int,
            iterations: int, measure: bool, save_each: bool) -> QuantumCircuit:
    """|s> on ``prims``, |-> on ``phase``, the iteration block repeated, then
    measurement into ``meas`` (bit i = prims[i]) or saved probabilities per t."""
    qc.h(prims)
    qc.x(phase)
    qc.h(phase)
    if save_each:
        qc.save_probabilities(prims, label="t0")
    for t in range(iterations):
        qc.compose(iteration, inplace=True)
        if save_each:
            qc.save_probabilities(prims, label=f"t{t + 1}")
    if measure:
        creg = ClassicalRegister(len(prims), "meas")
        qc.add_register(creg)
        qc.measure(prims, creg)
    return qc


def compiled_circuit(marked: np.ndarray, iterations: int, measure: bool = True,
                     save_each: bool = False) -> QuantumCircuit:
    """Grover over the primitive qubits alone with the oracle as a ±1 diagonal.

    ``marked[i]`` is the verified oracle output on sequence index i; the
    diagonal is exactly the phase the gate-level oracle applies.
    """
    n = int(marked.size).bit_length() - 1
    qc = QuantumCircuit(n, name=f"compiled_grover_t{iterations}")
    qubits = list(range(n))
    qc.h(qubits)
    phase = CircuitInstruction(DiagonalGate(list(np.where(marked, -1.0, 1.0))),
                               tuple(qc.qubits))
    dif = diffuser(n)
    if save_each:
        qc.save_probabilities(qubits, label="t0")
    for t in range(iterations):
        qc._append(phase)  # one shared instruction: append() would re-validate 2**n entries
        qc.compose(dif, inplace=True)
        if save_each:
            qc.save_probabilities(qubits, label=f"t{t + 1}")
    if measure:
        creg = ClassicalRegister(n, "meas")
        qc.add_register(creg)
        qc.measure(qubits, creg)
    return qc


def line_routed_grover_circuit(oracle: Oracle, iterations: int, measure: bool = True,
                               save_each: bool = False, seed: int = 0) -> QuantumCircuit:
    """The Grover circuit with every two-qubit gate between neighbours on a line.

    One iteration is routed once (Sabre, basis u/cx/swap), followed by swaps
    that bring every qubit back to its initial position, and that block is
    repeated. Matrix-product-state simulation then never moves qubits itself,
    so the bond dimension stays flat across iterations. Measured bits keep the
    order of :func:`grover_circuit` (bit i = primitive qubit i).
    """
    from qiskit import transpile
    from qiskit.transpiler import CouplingMap

    n = oracle.num_qubits
    routed = transpile(grover_iteration(oracle), basis_gates=["u", "cx", "swap"],
                       coupling_map=CouplingMap.from_line(n), optimization_level=1,
                       seed_transpiler=seed, qubits_initially_zero=False)
    initial = routed.layout.initial_index_layout(filter_ancillas=True)
    final = routed.layout.final_index_layout(filter_ancillas=True)
    body = QuantumCircuit(n, name="grover_iteration_line")
    body.compose(routed, inplace=True)
    # Odd-even transposition sort of the final positions back to the initial ones.
    goal_of = [0] * n  # goal_of[physical position] = initial position of the qubit there
    for virtual in range(n):
        goal_of[final[virtual]] = initial[virtual]
    for rnd in range(n):
        for p in range(rnd % 2, n - 1, 2):
            if goal_of[p] > goal_of[p + 1]:
                goal_of[p], goal_of[p + 1] = goal_of[p + 1], goal_of[p]
                body.swap(p, p + 1)
    prims = [initial[q] for q in oracle.layout.prim_qubits]
    qc = QuantumCircuit(n, name=f"grover_line_t{iterations}")
    return _repeat(qc, body, prims, initial[oracle.layout.phase], iterations, measure, save_each)
