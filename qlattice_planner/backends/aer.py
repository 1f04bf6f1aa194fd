"""Gate-level Qiskit Aer backends and the path to any Qiskit BackendV2 / SamplerV2.

- ``aer-statevector``: the full gate-level circuit on Aer's statevector
  method (``device="GPU"`` with qiskit-aer-gpu).
- ``aer-mps``: the full circuit on Aer's matrix_product_state method, routed
  to a line.
- :class:`QiskitBackend`: transpile the full circuit for a given BackendV2
  (or run it through a SamplerV2) - the path to hardware.

Every gate of the circuit is simulated. One Grover iteration is transpiled
(or routed) once and repeated. The simulators save the exact probabilities of
the primitive registers after every iteration, so one run up to t_max serves
every t <= t_max: shots of any t (a BBHT round, a sweep) are drawn from those
probabilities with a seeded generator - the distribution of separate runs
with Aer's own measurement (:meth:`run_shots`), at the cost of one.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import Any

import numpy as np
from qiskit import QuantumCircuit, transpile

from ..quantum.counting import CountingResult, bit_reversed_outcome, counting_circuit, counting_result
from ..quantum.grover import IterationBlock, grover_circuit, line_routed_block, plain_block, repeated_circuit
from ..quantum.oracle import Oracle, build_oracle
from ..results import ErrorCode, Fidelity, FixedCodeError
from ..scenario import Scenario
from . import estimates
from .aer_settings import aer_options, describe
from .base import Backend, Counts, ResourceEstimate, sample_probabilities


class DeviceError(FixedCodeError, ValueError):
    """The requested simulation device is not available (one line)."""

    CODE = ErrorCode.INVALID_PARAMETER


def _simulator(**options):
    try:
        from qiskit_aer import AerSimulator
    except ImportError:
        raise DeviceError("qiskit-aer is not installed: pip install 'qlattice_planner[aer]' "
                          "(CPU) or 'qlattice_planner[gpu]' (qiskit-aer-gpu)") from None
    return AerSimulator(**options)


def available_devices() -> tuple[str, ...]:
    """Devices of the installed Aer build (``AerSimulator().available_devices()``)."""
    return tuple(_simulator().available_devices())


def resolve_device(requested: str) -> str:
    """``CPU``, ``GPU`` or ``auto`` -> the device to use; DeviceError when GPU is absent."""
    if requested == "CPU":
        return "CPU"
    devices = available_devices()
    if requested == "auto":
        return "GPU" if "GPU" in devices else "CPU"
    if requested == "GPU":
        if "GPU" not in devices:
            raise DeviceError(f"device GPU was requested but this Aer build offers only "
                              f"{', '.join(devices)}: install qiskit-aer-gpu (see README) on a "
                              "machine with a CUDA GPU, or use device CPU or auto")
        return "GPU"
    raise DeviceError(f"device must be CPU, GPU or auto, got {requested!r}")


def counts_to_int(counts: dict[str, int]) -> Counts:
    """Qiskit's bitstring counts ('meas' register only) -> sequence index counts."""
    out: Counts = {}
    for key, value in counts.items():
        idx = int(key.replace(" ", ""), 2)
        out[idx] = out.get(idx, 0) + int(value)
    return out


