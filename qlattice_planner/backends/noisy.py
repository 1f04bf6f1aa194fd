"""Noisy gate-level Aer backends: the Grover circuit under a noise model.

Same interface and the same circuit as :mod:`.aer`, with a
:class:`~qlattice_planner.noise.NoiseSpec`:

- ``depolarizing:P1,P2`` (+ ``readout:P``): one Grover iteration transpiled
  to cx + u once and repeated (statevector), or routed to a line for MPS (the
  swaps that routing adds for the simulator carry no error);
- ``device:NAME``: the whole circuit transpiled to the fake device (its basis
  gates and coupling map) and run with ``AerSimulator.from_backend``'s noise
  model; Aer drops the device's idle qubits, so the simulated width is the
  number of physical qubits the routed circuit touches.

**How a noisy run is simulated.** ``trajectories``: each shot is one noise
trajectory (Aer samples every error channel along the way) and the exact
probabilities of the primitive registers are saved per trajectory after every
iteration, so one run gives a t-sweep. A measured shot is one outcome drawn
from its own trajectory's distribution, and every shot of one t comes from a
distinct trajectory: the shots are independent draws of the noisy circuit, as
on hardware (shots of different t may share trajectories, saved after
different iterations of one run, as the noiseless sweep shares one simulation).
The mean of the saved distributions over K trajectories is an unbiased estimate
of the noisy distribution; its standard error is the spread of the
per-trajectory values over sqrt(K) (never larger than that of K measured
shots). ``density_matrix``: the exact noisy distribution, for widths where
4^n entries cost less than K trajectories (``auto``); shots are then drawn from it.

Readout errors are applied to the saved distributions exactly
(:func:`~qlattice_planner.noise.model.apply_readout`), and by Aer itself where a
circuit is measured (:meth:`NoisyAerBackend.run_shots`).

Zero noise never gets here: :func:`~qlattice_planner.backends.make_backend`
runs the noiseless backend for it, so the same seed gives the same counts.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np
from qiskit import QuantumCircuit, transpile

from ..noise.budget import GateTally, confusion_flip, depolarizing_gate_error, device_gate_error, tally
from ..noise.circuits import cx_u_block, device_circuit, saved_circuit
from ..noise.devices import fake_backend, two_qubit_gate_names
from ..noise.model import (
    BASIS,
    apply_readout,
    depolarizing_noise_model,
    device_noise_model,
    device_readout_matrices,
    readout_matrix,
)
from ..noise.spec import NoiseSpec
from ..quantum.counting import CountingResult, bit_reversed_outcome, counting_circuit, counting_result
from ..quantum.grover import IterationBlock, line_routed_block
from ..quantum.oracle import Oracle
from ..results import as_json
from ..scenario import Scenario
from . import estimates
from .aer import _AerGateLevelBackend, counts_to_int
from .aer_settings import aer_options, describe
from .base import Counts, ResourceEstimate, sample_probabilities

#: Simulation kinds of a noisy run.
TRAJECTORIES = "trajectories"
DENSITY_MATRIX = "density_matrix"
SIMULATIONS = ("auto", TRAJECTORIES, DENSITY_MATRIX)
#: Trajectories of :meth:`NoisyAerBackend.distribution` when nothing else asks for more.
DEFAULT_TRAJECTORIES = 100
#: A density-matrix run costs about this factor x 2^n noisy statevector trajectories of
#: the same circuit (measured on the depth-2 reference circuits, depolarizing noise: 3.7
#: at 12 qubits, 0.7 at 8); ``auto`` picks it when 2^n x this factor is at most K.
DENSITY_MATRIX_COST_FACTOR = 4.0
#: Largest density matrix ``auto`` picks (MB).
DENSITY_MATRIX_MAX_MB = 1024.0
#: Noisy statevector trajectories: seconds per (gate x amplitude), fusion on, one thread
#: (``benchmarks/bench_noise.py``'s time per trajectory-iteration: about 1 s for the
#: reference's 1,864 gates on 2^18 amplitudes).
NOISY_S_PER_GATE_AMPLITUDE = 2.0e-9
#: Per-trajectory rows of all saved iterations in one Aer run stay below this (MB).
ROWS_LIMIT_MB = 64.0


def _draw_one_each(rows: np.ndarray, rng: np.random.Generator) -> Counts:
    """One outcome from every row's distribution (one shot per trajectory)."""
    cum = np.cumsum(rows, axis=1)
    u = rng.random(rows.shape[0]) * cum[:, -1]
    picks = np.minimum((cum < u[:, None]).sum(axis=1), rows.shape[1] - 1)
    values, counts = np.unique(picks, return_counts=True)
    return {int(v): int(c) for v, c in zip(values, counts)}


