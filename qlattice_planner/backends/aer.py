"""Qiskit Aer backends and the path to any Qiskit BackendV2 / SamplerV2.

- ``aer-statevector``: the full gate-level circuit on Aer's statevector
  method (``device="GPU"`` with qiskit-aer-gpu).
- ``aer-mps``: the full circuit on Aer's matrix_product_state method.
- ``aer-compiled``: the gate-level oracle is run once by the bit-level
  simulator (and checked to leave every work qubit clean); its exact ±1
  phase then acts as one diagonal gate on the primitive qubits alone. Same
  algorithm, same distribution, a fraction of the cost.
- :class:`QiskitBackend`: transpile the full circuit for a given BackendV2
  (or run it through a SamplerV2) - the path to hardware.

``sample`` uses the simulator's own shot sampling. ``sweep`` simulates once
with the exact probabilities saved after every iteration and draws the
shots for each t from them with a seeded generator - the same distribution
as separate runs, at the cost of one run.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from qiskit import QuantumCircuit, transpile
from qiskit_aer import AerSimulator

from ..quantum.bitsim import run_oracle
from ..quantum.grover import compiled_circuit, grover_circuit, line_routed_grover_circuit
from ..quantum.oracle import Oracle, build_oracle
from ..scenario import Scenario
from .base import Backend, Counts

if TYPE_CHECKING:
    from ..planning.config import PlannerConfig


class OracleVerificationError(RuntimeError):
    """The gate-level oracle does not leave its work qubits clean."""


def counts_to_int(counts: dict[str, int]) -> Counts:
    """Qiskit's bitstring counts ('meas' register only) -> sequence index counts."""
    out: Counts = {}
    for key, value in counts.items():
        idx = int(key.replace(" ", ""), 2)
        out[idx] = out.get(idx, 0) + int(value)
    return out


def sample_probabilities(probs: np.ndarray, shots: int, seed: int | None) -> Counts:
    """Draw ``shots`` outcomes from an exact distribution (seeded)."""
    rng = np.random.default_rng(seed)
    p = np.clip(np.asarray(probs, dtype=np.float64), 0.0, None)
    hist = rng.multinomial(shots, p / p.sum())
    return {int(i): int(hist[i]) for i in np.flatnonzero(hist)}


class _SimulatedBackend(Backend):
    """Shared logic: build a circuit per t, transpile once, run on an AerSimulator."""

    def __init__(self, scenario: Scenario, simulator: AerSimulator) -> None:
        super().__init__(scenario)
        self.simulator = simulator
        self._transpiled: dict[tuple[int, bool], QuantumCircuit] = {}

    def _build(self, iterations: int, save_each: bool) -> QuantumCircuit:
        raise NotImplementedError

    #: False where the circuit holds only instructions Aer runs natively.
    needs_transpile = True

    def _prepared(self, iterations: int, save_each: bool) -> QuantumCircuit:
        key = (iterations, save_each)
        if key not in self._transpiled:
            circuit = self._build(iterations, save_each)
            self._transpiled[key] = (transpile(circuit, self.simulator, optimization_level=1,
                                               seed_transpiler=0)
                                     if self.needs_transpile else circuit)
        return self._transpiled[key]

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        job = self.simulator.run(self._prepared(iterations, False), shots=shots,
                                 seed_simulator=seed)
        return counts_to_int(job.result().get_counts())

    def probabilities(self, iterations: Sequence[int]) -> dict[int, np.ndarray]:
        """Exact measurement distributions after each requested t, one simulation."""
        t_max = max(iterations)
        result = self.simulator.run(self._prepared(t_max, True), shots=1).result()
        data = result.data(0)
        return {t: np.asarray(data[f"t{t}"]) for t in set(iterations)}

    def sweep(self, iterations: Sequence[int], shots: int, seed: int | None) -> list[Counts]:
        probs = self.probabilities(iterations)
        base = 0 if seed is None else seed
        return [sample_probabilities(probs[t], shots, None if seed is None else base + i)
                for i, t in enumerate(iterations)]


