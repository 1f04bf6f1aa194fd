"""P(valid) against the iteration count and the noise strength, and per fake device.

Every point is one noisy gate-level run (:mod:`qlattice_planner.backends.noisy`)
of K noise trajectories up to the largest t, saving the exact distribution of
every trajectory after every t: one run gives the whole t-curve of one noise
model. Beside each measurement stand the random-guess baseline M/N, the
noiseless sin^2 law, the noiseless gate-level simulation of the same circuit,
and the error budget (:mod:`qlattice_planner.noise.budget`). M and N come from the classical
enumeration (to score the runs, never to steer them).

Every point is an independent task (:mod:`qlattice_planner.tasks`): a pure function of the
sweep's :class:`SweepSetup`, its noise model and its own seed, drawn from the sweep's seed
and the model's text (:func:`point_seed`), so a sweep gives the same points on 1, 2 or N
workers, in any completion order, resumed or not. The threshold search and the report
are in :mod:`.noise_report`.
"""

from __future__ import annotations

import hashlib
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..backends.emulated import success_probability
from ..classical import enumerate_sequences
from ..noise.budget import predicted_p_valid
from ..noise.spec import NoiseSpec
from ..noise.stats import Estimate, Verdict, from_trajectories, verdict, wilson, z_value
from ..planning.bbht import optimal_iterations
from ..quantum.oracle import Oracle, build_oracle
from ..results import NOT_IN_JSON, as_json, json_key
from ..scenario import Scenario

if TYPE_CHECKING:
    from ..quantum.grover import IterationBlock

#: Default P2 grid: a log grid from 1e-5 to 1e-1.
GRID_LOW, GRID_HIGH = 1e-5, 1e-1


def log_grid(low: float = GRID_LOW, high: float = GRID_HIGH, per_decade: int = 2) -> list[float]:
    """Log-spaced values from ``low`` to ``high`` inclusive, ``per_decade`` per factor 10."""
    if not 0 < low < high or per_decade < 1:
        raise ValueError(f"need 0 < low < high and per_decade >= 1, got {low}, {high}, "
                         f"{per_decade}")
    steps = int(round(np.log10(high / low) * per_decade))
    return [float(f"{v:.4g}") for v in np.logspace(np.log10(low), np.log10(high), steps + 1)]


@dataclass(frozen=True)
class Baseline:
    """What a noisy run is compared with.

    Attributes
    ----------
    search_space, num_solutions : int
        N and M (classical enumeration).
    random_guess : float
        M/N: P(valid) of a uniformly random guess, and of a fully scrambled state.
    optimal_t : int
        T = floor(pi / (4 asin(sqrt(M/N)))).
    iterations : list of int
    sin2 : list of float
        sin^2((2t+1) theta) per t.
    gate_level : list of float
        P(valid) of the noiseless gate-level simulation (Aer statevector) per t.
    marked : ndarray of bool
    """

    search_space: int
    num_solutions: int
    random_guess: float
    optimal_t: int
    iterations: list[int]
    sin2: list[float] = field(metadata=json_key("sin2_law"))
    gate_level: list[float] = field(metadata=json_key("noiseless_gate_level"))
    marked: np.ndarray = field(repr=False, metadata=NOT_IN_JSON)


def default_iterations(scenario: Scenario) -> list[int]:
    """t = 0 .. T + 2."""
    enum = enumerate_sequences(scenario)
    return list(range(optimal_iterations(enum.num_solutions, enum.search_space) + 3))


def baseline(scenario: Scenario, oracle: Oracle, iterations: Sequence[int]) -> Baseline:
    """The noiseless references of ``scenario`` at ``iterations``."""
    from ..backends.aer import AerStatevectorBackend
    enum = enumerate_sequences(scenario)
    ts = sorted(set(int(t) for t in iterations))
    ideal = AerStatevectorBackend(scenario, oracle).probabilities(ts)
    n, m = enum.search_space, enum.num_solutions
    return Baseline(n, m, m / n, optimal_iterations(m, n), ts,
                    [success_probability(t, m, n) for t in ts],
                    [float(ideal[t][enum.marked].sum()) for t in ts], enum.marked)


@dataclass(frozen=True)
class NoiseRow:
    """P(valid) of one noise model after t iterations, beside its references.

    Attributes
    ----------
    iterations : int
    p_valid, stderr : float
        Mean over the trajectories and its standard error (0 for an exact point).
    low, high : float
        95 % Wilson interval of as many shots (:mod:`qlattice_planner.noise.stats`).
    sin2_law, noiseless : float
        The noiseless law and the noiseless gate-level run at this t.
    depth, two_qubit_gates, one_qubit_gates : int
        Of the transpiled circuit up to t.
    budget_fidelity, budget_p_valid : float
        The error budget's F and its P(valid) = F P_ideal + (1 - F) M/N.
    excess, budget_excess : float
        P(valid) - M/N, measured and by the budget.
    """

    iterations: int
    p_valid: float
    stderr: float
    low: float
    high: float
    sin2_law: float
    noiseless: float
    depth: int
    two_qubit_gates: int
    one_qubit_gates: int
    budget_fidelity: float
    budget_p_valid: float
    excess: float
    budget_excess: float