class NoisyAerBackend(_AerGateLevelBackend):
    """The gate-level Grover circuit under ``depolarizing:P1,P2`` / ``readout:P``.

    Parameters
    ----------
    scenario : Scenario
    noise : NoiseSpec
        Not zero (zero noise is the noiseless backend).
    oracle : Oracle, optional
    method : str
        ``statevector`` or ``matrix_product_state`` (per trajectory).
    device : str
        Aer device (``CPU``/``GPU``; MPS runs on the CPU).
    trajectories : int
        Trajectories behind :meth:`distribution`; shots always get one each.
    simulation : str
        ``auto``, ``trajectories`` or ``density_matrix`` (statevector only).
    block : IterationBlock, optional
        The transpiled iteration of this oracle and method, when already built
        (a noise sweep builds it once for all its noise models).
    """

    noisy = True
    continues = False

    def __init__(self, scenario: Scenario, noise: NoiseSpec, oracle: Oracle | None = None,
                 method: str = "statevector", device: str = "CPU",
                 cost_below: float | None = None, trajectories: int = DEFAULT_TRAJECTORIES,
                 simulation: str = "auto", block: IterationBlock | None = None) -> None:
        if noise.is_zero:
            raise ValueError("zero noise is the noiseless backend (make_backend runs it)")
        if simulation not in SIMULATIONS:
            raise ValueError(f"simulation must be one of {', '.join(SIMULATIONS)}, "
                             f"got {simulation!r}")
        if method == "matrix_product_state" and simulation == DENSITY_MATRIX:
            raise ValueError("density_matrix simulation replaces the statevector method, not MPS")
        self.name = "aer-mps" if method == "matrix_product_state" else "aer-statevector"
        self.method = method
        super().__init__(scenario, oracle, "CPU" if method == "matrix_product_state" else device,
                         cost_below)
        self.noise_spec = noise
        self.trajectories = max(1, int(trajectories))
        self.requested_simulation = simulation
        self._rows: dict[int, list[np.ndarray]] = {}   # t -> per-trajectory distributions
        self._used: dict[int, int] = {}                # t -> rows already drawn as shots
        self._tallies: dict[int, GateTally] = {}
        self.trajectories_run = 0
        if block is not None:  # preset the cached property below
            self.__dict__["block"] = block

    # ------------------------------------------------------------------ what runs

    @cached_property
    def block(self) -> IterationBlock:
        if self.method == "matrix_product_state":
            return line_routed_block(self.oracle)
        return cx_u_block(self.oracle)

    @property
    def gates_per_iteration(self) -> int:
        return len(self.block.body.data)

    @cached_property
    def simulation(self) -> str:
        """``trajectories`` or ``density_matrix``, as requested or by cost (``auto``)."""
        if self.requested_simulation != "auto":
            return self.requested_simulation
        if self.method != "statevector":
            return TRAJECTORIES
        n = self.simulated_qubits
        dm_mb = estimates.statevector_mb(2 * n)
        cheaper = DENSITY_MATRIX_COST_FACTOR * float(1 << n) <= self.trajectories
        return DENSITY_MATRIX if cheaper and dm_mb <= DENSITY_MATRIX_MAX_MB else TRAJECTORIES

    @property
    def exact(self) -> bool:
        """True when the noisy distribution is computed exactly (density matrix)."""
        return self.simulation == DENSITY_MATRIX

    @cached_property
    def options(self) -> dict:
        method = "density_matrix" if self.exact else self.method
        options = aer_options(method, self.simulated_qubits, self.device)
        options["fusion_enable"] = True  # reference, 1e-3: 1.1 s vs 1.9 s per trajectory-iteration
        return options

    @cached_property
    def simulator(self):
        from .aer import _simulator
        return _simulator(noise_model=depolarizing_noise_model(self.noise_spec), **self.options)

    def _gate_error(self):
        return depolarizing_gate_error(self.noise_spec)

    def _readout(self, label: str, saved_qubits: dict | None) -> list:
        p = self.noise_spec.readout
        k = len(self.block.prims)
        return [readout_matrix(p) if p > 0 else None] * k

    def _readout_error(self, saved_qubits: dict | None):
        return lambda q: self.noise_spec.readout

    def _circuit(self, iterations: int, saves: Sequence[int], measure: bool = False
                 ) -> tuple[QuantumCircuit, dict | None]:
        """The circuit to run and, for device circuits, the physical primitive qubits per save."""
        return saved_circuit(self.block, iterations, saves, pershot=not self.exact,
                             measure=measure), None

    # ------------------------------------------------------------------ the runs

    def _rows_at(self, t: int) -> int:
        return sum(len(r) for r in self._rows.get(t, ()))

    def rows(self, iterations: int) -> np.ndarray:
        """Every saved distribution after t iterations: one row per trajectory, or the
        exact one (density matrix)."""
        return np.concatenate(self._rows[iterations]) if self._rows.get(iterations) else \
            np.zeros((0, self.scenario.search_space))

    def ensure(self, iterations: Sequence[int], count: int, seed: int | None) -> None:
        """Simulate until every t in ``iterations`` has ``count`` trajectories (one run to
        the largest t serves all; the density matrix needs one row)."""
        ts = sorted(set(int(t) for t in iterations))
        need = 1 if self.exact else count
        deficit = max(need - self._rows_at(t) for t in ts)
        if deficit <= 0:
            return
        rng = np.random.default_rng(seed)
        t_max = ts[-1]
        row_mb = self.scenario.search_space * 8 / estimates.MB
        saves = list(range(t_max + 1))
        if deficit * len(saves) * row_mb > ROWS_LIMIT_MB:
            saves = ts
        batch = max(1, int(ROWS_LIMIT_MB / (len(saves) * row_mb)))
        circuit, saved_qubits = self._circuit(t_max, saves)
        if t_max >= max(self._tallies, default=-1):
            self._tallies = tally(circuit, self._gate_error(), self._readout_error(saved_qubits))
        while deficit > 0:
            shots = 1 if self.exact else min(deficit, batch)
            data = self._run(circuit, shots, int(rng.integers(0, 2**31 - 1 - shots))).data(0)
            for t in saves:
                rows = np.asarray(data[f"t{t}"], dtype=np.float64).reshape(
                    -1, self.scenario.search_space)
                rows = apply_readout(rows, self._readout(f"t{t}", saved_qubits))
                self._rows.setdefault(t, []).append(rows)
            deficit = 0 if self.exact else deficit - shots
            self.trajectories_run += shots
            self.simulated_iterations += t_max * shots

    def distribution(self, iterations: int) -> np.ndarray:
        """The noisy distribution after t iterations: exact (density matrix) or the mean
        of at least ``trajectories`` trajectories."""
        self.ensure([iterations], self.trajectories, None)
        return self.rows(iterations).mean(axis=0)

    def probabilities(self, iterations: Sequence[int]) -> dict[int, np.ndarray]:
        self.ensure(iterations, self.trajectories, None)
        return {t: self.rows(t).mean(axis=0) for t in sorted(set(iterations))}

    def _draw(self, t: int, shots: int, rng: np.random.Generator) -> Counts:
        if self.exact:
            return sample_probabilities(self.rows(t)[0], shots, int(rng.integers(0, 2**31 - 1)))
        used = self._used.get(t, 0)
        self._used[t] = used + shots
        return _draw_one_each(self.rows(t)[used:used + shots], rng)

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        """``shots`` measurements after t iterations, each from its own fresh trajectory."""
        rng = np.random.default_rng(seed)
        self.ensure([iterations], self._used.get(iterations, 0) + shots,
                    int(rng.integers(0, 2**31 - 1)))
        return self._draw(iterations, shots, rng)

    def sweep(self, iterations: Sequence[int], shots: int, seed: int | None) -> list[Counts]:
        """Counts for several t from one run (each t's shots: distinct trajectories)."""
        rng = np.random.default_rng(seed)
        need = max(self._used.get(t, 0) for t in iterations) + shots
        self.ensure(iterations, need, int(rng.integers(0, 2**31 - 1)))
        return [self._draw(t, shots, rng) for t in iterations]

    def run_shots(self, iterations: int, shots: int, seed: int | None) -> Counts:
        """Counts from Aer's own noisy measurement (readout error included)."""
        circuit, _ = self._circuit(iterations, (), measure=True)
        self.simulated_iterations += iterations * shots
        return counts_to_int(self._run(circuit, shots, seed).get_counts())

    def _counting_target(self, circuit: QuantumCircuit) -> QuantumCircuit:
        return transpile(circuit, basis_gates=[*BASIS, "measure", "reset", "if_else"],
                         optimization_level=1, seed_transpiler=0)

    def count(self, counting_qubits: int, seed: int | None) -> CountingResult:
        """Quantum counting under the same noise (statevector trajectory, one shot)."""
        from .aer import _simulator
        circuit = self._counting_target(counting_circuit(self.oracle, counting_qubits))
        options = {**self.options, "method": "statevector" if self.exact else self.method}
        counts = self._counting_run(_simulator, options, circuit, seed)
        measured = int(next(iter(counts)).replace(" ", ""), 2)
        self.simulated_iterations += (1 << counting_qubits) - 1
        return counting_result(bit_reversed_outcome(measured, counting_qubits), counting_qubits,
                               self.scenario.search_space, self.circuit_qubits,
                               self.fidelity.value)

    def _counting_run(self, make_simulator, options: dict, circuit: QuantumCircuit, seed):
        simulator = make_simulator(noise_model=depolarizing_noise_model(self.noise_spec),
                                   **options)
        return simulator.run(circuit, shots=1, seed_simulator=seed).result().get_counts()

    def with_cost_bound(self, cost_below: float) -> NoisyAerBackend:
        return type(self)(self.scenario, self.noise_spec, method=self.method, device=self.device,
                          cost_below=cost_below, trajectories=self.trajectories,
                          simulation=self.requested_simulation)

    # ------------------------------------------------------------------ reporting

    def transpiled(self, iterations: Sequence[int]) -> dict[int, GateTally]:
        """Gates and error-budget fidelity after each t of the circuit that runs to the
        largest t, without simulating it (also kept for the ``noise`` field)."""
        ts = sorted(set(int(t) for t in iterations))
        circuit, saved_qubits = self._circuit(ts[-1], ts)
        self._tallies = tally(circuit, self._gate_error(), self._readout_error(saved_qubits))
        return dict(self._tallies)

    @property
    def tallies(self) -> dict[int, GateTally]:
        """Gates and error-budget fidelity after each saved t of the largest run so far."""
        return dict(self._tallies)

    @property
    def simulation_text(self) -> str:
        if self.exact:
            return "density matrix (exact noisy distribution)"
        per = "MPS" if self.method == "matrix_product_state" else "statevector"
        return f"{per} trajectories (one noise trajectory per shot)"

    @property
    def noise(self) -> dict:
        """The noise model as run: for the ``noise`` field of results."""
        return {**as_json(self.noise_spec), "simulation": self.simulation_text,
                "trajectories": 0 if self.exact else self.trajectories_run,
                "transpiled": {str(t): as_json(v) for t, v in sorted(self._tallies.items())}}

    @property
    def description(self) -> str:
        return (f"{self.name} with noise {self.noise_spec.text}: every gate of the "
                f"{self.circuit_qubits}-qubit circuit transpiled to cx+u and simulated with "
                f"its errors, {self.simulation_text} ({describe(self.options)})")

    # ------------------------------------------------------------------ estimates

    def estimate(self, iterations: int, runs: int = 1) -> ResourceEstimate:
        n = self.simulated_qubits
        gates = iterations * self.gates_per_iteration
        if self.exact:
            memory = estimates.BASE_PROCESS_MB + 1.1 * estimates.statevector_mb(2 * n)
            time_s = (DENSITY_MATRIX_COST_FACTOR * gates * float(1 << (2 * n))
                      * NOISY_S_PER_GATE_AMPLITUDE + runs * estimates.AER_RUN_OVERHEAD_S)
            return ResourceEstimate(self.name, n, memory, time_s,
                                    f"density matrix of {n} qubits, {iterations} iterations")
        k = self.trajectories * runs
        state = (estimates.mps_worst_case_mb(n) if self.method == "matrix_product_state"
                 else 1.1 * estimates.statevector_mb(n))
        rows = min(k * (iterations + 1), 2 * ROWS_LIMIT_MB / (
            self.scenario.search_space * 8 / estimates.MB)) * self.scenario.search_space * 8
        slowdown = estimates.MPS_SLOWDOWN if self.method == "matrix_product_state" else 1.0
        time_s = (slowdown * k * gates * float(1 << n) * NOISY_S_PER_GATE_AMPLITUDE
                  + runs * estimates.AER_RUN_OVERHEAD_S)
        return ResourceEstimate(self.name, n, estimates.BASE_PROCESS_MB + state
                                + rows / estimates.MB, time_s,
                                f"{k} noisy trajectories of {n} qubits, {iterations} iterations")


