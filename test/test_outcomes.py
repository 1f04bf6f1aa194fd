"""One outcome vocabulary: every project exception is a PlanningError with a code; the
output's status word follows from the code and the limit; the memory failures of a
simulator become a typed error where the simulator is called."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import qlattice_planner
from qlattice_planner.backends import OutOfMemoryError, QubitBudgetError, typed_memory_failures
from qlattice_planner.backends.base import MemoryBudgetError, ResourceEstimate, TimeBudgetError
from qlattice_planner.maps.map_server import MapError
from qlattice_planner.results import ErrorCode, FixedCodeError, Limit, PlanningError, status_name
from qlattice_planner.scenario import ScenarioError, StartOccupiedError


def _project_exceptions() -> list[type[BaseException]]:
    """Every exception class defined in a module of the package (imported to see them);
    warning categories are not errors. A module whose import needs a ROS interface this
    environment has not built (an external module missing) is left out, not failed."""
    found = []
    for info in pkgutil.walk_packages(qlattice_planner.__path__, "qlattice_planner."):
        try:
            module = importlib.import_module(info.name)
        except ModuleNotFoundError as exc:
            if (exc.name or "").startswith("qlattice_planner"):
                raise
            continue
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseException) and not issubclass(cls, Warning) \
                    and cls.__module__ == info.name:
                found.append(cls)
    return found


def test_every_project_exception_is_a_planning_error():
    classes = _project_exceptions()
    assert len(classes) >= 20   # the package's own exceptions were found, not none
    outside = [f"{c.__module__}.{c.__qualname__}" for c in classes
               if not issubclass(c, PlanningError)]
    assert outside == []


def test_fixed_code_errors_answer_their_code_and_keep_the_builtin_base():
    error = MapError("map.yaml: resolution: must be > 0")
    assert error.code is ErrorCode.INVALID_MAP and error.limit is None
    assert str(error) == error.message == "map.yaml: resolution: must be > 0"
    assert isinstance(error, ValueError) and isinstance(error, FixedCodeError)
    start = StartOccupiedError("start", "cell (1, 2) is an obstacle").with_source("a.yaml")
    assert start.code is ErrorCode.START_OCCUPIED and type(start) is StartOccupiedError
    assert str(start) == "a.yaml: start: cell (1, 2) is an obstacle" == start.message
    assert ScenarioError("depth", "must be >= 1").code is ErrorCode.INVALID_PARAMETER


def test_budget_errors_name_their_limit():
    estimate = ResourceEstimate("aer-statevector", 30, 16384.0, 12.0, "statevector of 30 qubits")
    qubits = QubitBudgetError(30, 24)
    assert (qubits.code, qubits.limit, qubits.needed, qubits.max_qubits) == \
        (ErrorCode.QUBIT_BUDGET, Limit.QUBITS, 30, 24)
    assert MemoryBudgetError(estimate, 1024).limit is Limit.MEMORY
    slow = TimeBudgetError(estimate, 5.0)
    assert (slow.code, slow.limit) == (ErrorCode.TIMEOUT, Limit.ESTIMATED_TIME)


@pytest.mark.parametrize("code, limit, word", [
    (ErrorCode.NONE, None, "FOUND"),
    (ErrorCode.NO_VALID_PATH, None, "NO_VALID_PATH"),
    (ErrorCode.NO_VALID_PATH, Limit.SEGMENTS, "MAX_SEGMENTS"),
    (ErrorCode.TIMEOUT, Limit.TIME, "TIMEOUT"),
    (ErrorCode.TIMEOUT, Limit.ESTIMATED_TIME, "TIMEOUT"),
    (ErrorCode.QUBIT_BUDGET, Limit.QUBITS, "QUBIT_BUDGET"),
    (ErrorCode.CANCELED, None, "CANCELED"),
])
def test_status_word(code, limit, word):
    assert status_name(code, limit) == word


def test_a_simulator_memory_failure_becomes_typed():
    with pytest.raises(OutOfMemoryError) as info, typed_memory_failures():
        raise RuntimeError("ERROR: Failed to load circuits: std::bad_alloc")
    assert info.value.code is ErrorCode.QUBIT_BUDGET and info.value.limit is Limit.MEMORY
    assert "std::bad_alloc" in info.value.message and "\n" not in info.value.message
    with pytest.raises(KeyError), typed_memory_failures():   # anything else passes unchanged
        raise KeyError("x")
    with pytest.raises(QubitBudgetError), typed_memory_failures():
        raise QubitBudgetError(30, 24)
