"""The one interface every simulation backend implements.

A backend runs "t Grover iterations, then measure the primitive registers"
and returns counts keyed by the sequence index (step 0's code in the lowest
bits, see :mod:`qlattice_planner.classical.enumerate`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Sequence

from ..scenario import Scenario

Counts = dict[int, int]


class QubitBudgetError(ValueError):
    """The circuit needs more qubits than allowed."""

    def __init__(self, needed: int, limit: int) -> None:
        self.needed = needed
        self.limit = limit
        super().__init__(f"circuit needs {needed} qubits, more than max_qubits = {limit}")


class Backend(ABC):
    """Samples measured code sequences after t Grover iterations."""

    #: Registry name, e.g. ``aer-statevector``.
    name: str = ""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario

    @property
    @abstractmethod
    def qubits(self) -> int:
        """Width of the circuit this backend simulates."""

    @abstractmethod
    def sample(self, iterations: int, shots: int, seed: int | None) -> Counts:
        """Counts of measured sequence indices after ``iterations`` Grover iterations."""

    def with_cost_bound(self, cost_below: float) -> "Backend":
        """The same backend over an oracle that marks only solutions cheaper than
        ``cost_below`` (Grover adaptive search)."""
        raise NotImplementedError(f"{self.name} does not support cost-bounded oracles")

    def sweep(self, iterations: Sequence[int], shots: int, seed: int | None) -> list[Counts]:
        """Counts for several iteration counts (backends may share one simulation)."""
        return [self.sample(t, shots, None if seed is None else seed + i)
                for i, t in enumerate(iterations)]
