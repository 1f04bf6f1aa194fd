"""Fault-tolerant resource estimates of a circuit, offline, by Microsoft's estimator.

**Why this estimator.** Microsoft's Azure Quantum Resource Estimator (the
``qdk`` package, formerly ``qsharp``; MIT licence) runs locally (a Rust core,
no account, no network), takes a Qiskit circuit directly, and models the
whole stack: a physical qubit model (gate times and error rates), a QEC
scheme (surface code, or Floquet code for Majorana qubits), T-state
factories and an error budget, and reports physical qubits, runtime, code
distance and the logical counts. Qualtran models algorithms as bloqs (we would
rewrite the oracle) and pyLIQTR targets its own algorithm library; both would
re-derive what the estimator already takes from the circuit.

**What is estimated.** The circuit is first transpiled, by us, to Clifford+T
with Toffolis kept (``h s sdg t tdg x y z cx ccx``, level 1,
``qubits_initially_zero=False``: the |-> qubit is never a clean ancilla) and
handed to the estimator with its own transpilation switched off, so it counts
exactly this circuit: T gates, Toffolis (CCZ states) and, should any remain,
arbitrary rotations. Repetitions of a circuit (a whole Grover search) are
estimated from its logical counts times the repetitions
(:func:`estimate_repeated`), which the estimator lays out as sequential
computation, like the circuit run that many times.

It is the estimator's first Python API (``qdk.estimator``, ``qdk.qiskit.estimate``),
which qdk 1.3x still ships while announcing a successor (``qdk.qre``); the
extra pins ``qdk < 2``. The package is optional (``pip install "qlattice_planner[ft]"``):
:func:`available` says whether it is installed, and every estimate raises
:class:`EstimatorUnavailableError` (one line) without it. Its telemetry is
switched off before it is imported (``QDK_PYTHON_TELEMETRY=none``).
"""

from __future__ import annotations

import importlib.util
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from types import ModuleType
from typing import Any, ClassVar

from qiskit import QuantumCircuit, transpile

from ..results import ErrorCode, FixedCodeError, json_key

#: The estimator's predefined physical qubit models (gate- or Majorana-based,
#: ns or us gate times, 1e-3 / 1e-4 / 1e-6 error rates).
QUBIT_MODELS = ("qubit_gate_ns_e3", "qubit_gate_ns_e4", "qubit_gate_us_e3",
                "qubit_gate_us_e4", "qubit_maj_ns_e4", "qubit_maj_ns_e6")
#: Its QEC schemes (``floquet_code`` needs a Majorana qubit model).
QEC_SCHEMES = ("surface_code", "floquet_code")
#: The basis the circuit is transpiled to before estimation: Clifford+T and Toffoli.
CLIFFORD_T = ["h", "s", "sdg", "t", "tdg", "x", "y", "z", "cx", "ccx"]

_NS = 1e-9


class EstimatorUnavailableError(FixedCodeError, RuntimeError):
    """The resource estimator (``qdk``) is not installed."""

    CODE = ErrorCode.INVALID_PARAMETER


def available() -> bool:
    """Whether the estimator (the ``qdk`` package) is installed."""
    return importlib.util.find_spec("qdk") is not None


def estimator_version() -> str:
    from importlib.metadata import version
    return f"qdk {version('qdk')}" if available() else "qdk (not installed)"


