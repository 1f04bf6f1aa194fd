"""Small value checks shared by the scenario, primitive and Nav2 lattice readers.

They live apart from the readers so that the readers can import each other's
results without importing each other (loader -> nav2_lattice -> values).
"""

from __future__ import annotations

import math
from typing import Any

from .errors import ScenarioError

#: Class name used when a file defines no classes.
DEFAULT_CLASS = "default"


def read_int(value: Any, key: str) -> int:
    """An integer (not a bool); ScenarioError naming ``key`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(key, f"must be an integer, got {value!r}")
    return value


def read_number(value: Any, key: str) -> float:
    """A finite int or float (not a bool); ScenarioError naming ``key`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(key, f"must be a finite number, got {value!r}")
    return float(value)


def read_mapping(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ScenarioError(key, f"must be a mapping, got {type(value).__name__}")
    return value


def read_list(value: Any, key: str) -> list[Any]:
    if not isinstance(value, list):
        raise ScenarioError(key, f"must be a list, got {type(value).__name__}")
    return value
