"""What one Grover planning request answers: its code, trajectory, samples, what ran."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from ..backends import ResourceEstimate
from ..lattice import Trajectory
from ..quantum.counting import CountingResult
from ..results import (
    NOT_IN_JSON,
    OMIT_IF_NONE,
    Accounting,
    ErrorCode,
    Limit,
    json_key,
    json_meta,
    status_name,
)

#: The :class:`~qlattice_planner.results.Accounting` items a single run's JSON object
#: carries at its top level (the ``plan`` and ``sweep`` commands' keys).
RUN_ACCOUNTING_KEYS = ("backend", "circuit_qubits", "simulated_qubits", "fidelity",
                       "classical_inputs", "search_space", "iterations_used", "oracle_calls",
                       "simulated_iterations", "attempts", "shots")


@dataclass(frozen=True)
class Sample:
    """One distinct measured sequence of the final attempt."""

    codes: tuple[int, ...] = field(metadata=json_key("primitives"))
    count: int
    valid: bool


@dataclass(frozen=True)
class TrajectoryRecord:
    """A measured trajectory as the JSON output shows it: its primitive codes, its
    configurations ``[x, y, class]`` (the class by name where the lattice names them),
    its cost and, among moving obstacles, its code per step (0 = wait)."""

    primitives: tuple[int, ...]
    configurations: list[list[int | str | None]]
    cost: float
    codes: tuple[int, ...] | None = field(default=None, metadata=OMIT_IF_NONE)

    @staticmethod
    def of(trajectory: Trajectory, class_names: tuple[str | None, ...]) -> TrajectoryRecord:
        return TrajectoryRecord(trajectory.codes, trajectory.as_lists(class_names or None),
                                trajectory.cost, trajectory.step_codes or None)


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`~qlattice_planner.planning.plan`; ``as_json`` of it is the CLI's JSON.

    ``code`` is the outcome: ``NONE`` (a valid trajectory was measured),
    ``NO_VALID_PATH``, ``TIMEOUT`` (``limit`` TIME) or ``CANCELED``.
    ``accounting`` says what ran: the backend, ``circuit_qubits`` (the full
    gate-level circuit, what a quantum computer would need), ``simulated_qubits``
    (what the backend's state held), the fidelity (gate-level or emulated), the
    classical inputs, oracle calls, shots and iterations; ``simulation`` is one
    line on how it was run and ``estimate`` the resource estimate checked before.
    The JSON's ``trajectory`` is :attr:`trajectory_record`, derived from ``trajectory``
    and ``class_names``.
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "status": "status_name", "estimated_solutions": "estimated_solutions",
        "trajectory": "trajectory_record"}

    code: ErrorCode = field(metadata=NOT_IN_JSON)
    accounting: Accounting = field(metadata=json_meta(select=RUN_ACCOUNTING_KEYS, flatten=True))
    policy: str
    num_solutions: int | None
    backend_requested: str = ""
    backend_reason: str = ""
    simulation: str = ""
    estimate: ResourceEstimate | None = None
    valid_shots: int = 0
    samples: tuple[Sample, ...] = ()
    trajectory: Trajectory | None = field(default=None, metadata=NOT_IN_JSON)
    planning_time_s: float = 0.0
    message: str = ""
    cost_history: tuple[float, ...] = ()
    counting: CountingResult | None = None
    #: The noise model as run (None: noiseless, no model given); see ``Backend.noise``.
    noise: dict[str, Any] | None = None
    #: Class names for JSON output (see ``Scenario.json_class_names``).
    class_names: tuple[str | None, ...] = field(default=(), metadata=NOT_IN_JSON)
    #: The limit that ended the request (TIME for a TIMEOUT), None otherwise.
    limit: Limit | None = field(default=None, metadata=NOT_IN_JSON)

    @property
    def trajectory_record(self) -> TrajectoryRecord | None:
        """``trajectory`` as the JSON shows it (its key ``trajectory``)."""
        if self.trajectory is None:
            return None
        return TrajectoryRecord.of(self.trajectory, self.class_names)

    @property
    def found(self) -> bool:
        """A valid trajectory was measured."""
        return self.code is ErrorCode.NONE

    @property
    def status_name(self) -> str:
        """The output's ``status`` word (``FOUND``, ``NO_VALID_PATH``, ...)."""
        return status_name(self.code, self.limit)

    @property
    def estimated_solutions(self) -> float | None:
        """Quantum counting's estimate of M (None: no counting ran)."""
        return None if self.counting is None else self.counting.estimate
