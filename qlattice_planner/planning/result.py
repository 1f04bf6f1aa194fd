"""What one Grover planning request answers: its code, trajectory, samples, what ran."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..backends import ResourceEstimate
from ..lattice import Trajectory
from ..quantum.counting import CountingResult
from ..results import Accounting, ErrorCode, Limit, status_name


@dataclass(frozen=True)
class Sample:
    """One distinct measured sequence of the final attempt."""

    codes: tuple[int, ...]
    count: int
    valid: bool


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`~qlattice_planner.planning.plan`; ``to_dict`` gives the CLI's JSON.

    ``code`` is the outcome: ``NONE`` (a valid trajectory was measured),
    ``NO_VALID_PATH``, ``TIMEOUT`` (``limit`` TIME) or ``CANCELED``.
    ``accounting`` says what ran: the backend, ``circuit_qubits`` (the full
    gate-level circuit, what a quantum computer would need), ``simulated_qubits``
    (what the backend's state held), the fidelity (gate-level or emulated), the
    classical inputs, oracle calls, shots and iterations; ``simulation`` is one
    line on how it was run and ``estimate`` the resource estimate checked before.
    """

    code: ErrorCode
    accounting: Accounting
    policy: str
    num_solutions: int | None
    backend_requested: str = ""
    backend_reason: str = ""
    simulation: str = ""
    estimate: ResourceEstimate | None = None
    valid_shots: int = 0
    samples: tuple[Sample, ...] = ()
    trajectory: Trajectory | None = None
    planning_time_s: float = 0.0
    message: str = ""
    cost_history: tuple[float, ...] = ()
    counting: CountingResult | None = None
    #: The noise model as run (None: noiseless, no model given); see ``Backend.noise``.
    noise: dict[str, Any] | None = None
    #: Class names for JSON output (see ``Scenario.json_class_names``).
    class_names: tuple[str | None, ...] = ()
    #: The limit that ended the request (TIME for a TIMEOUT), None otherwise.
    limit: Limit | None = None

    @property
    def found(self) -> bool:
        """A valid trajectory was measured."""
        return self.code is ErrorCode.NONE

    @property
    def status_name(self) -> str:
        """The output's ``status`` word (``FOUND``, ``NO_VALID_PATH``, ...)."""
        return status_name(self.code, self.limit)

    @property
    def backend(self) -> str:
        return self.accounting.backend

    @property
    def circuit_qubits(self) -> int:
        return self.accounting.circuit_qubits

    @property
    def qubits(self) -> int:
        """Alias of :attr:`circuit_qubits`."""
        return self.accounting.circuit_qubits

    @property
    def simulated_qubits(self) -> int:
        return self.accounting.simulated_qubits

    @property
    def fidelity(self) -> str:
        return self.accounting.fidelity

    @property
    def classical_inputs(self) -> list[str]:
        return list(self.accounting.classical_inputs)

    @property
    def search_space(self) -> int:
        return self.accounting.search_space

    @property
    def iterations_used(self) -> list[int]:
        return list(self.accounting.iterations_used)

    @property
    def oracle_calls(self) -> int:
        return self.accounting.oracle_calls

    @property
    def simulated_iterations(self) -> int:
        return self.accounting.simulated_iterations

    @property
    def attempts(self) -> int:
        return self.accounting.attempts

    @property
    def shots(self) -> int:
        return self.accounting.shots

    @property
    def estimated_solutions(self) -> float | None:
        return None if self.counting is None else self.counting.estimate

    def to_dict(self) -> dict[str, Any]:
        """The CLI's JSON object of this result."""
        traj = None
        if self.trajectory is not None:
            traj = {"primitives": list(self.trajectory.codes),
                    "configurations": self.trajectory.as_lists(self.class_names or None),
                    "cost": self.trajectory.cost}
            if self.trajectory.step_codes:  # moving obstacles: the timing, waits included
                traj["codes"] = list(self.trajectory.step_codes)
        acc = self.accounting
        return {
            "status": self.status_name, "backend": acc.backend,
            "backend_requested": self.backend_requested, "backend_reason": self.backend_reason,
            "qubits": acc.circuit_qubits, "circuit_qubits": acc.circuit_qubits,
            "simulated_qubits": acc.simulated_qubits, "fidelity": acc.fidelity,
            "classical_inputs": list(acc.classical_inputs), "simulation": self.simulation,
            "estimate": None if self.estimate is None else self.estimate.to_dict(),
            "search_space": acc.search_space, "num_solutions": self.num_solutions,
            "estimated_solutions": self.estimated_solutions,
            "counting": None if self.counting is None else self.counting.to_dict(),
            "policy": self.policy, "iterations_used": list(acc.iterations_used),
            "oracle_calls": acc.oracle_calls, "simulated_iterations": acc.simulated_iterations,
            "attempts": acc.attempts, "shots": acc.shots,
            "valid_shots": self.valid_shots,
            "samples": [{"primitives": list(s.codes), "count": s.count, "valid": s.valid}
                        for s in self.samples],
            "trajectory": traj, "planning_time_s": self.planning_time_s, "message": self.message,
            "cost_history": list(self.cost_history), "noise": self.noise,
        }
