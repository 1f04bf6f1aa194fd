"""Grover circuits: state preparation, oracle O, diffuser D, measurement.

The measured classical register ``meas`` holds the primitive registers with
bit i = primitive qubit i, so a measured integer is the sequence index of
:mod:`qlattice_planner.classical.enumerate` (step 0 in the lowest bits).

A circuit is an :class:`IterationBlock` (one O then D, possibly transpiled or
routed once) repeated t times after the state preparation, so t-dependent
circuits never need transpiling again.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

from qiskit import ClassicalRegister, QuantumCircuit, transpile
from qiskit.circuit.library import MCXGate
from qiskit.transpiler import CouplingMap

from .oracle import Gate, Oracle

if TYPE_CHECKING:
    from qiskit.providers import BackendV2
    from qiskit.quantum_info import Statevector
    from qiskit.transpiler import StagedPassManager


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


def grover_iteration(oracle: Oracle, native: bool = False) -> QuantumCircuit:
    """One Grover iteration O then D on the oracle's full width; with ``native`` the
    oracle as X gates and all-ones MCX (:func:`native_oracle_circuit`)."""
    body = native_oracle_circuit(oracle) if native else oracle.circuit()
    qc = body.copy_empty_like(name="grover_iteration")
    qc.compose(body, inplace=True)
    qc.compose(diffuser(len(oracle.layout.prim_qubits)), qubits=oracle.layout.prim_qubits,
               inplace=True)
    return qc


def native_oracle_circuit(oracle: Oracle) -> QuantumCircuit:
    """The oracle with only X and all-ones MCX gates, and few X gates.

    An MCX whose control state has zeros is an all-ones MCX between X gates on
    those controls. Instead of undoing each X right away, every qubit keeps a
    frame (stored inverted or not) and is flipped only when the next gate that
    reads it needs the other polarity; a gate's target never needs a flip (X on
    the target commutes with the MCX). Gates onto one target commute, so each
    such run is reordered greedily to need the fewest flips. Every frame is
    restored at the end. This halves the gate count Aer simulates on the
    reference oracle (``docs/benchmarks.md``); the bit-level verification of the
    test suite runs this circuit too.
    """
    base = oracle.circuit()
    qc = base.copy_empty_like(name="oracle_native")
    order = [q for _, qubits in oracle.register_names for q in qubits]
    bit = {q: qc.qubits[i] for i, q in enumerate(order)}
    inverted: set[int] = set()

    def flips(gate: Gate) -> list[int]:
        need = {c for i, c in enumerate(gate.controls) if not (gate.ctrl_state >> i) & 1}
        return sorted(need.symmetric_difference(inverted & set(gate.controls)))

    def emit(gate: Gate) -> None:
        for q in flips(gate):
            qc.x(bit[q])
            inverted.symmetric_difference_update({q})
        if not gate.controls:
            qc.x(bit[gate.target])
        else:
            qc.append(MCXGate(len(gate.controls)), [bit[c] for c in gate.controls]
                      + [bit[gate.target]])

    gates = oracle.gates
    i = 0
    while i < len(gates):
        j = i
        while j < len(gates) and gates[j].target == gates[i].target:
            j += 1
        run = list(gates[i:j])
        while run:
            nxt = min(range(len(run)), key=lambda k: len(flips(run[k])))
            emit(run.pop(nxt))
        i = j
    for q in sorted(inverted):
        qc.x(bit[q])
    return qc


@dataclass(frozen=True)
class IterationBlock:
    """One Grover iteration as it will be repeated, and where its registers sit.

    Attributes
    ----------
    body : QuantumCircuit
        O then D on ``num_qubits`` qubits, leaving every qubit where it found it.
    prims : list of int
        Positions of the primitive qubits (primitive qubit i at ``prims[i]``).
    phase : int
        Position of the phase qubit.
    """

    body: QuantumCircuit
    prims: list[int]
    phase: int

    @property
    def num_qubits(self) -> int:
        n: int = self.body.num_qubits
        return n


#: Preset pass managers (optimization level 1, seed 0, ``qubits_initially_zero=False``)
#: per noiseless simulator configuration. Building one reads the simulator's whole target,
#: most of what a ``transpile`` call costs (~0.05-0.3 s per segment, 1 s and more the first
#: time); running a kept one gives the same circuit (test_time_budget checks it).
_PASS_MANAGERS: dict[str, StagedPassManager] = {}


def _pass_manager(simulator: BackendV2) -> StagedPassManager:
    """What ``transpile(body, simulator, optimization_level=1, seed_transpiler=0,
    qubits_initially_zero=False)`` runs, kept per simulator configuration (not with a
    noise model, whose target it would have to compare)."""
    from qiskit.transpiler import generate_preset_pass_manager
    options = simulator.options
    key = (None if getattr(options, "noise_model", None) is not None
           else f"{type(simulator).__name__}:{options!r}")
    pm = _PASS_MANAGERS.get(key) if key is not None else None
    if pm is None:
        pm = generate_preset_pass_manager(1, backend=simulator, seed_transpiler=0,
                                          qubits_initially_zero=False)
        if key is not None:
            _PASS_MANAGERS[key] = pm
    return pm


def plain_block(oracle: Oracle, simulator: BackendV2 | None = None) -> IterationBlock:
    """The iteration on the oracle's own qubit order; transpiled once against
    ``simulator`` when given (``qubits_initially_zero=False``: transpiled on its
    own, synthesis must not take the |-> qubit or any other for a clean ancilla)."""
    body = grover_iteration(oracle, native=simulator is not None)
    if simulator is not None:
        body = _pass_manager(simulator).run(body)
        if body.layout is not None and body.layout.final_index_layout() != list(
                range(body.num_qubits)):
            raise RuntimeError("transpiling the Grover iteration moved qubits")
    return IterationBlock(body, list(oracle.layout.prim_qubits), oracle.layout.phase)


def line_routed_block(oracle: Oracle, seed: int = 0) -> IterationBlock:
    """The iteration with every two-qubit gate between neighbours on a line.

    Routed once (Sabre, basis u/cx/swap), then swaps bring every qubit back to
    its initial position, so the block can be repeated. Matrix-product-state
    simulation then never moves qubits itself and the bond dimension stays flat
    across iterations.
    """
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
    return IterationBlock(body, [initial[q] for q in oracle.layout.prim_qubits],
                          initial[oracle.layout.phase])


def repeated_circuit(block: IterationBlock, iterations: int, measure: bool = True,
                     save_each: bool = False, saves: Collection[int] = (),
                     initial_state: Statevector | None = None, start: int = 0,
                     save_state: bool = False) -> QuantumCircuit:
    """|s> on the primitives, |-> on the phase qubit, the block ``iterations`` times,
    then measurement into ``meas`` (bit i = primitive qubit i).

    Aer only: ``saves`` lists the t after which the primitives' exact
    probabilities are saved (label ``t{t}``); ``save_each`` saves after every
    iteration - one simulation, a whole sweep. ``initial_state`` (the
    statevector after ``start`` iterations, saved by an earlier run with
    ``save_state``, label ``state``) continues that run instead of preparing |s>.
    """
    prims, phase = block.prims, block.phase
    end = start + iterations
    at = set(range(start, end + 1)) if save_each else set(saves)
    qc = QuantumCircuit(block.num_qubits, name=f"grover_t{end}")
    if initial_state is None:
        qc.h(prims)
        qc.x(phase)
        qc.h(phase)
    else:
        qc.set_statevector(initial_state)
    for t in range(start, end + 1):
        if t > start:
            qc.compose(block.body, inplace=True)
        if t in at:
            qc.save_probabilities(prims, label=f"t{t}")
    if save_state:
        qc.save_statevector(label="state")
    if measure:
        creg = ClassicalRegister(len(prims), "meas")
        qc.add_register(creg)
        qc.measure(prims, creg)
    return qc


def grover_circuit(oracle: Oracle, iterations: int, measure: bool = True,
                   save_each: bool = False) -> QuantumCircuit:
    """Full gate-level circuit on the oracle's qubits (see :func:`repeated_circuit`)."""
    return repeated_circuit(plain_block(oracle), iterations, measure, save_each)


def line_routed_grover_circuit(oracle: Oracle, iterations: int, measure: bool = True,
                               save_each: bool = False, seed: int = 0) -> QuantumCircuit:
    """The Grover circuit with every two-qubit gate between neighbours on a line
    (see :func:`line_routed_block`); measured bits keep the order of :func:`grover_circuit`."""
    return repeated_circuit(line_routed_block(oracle, seed), iterations, measure, save_each)