@dataclass(frozen=True)
class NoisyPoint:
    """One noise model's P(valid) per t, its verdict and its error budget.

    Attributes
    ----------
    label : str
        The model's text (``depolarizing:P1,P2``, ``device:NAME``).
    p2 : float or None
        Its two-qubit depolarizing parameter (None for a device).
    rows : tuple of NoiseRow
        Per t.
    verdict : ~qlattice_planner.noise.stats.Verdict
    noise : dict
        The backend's ``noise`` field (model, simulation, trajectories, ...).
    simulated_qubits : int
    seed : int
        The seed of its noise trajectories (:func:`point_seed`).
    seconds : float
        Wall time of the point (transpiling and simulation): a measurement, kept out of
        the JSON report (which is a function of the inputs alone).
    """

    label: str = field(metadata=json_key("model"))
    p2: float | None
    rows: tuple[NoiseRow, ...]
    verdict: Verdict
    noise: dict[str, Any]
    simulated_qubits: int
    seed: int = 0
    seconds: float = field(default=0.0, metadata=NOT_IN_JSON)

    def row(self, t: int) -> NoiseRow:
        return next(r for r in self.rows if r.iterations == t)

    @property
    def best_row(self) -> NoiseRow:
        return self.row(self.verdict.best_t)

    def to_record(self) -> dict:
        """Everything, for a checkpoint: :meth:`from_record` gives the point back exactly."""
        v = self.verdict
        return {"label": self.label, "p2": self.p2, "rows": as_json(self.rows),
                "verdict": {"best_t": v.best_t, "estimate": as_json(v.estimate),
                            "random_guess": v.random_guess, "beats_random": v.beats_random,
                            "compared": v.compared, "trajectories": v.trajectories},
                "noise": self.noise, "simulated_qubits": self.simulated_qubits,
                "seed": self.seed, "seconds": self.seconds}

    @classmethod
    def from_record(cls, d: dict) -> NoisyPoint:
        v = d["verdict"]
        verdict_ = Verdict(v["best_t"], Estimate(**v["estimate"]), v["random_guess"],
                           v["beats_random"], v["compared"], v["trajectories"])
        return cls(d["label"], d["p2"], tuple(NoiseRow(**r) for r in d["rows"]), verdict_,
                   d["noise"], d["simulated_qubits"], d["seed"], d["seconds"])


def point_seed(sweep_seed: int, label: str) -> int:
    """The seed of one point: a function of the sweep's seed and the model's text only,
    so it does not depend on which points ran before, where, or in what order."""
    words = np.random.SeedSequence([sweep_seed, zlib.crc32(label.encode())]).generate_state(1)
    return int(words[0]) & 0x7FFFFFFF


@dataclass(frozen=True)
class SweepSetup:
    """What every point of a sweep shares: the task's inputs besides its model and seed.

    Attributes
    ----------
    scenario : Scenario
    iterations : tuple of int
        t of every point (sorted).
    trajectories : int
        K noise trajectories per point.
    shots : int
        Measured shots behind the interval of exact (density-matrix) points.
    device : str
        Aer device of the statevector runs.
    simulation : str
        ``auto``, ``trajectories`` or ``density_matrix``.
    """

    scenario: Scenario
    iterations: tuple[int, ...]
    trajectories: int = 100
    shots: int = 1000
    device: str = "CPU"
    simulation: str = "auto"

    @property
    def digest(self) -> str:
        """A digest of everything a point depends on besides its model and seed."""
        sc = self.scenario
        h = hashlib.sha256()
        for part in (sc.name, repr(sc.lattice), repr(sc.primitives), repr(sc.start),
                     repr(sc.goals), sc.depth, repr(sc.moving_obstacles), sc.step_duration_s,
                     self.iterations, self.trajectories, self.shots, self.device,
                     self.simulation):
            h.update(repr(part).encode())
        h.update(np.ascontiguousarray(sc.occupied, dtype=bool).tobytes())
        if sc.terminal_cost is not None:
            h.update(np.ascontiguousarray(sc.terminal_cost, dtype=float).tobytes())
        return h.hexdigest()[:16]


#: Sweeps built in this process, by setup digest: a worker builds a sweep's oracle,
#: baseline and cx+u iteration once for all the points it runs.
_SWEEPS: dict[str, NoiseSweep] = {}


def sweep_for(setup: SweepSetup) -> NoiseSweep:
    """The (memoised) sweep of ``setup`` in this process."""
    key = setup.digest
    if key not in _SWEEPS:
        _SWEEPS.clear()   # one sweep at a time per process
        _SWEEPS[key] = NoiseSweep(setup.scenario, setup.iterations, setup.trajectories,
                                  setup.shots, None, setup.device, setup.simulation)
    return _SWEEPS[key]


