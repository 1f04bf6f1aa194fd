"""Bit-level simulation of classical reversible circuits (X, CX, CCX, MCX).

Between its Hadamards the oracle is a permutation of basis states, so it can
be run on every basis state of the primitive registers at once with numpy
boolean arrays. This verifies the gate-level circuit itself, independently
of the tables it was generated from, and yields its exact phase function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from qiskit import QuantumCircuit
from qiskit.circuit import ControlledGate
from qiskit.circuit.library import XGate


def simulate(circuit: QuantumCircuit, state: np.ndarray) -> np.ndarray:
    """Apply the circuit to ``state[qubit, input]`` (bool), returning the new state."""
    state = state.copy()
    index = {q: i for i, q in enumerate(circuit.qubits)}
    for inst in circuit.data:
        op = inst.operation
        if op.name == "barrier":
            continue
        is_x = isinstance(op, XGate)
        if not is_x and not (isinstance(op, ControlledGate) and isinstance(op.base_gate, XGate)):
            raise ValueError(f"gate {op.name!r} is not a classical reversible gate")
        qubits = [index[q] for q in inst.qubits]
        if is_x:
            state[qubits[0]] ^= True
            continue
        controls, target = qubits[:-1], qubits[-1]
        ctrl_state = op.ctrl_state
        fire = np.ones(state.shape[1], dtype=bool)
        for i, c in enumerate(controls):
            fire &= state[c] if (ctrl_state >> i) & 1 else ~state[c]
        state[target] ^= fire
    return state


@dataclass(frozen=True)
class OracleCheck:
    """What the bit-level run of an oracle found.

    Attributes
    ----------
    marked : ndarray of bool, shape (2**n,)
        Inputs of the primitive registers whose phase qubit flipped.
    dirty_qubits : list of int
        Qubits that did not return to their initial value on some input.
    """

    marked: np.ndarray
    dirty_qubits: list[int]

    @property
    def clean(self) -> bool:
        return not self.dirty_qubits


def run_oracle(circuit: QuantumCircuit, input_qubits: list[int], phase_qubit: int,
               chunk: int = 1 << 18) -> OracleCheck:
    """Run a bit-flip oracle on every basis state of ``input_qubits``.

    The input integer's bit i is the value of ``input_qubits[i]`` (Qiskit's
    little-endian order); every other qubit starts at 0.
    """
    n = len(input_qubits)
    total = 1 << n
    marked = np.zeros(total, dtype=bool)
    dirty: set[int] = set()
    for lo in range(0, total, chunk):
        idx = np.arange(lo, min(total, lo + chunk), dtype=np.int64)
        state = np.zeros((circuit.num_qubits, idx.size), dtype=bool)
        for i, q in enumerate(input_qubits):
            state[q] = (idx >> i) & 1
        out = simulate(circuit, state)
        marked[idx] = out[phase_qubit]
        out[phase_qubit] = False
        changed = np.flatnonzero((out != state).any(axis=1))
        dirty.update(int(q) for q in changed)
    return OracleCheck(marked=marked, dirty_qubits=sorted(dirty))
