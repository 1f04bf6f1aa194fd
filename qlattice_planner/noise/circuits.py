"""The circuits noisy runs simulate: Grover transpiled to cx + u, or to a fake device.

Both save the exact probabilities of the primitive registers after chosen
iterations (labels ``t{t}``), so one run gives a whole t-sweep:

- :func:`cx_u_block` transpiles one Grover iteration to ``cx`` + ``u`` once
  (``qubits_initially_zero=False``: transpiled on its own, synthesis must not
  take the |-> qubit or any other for a clean ancilla) and
  :func:`saved_circuit` repeats it after a state preparation made of ``u`` gates,
  so every gate of the run is one the depolarizing model acts on.
- :func:`device_circuit` transpiles the *whole* circuit to a device (its basis
  gates, its coupling map, routing included). Routing moves qubits, so an
  iteration cannot be repeated as it is; instead a labelled barrier on the
  primitive qubits marks the end of every iteration. The router maps a
  barrier's qubits through the layout in force at that point, so after
  transpiling, the barrier's qubits are the physical positions of the
  primitive qubits there, in order; each is replaced by a save instruction on
  exactly those qubits. (The test suite checks that the noiseless run of such a
  circuit gives the ideal distribution after every iteration.)
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from qiskit import ClassicalRegister, QuantumCircuit, transpile
from qiskit.circuit import Barrier

from ..quantum.grover import IterationBlock, grover_iteration
from ..quantum.oracle import Oracle
from .model import BASIS

#: Label prefix of the barriers that mark where probabilities are saved.
SAVE_MARK = "qlattice_save:"


def cx_u_block(oracle: Oracle) -> IterationBlock:
    """One Grover iteration transpiled to cx + u (level 1, seed 0), qubits in place."""
    body = transpile(grover_iteration(oracle), basis_gates=list(BASIS), optimization_level=1,
                     seed_transpiler=0, qubits_initially_zero=False)
    if body.layout is not None and body.layout.final_index_layout() != list(range(body.num_qubits)):
        raise RuntimeError("transpiling the Grover iteration moved qubits")
    return IterationBlock(body, list(oracle.layout.prim_qubits), oracle.layout.phase)


def preparation(num_qubits: int, prims: list[int], phase: int) -> QuantumCircuit:
    """|s> on the primitives and |-> on the phase qubit, as ``u`` gates."""
    qc = QuantumCircuit(num_qubits, name="prepare")
    qc.h(prims)
    qc.x(phase)
    qc.h(phase)
    return transpile(qc, basis_gates=list(BASIS), optimization_level=1)


def saved_circuit(block: IterationBlock, iterations: int, saves: Collection[int],
                  pershot: bool, measure: bool = False) -> QuantumCircuit:
    """Preparation (``u`` gates), the block ``iterations`` times, the primitives'
    probabilities saved after every t in ``saves`` (one row per shot with
    ``pershot``), optionally measured into ``meas``."""
    qc = QuantumCircuit(block.num_qubits, name=f"noisy_grover_t{iterations}")
    qc.compose(preparation(block.num_qubits, block.prims, block.phase), inplace=True)
    at = set(saves)
    for t in range(iterations + 1):
        if t:
            qc.compose(block.body, inplace=True)
        if t in at:
            qc.save_probabilities(block.prims, label=f"t{t}", pershot=pershot)
    if measure:
        creg = ClassicalRegister(len(block.prims), "meas")
        qc.add_register(creg)
        qc.measure(block.prims, creg)
    return qc


@dataclass(frozen=True)
class DeviceCircuit:
    """A Grover circuit transpiled to a device, with save instructions in place.

    Attributes
    ----------
    circuit : QuantumCircuit
        On the device's physical qubits (Aer drops the idle ones).
    saved_qubits : dict
        Label ``t{t}`` -> physical qubit of primitive qubit i at that point.
    """

    circuit: QuantumCircuit
    saved_qubits: dict[str, list[int]]

    @property
    def active_qubits(self) -> list[int]:
        """Physical qubits some operation touches: what a simulation holds."""
        c = self.circuit
        return sorted({c.find_bit(q).index for inst in c.data for q in inst.qubits})


def device_circuit(oracle: Oracle, backend, iterations: int, saves: Collection[int],
                   pershot: bool, measure: bool = False, seed_transpiler: int = 0) -> DeviceCircuit:
    """The whole circuit of ``iterations`` iterations transpiled to ``backend`` (level 1),
    with saves after every t in ``saves`` (see the module docstring)."""
    prims, phase = list(oracle.layout.prim_qubits), oracle.layout.phase
    at = set(saves)
    qc = QuantumCircuit(oracle.num_qubits, name=f"grover_t{iterations}")
    qc.h(prims)
    qc.x(phase)
    qc.h(phase)
    iteration = grover_iteration(oracle)
    for t in range(iterations + 1):
        if t:
            qc.compose(iteration, inplace=True)
        if t in at:
            qc.append(Barrier(len(prims), label=f"{SAVE_MARK}t{t}"), prims)
    if measure:
        creg = ClassicalRegister(len(prims), "meas")
        qc.add_register(creg)
        qc.measure(prims, creg)
    routed = transpile(qc, backend=backend, optimization_level=1,
                       seed_transpiler=seed_transpiler)
    out = routed.copy_empty_like()
    saved: dict[str, list[int]] = {}
    for inst in routed.data:
        op = inst.operation
        qubits = [routed.find_bit(q).index for q in inst.qubits]
        if op.name == "barrier" and (op.label or "").startswith(SAVE_MARK):
            label = op.label[len(SAVE_MARK):]
            saved[label] = qubits
            out.save_probabilities(qubits, label=label, pershot=pershot)
            continue
        out.append(inst)
    if sorted(saved) != sorted(f"t{t}" for t in at):
        raise RuntimeError("transpiling for the device lost a save marker")
    return DeviceCircuit(out, saved)
