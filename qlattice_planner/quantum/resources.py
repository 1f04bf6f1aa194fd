"""Resource counts, the exported circuit and the bit-level verification of an oracle.

Every count is quoted after ``transpile(circuit, basis_gates=['cx', 'u'],
optimization_level=1, qubits_initially_zero=False, seed_transpiler=0)``
(:func:`counted_circuit`): the circuit is transpiled on its own, so synthesis
must not borrow the |-> qubit or any other as a clean ancilla. That very
circuit is what :func:`export_qasm` writes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from qiskit import QuantumCircuit, qasm2, qasm3, transpile

from ..classical import enumerate_sequences
from ..results import as_json, json_meta
from ..scenario import Scenario
from .bitsim import run_oracle
from .grover import grover_iteration
from .oracle import Oracle, build_oracle

#: The hardware-style basis every count is quoted in.
BASIS = ["cx", "u"]
#: OpenQASM 2's qelib1.inc has no ``u``; this line defines it by the built-in U.
_QASM2_U = "gate u(theta,phi,lambda) q { U(theta,phi,lambda) q; }"


def counted_circuit(circuit: QuantumCircuit) -> QuantumCircuit:
    """The circuit as counted: transpiled to cx + u at level 1 (module doc). Register
    names and qubit order are kept (no layout is applied)."""
    return transpile(circuit, basis_gates=BASIS, optimization_level=1,
                     qubits_initially_zero=False, seed_transpiler=0)


@dataclass(frozen=True)
class GateCounts:
    """CX, U, depth and every op of a transpiled circuit."""

    cx: int
    u: int
    depth: int
    ops: tuple[tuple[str, int], ...] = field(metadata=json_meta(mapping=True))

    @staticmethod
    def of(circuit: QuantumCircuit) -> GateCounts:
        ops = {k: int(v) for k, v in circuit.count_ops().items()}
        return GateCounts(ops.get("cx", 0), ops.get("u", 0), int(circuit.depth()),
                          tuple(sorted(ops.items())))


def oracle_cx(oracle: Oracle) -> int:
    """CX count of the oracle's circuit as counted (:func:`counted_circuit`)."""
    return int(counted_circuit(oracle.circuit()).count_ops().get("cx", 0))


def transpile_counts(circuit: QuantumCircuit) -> dict[str, Any]:
    """CX, U, depth and op counts of :func:`counted_circuit` (a dict, for benchmarks)."""
    counts: dict[str, Any] = as_json(GateCounts.of(counted_circuit(circuit)))
    return counts


@dataclass(frozen=True)
class OracleResources:
    """What one oracle and one Grover iteration need, gate-level.

    Attributes
    ----------
    qubits : int
        Full width, every ancilla.
    registers : tuple of (str, int)
        Register names and sizes, in qubit order.
    mark : str
        How the last step is marked (``match``, ``lookahead``, ``direct``).
    oracle, iteration : GateCounts
        The oracle; one Grover iteration (the oracle and the diffuser; its JSON without
        the op list).
    """

    qubits: int
    registers: tuple[tuple[str, int], ...] = field(metadata=json_meta(mapping=True))
    mark: str
    oracle: GateCounts
    iteration: GateCounts = field(metadata=json_meta(select=("cx", "u", "depth")))


def oracle_resources(scenario: Scenario, oracle: Oracle | None = None) -> OracleResources:
    """Width and transpiled gate counts of the oracle and of one Grover iteration."""
    oracle = oracle or build_oracle(scenario)
    return OracleResources(
        oracle.num_qubits, tuple((name, len(q)) for name, q in oracle.register_names),
        oracle.layout.mark.value, GateCounts.of(counted_circuit(oracle.circuit())),
        GateCounts.of(counted_circuit(grover_iteration(oracle))))


def circuit_resources(scenario: Scenario, oracle: Oracle | None = None) -> dict[str, Any]:
    """:func:`oracle_resources` as a dict (the ``resources`` command's JSON core)."""
    resources: dict[str, Any] = as_json(oracle_resources(scenario, oracle))
    return resources


def qasm_text(circuit: QuantumCircuit, version: int) -> str:
    """OpenQASM 2 or 3 of a cx + u circuit. QASM 2 gets a definition of ``u`` (qelib1.inc
    has none); QASM 3 renames a register called ``phase`` (a standard gate there) to
    ``phase_0``."""
    if version == 2:
        text: str = qasm2.dumps(circuit)
        head = 'include "qelib1.inc";\n'
        return text.replace(head, head + _QASM2_U + "\n", 1)
    if version == 3:
        text3: str = qasm3.dumps(circuit)
        return text3
    raise ValueError(f"OpenQASM version must be 2 or 3, got {version!r}")


def export_qasm(oracle: Oracle, path: Path, version: int | None = None) -> int:
    """Write the oracle exactly as counted (:func:`counted_circuit`) to ``path``; the
    version is 3 for a ``.qasm3`` suffix, else ``version`` or 2. Returns the version.

    Registers: ``p0`` .. ``p{d-1}`` (step 0 first, bit i of a register its qubit i,
    Qiskit's little-endian order), then the work registers, the kickback register
    last but the out-of-place ones; its name starts with ``phase``.
    """
    if version is None:
        version = 3 if path.suffix == ".qasm3" else 2
    text = qasm_text(counted_circuit(oracle.circuit()), version)
    path.write_text(text)
    return version


def load_qasm(text: str) -> QuantumCircuit:
    """A circuit written by :func:`qasm_text` (QASM 3 needs qiskit-qasm3-import)."""
    if text.lstrip().startswith("OPENQASM 3"):
        return qasm3.loads(text)
    return qasm2.loads(text)


@dataclass(frozen=True)
class OracleVerification:
    """The bit-level check of an oracle against the classical enumeration.

    ``marked`` counts the inputs the circuit marks; ``missing`` and ``extra`` the
    classical solutions it misses and the non-solutions it marks; ``dirty_qubits``
    the qubits it leaves changed and ``phase_errors`` the basis states left with a
    phase (relative phases that do not cancel)."""

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {"ok": "ok"}

    search_space: int
    num_solutions: int
    marked: int
    missing: int
    extra: int
    dirty_qubits: tuple[int, ...]
    phase_errors: int
    qubits: int

    @property
    def ok(self) -> bool:
        return not (self.missing or self.extra or self.dirty_qubits or self.phase_errors)


def verify_oracle(scenario: Scenario, oracle: Oracle | None = None) -> OracleVerification:
    """Run the oracle on every basis state of the primitive registers (the phase qubit
    0 and 1) and compare its marked set with the classical enumeration; check every
    qubit is restored and no relative phase is left."""
    oracle = oracle or build_oracle(scenario)
    layout = oracle.layout
    check = run_oracle(oracle.circuit(), layout.prim_qubits, layout.phase)
    enum = enumerate_sequences(scenario)
    return OracleVerification(
        enum.search_space, enum.num_solutions, int(np.count_nonzero(check.marked)),
        int(np.count_nonzero(enum.marked & ~check.marked)),
        int(np.count_nonzero(check.marked & ~enum.marked)), tuple(check.dirty_qubits),
        check.phase_errors, oracle.num_qubits)