class DeviceNoiseBackend(NoisyAerBackend):
    """The whole circuit transpiled to a fake device and run with its noise model."""

    def __init__(self, scenario: Scenario, noise: NoiseSpec, oracle: Oracle | None = None,
                 device: str = "CPU", cost_below: float | None = None,
                 trajectories: int = DEFAULT_TRAJECTORIES, simulation: str = "auto",
                 method: str = "statevector") -> None:
        if noise.device is None:
            raise ValueError("DeviceNoiseBackend needs a device:NAME noise model")
        if method != "statevector":
            raise ValueError("device noise runs on the statevector method (aer-statevector)")
        super().__init__(scenario, noise, oracle, "statevector", device, cost_below,
                         trajectories, simulation)
        self.target_backend = fake_backend(noise.device)
        self._circuits: dict[tuple, object] = {}

    @cached_property
    def readout_matrices(self) -> dict[int, np.ndarray]:
        return device_readout_matrices(self.target_backend)

    def _device_circuit(self, iterations: int, saves: Sequence[int], measure: bool = False):
        key = (iterations, tuple(saves), not self.exact, measure)
        if key not in self._circuits:
            self._circuits[key] = device_circuit(self.oracle, self.target_backend, iterations,
                                                 saves, pershot=not self.exact, measure=measure)
        return self._circuits[key]

    @cached_property
    def _probe(self):
        """One iteration transpiled to the device: its width and gates per iteration."""
        return device_circuit(self.oracle, self.target_backend, 1, [1], pershot=False)

    @cached_property
    def simulated_qubits(self) -> int:
        """Physical qubits the routed one-iteration circuit touches (Aer drops the idle
        ones of the device); runs of more iterations may touch a few more or fewer, and
        the ``noise`` field reports what each run held."""
        return len(self._probe.active_qubits)

    @property
    def gates_per_iteration(self) -> int:
        return len(self._probe.circuit.data)

    @cached_property
    def options(self) -> dict:
        method = "density_matrix" if self.exact else "statevector"
        options = aer_options(method, self.simulated_qubits, self.device)
        options["fusion_enable"] = True
        return options

    @cached_property
    def simulator(self):
        from .aer import _simulator
        _simulator()  # the one-line error when Aer is missing
        from qiskit_aer import AerSimulator
        return AerSimulator.from_backend(self.target_backend, **self.options,
                                         noise_model=device_noise_model(self.noise_spec.device))

    def _gate_error(self):
        return device_gate_error(self.target_backend)

    def _readout(self, label: str, saved_qubits: dict | None) -> list:
        if saved_qubits is None:  # _circuit below always gives them for device circuits
            raise ValueError("device circuits record the physical qubit of each save")
        return [self.readout_matrices.get(q) for q in saved_qubits[label]]

    def _readout_error(self, saved_qubits: dict | None):
        return confusion_flip(self.readout_matrices)

    def _circuit(self, iterations: int, saves: Sequence[int], measure: bool = False
                 ) -> tuple[QuantumCircuit, dict | None]:
        dc = self._device_circuit(iterations, saves, measure)
        self._active = max(getattr(self, "_active", 0), len(dc.active_qubits))
        return dc.circuit, dc.saved_qubits

    def _counting_target(self, circuit: QuantumCircuit) -> QuantumCircuit:
        return transpile(circuit, backend=self.target_backend, optimization_level=1,
                         seed_transpiler=0)

    def _counting_run(self, make_simulator, options: dict, circuit: QuantumCircuit, seed):
        from qiskit_aer import AerSimulator
        simulator = AerSimulator.from_backend(self.target_backend, **options,
                                              noise_model=device_noise_model(self.noise_spec.device))
        return simulator.run(circuit, shots=1, seed_simulator=seed).result().get_counts()

    @property
    def noise(self) -> dict:
        target = self.target_backend
        info = super().noise
        info.update({"device_qubits": target.num_qubits,
                     "basis_gates": sorted(target.operation_names),
                     "two_qubit_gates": list(two_qubit_gate_names(target)),
                     "active_qubits": getattr(self, "_active", self.simulated_qubits)})
        return info

    @property
    def simulation_text(self) -> str:
        return ("density matrix (exact noisy distribution)" if self.exact
                else "statevector trajectories (one noise trajectory per shot)")

    @property
    def description(self) -> str:
        t = self.target_backend
        return (f"{self.name} on {t.name} ({t.num_qubits} qubits): the "
                f"{self.circuit_qubits}-qubit circuit transpiled to the device's basis gates "
                f"and coupling map, {self.simulated_qubits} physical qubits simulated with its "
                f"noise model, {self.simulation_text}")

    def with_cost_bound(self, cost_below: float) -> DeviceNoiseBackend:
        return DeviceNoiseBackend(self.scenario, self.noise_spec, device=self.device,
                                  cost_below=cost_below, trajectories=self.trajectories,
                                  simulation=self.requested_simulation)


