"""Emulated backends: the exact output distribution of Grover search, without its gates.

From the uniform superposition, an oracle that flips the sign of the M
marked sequences and the diffuser keep the state in the plane of |good>
(uniform over the marked set) and |bad> (uniform over the rest): after t
iterations every marked sequence has probability sin^2((2t+1) theta) / M and
every other one cos^2((2t+1) theta) / (N - M), theta = asin(sqrt(M/N)). So
the evolution is exact in that two-dimensional subspace and sampling costs
O(shots), whatever the width. What differs is where the marked set comes from:

- ``ideal``: from classical enumeration of every sequence (no circuit at all);
- ``emulated-oracle``: from the gate-level oracle itself, run bit by bit on
  every basis state of the primitive registers (and checked to leave every
  work qubit clean and no phase), so it shows exactly what the circuit
  computes. Its old name ``aer-compiled`` is still accepted, with a warning:
  it runs no Aer.

Neither is a gate-level simulation, and both say so (``fidelity``,
``classical_inputs``). Quantum counting is emulated the same way, from the
exact phase-estimation distribution of the Grover operator.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..classical import enumerate_sequences
from ..quantum.counting import CountingResult, counting_distribution, counting_result
from ..quantum.oracle import oracle_layout

if TYPE_CHECKING:  # aer-compiled builds and runs the circuit; ideal needs no Qiskit
    from ..quantum.oracle import Oracle
from ..results import Fidelity, FixedCodeError
from ..scenario import Scenario
from . import estimates
from .base import Backend, Counts, ResourceEstimate


class OracleVerificationError(FixedCodeError, RuntimeError):
    """The gate-level oracle does not leave its work qubits clean."""


def success_probability(iterations: int, num_marked: int, space: int) -> float:
    """P(measure a marked sequence) after t iterations: sin^2((2t+1) theta)."""
    if num_marked == 0:
        return 0.0
    theta = math.asin(math.sqrt(num_marked / space))
    return math.sin((2 * iterations + 1) * theta) ** 2


def grover_distribution(marked: np.ndarray, iterations: int) -> np.ndarray:
    """Exact probabilities over all sequences after t iterations (``marked``: bool mask)."""
    n, m = marked.size, int(np.count_nonzero(marked))
    p = success_probability(iterations, m, n)
    if m == n:
        return np.full(n, 1.0 / n)
    return np.where(marked, p / max(m, 1), (1.0 - p) / (n - m))


class _EmulatedBackend(Backend):
    """Exact Grover statistics of a marked set (see the module docstring)."""

    fidelity = Fidelity.EMULATED

    def __init__(self, scenario: Scenario, cost_below: float | None = None) -> None:
        super().__init__(scenario)
        self.cost_below = cost_below
        self.space = scenario.search_space

    @property
    def simulated_qubits(self) -> int:
        """0: an emulation holds no qubit state. Its Grover statistics are two
        probabilities, one per marked sequence and one per other sequence (a table
        of all N sequences only where :meth:`distribution` is asked for)."""
        return 0

    @property
    def marked_indices(self) -> np.ndarray:
        raise NotImplementedError

    def distribution(self, iterations: int) -> np.ndarray:
        """Exact probabilities of every sequence index after t iterations."""
        mask = np.zeros(self.space, dtype=bool)
        mask[self.marked_indices] = True
        return grover_distribution(mask, iterations)

    def probabilities(self, iterations) -> dict[int, np.ndarray]:
        return {t: self.distribution(t) for t in set(iterations)}

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        rng = np.random.default_rng(seed)
        marked = self.marked_indices
        p_good = success_probability(iterations, len(marked), self.space)
        n_good = int(rng.binomial(shots, p_good)) if len(marked) < self.space else shots
        counts: Counts = {}
        if n_good and len(marked):
            picks = marked[rng.integers(0, len(marked), n_good)]
            for idx, k in zip(*np.unique(picks, return_counts=True)):
                counts[int(idx)] = int(k)
        n_bad = shots - n_good
        if n_bad:
            bad = _sample_unmarked(rng, marked, self.space, n_bad)
            for idx, k in zip(*np.unique(bad, return_counts=True)):
                counts[int(idx)] = counts.get(int(idx), 0) + int(k)
        return counts

    def count(self, counting_qubits: int, seed: int | None) -> CountingResult:
        """Quantum counting, emulated: one outcome drawn from its exact distribution."""
        rng = np.random.default_rng(seed)
        probs = counting_distribution(len(self.marked_indices), self.space, counting_qubits)
        k = int(rng.choice(probs.size, p=probs))
        return counting_result(k, counting_qubits, self.space, self.circuit_qubits,
                               self.fidelity.value)


class IdealBackend(_EmulatedBackend):
    """``ideal``: the marked set from classical enumeration, no circuit."""

    name = "ideal"

    def __init__(self, scenario: Scenario, marked_indices: np.ndarray | None = None,
                 cost_below: float | None = None, circuit_qubits: int | None = None) -> None:
        super().__init__(scenario, cost_below)
        self._marked = None if marked_indices is None else np.asarray(marked_indices, np.int64)
        self._circuit_qubits = circuit_qubits

    @property
    def circuit_qubits(self) -> int:
        """Width of the gate-level circuit this emulates, from its register layout
        (no gates are synthesised; with moving obstacles the oracle of step-indexed V)."""
        if self._circuit_qubits is None:
            self._circuit_qubits = oracle_layout(self.scenario, self.cost_below).num_qubits
        return self._circuit_qubits

    @property
    def marked_indices(self) -> np.ndarray:
        if self._marked is None:
            enum = enumerate_sequences(self.scenario)
            marked = enum.marked
            if self.cost_below is not None:
                marked = marked & (enum.total_cost(self.scenario) < self.cost_below - 1e-9)
            self._marked = np.flatnonzero(marked)
        return self._marked

    @property
    def classical_inputs(self) -> list[str]:
        marked = "" if self._marked is None else f" ({len(self._marked)} sequences)"
        return [f"marked set{marked} from classical enumeration of all {self.space} sequences "
                "(ideal emulation: no circuit runs)"]

    @property
    def description(self) -> str:
        text = ("ideal: exact Grover statistics of the classically enumerated marked set, "
                "a probability table, no qubit state; no circuit is simulated")
        if self.scenario.moving_obstacles:
            text += (f"; spatiotemporal marked set ({len(self.scenario.moving_obstacles)} moving "
                     "obstacles, V per step)")
        return text

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        return ResourceEstimate(self.name, self.simulated_qubits,
                                estimates.BASE_PROCESS_MB + estimates.enumeration_mb(self.space),
                                estimates.enumeration_s(self.space, self.scenario.depth),
                                f"enumeration of {self.space} sequences")

    def with_cost_bound(self, cost_below: float) -> IdealBackend:
        return IdealBackend(self.scenario, cost_below=cost_below)

class EmulatedOracleBackend(_EmulatedBackend):
    """``emulated-oracle``: the marked set from the bit-level run of the gate-level oracle."""

    name = "emulated-oracle"
    oracle: Oracle  # always built (or given) in __init__

    def __init__(self, scenario: Scenario, oracle: Oracle | None = None,
                 cost_below: float | None = None) -> None:
        super().__init__(scenario, cost_below)
        from ..quantum.oracle import build_oracle
        self.oracle = oracle or build_oracle(scenario, cost_below)

    @property
    def circuit_qubits(self) -> int:
        return self.oracle.num_qubits

    @cached_property
    def marked(self) -> np.ndarray:
        """The oracle's exact phase function, from the bit-level run of its circuit."""
        from ..quantum.bitsim import run_oracle
        layout = self.oracle.layout
        check = run_oracle(self.oracle.circuit(), layout.prim_qubits, layout.phase)
        if not check.clean:
            raise OracleVerificationError(f"oracle leaves qubits {check.dirty_qubits} dirty "
                                          f"and {check.phase_errors} inputs with a phase")
        return check.marked

    @cached_property
    def marked_indices(self) -> np.ndarray:
        return np.flatnonzero(self.marked)

    @property
    def classical_inputs(self) -> list[str]:
        return [f"oracle phase on all {self.space} inputs from the bit-level run of its "
                f"{self.circuit_qubits}-qubit gate-level circuit (emulation)"]

    @property
    def description(self) -> str:
        prim_qubits = self.scenario.bits_per_step * self.scenario.depth
        return (f"{self.name}: the {self.circuit_qubits}-qubit oracle circuit run bit by bit "
                f"on all {self.space} inputs, then the exact Grover statistics of the "
                f"{prim_qubits} primitive qubits (a probability table, no qubit state); not a "
                "gate-level simulation")

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        gate_qubits = sum(len(g.controls) + 1 for g in self.oracle.gates)
        memory = (estimates.BASE_PROCESS_MB
                  + estimates.bitsim_mb(self.circuit_qubits, self.space))
        time_s = 0.0 if "marked" in self.__dict__ else estimates.bitsim_s(gate_qubits, self.space)
        return ResourceEstimate(self.name, self.simulated_qubits, memory, time_s,
                                f"bit-level run of {len(self.oracle.gates)} gates on "
                                f"{self.space} inputs")

    def with_cost_bound(self, cost_below: float) -> EmulatedOracleBackend:
        return EmulatedOracleBackend(self.scenario, cost_below=cost_below)


#: The old name of :class:`EmulatedOracleBackend` (registry name ``aer-compiled``).
AerCompiledBackend = EmulatedOracleBackend


def _sample_unmarked(rng: np.random.Generator, marked: np.ndarray, space: int, n: int) -> np.ndarray:
    """Uniform samples from [0, space) minus the sorted marked set."""
    marked = np.sort(marked)
    free = space - len(marked)
    if free <= 0:
        raise ValueError("every sequence is marked; no unmarked outcome exists")
    ranks = rng.integers(0, free, n)
    # Map rank r among unmarked values to the value: shift by the marked values below it.
    shifted = ranks.copy()
    for _ in range(len(marked) + 1):
        below = np.searchsorted(marked, shifted, side="right")
        new = ranks + below
        if np.array_equal(new, shifted):
            break
        shifted = new
    return shifted
