"""Exhaustive, vectorised enumeration of all valid primitive-code sequences.

A sequence of d codes is packed into one integer with step k's code in bits
``[m*k, m*k + m)`` (step 0 in the lowest bits). This is also the integer
that measuring the primitive registers gives, so this order is the bit
order of the whole project.

Step k reads the tables of step k (``Scenario.step_tables``): with moving
obstacles V_k checks what is occupied during step k, so sequences that differ
only in the position of a null primitive are told apart (a wait changes when
the vehicle is where); without them every step reads the same static tables.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..scenario import Scenario


@dataclass(frozen=True)
class Enumeration:
    """Outcome of every sequence of the search space.

    Attributes
    ----------
    marked : ndarray of bool, shape (2**(m*d),)
        Sequence index -> valid and ends in a goal.
    final : ndarray of int64
        Configuration reached by each sequence (meaningful where all steps are valid).
    cost : ndarray of float
        Total cost of each sequence.
    bits_per_step, depth : int
    """

    marked: np.ndarray
    final: np.ndarray
    cost: np.ndarray
    bits_per_step: int
    depth: int

    def total_cost(self, scenario: Scenario) -> np.ndarray:
        """Cost plus the scenario's terminal cost of each sequence's last configuration
        (what a cost-bounded oracle compares with its bound)."""
        if scenario.terminal_cost is None:
            return self.cost
        total: np.ndarray = self.cost + scenario.terminal_cost[self.final]
        return total

    @property
    def search_space(self) -> int:
        return self.marked.size

    @property
    def num_solutions(self) -> int:
        return int(np.count_nonzero(self.marked))

    @property
    def solution_indices(self) -> np.ndarray:
        return np.flatnonzero(self.marked)

    @property
    def solutions(self) -> list[list[int]]:
        """Marked sequences as code lists (step 0 first), ascending by index."""
        return [unpack_codes(int(i), self.bits_per_step, self.depth) for i in self.solution_indices]


def unpack_codes(index: int, bits_per_step: int, depth: int) -> list[int]:
    """Sequence index -> code per step (step 0 first)."""
    mask = (1 << bits_per_step) - 1
    return [(index >> (bits_per_step * k)) & mask for k in range(depth)]


def pack_codes(codes: Iterable[int], bits_per_step: int) -> int:
    """Code per step (step 0 first) -> sequence index."""
    return sum(int(c) << (bits_per_step * k) for k, c in enumerate(codes))


def enumerate_sequences(scenario: Scenario, max_space: int = 1 << 26) -> Enumeration:
    """Evaluate every code sequence of the scenario at once (numpy).

    Raises ValueError when the search space exceeds ``max_space`` sequences.

    Examples
    --------
    The paper's reference scenario (4x8 lattice, {low, high}, depth 3) has 16 valid
    sequences among its 512:

    >>> from qlattice_planner.scenario import default_scenario_path, load_scenario
    >>> found = enumerate_sequences(load_scenario(default_scenario_path()))
    >>> found.num_solutions, found.search_space
    (16, 512)
    """
    m, d = scenario.bits_per_step, scenario.depth
    space = scenario.search_space
    if space > max_space:
        raise ValueError(f"search space 2^{m * d} is too large to enumerate (limit {max_space})")
    seqs = np.arange(space, dtype=np.int64)
    config = np.full(space, scenario.start_index, dtype=np.int64)
    ok = np.ones(space, dtype=bool)
    cost = np.zeros(space, dtype=np.float64)
    mask = (1 << m) - 1
    for k in range(d):
        tables = scenario.step_tables(k)
        codes = (seqs >> (m * k)) & mask
        ok &= tables.valid[codes, config]
        cost += tables.cost[codes, config]
        config = tables.next[codes, config]
    marked = ok & scenario.goal_mask[config]
    return Enumeration(marked=marked, final=config, cost=cost, bits_per_step=m, depth=d)