class _AerGateLevelBackend(Backend):
    """Shared logic of the Aer backends: one block, saved probabilities, counting."""

    fidelity = Fidelity.GATE_LEVEL
    method = "statevector"
    oracle: Oracle  # always built (or given) in __init__

    def __init__(self, scenario: Scenario, oracle: Oracle | None = None, device: str = "CPU",
                 cost_below: float | None = None) -> None:
        super().__init__(scenario)
        self.cost_below = cost_below
        self.oracle = oracle or build_oracle(scenario, cost_below)
        self.device = device
        self._probs: dict[int, np.ndarray] = {}  # exact distribution after t iterations
        self._state = None                           # statevector after _state_t iterations
        self._state_t = 0
        self.simulated_iterations = 0       # iterations simulated so far (all runs)

    @property
    def circuit_qubits(self) -> int:
        return self.oracle.num_qubits

    @cached_property
    def simulated_qubits(self) -> int:
        """Qubits the simulation holds: Aer drops qubits no gate touches (truncation). It can
        be fewer than the circuit's width where transpiling cancels a computation that no
        later gate reads (compute and uncompute of an unread state bit)."""
        body = self.block.body
        active = {body.find_bit(q).index for inst in body.data for q in inst.qubits}
        return len(active | set(self.block.prims) | {self.block.phase})

    @cached_property
    def options(self) -> dict:
        return aer_options(self.method, self.circuit_qubits, self.device)

    @cached_property
    def simulator(self):
        return _simulator(**self.options)

    @cached_property
    def block(self) -> IterationBlock:
        return plain_block(self.oracle, self.simulator)

    @property
    def description(self) -> str:
        return (f"{self.name}: every gate of the {self.circuit_qubits}-qubit circuit simulated "
                f"({describe(self.options)}); exact probabilities saved after each iteration, "
                "shots drawn from them")

    def with_cost_bound(self, cost_below: float) -> _AerGateLevelBackend:
        return type(self)(self.scenario, device=self.device, cost_below=cost_below)

    # ------------------------------------------------------------------ simulation

    def _run(self, circuit: QuantumCircuit, shots: int = 1, seed: int | None = None):
        return self.simulator.run(circuit, shots=shots, seed_simulator=seed).result()

    #: Most memory the saved distributions of one run may take (MB); beyond it only
    #: the requested t is saved.
    SAVED_LIMIT_MB = 64.0
    #: Statevectors up to this size (MB) are kept to continue the next run from.
    KEEP_STATE_MB = 1024.0
    #: Whether a run can continue from a saved state (statevector: yes; MPS: no).
    continues = True

    def distribution(self, iterations: int) -> np.ndarray:
        """Exact probabilities of every sequence index after t iterations.

        Runs save the distribution after every iteration, and the statevector
        method keeps its final state, so a larger t continues from there: a
        growing sequence of t (BBHT's rounds) costs t_max simulated iterations
        in all (MPS re-runs to max(t, 2 t_cached), at most 2 t_max). Where that
        many saved distributions would exceed ``SAVED_LIMIT_MB``, only t itself
        is saved.
        """
        if iterations in self._probs:
            return self._probs[iterations]
        per_mb = self.scenario.search_space * 8 / estimates.MB
        keep = self.continues and estimates.statevector_mb(self.simulated_qubits) <= \
            self.KEEP_STATE_MB
        start = self._state_t if keep and self._state is not None else 0
        if iterations < start:
            start = 0
        t_max = iterations if self.continues else max(iterations, 2 * max(self._probs, default=0))
        saves = list(range(start, t_max + 1))
        if len(saves) * per_mb > self.SAVED_LIMIT_MB:
            t_max, saves = iterations, [iterations]
        initial = self._state if start else None
        circuit = repeated_circuit(self.block, t_max - start, measure=False, saves=saves,
                                   initial_state=initial, start=start,
                                   save_state=keep and t_max >= self._state_t)
        data = self._run(circuit).data(0)
        self._probs.update({t: np.asarray(data[f"t{t}"]) for t in saves})
        if "state" in data:
            self._state, self._state_t = data["state"], t_max
        self.simulated_iterations += t_max - start
        return self._probs[iterations]

    def probabilities(self, iterations: Sequence[int]) -> dict[int, np.ndarray]:
        """Exact distributions after each requested t, one simulation."""
        return {t: self.distribution(t) for t in sorted(set(iterations), reverse=True)}

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        return sample_probabilities(self.distribution(iterations), shots, seed)

    def sweep(self, iterations: Sequence[int], shots: int, seed: int | None) -> list[Counts]:
        probs = self.probabilities(iterations)
        return [sample_probabilities(probs[t], shots, None if seed is None else seed + i)
                for i, t in enumerate(iterations)]

    def run_shots(self, iterations: int, shots: int, seed: int | None) -> Counts:
        """Counts from Aer's own measurement of a circuit with t iterations."""
        circuit = repeated_circuit(self.block, iterations, measure=True)
        self.simulated_iterations += iterations
        return counts_to_int(self._run(circuit, shots, seed).get_counts())

    def count(self, counting_qubits: int, seed: int | None) -> CountingResult:
        """Quantum counting, gate-level: the iterative phase-estimation circuit, one shot."""
        circuit = transpile(counting_circuit(self.oracle, counting_qubits), self.simulator,
                            optimization_level=1, seed_transpiler=0)
        counts = self._run(circuit, 1, seed).get_counts()
        measured = int(next(iter(counts)).replace(" ", ""), 2)
        self.simulated_iterations += (1 << counting_qubits) - 1
        return counting_result(bit_reversed_outcome(measured, counting_qubits), counting_qubits,
                               self.scenario.search_space, self.circuit_qubits,
                               self.fidelity.value)

    # ------------------------------------------------------------------ estimates

    def _ops_per_iteration(self) -> int:
        return len(self.oracle.gates) + 3 * len(self.oracle.layout.prim_qubits) + 3

    def _saved_mb(self, max_iterations: int) -> float:
        """The saved distributions: one float per sequence per iteration, capped."""
        per_mb = self.scenario.search_space * 8 / estimates.MB
        return min((max_iterations + 1) * per_mb, 2 * self.SAVED_LIMIT_MB + per_mb)

    def _statevector_s(self, iterations: int, runs: int) -> float:
        return (iterations * self._ops_per_iteration() * float(1 << self.simulated_qubits)
                * estimates.STATEVECTOR_S_PER_GATE_AMPLITUDE + runs * estimates.AER_RUN_OVERHEAD_S)

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        n = self.simulated_qubits
        state_mb = estimates.statevector_mb(n)
        kept = state_mb if state_mb <= self.KEEP_STATE_MB else 0.0  # the state continued from
        memory = estimates.BASE_PROCESS_MB + 1.1 * state_mb + kept + self._saved_mb(iterations)
        return ResourceEstimate(self.name, n, memory, self._statevector_s(iterations, runs),
                                f"statevector of {n} qubits, {iterations} iterations")


    def estimate_counting(self, counting_qubits: int) -> ResourceEstimate:
        """The iterative phase-estimation circuit: the oracle's qubits and the control."""
        n = self.circuit_qubits + 1
        iterations = (1 << counting_qubits) - 1
        state_mb = estimates.statevector_mb(n)
        time_s = (iterations * self._ops_per_iteration() * float(1 << n)
                  * estimates.STATEVECTOR_S_PER_GATE_AMPLITUDE + estimates.AER_RUN_OVERHEAD_S)
        return ResourceEstimate(self.name, n, estimates.BASE_PROCESS_MB + 1.1 * state_mb,
                                time_s, f"statevector of {n} qubits (the counting circuit), "
                                f"{iterations} controlled iterations")


