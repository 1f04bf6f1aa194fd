"""Iteration counts: the optimal T for a known M, and BBHT's schedule for an unknown one.

Boyer, Brassard, Hoyer and Tapp (1998): one measurement per round after t
iterations, t uniform in [0, m), m growing by lambda = 6/5 up to sqrt(N). The
search stops when :data:`BBHT_CAPPED_ROUNDS` rounds at the cap all fail, which
bounds its oracle calls (:func:`bbht_bound`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: BBHT's chance to miss an existing solution before reporting "none" (see bbht_bound).
BBHT_MISS_PROBABILITY = 1e-3
#: Failed rounds at the capped range after which BBHT reports "no solution": each such
#: round succeeds with probability >= 1/4 when 0 < M <= 3N/4 (BBHT Lemma 2).
BBHT_CAPPED_ROUNDS = math.ceil(math.log(BBHT_MISS_PROBABILITY) / math.log(0.75))


def optimal_iterations(num_marked: float, space: int) -> int:
    """T = floor(pi / (4 asin(sqrt(M/N)))); 0 when nothing or everything is marked.

    Examples
    --------
    The reference scenario, 16 marked of 512: four Grover iterations.

    >>> optimal_iterations(16, 512)
    4
    >>> optimal_iterations(0, 512), optimal_iterations(512, 512)
    (0, 0)
    """
    if num_marked <= 0 or num_marked >= space:
        return 0
    return int(math.floor(math.pi / (4.0 * math.asin(math.sqrt(num_marked / space)))))


def bbht_ranges(space: int, lam: float = 6.0 / 5.0) -> list[int]:
    """Iteration ranges ceil(m) of BBHT's growing rounds, up to the first capped one."""
    cap = math.sqrt(space)
    m, out = 1.0, []
    while True:
        out.append(max(1, math.ceil(m)))
        if m >= cap:
            return out
        m = min(lam * m, cap)


def bbht_bound(space: int, lam: float = 6.0 / 5.0) -> int:
    """Most oracle calls BBHT makes before it reports "no solution".

    The growing rounds, then :data:`BBHT_CAPPED_ROUNDS` rounds at the cap, each
    with at most ceil(m) - 1 iterations. When a solution exists (M <= 3N/4) the
    chance of reaching this bound is at most :data:`BBHT_MISS_PROBABILITY`.
    """
    ranges = bbht_ranges(space, lam)
    return sum(r - 1 for r in ranges[:-1]) + BBHT_CAPPED_ROUNDS * (ranges[-1] - 1)


def bbht_expected_bound(num_marked: int, space: int) -> float:
    """BBHT Theorem 3: at most (9/2) sqrt(N/M) expected iterations for 0 < M <= 3N/4."""
    return 4.5 * math.sqrt(space / num_marked)


def run_bbht(attempt: Callable[[int, int], bool], rng: np.random.Generator, space: int,
             lam: float) -> bool:
    """BBHT: ``attempt(t, 1)`` after t iterations, t uniform among the integers below m;
    m grows by lambda up to sqrt(N). False after BBHT_CAPPED_ROUNDS failed capped rounds."""
    cap = math.sqrt(space)
    m, capped_failures = 1.0, 0
    while True:
        t = int(rng.integers(0, max(1, math.ceil(m))))
        if attempt(t, 1):
            return True
        if m >= cap:
            capped_failures += 1
            if capped_failures >= BBHT_CAPPED_ROUNDS:
                return False
        m = min(lam * m, cap)


def bbht_expected_calls(num_marked: int, space: int, lam: float = 6.0 / 5.0,
                        rounds: int = 4000) -> float:
    """Exact expected oracle calls of :func:`run_bbht` until its first valid measurement
    (M > 0): round r draws t uniformly below its range m_r, so it makes (m_r - 1) / 2
    calls on average and succeeds with the mean of sin^2((2t + 1) theta) over those t.
    Summed over rounds until the survival probability is negligible (the cap's rounds
    repeat; BBHT's give-up bound is not applied, as for the expectation of BBHT)."""
    if not 0 < num_marked <= space:
        raise ValueError(f"need 0 < M <= N, got M = {num_marked}, N = {space}")
    theta = math.asin(math.sqrt(num_marked / space))
    ranges = bbht_ranges(space, lam)
    alive, expected = 1.0, 0.0
    for r in range(rounds):
        width = ranges[min(r, len(ranges) - 1)]
        expected += alive * (width - 1) / 2.0
        t = np.arange(width)
        alive *= 1.0 - float(np.mean(np.sin((2 * t + 1) * theta) ** 2))
        if alive < 1e-15:
            break
    return expected


def known_m_expected_calls(num_marked: int, space: int) -> float:
    """Expected oracle calls with M known: T = :func:`optimal_iterations` per attempt,
    attempts until one measurement is valid (each succeeds with sin^2((2T+1) theta))."""
    if not 0 < num_marked <= space:
        raise ValueError(f"need 0 < M <= N, got M = {num_marked}, N = {space}")
    t = optimal_iterations(num_marked, space)
    theta = math.asin(math.sqrt(num_marked / space))
    return t / math.sin((2 * t + 1) * theta) ** 2
