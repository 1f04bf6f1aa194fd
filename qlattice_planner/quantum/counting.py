"""Quantum counting: phase estimation of the Grover operator to estimate M.

The Grover operator G = (2|s><s| - I) O rotates the plane of |good> and
|bad> by 2 theta, theta = asin(sqrt(M/N)), so its eigenvalues there are
exp(+-2i theta) and |s> has weight 1/2 on each eigenvector. Phase estimation
with c bits then measures k with k / 2**c close to theta / pi or 1 - theta / pi,
and M~ = N sin^2(pi k / 2**c) (Brassard, Hoyer, Mosca, Tapp 2002, Thm 12:
|M~ - M| <= 2 pi sqrt(M (N - M)) / 2**c + pi**2 N / 4**c with probability
>= 8 / pi**2, using 2**c - 1 applications of G).

The gate-level circuit is *iterative* phase estimation (Kitaev; the
semiclassical Fourier transform of Griffiths and Niu): one control qubit is
reused c times, measured mid-circuit, and earlier bits steer phase
corrections. Its outcome distribution equals that of the textbook circuit
with c counting qubits and an inverse QFT, with c - 1 fewer qubits.

**Confidence.** The BHMT bound holds with probability >= 8/pi^2 only. Each
result therefore also states a confidence interval for M from the exact
outcome distribution (:func:`confidence_interval`, a Neyman construction):
for every M the outcomes of highest probability that together reach the
confidence level form its acceptance set, and the interval of an outcome k
spans every M whose acceptance set holds k. So whatever the true M, the
interval covers it with probability >= the stated confidence.
Controlled-G needs a control only on the oracle's marking gates (its compute
and uncompute cancel when the control is 0) and on the diffuser's
multi-controlled Z; a Z on the control fixes the diffuser's global phase
(the circuit's diffuser is I - 2|s><s|).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the circuit functions import qiskit themselves (a light import for the rest)
    from collections.abc import Sequence

    from qiskit import QuantumCircuit
    from qiskit.circuit import Qubit

    from .oracle import Gate, Oracle


@dataclass(frozen=True)
class CountingResult:
    """One run of quantum counting.

    Attributes
    ----------
    counting_qubits : int
        Bits c of the estimated phase.
    outcome : int
        Measured k in 0 .. 2**c - 1.
    estimate : float
        M~ = N sin^2(pi k / 2**c).
    precision : float
        Half-width of the confidence interval around the estimate:
        max(estimate - interval_low, interval_high - estimate).
    interval_low, interval_high : int
        The confidence interval for M (:func:`confidence_interval`).
    confidence : float
        The probability, for every M, that the interval covers it.
    bhmt_bound : float
        The BHMT error bound evaluated at the estimate (holds with probability >=
        8/pi^2 only).
    oracle_calls : int
        Applications of the (controlled) Grover operator: 2**c - 1.
    circuit_qubits : int
        Width of the circuit that ran: the oracle's width + 1 control qubit.
    textbook_qubits : int
        Width of the textbook circuit with c counting qubits.
    fidelity : str
        ``gate-level`` or ``emulated``.
    """

    counting_qubits: int
    outcome: int
    estimate: float
    precision: float
    interval_low: int
    interval_high: int
    confidence: float
    bhmt_bound: float
    oracle_calls: int
    circuit_qubits: int
    textbook_qubits: int
    fidelity: str


#: Confidence level of every counting interval.
COUNTING_CONFIDENCE = 0.95
#: Largest search space whose every M is tried for the interval; above, a grid of M.
_EXACT_INTERVAL_SPACE = 8192


def counting_result(outcome: int, counting_qubits: int, space: int, oracle_qubits: int,
                    fidelity: str) -> CountingResult:
    """The result of one counting run that measured phase index ``outcome`` (k), with the
    estimate, its confidence interval, the BHMT bound, the oracle calls and both circuit
    widths."""
    estimate = estimate_from_outcome(outcome, counting_qubits, space)
    low, high = confidence_interval(outcome, counting_qubits, space)
    return CountingResult(counting_qubits, outcome, estimate,
                          max(estimate - low, high - estimate), low, high, COUNTING_CONFIDENCE,
                          precision_bound(estimate, space, counting_qubits),
                          (1 << counting_qubits) - 1, oracle_qubits + 1,
                          oracle_qubits + counting_qubits, fidelity)


def _candidate_counts(space: int) -> np.ndarray:
    """Every M in 0..N, or for large N a grid dense in theta (the distribution's variable)."""
    if space <= _EXACT_INTERVAL_SPACE:
        return np.arange(space + 1)
    theta = np.linspace(0.0, np.pi / 2, _EXACT_INTERVAL_SPACE + 1)
    return np.unique(np.round(space * np.sin(theta) ** 2).astype(np.int64))


def confidence_interval(outcome: int, counting_qubits: int, space: int,
                        confidence: float = COUNTING_CONFIDENCE) -> tuple[int, int]:
    """[low, high] holding every M whose acceptance set (its most likely outcomes, at
    least ``confidence`` of its probability) contains ``outcome``: it covers the true M
    with probability >= ``confidence`` whatever M is (the module doc). On a grid of M
    (large N) the ends are widened to the next grid points, which keeps that."""
    low, high = confidence_intervals(counting_qubits, space, confidence)
    return int(low[outcome]), int(high[outcome])


@lru_cache(maxsize=32)
def confidence_intervals(counting_qubits: int, space: int,
                         confidence: float = COUNTING_CONFIDENCE) -> tuple[np.ndarray, np.ndarray]:
    """:func:`confidence_interval` of every outcome k = 0..2**c - 1 (low, high arrays)."""
    counts = _candidate_counts(space)
    probs = _distributions(counts, space, counting_qubits)           # [M, k]
    order = np.argsort(-probs, axis=1, kind="stable")
    ranked = np.take_along_axis(probs, order, axis=1)
    need = (np.cumsum(ranked, axis=1) < confidence - 1e-12).sum(axis=1) + 1
    accepted = np.zeros(probs.shape, dtype=bool)                     # [M, k]
    rows = np.arange(counts.size)[:, None]
    accepted[rows, order] = np.arange(probs.shape[1])[None, :] < need[:, None]
    any_m = accepted.any(axis=0)
    lo = np.where(any_m, np.argmax(accepted, axis=0), 0)
    hi = np.where(any_m, counts.size - 1 - np.argmax(accepted[::-1], axis=0), counts.size - 1)
    if space > _EXACT_INTERVAL_SPACE:
        lo, hi = np.maximum(0, lo - 1), np.minimum(counts.size - 1, hi + 1)
    low, high = counts[lo], counts[hi]
    low.setflags(write=False)
    high.setflags(write=False)
    return low, high


def default_counting_qubits(space: int) -> int:
    """c = ceil(log2 sqrt(N)) + 2: the phase error pi / 2**c is then at most a quarter
    of the smallest theta (1 / sqrt(N)), so T from the estimate is close to optimal."""
    return max(3, math.ceil(0.5 * math.log2(max(space, 2)))) + 2


def estimate_from_outcome(outcome: int, counting_qubits: int, space: int) -> float:
    return space * math.sin(math.pi * outcome / (1 << counting_qubits)) ** 2


def precision_bound(num_marked: float, space: int, counting_qubits: int) -> float:
    """BHMT Theorem 12: |M~ - M| <= 2 pi sqrt(M (N - M)) / 2**c + pi**2 N / 4**c."""
    m = min(max(num_marked, 0.0), float(space))
    scale = float(1 << counting_qubits)
    return 2 * math.pi * math.sqrt(m * (space - m)) / scale + math.pi ** 2 * space / scale ** 2


def phase_estimation_distribution(phase: float, counting_qubits: int) -> np.ndarray:
    """P(k) of textbook phase estimation with c bits for an eigenphase exp(2 pi i phase)."""
    size = 1 << counting_qubits
    delta = phase - np.arange(size) / size
    num = np.sin(np.pi * size * delta) ** 2
    den = (size ** 2) * np.sin(np.pi * delta) ** 2
    exact = np.isclose(np.sin(np.pi * delta), 0.0, atol=1e-15)
    p = np.where(exact, 1.0, num / np.where(exact, 1.0, den))
    distribution: np.ndarray = p / p.sum()
    return distribution


def counting_distribution(num_marked: int, space: int, counting_qubits: int) -> np.ndarray:
    """Exact outcome distribution of quantum counting from |s>: half on each eigenphase
    +-theta/pi of G (M = 0 or M = N give one eigenvalue, 1 or -1)."""
    theta = math.asin(math.sqrt(min(max(num_marked / space, 0.0), 1.0)))
    phase = theta / math.pi
    distribution: np.ndarray = 0.5 * (phase_estimation_distribution(phase, counting_qubits)
                                      + phase_estimation_distribution(-phase, counting_qubits))
    return distribution


def _distributions(counts: np.ndarray, space: int, counting_qubits: int) -> np.ndarray:
    """:func:`counting_distribution` for every M of ``counts`` at once, one row each."""
    size = 1 << counting_qubits
    theta = np.arcsin(np.sqrt(np.clip(counts / space, 0.0, 1.0)))
    phase = theta / np.pi
    grid = np.arange(size) / size

    def pe(ph: np.ndarray) -> np.ndarray:
        delta = ph[:, None] - grid[None, :]
        sin = np.sin(np.pi * delta)
        exact = np.isclose(sin, 0.0, atol=1e-15)
        p = np.where(exact, 1.0, np.sin(np.pi * size * delta) ** 2
                     / np.where(exact, 1.0, size ** 2 * sin ** 2))
        rows: np.ndarray = p / p.sum(axis=1, keepdims=True)
        return rows

    distributions: np.ndarray = 0.5 * (pe(phase) + pe(-phase))
    return distributions


def _controlled_grover(oracle: Oracle, qc: QuantumCircuit, control: Qubit,
                       qubits: Sequence[Qubit]) -> None:
    """Append controlled-G (G = (2|s><s| - I) O) with ``control`` as the extra control."""
    from qiskit.circuit.library import MCXGate
    layout = oracle.layout
    for gate in oracle.compute:
        _append_gate(qc, qubits, gate)
    for gate in oracle.mark:
        _append_gate(qc, qubits, gate, control)
    for gate in reversed(oracle.compute):
        _append_gate(qc, qubits, gate)
    prims = [qubits[q] for q in layout.prim_qubits]
    qc.h(prims)
    qc.x(prims)
    last = prims[-1]
    qc.h(last)
    qc.append(MCXGate(len(prims)), [control] + prims[:-1] + [last])  # controlled MCZ
    qc.h(last)
    qc.x(prims)
    qc.h(prims)
    qc.z(control)  # I - 2|s><s| is -(2|s><s| - I): undo the -1 when the control is 1


def _append_gate(qc: QuantumCircuit, qubits: Sequence[Qubit], gate: Gate,
                 extra_control: Qubit | None = None) -> None:
    from qiskit.circuit.library import MCXGate
    controls = [qubits[c] for c in gate.controls]
    state = gate.ctrl_state
    if extra_control is not None:
        state |= 1 << len(controls)
        controls.append(extra_control)
    target = qubits[gate.target]
    if not controls:
        qc.x(target)
    else:
        qc.append(MCXGate(len(controls), ctrl_state=state), controls + [target])


def counting_circuit(oracle: Oracle, counting_qubits: int) -> QuantumCircuit:
    """Iterative phase estimation of G on the oracle's full register plus one control.

    The classical register ``phase`` holds k (bit j = bit j of k); bits are
    measured from the least significant one, each after 2**j applications of
    controlled-G and the phase correction given by the bits already measured.
    """
    from qiskit import ClassicalRegister, QuantumCircuit, QuantumRegister
    c = counting_qubits
    n = oracle.num_qubits
    work = QuantumRegister(n, "search")
    ctrl = QuantumRegister(1, "count")
    bits = ClassicalRegister(c, "phase")
    qc = QuantumCircuit(work, ctrl, bits, name=f"counting_c{c}")
    qubits = list(work)
    anc = ctrl[0]
    layout = oracle.layout
    qc.h([qubits[q] for q in layout.prim_qubits])
    qc.x(qubits[layout.phase])
    qc.h(qubits[layout.phase])
    for j in reversed(range(c)):   # bit j of k comes from controlled-G^(2^j)
        qc.h(anc)
        for _ in range(1 << j):
            _controlled_grover(oracle, qc, anc, qubits)
        for later in range(j + 1, c):   # remove the phase of the bits below, already measured
            with qc.if_test((bits[later], 1)):
                qc.p(-math.pi / (1 << (later - j)), anc)
        qc.h(anc)
        qc.measure(anc, bits[j])
        if j:
            qc.reset(anc)
    return qc


def bit_reversed_outcome(measured: int, counting_qubits: int) -> int:
    """k from the classical register of :func:`counting_circuit`.

    Bit j of ``phase`` was measured after controlled-G^(2^j); phase estimation
    reads the phase's binary fraction 0.b_1 b_2 ... b_c with b_(c-j) that bit,
    so k = sum_j bit_j 2^(c-1-j).
    """
    c = counting_qubits
    return sum(((measured >> j) & 1) << (c - 1 - j) for j in range(c))
