"""Error budget: the chance that no gate of the run errs, beside what is measured.

For a circuit with save points (labels ``t{t}``), :func:`tally` counts the
gates before each save and multiplies (1 - p) over them, p being each gate's
error probability, and over the readout of the primitive bits. The crude
model behind it: with probability F = prod(1 - p) nothing went wrong and the
run gives the ideal P(valid); otherwise the state is scrambled and a
measurement is a random guess, so

    P(valid) ~ F * P_ideal(t) + (1 - F) * M/N,   P(valid) - M/N ~ F * (P_ideal(t) - M/N).

It ignores errors that do no harm (a Z before a measurement, an error on a
qubit that is uncomputed anyway) and errors that keep some amplification, so
it tends to be pessimistic; the noise sweep prints it beside the measurement.

The error probability of a gate is the probability that its error channel
acts with a non-identity Pauli: ``P * (4^n - 1) / 4^n`` for
``depolarizing_error(P, n)``; for a fake device the gate error its calibration
reports (``Target[name][qubits].error``), and for readout the mean of the two
flip probabilities of the qubit's confusion matrix.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from qiskit import QuantumCircuit

from .spec import NoiseSpec


@dataclass(frozen=True)
class GateTally:
    """The gates a run applies up to one save point, and its estimated fidelity.

    Attributes
    ----------
    iterations : int
    depth : int
        Circuit depth up to this point (directives such as barriers and saves excluded).
    one_qubit_gates, two_qubit_gates : int
    fidelity : float
        prod(1 - p) over these gates and the readout of the primitive bits.
    """

    iterations: int
    depth: int
    one_qubit_gates: int
    two_qubit_gates: int
    fidelity: float


GateError = Callable[[str, tuple[int, ...]], float]
ReadoutError = Callable[[int], float]


def tally(circuit: QuantumCircuit, gate_error: GateError,
          readout_error: ReadoutError) -> dict[int, GateTally]:
    """:class:`GateTally` at every save instruction ``t{t}`` of ``circuit``."""
    level = [0] * circuit.num_qubits
    ones = twos = 0
    log_f = 0.0
    out: dict[int, GateTally] = {}
    for inst in circuit.data:
        op = inst.operation
        qubits = tuple(circuit.find_bit(q).index for q in inst.qubits)
        if op.name.startswith("save_"):
            label = op.label or ""
            if label.startswith("t"):
                readout = sum(_log_survival(readout_error(q)) for q in qubits)
                out[int(label[1:])] = GateTally(int(label[1:]), max(level, default=0), ones,
                                                twos, math.exp(log_f + readout))
            continue
        if getattr(op, "_directive", False) or op.name == "barrier":
            continue
        depth = 1 + max(level[q] for q in qubits)
        for q in qubits:
            level[q] = depth
        if op.name in ("measure", "reset", "delay"):
            continue
        if len(qubits) == 1:
            ones += 1
        elif len(qubits) == 2:
            twos += 1
        log_f += _log_survival(gate_error(op.name, qubits))
    return out


def _log_survival(p: float) -> float:
    """log(1 - p), -inf for p >= 1."""
    return math.log1p(-p) if p < 1.0 else -math.inf


def depolarizing_gate_error(spec: NoiseSpec) -> GateError:
    """Pauli-error probability of the model's channels: u and cx only."""
    def error(name: str, qubits: tuple[int, ...]) -> float:
        if name == "u":
            return spec.p1 * 3.0 / 4.0
        if name == "cx":
            return spec.p2 * 15.0 / 16.0
        return 0.0
    return error


def device_gate_error(backend) -> GateError:
    """The device's calibrated error of each gate on its qubits (0 where none is given)."""
    target = backend.target

    def error(name: str, qubits: tuple[int, ...]) -> float:
        props = target[name].get(qubits) if name in target.operation_names else None
        value = getattr(props, "error", None) if props is not None else None
        return float(value) if value is not None else 0.0
    return error


def confusion_flip(matrices: Mapping[int, np.ndarray | Sequence[Sequence[float]]]) -> ReadoutError:
    """Mean flip probability of each qubit's confusion matrix (0 where none)."""
    def error(q: int) -> float:
        m = matrices.get(q)
        return 0.0 if m is None else 0.5 * (float(m[0][1]) + float(m[1][0]))
    return error


def predicted_p_valid(fidelity: float, ideal: float, random_guess: float) -> float:
    """F * P_ideal + (1 - F) * M/N: the error-budget model's P(valid)."""
    return fidelity * ideal + (1.0 - fidelity) * random_guess
