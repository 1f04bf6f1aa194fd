"""P(valid) against the iteration count and the noise strength, and per fake device.

Every point is one noisy gate-level run (:mod:`qlattice_planner.backends.noisy`)
of K noise trajectories up to the largest t, saving the exact distribution of
every trajectory after every t: one run gives the whole t-curve of one noise
model. Beside each measurement stand the random-guess baseline M/N, the
noiseless sin^2 law, the noiseless gate-level simulation of the same circuit,
and the error budget (:mod:`qlattice_planner.noise.budget`). M and N come from the classical
enumeration (to score the runs, never to steer them).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..backends.emulated import success_probability
from ..classical import enumerate_sequences
from ..noise.budget import predicted_p_valid
from ..noise.spec import NoiseSpec
from ..noise.stats import CONFIDENCE, Verdict, from_trajectories, verdict, wilson, z_value
from ..planning.bbht import optimal_iterations
from ..quantum.oracle import Oracle, build_oracle
from ..scenario import Scenario

if TYPE_CHECKING:
    from ..quantum.grover import IterationBlock

#: Default P2 grid: a log grid from 1e-5 to 1e-1.
GRID_LOW, GRID_HIGH = 1e-5, 1e-1
#: One-qubit error as a share of the two-qubit error on the P2 grid (typical of
#: superconducting devices, whose one-qubit gates err about ten times less).
DEFAULT_P1_RATIO = 0.1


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
    sin2: list[float]
    gate_level: list[float]
    marked: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        return {"search_space": self.search_space, "num_solutions": self.num_solutions,
                "random_guess": self.random_guess, "optimal_t": self.optimal_t,
                "iterations": self.iterations, "sin2_law": self.sin2,
                "noiseless_gate_level": self.gate_level}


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
class NoisyPoint:
    """One noise model's P(valid) per t, its verdict and its error budget.

    Attributes
    ----------
    label : str
        The model's text (``depolarizing:P1,P2``, ``device:NAME``).
    p2 : float or None
        Its two-qubit depolarizing parameter (None for a device).
    rows : list of dict
        Per t: P(valid) with its standard error over the trajectories and the 95 %
        Wilson interval of as many shots (:mod:`.stats`), the transpiled
        depth and gate counts up to t, the error-budget fidelity F, the budget's
        P(valid) = F P_ideal + (1 - F) M/N, and both excesses over M/N.
    verdict : Verdict
    noise : dict
        The backend's ``noise`` field (model, simulation, trajectories, ...).
    simulated_qubits : int
    seconds : float
        Wall time of the point (transpiling and simulation).
    """

    label: str
    p2: float | None
    rows: list[dict]
    verdict: Verdict
    noise: dict
    simulated_qubits: int
    seconds: float

    def to_dict(self) -> dict:
        return {"model": self.label, "p2": self.p2, "rows": self.rows,
                "verdict": self.verdict.to_dict(), "noise": self.noise,
                "simulated_qubits": self.simulated_qubits, "seconds": self.seconds}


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
        self._points: dict[str, NoisyPoint] = {}

    @property
    def circuit_qubits(self) -> int:
        return self.oracle.num_qubits

    def cached(self, spec: NoiseSpec) -> NoisyPoint | None:
        """The point of ``spec`` when it has run already."""
        return self._points.get(spec.text)

    def transpiled(self, spec: NoiseSpec) -> dict:
        """Depth, gate counts and error-budget fidelity per t of the circuit ``spec`` would
        run (transpiled to the device for ``device:NAME``), without simulating it."""
        from ..backends.noisy import make_noisy_backend
        backend = make_noisy_backend("aer-statevector", self.scenario, spec, self.device,
                                     self.oracle, self.trajectories, self.simulation)
        return {"model": spec.text, "simulated_qubits": backend.simulated_qubits,
                "noise": backend.noise,
                "rows": [t.to_dict() for _, t in sorted(backend.transpiled(self.iterations)
                                                        .items())]}

    def run(self, spec: NoiseSpec) -> NoisyPoint:
        """P(valid) per t under ``spec`` (memoised per model)."""
        if spec.text in self._points:
            return self._points[spec.text]
        from ..backends.noisy import make_noisy_backend
        from ..noise.circuits import cx_u_block
        t0 = time.perf_counter()
        if spec.device is None and self._block is None:
            self._block = cx_u_block(self.oracle)
        backend = make_noisy_backend("aer-statevector", self.scenario, spec, self.device,
                                     self.oracle, self.trajectories, self.simulation,
                                     block=self._block if spec.device is None else None)
        backend.ensure(self.iterations, self.trajectories, int(self.rng.integers(0, 2**31 - 1)))
        point = self._point(spec, backend, time.perf_counter() - t0)
        self._points[spec.text] = point
        return point

    def _point(self, spec: NoiseSpec, backend, seconds: float) -> NoisyPoint:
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
            rows.append({"iterations": t, "p_valid": p, "stderr": spread,
                         "low": shots.low, "high": shots.high,
                         "sin2_law": law, "noiseless": ideal, "depth": tal.depth,
                         "two_qubit_gates": tal.two_qubit_gates,
                         "one_qubit_gates": tal.one_qubit_gates,
                         "budget_fidelity": tal.fidelity,
                         "budget_p_valid": predicted_p_valid(tal.fidelity, ideal, guess),
                         "excess": p - guess,
                         "budget_excess": tal.fidelity * (ideal - guess)})
        k = len(per_t[self.iterations[0]])
        v = (verdict(per_t, guess, self.shots) if backend.exact
             else verdict(per_t, guess, k, trajectories=k))
        return NoisyPoint(spec.text, None if spec.device else spec.p2, rows, v, backend.noise,
                          backend.simulated_qubits, seconds)


@dataclass(frozen=True)
class Threshold:
    """The largest P2 of a grid at which the scenario still beats random at its best t.

    Attributes
    ----------
    last_beating : float or None
        Largest grid P2 found to beat random (None: not even the smallest does).
    first_failing : float or None
        Smallest grid P2 found not to (None: even the largest beats random).
    estimate : float or None
        Geometric mean of the two (the bracket's centre on the log grid).
    factor : float or None
        The threshold lies within estimate / factor .. estimate * factor.
    evaluated : list of dict
        Every grid point the search ran: P2, best t, P(valid), interval, verdict, its
        p-value and the trajectories (or shots) it rests on.
    samples : int
        Trajectories (or, for exact points, shots) behind every verdict.
    monotone : bool
        Whether the evaluated verdicts change only once along the grid (what the
        binary search assumes).
    budget_p2 : float or None
        Where the error budget alone would put the threshold: the largest P2 whose
        predicted excess F (P_ideal - M/N) at some t reaches the interval half-width
        of K trajectories at M/N.
    """

    last_beating: float | None
    first_failing: float | None
    estimate: float | None
    factor: float | None
    evaluated: list[dict]
    monotone: bool
    budget_p2: float | None
    samples: int = 0
    #: The points were exact (density matrix): ``samples`` counts measured shots.
    exact: bool = False

    def to_dict(self) -> dict:
        return {"last_beating_p2": self.last_beating, "first_failing_p2": self.first_failing,
                "estimate_p2": self.estimate, "factor": self.factor,
                "evaluated": self.evaluated, "monotone": self.monotone,
                "budget_p2": self.budget_p2, "samples": self.samples,
                "confidence": CONFIDENCE}

    @property
    def text(self) -> str:
        unit = "shots" if self.exact else "trajectories"
        basis = f" (each verdict at {CONFIDENCE:.0%} confidence, K = {self.samples} {unit})"
        if self.last_beating is None:
            return (f"below the grid: P2 = {self.first_failing:g} already does not beat "
                    f"random{basis}")
        if self.first_failing is None:
            return f"above the grid: P2 = {self.last_beating:g} still beats random{basis}"
        return (f"P2 ~ {self.estimate:.2g} (x/ {self.factor:.2g}): beats random at "
                f"{self.last_beating:g}, not at {self.first_failing:g}{basis}")


def find_threshold(run: Callable[[float], NoisyPoint], grid: Sequence[float],
                   known: Callable[[float], NoisyPoint | None] | None = None) -> Threshold:
    """Binary search on an increasing P2 grid for the last point that beats random.

    ``run(p2)`` gives the point of that P2 (memoised by the caller). The search
    assumes the verdict changes once along the grid: its bracket starts from the
    grid points ``known(p2)`` already has (the largest known win below the
    smallest known loss), else from the grid's ends, and is halved until it
    spans one grid step. ``budget_p2`` is left None (:func:`budget_threshold`).
    """
    grid = sorted(grid)
    done: dict[int, NoisyPoint] = {}
    if known is not None:
        for i, p2 in enumerate(grid):
            point = known(p2)
            if point is not None:
                done[i] = point

    def beats(i: int) -> bool:
        if i not in done:
            done[i] = run(grid[i])
        return done[i].verdict.beats_random

    losses = [i for i in sorted(done) if not done[i].verdict.beats_random]
    wins = [i for i in sorted(done) if done[i].verdict.beats_random
            and (not losses or i < losses[0])]
    lo = wins[-1] if wins else 0
    hi = min((i for i in losses if i > lo), default=len(grid) - 1)
    if not beats(lo):
        last, first = None, grid[0]
    elif beats(hi):
        last, first = grid[-1], None
    else:
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if beats(mid) else (lo, mid)
        last, first = grid[lo], grid[hi]
    evaluated = []
    for i in sorted(done):
        v = done[i].verdict
        evaluated.append({"p2": grid[i], "best_t": v.best_t, "p_valid": v.estimate.p_valid,
                          "low": v.estimate.low, "high": v.estimate.high,
                          "beats_random": v.beats_random, "p_value": v.p_value,
                          "samples": v.estimate.samples, "seconds": done[i].seconds})
    flags = [e["beats_random"] for e in evaluated]
    monotone = all(a >= b for a, b in zip(flags, flags[1:]))
    estimate = factor = None
    if last is not None and first is not None:
        estimate, factor = float(np.sqrt(last * first)), float(np.sqrt(first / last))
    samples = max((done[i].verdict.estimate.samples for i in done), default=0)
    exact = all(done[i].verdict.estimate.basis == "shots" for i in done)
    return Threshold(last, first, estimate, factor, evaluated, monotone, None, samples, exact)


def budget_threshold(wins: Callable[[float], bool], low: float, high: float) -> float | None:
    """Largest P2 in [low, high] (to 1 %) where ``wins`` holds, assuming it holds below."""
    if not wins(low):
        return None
    if wins(high):
        return high
    a, b = low, high
    while b / a > 1.01:
        mid = float(np.sqrt(a * b))
        a, b = (mid, b) if wins(mid) else (a, mid)
    return a


def budget_wins(point: NoisyPoint, spec_of: Callable[[float], NoiseSpec], random_guess: float,
                trajectories: int, bits: int) -> Callable[[float], bool]:
    """Whether the error budget predicts a win at P2: F(P2) (P_ideal - M/N) at some t
    exceeds the interval half-width of ``trajectories`` measured shots at M/N. The
    gate counts per t come from ``point`` (any depolarizing point of the same circuit);
    ``bits`` primitive bits are read out."""
    z = z_value(len(point.rows))
    half = z * float(np.sqrt(random_guess * (1 - random_guess) / trajectories))

    def wins(p2: float) -> bool:
        spec = spec_of(p2)
        for row in point.rows:
            f = ((1.0 - spec.p2 * 15.0 / 16.0) ** row["two_qubit_gates"]
                 * (1.0 - spec.p1 * 3.0 / 4.0) ** row["one_qubit_gates"]
                 * (1.0 - spec.readout) ** bits)
            if f * (row["noiseless"] - random_guess) > half:
                return True
        return False
    return wins


def run_report(sweep: NoiseSweep, p2_values: Sequence[float], devices: Sequence[str],
               threshold_grid: Sequence[float] | None, p1_ratio: float = DEFAULT_P1_RATIO,
               readout: float = 0.0, progress: Callable[[str], None] | None = None) -> dict:
    """The whole noise sweep as one JSON-ready dict: P(valid) per t at every P2 of
    ``p2_values``, per fake device, and the threshold on ``threshold_grid`` (None: skip)."""
    base = NoiseSpec(readout=readout)

    def spec_of(p2: float) -> NoiseSpec:
        return base.with_p2(p2, p1_ratio)

    def run(spec: NoiseSpec) -> NoisyPoint:
        if progress is not None and sweep.cached(spec) is None:
            progress(spec.text)
        return sweep.run(spec)

    t0 = time.perf_counter()
    points = [run(spec_of(p2)) for p2 in p2_values]
    device_points = [run(NoiseSpec(device=name)) for name in devices]
    threshold = None
    if threshold_grid:
        grid = sorted(threshold_grid)
        threshold = find_threshold(lambda p2: run(spec_of(p2)), grid,
                                   lambda p2: sweep.cached(spec_of(p2)))
        reference = points[0] if points else run(spec_of(grid[0]))
        bits = sweep.scenario.bits_per_step * sweep.scenario.depth
        wins = budget_wins(reference, spec_of, sweep.baseline.random_guess, sweep.trajectories,
                           bits)
        threshold = replace(threshold, budget_p2=budget_threshold(wins, grid[0], grid[-1]))
    b = sweep.baseline
    return {"scenario": sweep.scenario.name, "depth": sweep.scenario.depth,
            "circuit_qubits": sweep.circuit_qubits, **b.to_dict(),
            "trajectories": sweep.trajectories, "p1_ratio": p1_ratio, "readout": readout,
            "confidence": "95 %, Bonferroni-corrected over the t compared at the best t",
            "points": [p.to_dict() for p in points],
            "devices": [p.to_dict() for p in device_points],
            "threshold": threshold.to_dict() if threshold is not None else None,
            "threshold_text": threshold.text if threshold is not None else None,
            "seconds": time.perf_counter() - t0}