class AerStatevectorBackend(_AerGateLevelBackend):
    name = "aer-statevector"


class AerMPSBackend(_AerGateLevelBackend):
    """Matrix product state simulation of the full circuit, routed to a line.

    Aer's MPS has no native MCX and swaps qubits together for every distant
    gate, leaving them moved; routing one iteration to a line and restoring the
    layout after it keeps the bond dimension flat (see ``docs/benchmarks.md``).
    """

    name = "aer-mps"
    method = "matrix_product_state"
    continues = False

    def __init__(self, scenario: Scenario, oracle: Oracle | None = None, device: str = "CPU",
                 cost_below: float | None = None) -> None:
        super().__init__(scenario, oracle, "CPU", cost_below)  # Aer's MPS runs on the CPU only

    @cached_property
    def block(self) -> IterationBlock:
        return line_routed_block(self.oracle)

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        n = self.simulated_qubits
        memory = (estimates.BASE_PROCESS_MB + estimates.mps_worst_case_mb(n)
                  + self._saved_mb(iterations))
        return ResourceEstimate(self.name, n, memory,
                                estimates.MPS_SLOWDOWN * self._statevector_s(iterations, runs),
                                f"MPS of {n} qubits at the largest bond dimensions (worst "
                                f"case), {iterations} iterations")