@dataclass(frozen=True)
class Assumptions:
    """What the physical estimate assumes.

    Attributes
    ----------
    qubit_model : str
        One of :data:`QUBIT_MODELS` (e.g. ``qubit_gate_ns_e3``: 50 ns gates, 100 ns
        measurement, error rate 1e-3).
    qec_scheme : str
        One of :data:`QEC_SCHEMES`.
    error_budget : float
        Total probability that the estimated run fails (logical errors, T states,
        rotation synthesis), in (0, 1).
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "estimator": "estimator", "layout": "layout", "circuit": "circuit"}

    qubit_model: str = "qubit_gate_ns_e3"
    qec_scheme: str = "surface_code"
    error_budget: float = 1e-3

    def __post_init__(self) -> None:
        if self.qubit_model not in QUBIT_MODELS:
            raise ValueError(f"qubit model {self.qubit_model!r} is not one of "
                             f"{', '.join(QUBIT_MODELS)}")
        if self.qec_scheme not in QEC_SCHEMES:
            raise ValueError(f"QEC scheme {self.qec_scheme!r} is not one of "
                             f"{', '.join(QEC_SCHEMES)}")
        if not 0.0 < self.error_budget < 1.0:
            raise ValueError(f"error budget must lie in (0, 1), got {self.error_budget!r}")

    def params(self) -> dict[str, Any]:
        return {"qubitParams": {"name": self.qubit_model},
                "qecScheme": {"name": self.qec_scheme}, "errorBudget": self.error_budget}

    @property
    def estimator(self) -> str:
        """The estimator and its version."""
        return estimator_version()

    @property
    def layout(self) -> str:
        """How the estimator lays the circuit out."""
        return ("the estimator's sequential layout (PSSPC): T states from distillation "
                "factories, logical depth at least the T count")

    @property
    def circuit(self) -> str:
        """What circuit the estimator counts."""
        return ("transpiled by qlattice_planner to Clifford+T with Toffolis "
                "(h s sdg t tdg x y z cx ccx, level 1), counted as given")


@dataclass(frozen=True)
class LogicalCounts:
    """What the estimator counts in a circuit (its ``logicalCounts``)."""

    num_qubits: int
    t_count: int
    rotation_count: int
    rotation_depth: int
    ccz_count: int
    ccix_count: int
    measurement_count: int

    @staticmethod
    def of(report: dict[str, Any]) -> LogicalCounts:
        return LogicalCounts(int(report["numQubits"]), int(report["tCount"]),
                             int(report["rotationCount"]), int(report["rotationDepth"]),
                             int(report["cczCount"]), int(report["ccixCount"]),
                             int(report["measurementCount"]))

    def times(self, repetitions: int) -> LogicalCounts:
        """The counts of the circuit run ``repetitions`` times, one after the other."""
        r = int(repetitions)
        return replace(self, t_count=self.t_count * r, rotation_count=self.rotation_count * r,
                       rotation_depth=self.rotation_depth * r, ccz_count=self.ccz_count * r,
                       ccix_count=self.ccix_count * r,
                       measurement_count=self.measurement_count * r)

    def report(self) -> dict[str, int]:
        return {"numQubits": self.num_qubits, "tCount": self.t_count,
                "rotationCount": self.rotation_count, "rotationDepth": self.rotation_depth,
                "cczCount": self.ccz_count, "ccixCount": self.ccix_count,
                "measurementCount": self.measurement_count}


@dataclass(frozen=True)
class FaultTolerantEstimate:
    """One physical estimate.

    Attributes
    ----------
    what : str
        What was estimated (e.g. "one oracle call").
    counts : LogicalCounts
    logical_qubits : int
        Algorithmic logical qubits after the estimator's layout (more than the
        circuit's qubits: it adds routing space).
    physical_qubits : int
        For the algorithm and the T factories.
    runtime_s : float
    code_distance : int
    t_states : int
        T states consumed (T gates, 4 per Toffoli, the rotations' synthesis).
    t_factories : int
    logical_depth : int
    physical_qubits_algorithm, physical_qubits_factories : int
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "t_count": "t_count", "toffoli_count": "toffoli_count"}

    what: str
    counts: LogicalCounts = field(metadata=json_key("logical_counts"))
    logical_qubits: int
    physical_qubits: int
    runtime_s: float
    code_distance: int
    t_states: int
    t_factories: int
    logical_depth: int
    physical_qubits_algorithm: int
    physical_qubits_factories: int

    @property
    def toffoli_count(self) -> int:
        return self.counts.ccz_count

    @property
    def t_count(self) -> int:
        return self.counts.t_count


def _qdk() -> ModuleType:
    """The estimator's package, imported with its telemetry off (one-line error without it)."""
    if not available():
        raise EstimatorUnavailableError(
            "the fault-tolerant resource estimator is not installed: pip install "
            "'qlattice_planner[ft]' (Microsoft's qdk, offline)")
    os.environ.setdefault("QDK_PYTHON_TELEMETRY", "none")
    os.environ.setdefault("QSHARP_PYTHON_TELEMETRY", "none")
    importlib.import_module("qdk.estimator")
    importlib.import_module("qdk.qiskit")
    return importlib.import_module("qdk")


def clifford_t(circuit: QuantumCircuit) -> QuantumCircuit:
    """The circuit in Clifford+T with Toffolis (:data:`CLIFFORD_T`), as estimated."""
    return transpile(circuit, basis_gates=CLIFFORD_T, optimization_level=1,
                     qubits_initially_zero=False, seed_transpiler=0)


def _result(what: str, report: dict[str, Any]) -> FaultTolerantEstimate:
    phys, logical = report["physicalCounts"], report["logicalQubit"]
    br = phys["breakdown"]
    return FaultTolerantEstimate(
        what, LogicalCounts.of(report["logicalCounts"]), int(br["algorithmicLogicalQubits"]),
        int(phys["physicalQubits"]), float(phys["runtime"]) * _NS, int(logical["codeDistance"]),
        int(br["numTstates"]), int(br["numTfactories"]), int(br["logicalDepth"]),
        int(br["physicalQubitsForAlgorithm"]), int(br["physicalQubitsForTfactories"]))


def _run(call: Callable[[ModuleType], dict[str, Any]], what: str) -> FaultTolerantEstimate:
    lib = _qdk()
    try:
        with warnings.catch_warnings():
            # qdk 1.3x announces a successor API (qdk.qre); this one is still supported
            warnings.filterwarnings("ignore", message="This version of QRE is deprecated",
                                    category=DeprecationWarning)
            return _result(what, call(lib))
    except lib.estimator.EstimatorError as exc:
        raise ValueError(f"resource estimator: {str(exc).splitlines()[-1]}") from None


def logical_counts(circuit: QuantumCircuit) -> LogicalCounts:
    """What the estimator counts in ``circuit`` (transpiled by :func:`clifford_t`)."""
    return estimate_circuit(circuit, Assumptions(), "counts").counts


def estimate_circuit(circuit: QuantumCircuit, assumptions: Assumptions,
                     what: str) -> FaultTolerantEstimate:
    """The physical estimate of one run of ``circuit`` (transpiled to Clifford+T first)."""
    ct = clifford_t(circuit)
    return _run(lambda lib: lib.qiskit.estimate(ct, assumptions.params(),
                                                skip_transpilation=True), what)


def estimate_repeated(counts: LogicalCounts, repetitions: int, assumptions: Assumptions,
                      what: str) -> FaultTolerantEstimate:
    """The physical estimate of a circuit with these counts run ``repetitions`` times."""
    if repetitions < 1:
        raise ValueError(f"repetitions must be >= 1, got {repetitions}")
    scaled = counts.times(repetitions).report()
    return _run(lambda lib: lib.estimator.LogicalCounts(scaled).estimate(assumptions.params()),
                what)
