"""What ran and what it cost: one type from a single Grover run up to a whole-map plan.

A backend run is accounted where it happens (:func:`~qlattice_planner.planning.plan`);
a segment, a plan and the node's status combine those records with
:meth:`Accounting.combine` (widths are maxima, counts and times are sums), so every
figure is computed once and no layer copies counters field by field.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class Fidelity(str, Enum):
    """How faithfully a backend runs the gate-level circuit."""

    GATE_LEVEL = "gate-level"  #: every gate of the full circuit is simulated (or run on hardware)
    EMULATED = "emulated"      #: the exact output distribution, computed another way

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Accounting:
    """The quantum and classical cost of one or more Grover runs.

    Attributes
    ----------
    backends : tuple of str
        Backends that ran, sorted, each once.
    fidelities : tuple of Fidelity
        Their fidelities, sorted, each once.
    circuit_qubits : int
        Widest full gate-level circuit (every ancilla): what a quantum computer
        would need, whatever the backend simulated.
    simulated_qubits : int
        Widest state a backend held.
    search_space : int
        Largest search space N searched.
    oracle_calls : int
        Oracle applications a device would make (iterations x shots per run).
    simulated_iterations : int
        Grover iterations the simulator itself ran. Less than ``oracle_calls`` where a
        run continues from a saved state or draws many shots from one saved
        distribution; 0 on the emulated backends, which apply no iteration at all.
    oracle_calls_by_fidelity : tuple of (Fidelity, int)
        ``oracle_calls`` split by the fidelity of the runs that made them (sorted by
        fidelity, each once); the parts sum to ``oracle_calls``.
    attempts : int
        Circuit executions (Grover runs).
    shots : int
        Measurements.
    iterations_used : tuple of int
        Grover iterations of every execution, in order.
    classical_inputs : tuple of str
        What came from classical computation, each once, in order.
    simulation_time_s : float
        Time inside the Grover planner: backend and oracle construction, simulation or
        emulation, the classical check of each measured sequence.
    classical_time_s : float
        Other classical work around it (cost-to-go, windows, tables, choosing).
    oracle_cx : int or None
        CX count of the oracle of the circuit that ran (transpiled to cx + u at level 1,
        :func:`~qlattice_planner.quantum.resources.counted_circuit`), the largest of
        the runs that built one; None: not counted, no run built a circuit (the
        ``ideal`` emulation synthesises no gates).
    """

    backends: tuple[str, ...] = ()
    fidelities: tuple[Fidelity, ...] = ()
    circuit_qubits: int = 0
    simulated_qubits: int = 0
    search_space: int = 0
    oracle_calls: int = 0
    simulated_iterations: int = 0
    oracle_calls_by_fidelity: tuple[tuple[Fidelity, int], ...] = ()
    attempts: int = 0
    shots: int = 0
    iterations_used: tuple[int, ...] = field(default=())
    classical_inputs: tuple[str, ...] = ()
    simulation_time_s: float = 0.0
    classical_time_s: float = 0.0
    oracle_cx: int | None = None

    @property
    def backend(self) -> str:
        """The backends that ran, comma-separated (one name for a single run)."""
        return ", ".join(self.backends)

    @property
    def fidelity(self) -> str:
        """The fidelities, comma-separated (one for a single run)."""
        return ", ".join(f.value for f in self.fidelities)

    @property
    def time_s(self) -> float:
        return self.simulation_time_s + self.classical_time_s

    @property
    def calls_by_fidelity(self) -> dict[str, int]:
        """``oracle_calls_by_fidelity`` for JSON: every fidelity a key, 0 where none ran."""
        out = {f.value: 0 for f in Fidelity}
        for f, n in self.oracle_calls_by_fidelity:
            out[f.value] += n
        return out

    @staticmethod
    def of_run(fidelity: Fidelity, oracle_calls: int, **fields: Any) -> Accounting:
        """One run's record: its oracle calls are all of the run's fidelity."""
        return Accounting(fidelities=(fidelity,), oracle_calls=oracle_calls,
                          oracle_calls_by_fidelity=((fidelity, oracle_calls),), **fields)

    @staticmethod
    def combine(parts: Iterable[Accounting]) -> Accounting:
        """The accounting of several runs (segments, a plan): widths and the search
        space are maxima, counts and times sums, lists concatenated in order."""
        parts = list(parts)
        inputs: dict[str, None] = {}
        by_fidelity: dict[Fidelity, int] = {}
        for p in parts:
            inputs.update(dict.fromkeys(p.classical_inputs))
            for f, n in p.oracle_calls_by_fidelity:
                by_fidelity[f] = by_fidelity.get(f, 0) + n
        return Accounting(
            backends=tuple(sorted({b for p in parts for b in p.backends})),
            fidelities=tuple(sorted({f for p in parts for f in p.fidelities},
                                    key=lambda f: f.value)),
            circuit_qubits=max((p.circuit_qubits for p in parts), default=0),
            simulated_qubits=max((p.simulated_qubits for p in parts), default=0),
            search_space=max((p.search_space for p in parts), default=0),
            oracle_calls=sum(p.oracle_calls for p in parts),
            simulated_iterations=sum(p.simulated_iterations for p in parts),
            oracle_calls_by_fidelity=tuple(sorted(by_fidelity.items(), key=lambda i: i[0].value)),
            attempts=sum(p.attempts for p in parts),
            shots=sum(p.shots for p in parts),
            iterations_used=tuple(t for p in parts for t in p.iterations_used),
            classical_inputs=tuple(inputs),
            simulation_time_s=sum(p.simulation_time_s for p in parts),
            classical_time_s=sum(p.classical_time_s for p in parts),
            oracle_cx=max((p.oracle_cx for p in parts if p.oracle_cx is not None),
                          default=None))
