"""Simulation backends behind one interface (:class:`Backend`), and the ``auto`` choice.

- :mod:`.base`       the interface, resource estimates, budget errors
- :mod:`.auto`       :func:`make_backend`, ``auto`` and the budget check before a run
- :mod:`.emulated`   ``ideal`` and ``emulated-oracle``: exact Grover statistics, no gates
- :mod:`.aer`        ``aer-statevector``, ``aer-mps`` and any Qiskit BackendV2
- :mod:`.noisy`      the gate-level backends under a noise model or a fake device
- :mod:`.estimates`, :mod:`.aer_settings`: cost models and Aer options

May import: results, params, lattice, scenario, classical, quantum, noise
"""

from .auto import (
    BACKEND_NAMES,
    BackendLimits,
    aer_installed,
    budgeted_backend,
    check_budget,
    choose_backend,
    make_backend,
)
from .base import (
    MEMORY_FAILURE_MARKERS,
    Backend,
    BudgetError,
    Counts,
    MemoryBudgetError,
    OutOfMemoryError,
    QubitBudgetError,
    ResourceEstimate,
    TimeBudgetError,
    sample_probabilities,
    typed_memory_failures,
)
from .emulated import AerCompiledBackend, EmulatedOracleBackend, IdealBackend, success_probability

__all__ = ["BACKEND_NAMES", "MEMORY_FAILURE_MARKERS", "AerCompiledBackend",
           "Backend", "BackendLimits", "BudgetError", "Counts", "EmulatedOracleBackend",
           "IdealBackend", "MemoryBudgetError", "OutOfMemoryError", "QubitBudgetError",
           "ResourceEstimate", "TimeBudgetError", "aer_installed", "budgeted_backend",
           "check_budget", "choose_backend", "make_backend", "sample_probabilities",
           "success_probability", "typed_memory_failures"]
