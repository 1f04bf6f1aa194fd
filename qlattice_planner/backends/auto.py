"""Which backend runs a problem, and whether it may run at all: the one home of ``auto``.

:func:`make_backend` builds a backend by registry name (``auto`` included) under
:class:`BackendLimits`; :func:`budgeted_backend` checks its resource estimate before
anything runs and, for ``auto``, falls back to the emulator when the gate-level
choice would exceed the memory or time budget. ``auto`` decides by:

1. **width**: the gate-level statevector when the full circuit fits
   ``gate_level_max_qubits`` (:func:`choose_backend`), else the emulator;
2. **time**: still the emulator when the gate-level run is estimated over
   ``gate_level_max_seconds`` (without known iterations: BBHT's whole range, the
   costly case of a goal set out of reach);
3. **memory**: still the emulator when the statevector exceeds ``max_memory_mb``.

With a noise model ``auto`` always means gate level (noise needs gates).
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..noise.spec import NoiseSpec, parse_noise_cached
from ..params import BackendName, Target, canonical_backend, check_fields, field_default
from ..results import as_json
from ..scenario import Scenario
from . import estimates
from .base import Backend, BudgetError, MemoryBudgetError, QubitBudgetError, ResourceEstimate, TimeBudgetError
from .emulated import EmulatedOracleBackend, IdealBackend
from .estimates import memory_limit_mb

if TYPE_CHECKING:
    from ..quantum.oracle import Oracle

#: Registry names; ``auto`` picks one of the others per problem.
BACKEND_NAMES = BackendName.values()
#: The emulators ``auto`` may fall back to, and what each says it did.
AUTO_EMULATORS = {
    BackendName.IDEAL: "the marked set from the lattice's V/P tables, the circuit "
                             "width from its register layout, nothing synthesised",
    BackendName.EMULATED_ORACLE: "the synthesised oracle circuit run bit by bit on "
                                       "every input",
}


_limit = field_default(Target.LIMITS)


@dataclass(frozen=True)
class BackendLimits:
    """What bounds a backend and steers ``auto`` (the planner's settings that concern it).

    Every field is a parameter (:mod:`qlattice_planner.params.schema`, target
    ``BackendLimits``): default from ``config/planner.yaml``, checked by its declaration.
    :class:`~qlattice_planner.planning.PlannerConfig` derives from this class, so a plan's
    config is its limits too.

    Attributes
    ----------
    max_qubits : int
        Widest full gate-level circuit, on every backend (emulators included).
    gate_level_max_qubits : int
        Widest circuit ``auto`` simulates gate-level.
    gate_level_max_seconds : float
        ``auto``: gate level only when the run's estimate is within this (0: any).
    max_memory_mb : float
        Memory limit of every estimate; 0: 75 % of the memory available.
    device : str
        Aer device of the statevector backend (``CPU``, ``GPU``, ``auto``).
    noise_model : str
        Noise of the gate-level simulation (:mod:`qlattice_planner.noise.spec`).
    shots : int
        Measurements per attempt; a noisy backend's noise trajectories.
    auto_emulator : BackendName
        What ``auto`` runs when gate level is out of reach: ``ideal`` (the exact
        Grover statistics of the marked set taken from the V/P tables; the
        circuit's width from its layout) or ``emulated-oracle`` (the synthesised
        oracle run bit by bit). Both are emulations and say so.
    """

    max_qubits: int = _limit("max_qubits")
    gate_level_max_qubits: int = _limit("gate_level_max_qubits")
    gate_level_max_seconds: float = _limit("gate_level_max_seconds")
    max_memory_mb: float = _limit("max_memory_mb")
    device: str = _limit("device")
    noise_model: str = _limit("noise_model")
    shots: int = _limit("shots")
    auto_emulator: BackendName = _limit("auto_emulator")

    def __post_init__(self) -> None:
        problems = check_fields(self, Target.LIMITS)
        if problems:
            raise ValueError("; ".join(problems))

    @property
    def noise(self) -> NoiseSpec | None:
        """The parsed ``noise_model`` (None: no noise)."""
        return parse_noise_cached(self.noise_model)


def aer_installed() -> bool:
    """Whether qiskit-aer (CPU or GPU build) is importable."""
    return importlib.util.find_spec("qiskit_aer") is not None


def choose_backend(circuit_qubits: int, limits: BackendLimits) -> tuple[str, str]:
    """``auto`` by width: gate-level statevector when the circuit fits
    ``gate_level_max_qubits`` (and qiskit-aer is installed), else the emulator;
    returns (backend name, reason)."""
    limit = limits.gate_level_max_qubits
    emulator = limits.auto_emulator
    emulated = f"emulated ({emulator}: {AUTO_EMULATORS[emulator]})"
    if circuit_qubits <= limit and not aer_installed():
        return emulator, (f"the {circuit_qubits}-qubit circuit fits gate_level_max_qubits "
                          f"= {limit}, but qiskit-aer is not installed: {emulated}")
    if circuit_qubits <= limit:
        return BackendName.STATEVECTOR.value, (f"the {circuit_qubits}-qubit circuit fits "
                                   f"gate_level_max_qubits = {limit}: gate-level statevector")
    return emulator, (f"the {circuit_qubits}-qubit circuit exceeds gate_level_max_qubits = "
                      f"{limit}: {emulated}")


def gate_level_time_floor(circuit_qubits: int, scenario: Scenario) -> ResourceEstimate:
    """A lower bound of the gate-level statevector estimate over BBHT's range, without
    synthesising the oracle: the estimate :func:`budgeted_backend` checks against
    ``gate_level_max_seconds`` counts ``len(oracle.gates)`` operations per iteration
    besides the diffuser's; the floor counts the oracle as a single gate. When even the
    floor exceeds the limit, ``auto`` emulates, exactly as it would after building the
    circuit to estimate it."""
    iterations = max(1, math.ceil(math.sqrt(scenario.search_space)))
    ops = 1 + 3 * scenario.depth * scenario.bits_per_step + 3
    time_s = (iterations * ops * float(1 << circuit_qubits)
              * estimates.STATEVECTOR_S_PER_GATE_AMPLITUDE + estimates.AER_RUN_OVERHEAD_S)
    return ResourceEstimate(BackendName.STATEVECTOR.value, circuit_qubits,
                            estimates.statevector_mb(circuit_qubits), time_s,
                            f"statevector of {circuit_qubits} qubits, {iterations} iterations, "
                            f"at least {ops} operations each (a lower bound: no circuit built)")


def auto_bbht_choice(circuit_qubits: int, scenario: Scenario,
                     limits: BackendLimits) -> tuple[str, str]:
    """``auto``'s choice for a BBHT search of a circuit of this width: by the width
    (:func:`choose_backend`), then the emulator when :func:`gate_level_time_floor`
    already exceeds ``gate_level_max_seconds``; (name, reason). A gate-level name means
    the exact estimate decides (:func:`budgeted_backend`, once the circuit is built)."""
    chosen, reason = choose_backend(circuit_qubits, limits)
    limit = limits.gate_level_max_seconds
    if chosen != BackendName.STATEVECTOR.value or limit <= 0:
        return chosen, reason
    floor = gate_level_time_floor(circuit_qubits, scenario)
    if floor.time_s <= limit:
        return chosen, reason
    emulator = limits.auto_emulator
    return emulator, (f"{reason}, but {TimeBudgetError(floor, limit, 'gate_level_max_seconds')}; "
                      f"emulated ({emulator}: {AUTO_EMULATORS[emulator]}) instead")


def make_backend(name: str, scenario: Scenario, limits: BackendLimits,
                 oracle: Oracle | None = None) -> Backend:
    """Backend by registry name (``auto`` included).

    Raises QubitBudgetError when the gate-level circuit is wider than
    ``max_qubits``, whatever the backend simulates, and DeviceError when the
    device is not available. The chosen backend carries ``requested`` and
    ``reason`` (why it was chosen).

    With a noise model the gate-level backends simulate that noise (``auto``
    then means gate-level statevector, and emulated backends are refused). A
    model whose every error is 0 runs the noiseless backend itself, so the same
    seed gives the same counts; its ``noise`` field still echoes the model.
    """
    from ..quantum.oracle import build_oracle, oracle_layout
    name = canonical_backend(name)
    if name not in BACKEND_NAMES:
        raise ValueError(f"backend {name!r} is not one of {', '.join(BACKEND_NAMES)}")
    width = oracle.num_qubits if oracle is not None else oracle_layout(scenario).num_qubits
    if width > limits.max_qubits:  # refused from the register layout, before any synthesis
        raise QubitBudgetError(width, limits.max_qubits)
    spec = limits.noise
    if spec is not None and not spec.is_zero:
        return _noisy_backend(name, scenario, limits, spec, oracle, width)
    reason = "requested"
    chosen = name
    if name == BackendName.AUTO:
        chosen, reason = choose_backend(width, limits)
    backend: Backend
    if chosen == BackendName.IDEAL:
        backend = IdealBackend(scenario, circuit_qubits=width)
    elif chosen == BackendName.EMULATED_ORACLE:
        backend = EmulatedOracleBackend(scenario, oracle or build_oracle(scenario))
    else:
        from .aer import make_aer_backend, resolve_device
        device = resolve_device(limits.device) if chosen == BackendName.STATEVECTOR else "CPU"
        backend = make_aer_backend(chosen, scenario, device, oracle or build_oracle(scenario))
        if chosen == BackendName.STATEVECTOR and name == BackendName.AUTO:
            reason += f" on the {device}"
    backend.requested = name
    backend.reason = reason
    if spec is not None:
        backend.zero_noise = {**as_json(spec), "simulation": "every error probability is 0: the "
                         "noiseless simulation, exactly (same seed, same counts)"}
    return backend


def _noisy_backend(name: str, scenario: Scenario, limits: BackendLimits, spec: NoiseSpec,
                   oracle: Oracle | None, width: int) -> Backend:
    """The noisy gate-level backend of a noise model (see :func:`make_backend`)."""
    from .aer import resolve_device
    from .noisy import make_noisy_backend
    chosen, reason = name, "requested"
    if name in AUTO_EMULATORS:
        raise ValueError(f"backend {name} is emulated (no gates to put noise on): noise "
                         f"{spec.text} needs aer-statevector, aer-mps or auto")
    if name == BackendName.AUTO:
        limit = limits.gate_level_max_qubits
        if width > limit:
            raise ValueError(f"noise is simulated gate-level only: the {width}-qubit circuit "
                             f"exceeds gate_level_max_qubits = {limit} (raise it, or pass "
                             "--backend aer-mps for depolarizing noise)")
        chosen = BackendName.STATEVECTOR.value
        reason = f"noise model {spec.text}: gate-level statevector ({width} qubits)"
    device = resolve_device(limits.device) if chosen == BackendName.STATEVECTOR else "CPU"
    backend = make_noisy_backend(chosen, scenario, spec, device, oracle,
                                 trajectories=limits.shots)
    backend.requested = name
    backend.reason = reason
    return backend


def check_budget(backend: Backend, limits: BackendLimits, iterations: int | None,
                 timeout_s: float | None,
                 counting_qubits: int | None = None) -> ResourceEstimate:
    """Refuse a run over ``max_memory_mb`` (or, when ``iterations`` is known in
    advance, over the time limit) before it starts; returns the estimate.

    Without known iterations (bbht, adaptive) the estimate covers BBHT's whole
    range, up to sqrt(N) iterations, and only its memory is enforced: the time
    limit is then checked between rounds. With ``counting_qubits`` it is the
    counting circuit's estimate (one qubit more on gate-level backends).
    """
    known = iterations is not None or counting_qubits is not None
    if iterations is None:  # BBHT's range grows to sqrt(N); re-runs to twice that at most
        iterations = 2 * max(1, math.ceil(math.sqrt(backend.scenario.search_space)))
    est = (backend.estimate(iterations) if counting_qubits is None
           else backend.estimate_counting(counting_qubits))
    limit = memory_limit_mb(limits.max_memory_mb)
    if est.memory_mb > limit:
        raise MemoryBudgetError(est, limit)
    if known and timeout_s is not None and timeout_s > 0 and est.time_s > timeout_s:
        raise TimeBudgetError(est, timeout_s)
    return est


def _check_gate_level_time(backend: Backend, limits: BackendLimits,
                           iterations: int | None) -> None:
    """``auto``'s time criterion: TimeBudgetError when the gate-level run is estimated
    over ``gate_level_max_seconds``. Without known iterations (bbht, adaptive) the
    estimate is BBHT's whole range, sqrt(N) simulated iterations (a statevector run
    continues from the previous round's state), which bounds a search that finds
    nothing, the costly case of segments whose goal set is out of reach."""
    limit = limits.gate_level_max_seconds
    if limit <= 0:
        return
    if iterations is None:
        iterations = max(1, math.ceil(math.sqrt(backend.scenario.search_space)))
    est = backend.estimate(iterations)
    if est.time_s > limit:
        raise TimeBudgetError(est, limit, "gate_level_max_seconds")


def budgeted_backend(backend: Backend, limits: BackendLimits, iterations: int | None,
                     timeout_s: float | None,
                     counting_qubits: int | None = None) -> tuple[Backend, ResourceEstimate]:
    """The backend with its estimate; ``auto`` falls back to the emulator when the
    gate-level choice would exceed the memory or time budget (a noisy run needs gate
    level, so it never falls back). Raises BudgetError otherwise."""
    may_emulate = (backend.requested == BackendName.AUTO and backend.name not in AUTO_EMULATORS
                   and not backend.noisy)
    try:
        estimate = check_budget(backend, limits, iterations, timeout_s, counting_qubits)
        if may_emulate:
            _check_gate_level_time(backend, limits, iterations)
        return backend, estimate
    except BudgetError as exc:
        if not may_emulate:
            raise
        emulator = limits.auto_emulator
        fallback = make_backend(emulator, backend.scenario, limits,
                                getattr(backend, "oracle", None))
        fallback.requested = BackendName.AUTO.value
        fallback.reason = (f"{backend.reason}, but {exc}; emulated ({emulator}: "
                           f"{AUTO_EMULATORS[emulator]}) instead")
        return fallback, check_budget(fallback, limits, iterations, timeout_s, counting_qubits)
