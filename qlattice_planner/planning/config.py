"""Planner settings shared by the CLI and the ROS node."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..backends import BackendLimits
from ..noise.spec import NoiseSpec, parse_noise_cached
from ..params import BackendName, Device, IterationPolicy, check, default

BACKENDS = BackendName.values()
DEVICES = Device.values()


def _default(name: str) -> Any:
    return field(default_factory=lambda: default(name))


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of one planning request; defaults come from ``config/planner.yaml``.

    Every field that is a node parameter is checked by that parameter's declaration
    (:mod:`qlattice_planner.params.schema`), so node, CLI and this class refuse the
    same values with the same one-line message.

    Attributes
    ----------
    backend : str
        One of :data:`BACKENDS`; ``auto`` runs the gate-level statevector when the
        circuit fits ``gate_level_max_qubits``, else the emulator ``auto_emulator``
        (the old name ``aer-compiled`` is taken as ``emulated-oracle``, with a warning).
    auto_emulator : str
        ``ideal`` (the marked set from the V/P tables, the width from the layout) or
        ``emulated-oracle`` (the synthesised oracle run bit by bit).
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
        Refuse problems whose full gate-level circuit is wider than this, on
        every backend (emulators included).
    gate_level_max_qubits : int
        Widest circuit ``auto`` simulates gate-level.
    gate_level_max_seconds : float
        ``auto``: gate level only when the run's estimate is within this.
    max_memory_mb : float
        Refuse runs whose estimated memory exceeds this; 0: 75 % of the memory
        available when the run starts.
    counting_qubits : int
        Phase bits of quantum counting; 0: ceil(log2 sqrt(N)) + 2.
    device : str
        ``CPU``, ``GPU`` (Aer statevector with qiskit-aer-gpu) or ``auto`` (GPU when
        the installed Aer has one).
    bbht_lambda : float
        Growth factor of BBHT's iteration range.
    noise_model : str
        Noise of the gate-level simulation (:mod:`qlattice_planner.noise.spec`):
        ``""`` none, ``depolarizing:P1,P2``, ``readout:P``, ``device:NAME``, terms
        separated by ``;``.
    """

    backend: str = _default("backend")
    auto_emulator: str = _default("auto_emulator")
    policy: IterationPolicy = field(default_factory=lambda: IterationPolicy(
        default("iteration_policy")))
    iterations: int = _default("iterations")
    schedule: tuple[int, ...] = field(default_factory=lambda: tuple(default("schedule")))
    shots: int = _default("shots")
    seed: int | None = field(default_factory=lambda: None if default("seed") < 0
                             else default("seed"))
    max_attempts: int = _default("max_attempts")
    max_qubits: int = _default("max_qubits")
    gate_level_max_qubits: int = _default("gate_level_max_qubits")
    gate_level_max_seconds: float = _default("gate_level_max_seconds")
    max_memory_mb: float = _default("max_memory_mb")
    counting_qubits: int = _default("counting_qubits")
    device: str = _default("device")
    bbht_lambda: float = 6.0 / 5.0
    noise_model: str = _default("noise_model")

    #: Fields checked by the node parameter of another name (the rest share the name).
    PARAMETER_OF = {"policy": "iteration_policy"}
    #: Fields that are no node parameter (checked here).
    OWN_FIELDS = ("seed", "bbht_lambda")

    @property
    def noise(self) -> NoiseSpec | None:
        """The parsed :attr:`noise_model` (None: no noise)."""
        return parse_noise_cached(self.noise_model)

    @property
    def limits(self) -> BackendLimits:
        """What of these settings bounds a backend and steers ``auto``."""
        return BackendLimits(self.max_qubits, self.gate_level_max_qubits,
                             self.gate_level_max_seconds, self.max_memory_mb, self.device,
                             self.noise_model, self.shots, self.auto_emulator)

    def __post_init__(self) -> None:
        problems = []
        for name in self.__dataclass_fields__:
            if name in self.OWN_FIELDS:
                continue
            value = getattr(self, name)
            if name == "schedule" and isinstance(value, tuple):
                value = list(value)
            if name == "max_memory_mb" and isinstance(value, float) and value.is_integer():
                value = int(value)
            try:
                checked = check(self.PARAMETER_OF.get(name, name), value)
            except ValueError as exc:
                problems.append(str(exc))
                continue
            if name in ("backend", "auto_emulator"):  # a deprecated name becomes its new one
                object.__setattr__(self, name, checked)
        problems += self._own_problems()
        if problems:
            raise ValueError("; ".join(problems))
        object.__setattr__(self, "policy", IterationPolicy(self.policy))
        object.__setattr__(self, "schedule", tuple(int(t) for t in self.schedule))

    def _own_problems(self) -> list[str]:
        """What the parameter declarations cannot check: the fields that are no
        parameter, and the values that depend on each other."""
        problems = []
        if self.seed is not None and not (isinstance(self.seed, int) and self.seed >= 0):
            problems.append(f"seed must be None or an integer >= 0, got {self.seed!r}")
        if not self.bbht_lambda > 1.0:
            problems.append(f"bbht_lambda must be > 1, got {self.bbht_lambda}")
        if self.policy == IterationPolicy.SCHEDULE and not self.schedule:
            problems.append("schedule must list at least one iteration count")
        if isinstance(self.noise_model, str):
            try:
                parse_noise_cached(self.noise_model)
            except ValueError as exc:
                problems.append(f"noise_model: {exc}")
        return problems
