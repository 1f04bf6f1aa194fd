"""P(valid) estimates from noisy runs, and the verdict "beats random".

A noisy run gives one row per noise trajectory: the exact probability that a
measurement of *that* trajectory is valid. One measured shot of a trajectory is
a Bernoulli draw with that probability, so the mean of K rows estimates
P(valid) at least as well as K measured shots: it averages out the measurement
noise and keeps only the spread between trajectories (its standard error,
sd / sqrt(K), is reported as the precision of the estimate). That spread can be
0 where no trajectory of K met an error, so the verdict does not rest on it:
its interval is the Wilson interval of K measured shots at the estimated
P(valid) - what a hardware run of K shots could tell, and never narrower than
the estimate's own uncertainty. An exact run (density matrix) gets the Wilson
interval of ``shots`` measured shots.

"Beats random" means that interval lies above M/N. At the best of several t
the interval is widened for the choice (Bonferroni: z of 0.05 / (2 * number
of t compared)), so picking the best t does not make random look like a win.
Every verdict states its confidence level, the number of trajectories (or
shots) it rests on, and its p-value: the chance, Bonferroni-corrected, that K
shots of a device no better than random (P(valid) = M/N) would give at least
the observed valid fraction at one of the t compared (exact binomial tail).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import ClassVar

import numpy as np

from ..results import json_key, json_meta

#: Two-sided confidence level of every interval.
CONFIDENCE = 0.95
#: P(valid) closer to M/N than this counts as equal (rounding of saved probabilities).
TOLERANCE = 1e-9


def z_value(comparisons: int = 1) -> float:
    """Two-sided z of :data:`CONFIDENCE`, Bonferroni-corrected for ``comparisons``."""
    alpha = (1.0 - CONFIDENCE) / max(1, comparisons)
    return NormalDist().inv_cdf(1.0 - alpha / 2.0)


@dataclass(frozen=True)
class Estimate:
    """P(valid) after one t, with its interval.

    Attributes
    ----------
    p_valid : float
    stderr : float
    low, high : float
        Interval at :data:`CONFIDENCE` (with the z it was computed with).
    samples : int
        Trajectories averaged, or measured shots.
    basis : str
        ``trajectories`` (mean +- z sd / sqrt(K)) or ``shots`` (Wilson interval).
    """

    p_valid: float
    stderr: float
    low: float
    high: float
    samples: int
    basis: str


def from_trajectories(values: np.ndarray, z: float) -> Estimate:
    """Mean and interval of per-trajectory P(valid) values."""
    v = np.asarray(values, dtype=np.float64)
    k = v.size
    mean = float(v.mean())
    se = float(v.std(ddof=1) / math.sqrt(k)) if k > 1 else float("inf")
    return Estimate(mean, se, max(0.0, mean - z * se), min(1.0, mean + z * se), k,
                    "trajectories")


def wilson(p: float, shots: int, z: float) -> Estimate:
    """Wilson interval of ``shots`` measured shots with valid fraction ``p``."""
    denom = 1.0 + z * z / shots
    centre = (p + z * z / (2 * shots)) / denom
    half = z * math.sqrt(p * (1 - p) / shots + z * z / (4 * shots * shots)) / denom
    return Estimate(p, math.sqrt(max(p * (1 - p), 0.0) / shots), max(0.0, centre - half),
                    min(1.0, centre + half), shots, "shots")


@dataclass(frozen=True)
class Verdict:
    """Whether a run beats random guessing at its best t.

    Attributes
    ----------
    best_t : int
        The t of the largest estimated P(valid).
    estimate : Estimate
        At ``best_t``, interval widened for the choice among ``compared`` t.
    random_guess : float
        M/N.
    beats_random : bool
        The interval's lower end lies above M/N.
    compared : int
    trajectories : int or None
        Noise trajectories simulated, one measured shot each (None: an exact
        distribution, scored as ``estimate.samples`` shots).
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "confidence": "confidence", "p_value": "p_value", "verdict": "word"}

    best_t: int
    estimate: Estimate = field(metadata=json_meta(flatten=True))
    random_guess: float
    beats_random: bool
    compared: int = field(metadata=json_key("compared_t"))
    trajectories: int | None = None

    @property
    def confidence(self) -> float:
        """The two-sided confidence level of the interval (:data:`CONFIDENCE`)."""
        return CONFIDENCE

    @property
    def word(self) -> str:
        """``beats random`` or ``does not beat random``."""
        return "beats random" if self.beats_random else "does not beat random"

    @property
    def p_value(self) -> float:
        """Bonferroni-corrected one-sided p-value of "no better than random" (module doc)."""
        return p_value(self.estimate.p_valid, self.estimate.samples, self.random_guess,
                       self.compared)

    @property
    def text(self) -> str:
        e = self.estimate
        word = self.word
        unit = ("shots, one per noise trajectory" if self.trajectories is not None
                else "shots")
        return (f"{word}: P(valid) {e.p_valid:.4f} [{e.low:.4f}, {e.high:.4f}] at t = "
                f"{self.best_t} vs M/N {self.random_guess:.4f} ({CONFIDENCE:.0%} confidence, "
                f"Bonferroni over {self.compared} t, K = {e.samples} {unit}, "
                f"p = {self.p_value:.2g})")


def p_value(p_valid: float, samples: int, random_guess: float, compared: int = 1) -> float:
    """min(1, compared * P(X >= ceil(K p_valid)) for X ~ Binomial(K, M/N)): how likely
    K shots of random guessing reach the observed valid fraction at one of ``compared``
    t."""
    from scipy.stats import binom
    successes = math.ceil(p_valid * samples - 1e-9)
    tail = float(binom.sf(successes - 1, samples, random_guess))
    return min(1.0, max(1, compared) * tail)


def verdict(per_t: dict[int, np.ndarray], random_guess: float, shots: int,
            trajectories: int | None = None) -> Verdict:
    """Best t of per-t P(valid) values (one row per trajectory, or one exact value) and
    whether it beats ``random_guess``, with the Wilson interval of ``shots`` shots
    (pass K for trajectories, and ``trajectories`` = K)."""
    ts = sorted(per_t)
    means = {t: float(np.mean(per_t[t])) for t in ts}
    best = max(ts, key=lambda t: (means[t], -t))
    est = wilson(means[best], shots, z_value(len(ts)))
    return Verdict(best, est, random_guess, est.low > random_guess + TOLERANCE, len(ts),
                   trajectories)