def make_noisy_backend(name: str, scenario: Scenario, noise: NoiseSpec, device: str = "CPU",
                       oracle: Oracle | None = None, trajectories: int = DEFAULT_TRAJECTORIES,
                       simulation: str = "auto",
                       block: IterationBlock | None = None) -> NoisyAerBackend:
    """The noisy backend of a gate-level registry name (``aer-statevector``, ``aer-mps``)."""
    method = {"aer-statevector": "statevector", "aer-mps": "matrix_product_state"}.get(name)
    if method is None:
        raise ValueError(f"noise ({noise.text}) needs a gate-level backend (aer-statevector, "
                         f"aer-mps or auto), not {name}")
    if noise.device is not None:
        if method != "statevector":
            raise ValueError(f"device noise ({noise.text}) runs on aer-statevector (or auto), "
                             f"not {name}")
        return DeviceNoiseBackend(scenario, noise, oracle, device, trajectories=trajectories,
                                  simulation=simulation)
    return NoisyAerBackend(scenario, noise, oracle, method, device, trajectories=trajectories,
                           simulation=simulation, block=block)


__all__ = ["DENSITY_MATRIX", "DEFAULT_TRAJECTORIES", "DeviceNoiseBackend", "NoisyAerBackend",
           "SIMULATIONS", "TRAJECTORIES", "make_noisy_backend"]