class _GateLevelBackend(_SimulatedBackend):
    def __init__(self, scenario: Scenario, simulator: AerSimulator,
                 oracle: Oracle | None = None) -> None:
        super().__init__(scenario, simulator)
        self.oracle = oracle or build_oracle(scenario)

    @property
    def qubits(self) -> int:
        return self.oracle.num_qubits

    def _build(self, iterations: int, save_each: bool) -> QuantumCircuit:
        return grover_circuit(self.oracle, iterations, measure=not save_each, save_each=save_each)


class AerStatevectorBackend(_GateLevelBackend):
    name = "aer-statevector"

    def __init__(self, scenario: Scenario, device: str = "CPU", oracle: Oracle | None = None):
        super().__init__(scenario, AerSimulator(method="statevector", device=device), oracle)
        self.device = device

    def with_cost_bound(self, cost_below: float) -> "AerStatevectorBackend":
        return AerStatevectorBackend(self.scenario, self.device,
                                     build_oracle(self.scenario, cost_below))


class AerMPSBackend(_GateLevelBackend):
    """Matrix product state simulation of the full circuit, routed to a line.

    Aer's MPS has no native MCX and swaps qubits together for every distant
    gate, leaving them moved; routing one iteration to a line and restoring the
    layout after it keeps the bond dimension flat (see ``docs/benchmarks.md``).
    """

    name = "aer-mps"
    #: The routed circuit is already in Aer's MPS basis (u, cx, swap).
    needs_transpile = False

    def __init__(self, scenario: Scenario, oracle: Oracle | None = None):
        super().__init__(scenario, AerSimulator(method="matrix_product_state"), oracle)

    def _build(self, iterations: int, save_each: bool) -> QuantumCircuit:
        return line_routed_grover_circuit(self.oracle, iterations, measure=not save_each,
                                          save_each=save_each)

    def with_cost_bound(self, cost_below: float) -> "AerMPSBackend":
        return AerMPSBackend(self.scenario, build_oracle(self.scenario, cost_below))


class AerCompiledBackend(_SimulatedBackend):
    name = "aer-compiled"
    #: H, X, MCX and one diagonal: all native to Aer's statevector method.
    needs_transpile = False

    def __init__(self, scenario: Scenario, device: str = "CPU", oracle: Oracle | None = None):
        super().__init__(scenario, AerSimulator(method="statevector", device=device))
        self.oracle = oracle or build_oracle(scenario)
        self.device = device

    def with_cost_bound(self, cost_below: float) -> "AerCompiledBackend":
        return AerCompiledBackend(self.scenario, self.device,
                                  build_oracle(self.scenario, cost_below))

    @cached_property
    def marked(self) -> np.ndarray:
        """The oracle's exact phase function, from the bit-level run of its circuit."""
        layout = self.oracle.layout
        check = run_oracle(self.oracle.circuit(), layout.prim_qubits, layout.phase)
        if not check.clean:
            raise OracleVerificationError(f"oracle leaves qubits {check.dirty_qubits} dirty")
        return check.marked

    @property
    def qubits(self) -> int:
        return len(self.oracle.layout.prim_qubits)

    def _build(self, iterations: int, save_each: bool) -> QuantumCircuit:
        return compiled_circuit(self.marked, iterations, measure=not save_each,
                                save_each=save_each)


class QiskitBackend(Backend):
    """Run the full gate-level circuit on a Qiskit BackendV2 or through a SamplerV2."""

    def __init__(self, scenario: Scenario, target: Any, oracle: Oracle | None = None,
                 optimization_level: int = 1) -> None:
        super().__init__(scenario)
        self.target = target
        self.oracle = oracle or build_oracle(scenario)
        self.optimization_level = optimization_level
        self.name = f"qiskit:{getattr(target, 'name', type(target).__name__)}"
        self._cache: dict[int, QuantumCircuit] = {}

    @property
    def qubits(self) -> int:
        return self.oracle.num_qubits

    def with_cost_bound(self, cost_below: float) -> "QiskitBackend":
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
    return isinstance(backend, AerSimulator) or "aer" in type(backend).__module__


def make_aer_backend(name: str, scenario: Scenario, config: "PlannerConfig") -> Backend:
    if name == "aer-statevector":
        return AerStatevectorBackend(scenario, device=config.device)
    if name == "aer-mps":
        return AerMPSBackend(scenario)
    if name == "aer-compiled":
        return AerCompiledBackend(scenario, device=config.device)
    raise ValueError(f"unknown backend {name!r}")
