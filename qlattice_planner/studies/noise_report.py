"""A whole noise sweep: its points as tasks, the threshold search in rounds, the report.

The points of the P2 grid and of the fake devices are independent tasks; the threshold
search needs earlier verdicts, so it runs in **rounds** of a fixed number of grid points
(``batch``, never the worker count): each round's points depend only on the verdicts
before it, so the search visits the same points, and reports the same threshold, on 1,
2 or N workers. ``batch`` 1 is a binary search; ``batch`` b shrinks the bracket about
b + 1 times per round.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar, NamedTuple

import numpy as np

from ..noise.spec import DEFAULT_P1_RATIO, NoiseSpec
from ..noise.stats import CONFIDENCE, z_value
from ..results import NOT_IN_JSON, json_key, json_meta
from ..tasks import Codec, EngineOptions, Task, TaskEngine
from .noise_sweep import (
    Baseline,
    NoiseSweep,
    NoisyPoint,
    SweepSetup,
    noise_point,
    point_seed,
)

#: How a point goes into a checkpoint and comes back exactly.
POINT_CODEC: Codec[NoisyPoint] = Codec(encode=NoisyPoint.to_record,
                                       decode=NoisyPoint.from_record)


class EvaluatedPoint(NamedTuple):
    """One grid point of the threshold search: its P2 and its verdict's figures."""

    p2: float
    best_t: int
    p_valid: float
    low: float
    high: float
    beats_random: bool
    p_value: float
    samples: int

    @staticmethod
    def of(p2: float, point: NoisyPoint) -> EvaluatedPoint:
        v = point.verdict
        return EvaluatedPoint(p2, v.best_t, v.estimate.p_valid, v.estimate.low,
                              v.estimate.high, v.beats_random, v.p_value, v.estimate.samples)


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
    evaluated : tuple of (float, NoisyPoint)
        Every grid point the search ran, by P2.
    monotone : bool
        Whether the evaluated verdicts change only once along the grid (what the
        search assumes).
    budget_p2 : float or None
        Where the error budget alone would put the threshold: the largest P2 whose
        predicted excess F (P_ideal - M/N) at some t reaches the interval half-width
        of K trajectories at M/N.
    samples : int
        Trajectories (or, for exact points, shots) behind every verdict.
    exact : bool
        The points were exact (density matrix): ``samples`` counts measured shots.
    rounds : int
        Rounds of the search (each of at most ``batch`` new points).
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "evaluated": "evaluated_points", "confidence": "confidence"}

    last_beating: float | None = field(metadata=json_key("last_beating_p2"))
    first_failing: float | None = field(metadata=json_key("first_failing_p2"))
    estimate: float | None = field(metadata=json_key("estimate_p2"))
    factor: float | None
    evaluated: tuple[tuple[float, NoisyPoint], ...] = field(metadata=NOT_IN_JSON)
    monotone: bool
    budget_p2: float | None
    samples: int = 0
    exact: bool = field(default=False, metadata=NOT_IN_JSON)
    rounds: int = 0

    @property
    def evaluated_points(self) -> tuple[EvaluatedPoint, ...]:
        """Every grid point the search ran, by P2, with its verdict's figures."""
        return tuple(EvaluatedPoint.of(p2, point) for p2, point in self.evaluated)

    @property
    def confidence(self) -> float:
        """The confidence level of every verdict."""
        return CONFIDENCE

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


