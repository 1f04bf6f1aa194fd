"""Bit-level simulation of classical reversible circuits, relative phases included.

Between its Hadamards the oracle maps every basis state to one basis state
times a phase: its gates are X, CX, CCX and MCX (permutations) and the
relative-phase Toffolis ``rccx`` / ``rcccx`` (a permutation times a diagonal).
So it can be run on every basis state of the primitive registers at once with
numpy boolean arrays and one complex phase per input. This verifies the
gate-level circuit itself, independently of the tables it was generated from:
its exact phase function, that every other qubit comes back, and that the
relative phases cancel (the accumulated phase of every input is 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from qiskit import QuantumCircuit
from qiskit.circuit import ControlledGate, Gate, Operation
from qiskit.circuit.library import XGate
from qiskit.quantum_info import Operator

#: |phase - 1| below this counts as 1 (the gates' matrices are floats).
PHASE_TOLERANCE = 1e-9


#: (name, qubits, parameters) of a gate -> its (permutation, phase), computed once.
_MONOMIALS: dict[tuple[str, int, tuple[float, ...]], tuple[np.ndarray, np.ndarray]] = {}


def _monomial(op: Gate) -> tuple[np.ndarray, np.ndarray]:
    """(permutation, phase) of a gate whose matrix has one nonzero per column:
    basis state i goes to ``phase[i] |perm[i]>``. ValueError for any other gate."""
    key = (op.name, op.num_qubits, tuple(float(p) for p in op.params))
    if key not in _MONOMIALS:
        _MONOMIALS[key] = _monomial_of(Operator(op).data, op.name)
    return _MONOMIALS[key]


def _monomial_of(matrix: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    rows = np.argmax(np.abs(matrix), axis=0)
    phases = matrix[rows, np.arange(matrix.shape[1])]
    rest = matrix.copy()
    rest[rows, np.arange(matrix.shape[1])] = 0
    if not (np.allclose(np.abs(phases), 1.0) and np.allclose(rest, 0.0)
            and np.unique(rows).size == rows.size):
        raise ValueError(f"gate {name!r} is not a classical reversible gate")
    return rows.astype(np.int64), phases


def _is_x_family(op: Operation) -> bool:
    return isinstance(op, XGate) or (isinstance(op, ControlledGate)
                                     and isinstance(op.base_gate, XGate))


def simulate_with_phase(circuit: QuantumCircuit, state: np.ndarray,
                        phase: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Apply the circuit to ``state[qubit, input]`` (bool); returns the new state and
    the phase each input picked up (start: ``phase``, default 1)."""
    state = state.copy()
    phase = (np.ones(state.shape[1], dtype=complex) if phase is None
             else np.asarray(phase, dtype=complex).copy())
    index = {q: i for i, q in enumerate(circuit.qubits)}
    for inst in circuit.data:
        op = inst.operation
        if op.name == "barrier":
            continue
        qubits = [index[q] for q in inst.qubits]
        if isinstance(op, XGate):
            state[qubits[0]] ^= True
            continue
        if _is_x_family(op):
            controls, target = qubits[:-1], qubits[-1]
            ctrl_state = op.ctrl_state
            fire = np.ones(state.shape[1], dtype=bool)
            for i, c in enumerate(controls):
                fire &= state[c] if (ctrl_state >> i) & 1 else ~state[c]
            state[target] ^= fire
            continue
        if not isinstance(op, Gate) or op.num_qubits > 6:
            raise ValueError(f"gate {op.name!r} is not a classical reversible gate")
        perm, phases = _monomial(op)
        idx = np.zeros(state.shape[1], dtype=np.int64)
        for i, q in enumerate(qubits):
            idx |= state[q].astype(np.int64) << i
        new = perm[idx]
        phase *= phases[idx]
        for i, q in enumerate(qubits):
            state[q] = (new >> i) & 1
    return state, phase


def simulate(circuit: QuantumCircuit, state: np.ndarray) -> np.ndarray:
    """Apply the circuit to ``state[qubit, input]`` (bool), returning the new state
    (the phases are dropped: :func:`simulate_with_phase` keeps them)."""
    return simulate_with_phase(circuit, state)[0]


@dataclass(frozen=True)
class OracleCheck:
    """What the bit-level run of an oracle found.

    Attributes
    ----------
    marked : ndarray of bool, shape (2**n,)
        Inputs of the primitive registers whose phase qubit flipped.
    dirty_qubits : list of int
        Qubits that did not return to their initial value on some input.
    phase_errors : int
        Basis states (inputs, with the phase qubit 0 or 1) whose accumulated phase
        is not 1: relative phases that do not cancel.
    """

    marked: np.ndarray
    dirty_qubits: list[int]
    phase_errors: int = 0

    @property
    def clean(self) -> bool:
        return not self.dirty_qubits and not self.phase_errors


def run_oracle(circuit: QuantumCircuit, input_qubits: list[int], phase_qubit: int,
               chunk: int = 1 << 17) -> OracleCheck:
    """Run a bit-flip oracle on every basis state of ``input_qubits``, with the phase
    qubit 0 and with it 1.

    The input integer's bit i is the value of ``input_qubits[i]`` (Qiskit's
    little-endian order); every other qubit starts at 0. The oracle is exact on
    that subspace when the phase qubit flips exactly on the marked inputs in both
    runs, every other qubit is restored and no input picks up a phase.
    """
    n = len(input_qubits)
    total = 1 << n
    marked = np.zeros(total, dtype=bool)
    dirty: set[int] = set()
    phase_errors = 0
    for lo in range(0, total, chunk):
        idx = np.arange(lo, min(total, lo + chunk), dtype=np.int64)
        for kick in (False, True):
            state = np.zeros((circuit.num_qubits, idx.size), dtype=bool)
            for i, q in enumerate(input_qubits):
                state[q] = (idx >> i) & 1
            state[phase_qubit] = kick
            out, phase = simulate_with_phase(circuit, state)
            flipped = out[phase_qubit] ^ kick
            if not kick:
                marked[idx] = flipped
            elif np.any(flipped != marked[idx]):
                dirty.add(phase_qubit)
            out[phase_qubit] = state[phase_qubit]
            changed = np.flatnonzero((out != state).any(axis=1))
            dirty.update(int(q) for q in changed)
            phase_errors += int(np.count_nonzero(np.abs(phase - 1.0) > PHASE_TOLERANCE))
    return OracleCheck(marked=marked, dirty_qubits=sorted(dirty), phase_errors=phase_errors)