def noise_point(setup: SweepSetup, spec: NoiseSpec, seed: int) -> NoisyPoint:
    """The task of one point: P(valid) per t of ``setup`` under ``spec`` with ``seed``."""
    return sweep_for(setup).run(spec, seed)


class NoiseSweep:
    """Noisy runs of one scenario: the oracle and the cx+u iteration are built once.

    Parameters
    ----------
    scenario : Scenario
    iterations : sequence of int, optional
        Default t = 0 .. T + 2.
    trajectories : int
        K noise trajectories per point.
    shots : int
        Measured shots behind the interval of exact (density-matrix) points.
    seed : int or None
    device : str
        Aer device of the statevector runs.
    simulation : str
        ``auto``, ``trajectories`` or ``density_matrix``.
    """

    def __init__(self, scenario: Scenario, iterations: Sequence[int] | None = None,
                 trajectories: int = 100, shots: int = 1000, seed: int | None = None,
                 device: str = "CPU", simulation: str = "auto") -> None:
        self.scenario = scenario
        self.oracle = build_oracle(scenario)
        self.iterations = sorted(set(iterations)) if iterations else default_iterations(scenario)
        self.trajectories = trajectories
        self.shots = shots
        self.rng = np.random.default_rng(seed)
        self.device = device
        self.simulation = simulation
        self.baseline = baseline(scenario, self.oracle, self.iterations)
        self._block: IterationBlock | None = None  # the cx+u iteration, built once
        self._points: dict[tuple[str, int], NoisyPoint] = {}

    @property
    def setup(self) -> SweepSetup:
        """This sweep's task inputs (registers it, so tasks in this process reuse it)."""
        setup = SweepSetup(self.scenario, tuple(self.iterations), self.trajectories,
                           self.shots, self.device, self.simulation)
        _SWEEPS.clear()
        _SWEEPS[setup.digest] = self
        return setup

    @property
    def circuit_qubits(self) -> int:
        return self.oracle.num_qubits

    def transpiled(self, spec: NoiseSpec) -> dict:
        """Depth, gate counts and error-budget fidelity per t of the circuit ``spec`` would
        run (transpiled to the device for ``device:NAME``), without simulating it."""
        from ..backends.noisy import make_noisy_backend
        backend = make_noisy_backend("aer-statevector", self.scenario, spec, self.device,
                                     self.oracle, self.trajectories, self.simulation)
        return {"model": spec.text, "simulated_qubits": backend.simulated_qubits,
                "noise": backend.noise,
                "rows": [as_json(t) for _, t in sorted(backend.transpiled(self.iterations)
                                                        .items())]}

    def run(self, spec: NoiseSpec, seed: int | None = None) -> NoisyPoint:
        """P(valid) per t under ``spec`` with trajectory seed ``seed`` (None: drawn from
        the sweep's generator), memoised per model and seed."""
        if seed is None:
            seed = int(self.rng.integers(0, 2**31 - 1))
        if (spec.text, seed) in self._points:
            return self._points[(spec.text, seed)]
        from ..backends.noisy import make_noisy_backend
        from ..noise.circuits import cx_u_block
        t0 = time.perf_counter()
        if spec.device is None and self._block is None:
            self._block = cx_u_block(self.oracle)
        backend = make_noisy_backend("aer-statevector", self.scenario, spec, self.device,
                                     self.oracle, self.trajectories, self.simulation,
                                     block=self._block if spec.device is None else None)
        backend.ensure(self.iterations, self.trajectories, seed)
        point = self._point(spec, backend, seed, time.perf_counter() - t0)
        self._points[(spec.text, seed)] = point
        return point

    def _point(self, spec: NoiseSpec, backend, seed: int, seconds: float) -> NoisyPoint:
        base = self.baseline
        marked, guess = base.marked, base.random_guess
        per_t = {t: backend.rows(t)[:, marked].sum(axis=1) for t in self.iterations}
        tallies = backend.tallies
        z = z_value()
        rows = []
        for t, ideal, law in zip(self.iterations, base.gate_level, base.sin2):
            p = float(np.mean(per_t[t]))
            spread = from_trajectories(per_t[t], z).stderr if not backend.exact else 0.0
            shots = wilson(p, self.shots if backend.exact else per_t[t].size, z)
            tal = tallies[t]
            rows.append(NoiseRow(t, p, spread, shots.low, shots.high, law, ideal, tal.depth,
                                 tal.two_qubit_gates, tal.one_qubit_gates, tal.fidelity,
                                 predicted_p_valid(tal.fidelity, ideal, guess), p - guess,
                                 tal.fidelity * (ideal - guess)))
        k = len(per_t[self.iterations[0]])
        v = (verdict(per_t, guess, self.shots) if backend.exact
             else verdict(per_t, guess, k, trajectories=k))
        return NoisyPoint(spec.text, None if spec.device else spec.p2, tuple(rows), v,
                          backend.noise, backend.simulated_qubits, seed, seconds)
