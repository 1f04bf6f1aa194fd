"""Resource counts and the bit-level verification of a scenario's oracle."""

from __future__ import annotations

import numpy as np
from qiskit import QuantumCircuit, transpile

from ..classical import enumerate_sequences
from ..scenario import Scenario
from .bitsim import run_oracle
from .grover import grover_iteration
from .oracle import Oracle, build_oracle

#: The hardware-style basis every count is quoted in.
BASIS = ["cx", "u"]


def transpile_counts(circuit: QuantumCircuit) -> dict:
    """CX, U, depth and op counts after ``transpile(..., basis cx+u, level 1)``.

    ``qubits_initially_zero=False``: the circuit is transpiled on its own, so
    synthesis must not borrow the |-> qubit or any other as a clean ancilla.
    """
    tq = transpile(circuit, basis_gates=BASIS, optimization_level=1,
                   qubits_initially_zero=False, seed_transpiler=0)
    ops = {k: int(v) for k, v in tq.count_ops().items()}
    return {"cx": ops.get("cx", 0), "u": ops.get("u", 0), "depth": int(tq.depth()), "ops": ops}


def circuit_resources(scenario: Scenario, oracle: Oracle | None = None) -> dict:
    oracle = oracle or build_oracle(scenario)
    it = transpile_counts(grover_iteration(oracle))
    return {
        "qubits": oracle.num_qubits,
        "registers": {name: len(q) for name, q in oracle.register_names},
        "oracle": transpile_counts(oracle.circuit()),
        "iteration": {"cx": it["cx"], "depth": it["depth"]},
    }


def verify_oracle(scenario: Scenario, oracle: Oracle | None = None) -> dict:
    """Run the oracle on every basis state of the primitive registers (the phase qubit
    0 and 1) and compare its marked set with the classical enumeration; check every
    qubit is restored and no relative phase is left."""
    oracle = oracle or build_oracle(scenario)
    layout = oracle.layout
    check = run_oracle(oracle.circuit(), layout.prim_qubits, layout.phase)
    enum = enumerate_sequences(scenario)
    missing = int(np.count_nonzero(enum.marked & ~check.marked))
    extra = int(np.count_nonzero(check.marked & ~enum.marked))
    return {"ok": check.clean and missing == 0 and extra == 0,
            "search_space": enum.search_space, "num_solutions": enum.num_solutions,
            "marked": int(np.count_nonzero(check.marked)), "missing": missing, "extra": extra,
            "dirty_qubits": check.dirty_qubits, "phase_errors": check.phase_errors,
            "qubits": oracle.num_qubits}
