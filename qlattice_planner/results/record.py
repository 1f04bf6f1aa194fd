"""Typed records to JSON objects, one generic way: the fields in order, enums as their
values, tuples as lists, nested records as objects.

A field whose metadata holds :data:`OMIT_IF_NONE` is left out of the object when it is
None (keys that appear only when they apply); every other field is always there.
"""

from __future__ import annotations

import dataclasses
from enum import Enum
from typing import Any

#: Field metadata of a key that is left out when its value is None.
OMIT_IF_NONE = {"omit_if_none": True}


def as_json(value: Any) -> Any:
    """``value`` as JSON-able data (see the module docstring)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: as_json(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not (f.metadata.get("omit_if_none") and getattr(value, f.name) is None)}
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, (list, tuple)):
        return [as_json(v) for v in value]
    if isinstance(value, dict):
        return {str(as_json(k)): as_json(v) for k, v in value.items()}
    return value
