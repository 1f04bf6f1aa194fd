"""Planner settings shared by the CLI and the ROS node."""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..backends import BackendLimits
from ..noise.spec import parse_noise_cached
from ..params import BackendName, Device, IterationPolicy, Target, check_fields, field_default

BACKENDS = BackendName.values()
DEVICES = Device.values()

_default = field_default(Target.PLANNER)


@dataclass(frozen=True)
class PlannerConfig(BackendLimits):
    """Settings of one planning request: the :class:`BackendLimits` fields and the search's.

    Every field is a parameter (:mod:`qlattice_planner.params.schema`, targets
    ``BackendLimits`` and ``PlannerConfig``): its default from ``config/planner.yaml``,
    checked by its declaration, so node, CLI and this class refuse the same values with
    the same one-line message. A whole set of parameter values becomes a config by
    :func:`~qlattice_planner.mapplan.options_from_parameters`.

    Attributes
    ----------
    backend : BackendName
        ``auto`` runs the gate-level statevector when the circuit fits
        ``gate_level_max_qubits``, else the emulator ``auto_emulator`` (the old name
        ``aer-compiled`` is taken as ``emulated-oracle``, with a warning); a string
        is taken as its member.
    policy : IterationPolicy
        The parameter ``iteration_policy``.
    iterations : int
        Grover iterations for the ``fixed`` policy.
    schedule : tuple of int
        Iterations per attempt for the ``schedule`` policy.
    seed : int or None
        Seed of simulator sampling and of BBHT's random choices (the parameter's -1:
        None, random).
    max_attempts : int
        Attempts before giving up when no sampled sequence is valid.
    counting_qubits : int
        Phase bits of quantum counting; 0: ceil(log2 sqrt(N)) + 2.
    bbht_lambda : float
        Growth factor of BBHT's iteration range.
    """

    backend: BackendName = _default("backend")
    policy: IterationPolicy = _default("policy")
    iterations: int = _default("iterations")
    schedule: tuple[int, ...] = _default("schedule")
    seed: int | None = _default("seed")
    max_attempts: int = _default("max_attempts")
    counting_qubits: int = _default("counting_qubits")
    bbht_lambda: float = _default("bbht_lambda")

    @property
    def limits(self) -> BackendLimits:
        """What of these settings bounds a backend and steers ``auto`` (a plain
        :class:`BackendLimits`, its fields taken from this config)."""
        return BackendLimits(**{f.name: getattr(self, f.name) for f in fields(BackendLimits)})

    def __post_init__(self) -> None:
        problems = check_fields(self, Target.LIMITS, Target.PLANNER) + self._own_problems()
        if problems:
            raise ValueError("; ".join(problems))

    def _own_problems(self) -> list[str]:
        """What the parameter declarations cannot check: the values that depend on each
        other, the strict bound of bbht_lambda, the noise model's terms."""
        problems = []
        if isinstance(self.bbht_lambda, float) and not self.bbht_lambda > 1.0:
            problems.append(f"bbht_lambda must be > 1, got {self.bbht_lambda}")
        if self.policy == IterationPolicy.SCHEDULE and not self.schedule:
            problems.append("schedule must list at least one iteration count")
        if isinstance(self.noise_model, str):
            try:
                parse_noise_cached(self.noise_model)
            except ValueError as exc:
                problems.append(f"noise_model: {exc}")
        return problems
