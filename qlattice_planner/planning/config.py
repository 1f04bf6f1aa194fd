"""Planner settings shared by the CLI and the ROS node."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from .defaults import default


class IterationPolicy(str, Enum):
    """How many Grover iterations each attempt uses."""

    FIXED = "fixed"        #: the given ``iterations``
    OPTIMAL = "optimal"    #: T = floor(pi / (4 asin(sqrt(M/N)))), M from the classical reference
    BBHT = "bbht"          #: Boyer-Brassard-Hoyer-Tapp, M unknown, lambda = 6/5
    SCHEDULE = "schedule"  #: attempt i uses ``schedule[i]``
    ADAPTIVE = "adaptive"  #: Grover adaptive search: BBHT, then only cheaper trajectories marked


BACKENDS = ("aer-statevector", "aer-mps", "aer-compiled", "ideal")


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of one planning request; defaults come from ``config/planner.yaml``.

    Attributes
    ----------
    backend : str
        One of :data:`BACKENDS`.
    policy : IterationPolicy
    iterations : int
        Grover iterations for the ``fixed`` policy.
    schedule : tuple of int
        Iterations per attempt for the ``schedule`` policy.
    shots : int
        Measurements per attempt.
    seed : int or None
        Seed of simulator sampling and of BBHT's random choices.
    max_attempts : int
        Attempts before giving up when no sampled sequence is valid.
    max_qubits : int
        Refuse circuits wider than this.
    device : str
        ``CPU`` or ``GPU`` (Aer statevector with qiskit-aer-gpu).
    bbht_lambda : float
        Growth factor of BBHT's iteration range.
    """

    backend: str = field(default_factory=lambda: default("backend"))
    policy: IterationPolicy = field(default_factory=lambda: default("iteration_policy"))
    iterations: int = field(default_factory=lambda: default("iterations"))
    schedule: tuple[int, ...] = field(default_factory=lambda: tuple(default("schedule")))
    shots: int = field(default_factory=lambda: default("shots"))
    seed: int | None = field(default_factory=lambda: None if default("seed") < 0 else default("seed"))
    max_attempts: int = field(default_factory=lambda: default("max_attempts"))
    max_qubits: int = field(default_factory=lambda: default("max_qubits"))
    device: str = "CPU"
    bbht_lambda: float = 6.0 / 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "policy", IterationPolicy(self.policy))
        object.__setattr__(self, "schedule", tuple(int(t) for t in self.schedule))
        problems = []
        if self.backend not in BACKENDS:
            problems.append(f"backend {self.backend!r} is not one of {', '.join(BACKENDS)}")
        if self.iterations < 0:
            problems.append(f"iterations must be >= 0, got {self.iterations}")
        if self.policy is IterationPolicy.SCHEDULE and not self.schedule:
            problems.append("schedule must list at least one iteration count")
        if any(t < 0 for t in self.schedule):
            problems.append(f"schedule entries must be >= 0, got {list(self.schedule)}")
        if self.shots < 1:
            problems.append(f"shots must be >= 1, got {self.shots}")
        if self.max_attempts < 1:
            problems.append(f"max_attempts must be >= 1, got {self.max_attempts}")
        if self.max_qubits < 1:
            problems.append(f"max_qubits must be >= 1, got {self.max_qubits}")
        if self.device not in ("CPU", "GPU"):
            problems.append(f"device must be CPU or GPU, got {self.device!r}")
        if not self.bbht_lambda > 1.0:
            problems.append(f"bbht_lambda must be > 1, got {self.bbht_lambda}")
        if problems:
            raise ValueError("; ".join(problems))
