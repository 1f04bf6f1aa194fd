"""The one interface every simulation backend implements, and what it reports.

A backend runs "t Grover iterations, then measure the primitive registers"
and returns counts keyed by the sequence index (step 0's code in the lowest
bits, see :mod:`qlattice_planner.classical.enumerate`). Every backend says
honestly what it is:

- ``circuit_qubits``: width of the full gate-level circuit, every ancilla
  included - what a quantum computer would need, whatever this backend runs;
- ``simulated_qubits``: how many qubits the backend's own state holds;
- ``fidelity``: ``gate-level`` when every gate of that circuit is simulated,
  ``emulated`` when the exact output distribution is computed another way;
- ``classical_inputs``: what the backend itself took from classical
  computation (e.g. an emulator's marked set);
- :meth:`Backend.estimate`: memory and time of a run, before it is spent.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..results import ErrorCode, Fidelity, FixedCodeError, Limit, PlanningError
from ..scenario import Scenario

if TYPE_CHECKING:
    from ..quantum.counting import CountingResult
    from ..quantum.oracle import Oracle

Counts = dict[int, int]


class BudgetError(FixedCodeError, ValueError):
    """A request would exceed a resource limit; refused before anything is allocated.

    The message is one line naming the estimate and the limit. The node
    answers it with status ``QUBIT_BUDGET`` (``TIMEOUT`` for :class:`TimeBudgetError`);
    :attr:`limit` says which limit.
    """

    CODE = ErrorCode.QUBIT_BUDGET


class QubitBudgetError(BudgetError):
    """The gate-level circuit needs more qubits than ``max_qubits``."""

    LIMIT = Limit.QUBITS

    def __init__(self, needed: int, max_qubits: int, what: str = "circuit") -> None:
        self.needed = needed
        self.max_qubits = max_qubits
        super().__init__(f"{what} needs {needed} qubits, more than max_qubits = {max_qubits}")


class MemoryBudgetError(BudgetError):
    """The simulation's estimated memory exceeds ``max_memory_mb``."""

    LIMIT = Limit.MEMORY

    def __init__(self, estimate: ResourceEstimate, limit_mb: float) -> None:
        self.estimate = estimate
        self.limit_mb = limit_mb
        super().__init__(f"{estimate.backend} would need about {estimate.memory_mb:,.0f} MB "
                         f"({estimate.basis}), more than max_memory_mb = {limit_mb:,.0f}")


class TimeBudgetError(BudgetError):
    """The simulation's estimated time exceeds the request's time limit."""

    CODE = ErrorCode.TIMEOUT
    LIMIT = Limit.ESTIMATED_TIME

    def __init__(self, estimate: ResourceEstimate, limit_s: float,
                 limit_name: str = "the time limit") -> None:
        self.estimate = estimate
        self.limit_s = limit_s
        super().__init__(f"{estimate.backend} would take about {estimate.time_s:,.3g} s "
                         f"({estimate.basis}), more than {limit_name} of {limit_s:g} s; "
                         "refused before running")


#: What a C/C++ or Python allocation failure says (an exception's text, a dying process's output).
MEMORY_FAILURE_MARKERS = ("std::bad_alloc", "MemoryError", "Cannot allocate memory",
                          "out of memory", "Insufficient memory")


class OutOfMemoryError(FixedCodeError, MemoryError):
    """A simulation ran out of the process's memory (``max_memory_mb``, RLIMIT_AS)."""

    CODE = ErrorCode.QUBIT_BUDGET
    LIMIT = Limit.MEMORY


@contextmanager
def typed_memory_failures() -> Iterator[None]:
    """Turn a simulator's allocation failure into :class:`OutOfMemoryError`.

    Aer reports a failed allocation as a generic error whose text says so (e.g.
    ``posix_memalign``, ``std::bad_alloc``); this is the one place that text is read,
    where the simulator is called, so that every caller decides on the typed error.
    """
    try:
        yield
    except PlanningError:
        raise
    except Exception as exc:
        if any(m in str(exc) for m in MEMORY_FAILURE_MARKERS):
            raise OutOfMemoryError(f"the planning process ran out of its memory limit "
                                   f"(max_memory_mb): {exc}") from exc
        raise