def _probe(lo: int, hi: int, batch: int) -> list[int]:
    """Up to ``batch`` grid indices strictly between lo and hi, evenly spread."""
    return sorted({lo + (hi - lo) * j // (batch + 1) for j in range(1, batch + 1)} - {lo, hi})


def find_threshold(run_many: Callable[[list[float]], list[NoisyPoint]], grid: Sequence[float],
                   known: Callable[[float], NoisyPoint | None] | None = None,
                   batch: int = 1) -> Threshold:
    """Search an increasing P2 grid for the last point that beats random, in rounds.

    ``run_many(p2s)`` gives the points of one round. The search assumes the verdict
    changes once along the grid: its bracket starts from the points ``known(p2)``
    already has (the largest known win below the smallest known loss), else from the
    grid's ends, and each round runs up to ``batch`` points inside it until it spans one
    grid step. ``budget_p2`` is left None (:func:`budget_threshold`).
    """
    if batch < 1:
        raise ValueError(f"batch must be >= 1, got {batch}")
    grid = sorted(grid)
    done: dict[int, NoisyPoint] = {}
    if known is not None:
        for i, p2 in enumerate(grid):
            point = known(p2)
            if point is not None:
                done[i] = point
    rounds = 0

    def ensure(indices: list[int]) -> None:
        nonlocal rounds
        new = [i for i in indices if i not in done]
        if new:
            rounds += 1
            for i, point in zip(new, run_many([grid[i] for i in new])):
                done[i] = point

    def beats(i: int) -> bool:
        return done[i].verdict.beats_random

    losses = [i for i in sorted(done) if not beats(i)]
    wins = [i for i in sorted(done) if beats(i) and (not losses or i < losses[0])]
    lo = wins[-1] if wins else 0
    hi = min((i for i in losses if i > lo), default=len(grid) - 1)
    ensure([lo] if batch == 1 else [lo, hi])   # binary search: the top only if needed
    if not beats(lo):
        last, first = None, grid[0]
    else:
        ensure([hi])
        if beats(hi):
            last, first = grid[-1], None
        else:
            while hi - lo > 1:
                probe = _probe(lo, hi, batch)
                ensure(probe)
                lo = max([lo] + [i for i in probe if beats(i)
                                 and all(beats(j) for j in probe if j < i)])
                hi = min([hi] + [i for i in probe if i > lo and not beats(i)])
            last, first = grid[lo], grid[hi]
    flags = [beats(i) for i in sorted(done)]
    monotone = all(a >= b for a, b in zip(flags, flags[1:]))
    estimate = factor = None
    if last is not None and first is not None:
        estimate, factor = float(np.sqrt(last * first)), float(np.sqrt(first / last))
    samples = max((p.verdict.estimate.samples for p in done.values()), default=0)
    exact = all(p.verdict.estimate.basis == "shots" for p in done.values())
    return Threshold(last, first, estimate, factor,
                     tuple((grid[i], done[i]) for i in sorted(done)), monotone, None,
                     samples, exact, rounds)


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
            f = ((1.0 - spec.p2 * 15.0 / 16.0) ** row.two_qubit_gates
                 * (1.0 - spec.p1 * 3.0 / 4.0) ** row.one_qubit_gates
                 * (1.0 - spec.readout) ** bits)
            if f * (row.noiseless - random_guess) > half:
                return True
        return False
    return wins


@dataclass(frozen=True)
class NoiseSweepReport:
    """A whole noise sweep: what ran, its references, the points, the threshold.

    Its ``as_json`` is the ``--json`` output: a function of the inputs (the seed among
    them), identical for any worker count; ``seconds`` (wall time) stays out of it.
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "confidence": "confidence", "threshold_text": "threshold_text"}

    scenario: str
    depth: int
    circuit_qubits: int
    baseline: Baseline = field(metadata=json_meta(flatten=True))
    trajectories: int
    p1_ratio: float
    readout: float
    seed: int
    points: tuple[NoisyPoint, ...]
    devices: tuple[NoisyPoint, ...]
    threshold: Threshold | None
    seconds: float = field(default=0.0, metadata=NOT_IN_JSON)

    @property
    def confidence(self) -> str:
        """How every verdict's interval is set."""
        return (f"{CONFIDENCE * 100:.0f} %, Bonferroni-corrected over the t compared at "
                "the best t")

    @property
    def threshold_text(self) -> str | None:
        return None if self.threshold is None else self.threshold.text

    @property
    def compute_seconds(self) -> float:
        """Wall time summed over every point that ran (on whichever worker)."""
        seen = {p.label: p.seconds for p in self.points + self.devices}
        if self.threshold is not None:
            seen.update({p.label: p.seconds for _, p in self.threshold.evaluated})
        return float(sum(seen.values()))


def run_report(sweep: NoiseSweep, p2_values: Sequence[float], devices: Sequence[str],
               threshold_grid: Sequence[float] | None, p1_ratio: float = DEFAULT_P1_RATIO,
               readout: float = 0.0, seed: int = 0, engine: TaskEngine | None = None,
               batch: int = 2) -> NoiseSweepReport:
    """P(valid) per t at every P2 of ``p2_values``, per fake device, and the threshold on
    ``threshold_grid`` (None: skip), each point a task of ``engine`` (None: in this
    process) seeded by :func:`point_seed` of ``seed``."""
    base = NoiseSpec(readout=readout)
    setup: SweepSetup = sweep.setup
    memo: dict[str, NoisyPoint] = {}
    own = engine or TaskEngine(EngineOptions(workers=1))

    def spec_of(p2: float) -> NoiseSpec:
        return base.with_p2(p2, p1_ratio)

    def run_specs(specs: list[NoiseSpec]) -> list[NoisyPoint]:
        new = list({s.text: s for s in specs if s.text not in memo}.values())
        tasks = [Task(s.text, noise_point, (setup, s, point_seed(seed, s.text))) for s in new]
        for spec, point in zip(new, own.run(tasks, POINT_CODEC)):
            memo[spec.text] = point
        return [memo[s.text] for s in specs]

    t0 = time.perf_counter()
    try:
        curve = [spec_of(p2) for p2 in p2_values]
        device_specs = [NoiseSpec(device=name) for name in devices]
        first = run_specs(curve + device_specs)
        points, device_points = first[:len(curve)], first[len(curve):]
        threshold = None
        if threshold_grid:
            grid = sorted(threshold_grid)
            threshold = find_threshold(lambda p2s: run_specs([spec_of(p) for p in p2s]), grid,
                                       lambda p2: memo.get(spec_of(p2).text), batch)
            reference = points[0] if points else run_specs([spec_of(grid[0])])[0]
            bits = sweep.scenario.bits_per_step * sweep.scenario.depth
            wins = budget_wins(reference, spec_of, sweep.baseline.random_guess,
                               sweep.trajectories, bits)
            threshold = replace(threshold, budget_p2=budget_threshold(wins, grid[0], grid[-1]))
    finally:
        if engine is None:
            own.close()
    return NoiseSweepReport(sweep.scenario.name, sweep.scenario.depth, sweep.circuit_qubits,
                            sweep.baseline, sweep.trajectories, p1_ratio, readout, seed,
                            tuple(points), tuple(device_points), threshold,
                            time.perf_counter() - t0)


__all__ = ["POINT_CODEC", "NoiseSweepReport", "Threshold", "budget_threshold", "budget_wins",
           "find_threshold", "run_report"]
