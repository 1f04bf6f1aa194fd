"""Valid shots against the Grover iteration count t, beside the sin^2 law.

One backend run up to the largest t serves every t (the gate-level backends save
the exact distribution after each iteration). M and N come from the classical
enumeration, to score the runs, never to steer them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..backends import ResourceEstimate, check_budget, make_backend, success_probability
from ..classical import enumerate_sequences, unpack_codes
from ..planning import PlannerConfig
from ..results import Accounting, json_meta
from ..scenario import Scenario


@dataclass(frozen=True)
class SweepRow:
    """Shots after t iterations: measured valid, and expected from the sin^2 law."""

    iterations: int
    shots: int
    valid_shots: int
    expected_valid: float


@dataclass(frozen=True)
class TrajectoryCount:
    """One valid trajectory (its non-null codes, or its codes per step among moving
    obstacles) and its shots at the best t."""

    primitives: tuple[int, ...]
    count: int


#: The :class:`~qlattice_planner.results.Accounting` items at the top of the ``sweep``
#: command's JSON object.
SWEEP_ACCOUNTING_KEYS = ("backend", "circuit_qubits", "simulated_qubits", "fidelity",
                         "classical_inputs", "search_space", "oracle_calls",
                         "simulated_iterations")


@dataclass(frozen=True)
class TSweep:
    """A whole t-sweep: what ran, the rows, and the valid trajectories at the best t.

    ``trajectory_counts`` pairs each valid trajectory (its non-null codes; with moving
    obstacles its codes of every step, since a wait's position then matters) with its
    shots at the best t, most frequent first.
    """

    accounting: Accounting = field(metadata=json_meta(select=SWEEP_ACCOUNTING_KEYS, flatten=True))
    backend_requested: str
    backend_reason: str
    simulation: str
    estimate: ResourceEstimate
    num_solutions: int
    rows: tuple[SweepRow, ...]
    trajectory_counts: tuple[TrajectoryCount, ...]
    noise: dict[str, Any] | None

    @property
    def best(self) -> SweepRow:
        return max(self.rows, key=lambda r: r.valid_shots)


def t_sweep(scenario: Scenario, config: PlannerConfig, iterations: Sequence[int],
            shots: int) -> TSweep:
    """Run the sweep (BudgetError before anything runs when it does not fit)."""
    backend = make_backend(config.backend, scenario, config.limits)
    enum = enumerate_sequences(scenario)
    ts = list(iterations)
    estimate = check_budget(backend, config.limits, max(ts), None)
    counts = backend.sweep(ts, shots, config.seed)
    rows = tuple(SweepRow(t, shots, sum(k for idx, k in c.items() if enum.marked[idx]),
                          shots * success_probability(t, enum.num_solutions, enum.search_space))
                 for t, c in zip(ts, counts))
    best = max(range(len(rows)), key=lambda i: rows[i].valid_shots)
    split: dict[tuple[int, ...], int] = {}
    for idx, k in counts[best].items():
        if enum.marked[idx]:
            traj = scenario.follow(unpack_codes(idx, scenario.bits_per_step, scenario.depth))
            assert traj is not None
            split[traj.identity] = split.get(traj.identity, 0) + k
    accounting = Accounting.of_run(
        backend.fidelity, sum(t * shots for t in ts), backends=(backend.name,),
        circuit_qubits=backend.circuit_qubits, simulated_qubits=backend.simulated_qubits,
        search_space=enum.search_space, simulated_iterations=backend.simulated_iterations,
        attempts=len(ts), shots=shots * len(ts), iterations_used=tuple(ts),
        classical_inputs=tuple(backend.classical_inputs))
    return TSweep(accounting, backend.requested, backend.reason, backend.description, estimate,
                  enum.num_solutions, rows,
                  tuple(TrajectoryCount(codes, k)
                        for codes, k in sorted(split.items(), key=lambda kv: (-kv[1], kv[0]))),
                  backend.noise)
