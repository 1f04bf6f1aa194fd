"""Simulation backends behind one interface (:class:`Backend`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import Backend, Counts, QubitBudgetError
from .ideal import IdealBackend, success_probability

if TYPE_CHECKING:
    from ..planning.config import PlannerConfig
    from ..scenario import Scenario


def make_backend(name: str, scenario: "Scenario", config: "PlannerConfig") -> Backend:
    """Backend by registry name; raises QubitBudgetError when too wide."""
    if name == "ideal":
        backend: Backend = IdealBackend(scenario)
    else:
        from .aer import make_aer_backend
        backend = make_aer_backend(name, scenario, config)
    if backend.qubits > config.max_qubits:
        raise QubitBudgetError(backend.qubits, config.max_qubits)
    return backend


__all__ = ["Backend", "Counts", "IdealBackend", "QubitBudgetError", "make_backend",
           "success_probability"]