@dataclass(frozen=True)
class ResourceEstimate:
    """What simulating a run would cost, estimated before it starts.

    Attributes
    ----------
    backend : str
    simulated_qubits : int
    memory_mb : float
        Peak memory of the simulation (MB = 2**20 bytes).
    time_s : float
        Wall time, from a cost model calibrated on the benchmark machine
        (``docs/benchmarks.md``); a guide, not a promise.
    basis : str
        What the estimate counts, e.g. ``"statevector of 18 qubits, 64 iterations"``.
    """

    backend: str
    simulated_qubits: int
    memory_mb: float
    time_s: float
    basis: str


class Backend(ABC):
    """Samples measured code sequences after t Grover iterations."""

    #: Registry name, e.g. ``aer-statevector``.
    name: str = ""
    fidelity: Fidelity = Fidelity.GATE_LEVEL
    #: True when the backend simulates a noise model (:mod:`.noisy`).
    noisy: bool = False
    #: A noise model asked for whose every probability is 0 (the noiseless simulation
    #: runs); :attr:`noise` echoes it.
    zero_noise: dict | None = None
    #: The gate-level oracle the backend runs or emulates (None: no circuit is built).
    oracle: Oracle | None = None
    #: Grover iterations the simulator itself ran so far (later runs may continue
    #: from a saved state, so this can be less than the oracle calls a device makes).
    simulated_iterations: int = 0

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        #: The name the caller asked for (``auto`` or this one) and why this backend runs.
        self.requested = self.name
        self.reason = "requested"

    @property
    @abstractmethod
    def circuit_qubits(self) -> int:
        """Width of the full gate-level circuit (oracle, every ancilla, phase qubit)."""

    @property
    @abstractmethod
    def simulated_qubits(self) -> int:
        """Qubits held by this backend's own state."""

    @property
    def qubits(self) -> int:
        """Alias of :attr:`circuit_qubits`."""
        return self.circuit_qubits

    @property
    def noise(self) -> dict | None:
        """The noise model as run, echoed in results (None: noiseless, no model given)."""
        return self.zero_noise

    @property
    def classical_inputs(self) -> list[str]:
        """What this backend takes from classical computation (empty when nothing)."""
        return []

    @property
    def description(self) -> str:
        """One line: what this backend runs."""
        return self.name

    @abstractmethod
    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        """Memory and time of simulating ``iterations`` Grover iterations in ``runs`` runs
        (the saved distributions of a run serve every t up to its last)."""

    def estimate_counting(self, counting_qubits: int) -> ResourceEstimate:
        """Memory and time of one quantum-counting run with ``counting_qubits`` phase
        bits (2**c - 1 applications of the Grover operator); gate-level backends
        simulate one qubit more than their oracle."""
        return self.estimate((1 << counting_qubits) - 1)

    @abstractmethod
    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        """Counts of measured sequence indices after ``iterations`` Grover iterations."""

    def with_cost_bound(self, cost_below: float) -> Backend:
        """The same backend over an oracle that marks only solutions cheaper than
        ``cost_below`` (Grover adaptive search)."""
        raise NotImplementedError(f"{self.name} does not support cost-bounded oracles")

    def count(self, counting_qubits: int, seed: int | None) -> CountingResult:
        """Quantum counting: one phase-estimation outcome of the Grover operator."""
        raise NotImplementedError(f"{self.name} does not support quantum counting")

    def sweep(self, iterations: Sequence[int], shots: int, seed: int | None) -> list[Counts]:
        """Counts for several iteration counts (backends may share one simulation)."""
        return [self.sample(t, shots, None if seed is None else seed + i)
                for i, t in enumerate(iterations)]


def sample_probabilities(probs: np.ndarray, shots: int, seed: int | None) -> Counts:
    """Draw ``shots`` outcomes from an exact distribution (seeded)."""
    rng = np.random.default_rng(seed)
    p = np.clip(np.asarray(probs, dtype=np.float64), 0.0, None)
    hist = rng.multinomial(shots, p / p.sum())
    return {int(i): int(hist[i]) for i in np.flatnonzero(hist)}