class QiskitBackend(Backend):
    """Run the full gate-level circuit on a Qiskit BackendV2 or through a SamplerV2."""

    fidelity = Fidelity.GATE_LEVEL
    oracle: Oracle  # always built (or given) in __init__

    def __init__(self, scenario: Scenario, target: Any, oracle: Oracle | None = None,
                 optimization_level: int = 1, cost_below: float | None = None) -> None:
        super().__init__(scenario)
        self.target = target
        self.oracle = oracle or build_oracle(scenario, cost_below)
        self.optimization_level = optimization_level
        self.name = f"qiskit:{getattr(target, 'name', type(target).__name__)}"
        self._cache: dict[int, QuantumCircuit] = {}

    @property
    def circuit_qubits(self) -> int:
        return self.oracle.num_qubits

    @property
    def simulated_qubits(self) -> int:
        return self.oracle.num_qubits

    @property
    def description(self) -> str:
        return f"{self.name}: the full {self.circuit_qubits}-qubit circuit, transpiled and run"

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        n = self.circuit_qubits
        if "aer" not in type(getattr(self.target, "_backend", self.target)).__module__:
            return ResourceEstimate(self.name, n, estimates.BASE_PROCESS_MB, 0.0,
                                    "remote or hardware target: not estimated")
        return ResourceEstimate(self.name, n, estimates.BASE_PROCESS_MB
                                + 1.1 * estimates.statevector_mb(n),
                                runs * iterations * len(self.oracle.gates) * float(1 << n)
                                * estimates.STATEVECTOR_S_PER_GATE_AMPLITUDE,
                                f"Aer statevector of {n} qubits, {runs} runs")

    def with_cost_bound(self, cost_below: float) -> QiskitBackend:
        return QiskitBackend(self.scenario, self.target, build_oracle(self.scenario, cost_below),
                             self.optimization_level)

    def _is_sampler(self) -> bool:
        return not hasattr(self.target, "target") and hasattr(self.target, "run")

    def _prepared(self, iterations: int) -> QuantumCircuit:
        if iterations not in self._cache:
            qc = grover_circuit(self.oracle, iterations)
            backend = getattr(self.target, "_backend", None) if self._is_sampler() else self.target
            self._cache[iterations] = (transpile(qc, backend=backend,
                                                 optimization_level=self.optimization_level)
                                       if backend is not None else qc)
        return self._cache[iterations]

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        qc = self._prepared(iterations)
        if self._is_sampler():
            result = self.target.run([qc], shots=shots).result()
            return counts_to_int(result[0].data.meas.get_counts())
        options = {"seed_simulator": seed} if seed is not None and _accepts_seed(self.target) else {}
        return counts_to_int(self.target.run(qc, shots=shots, **options).result().get_counts())


def _accepts_seed(backend: Any) -> bool:
    return "aer" in type(backend).__module__


def make_aer_backend(name: str, scenario: Scenario, device: str = "CPU",
                     oracle: Oracle | None = None) -> Backend:
    if name == "aer-statevector":
        return AerStatevectorBackend(scenario, oracle, device=device)
    if name == "aer-mps":
        return AerMPSBackend(scenario, oracle)
    raise ValueError(f"unknown backend {name!r}")

