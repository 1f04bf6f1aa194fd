"""``ideal``: sample the exact amplitude law of Grover search, no circuit.

After t iterations over N sequences of which M are marked, every marked
sequence has probability sin^2((2t+1) theta) / M and every other one
cos^2((2t+1) theta) / (N - M), with theta = asin(sqrt(M/N)). Sampling this
law directly costs O(shots), independent of the qubit count.
"""

from __future__ import annotations

import math

import numpy as np

from ..classical import enumerate_sequences
from ..scenario import Scenario
from .base import Backend, Counts


def success_probability(iterations: int, num_marked: int, space: int) -> float:
    """P(measure a marked sequence) after t iterations: sin^2((2t+1) theta)."""
    if num_marked == 0:
        return 0.0
    theta = math.asin(math.sqrt(num_marked / space))
    return math.sin((2 * iterations + 1) * theta) ** 2


class IdealBackend(Backend):
    """Exact Grover statistics for the scenario's marked set."""

    name = "ideal"

    def __init__(self, scenario: Scenario, marked_indices: np.ndarray | None = None) -> None:
        super().__init__(scenario)
        if marked_indices is None:
            marked_indices = enumerate_sequences(scenario).solution_indices
        self.marked = np.asarray(marked_indices, dtype=np.int64)
        self.space = scenario.search_space

    @property
    def qubits(self) -> int:
        return self.scenario.bits_per_step * self.scenario.depth

    def with_cost_bound(self, cost_below: float) -> "IdealBackend":
        enum = enumerate_sequences(self.scenario)
        cheaper = enum.marked & (enum.cost < cost_below - 1e-9)
        return IdealBackend(self.scenario, np.flatnonzero(cheaper))

    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        rng = np.random.default_rng(seed)
        p_good = success_probability(iterations, len(self.marked), self.space)
        n_good = int(rng.binomial(shots, p_good)) if len(self.marked) < self.space else shots
        counts: Counts = {}
        if n_good and len(self.marked):
            picks = self.marked[rng.integers(0, len(self.marked), n_good)]
            for idx, k in zip(*np.unique(picks, return_counts=True)):
                counts[int(idx)] = int(k)
        n_bad = shots - n_good
        if n_bad:
            bad = _sample_unmarked(rng, self.marked, self.space, n_bad)
            for idx, k in zip(*np.unique(bad, return_counts=True)):
                counts[int(idx)] = counts.get(int(idx), 0) + int(k)
        return counts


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
