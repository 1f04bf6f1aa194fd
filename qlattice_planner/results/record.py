"""Typed records to JSON objects, one generic way: the fields in order, enums as their
values, tuples as lists (named tuples as objects), nested records as objects, numpy
scalars and arrays as numbers and lists.

A record says how it is exported by its fields' metadata (:func:`json_meta`, with the
shorthands :func:`json_key`, :data:`NOT_IN_JSON` and :data:`OMIT_IF_NONE`) and by a
class attribute ``JSON_PROPERTIES``, never by a hand-written method:

- ``key``: the field's JSON key, where it differs from the attribute's name;
- ``skip``: the field is not exported (a cache, a wall time kept out of a report, the
  raw value behind an exported derived field);
- ``omit_if_none`` (:data:`OMIT_IF_NONE`): the key is left out when the value is None
  (keys that appear only when they apply); every other field is always there;
- ``omit_when``: the key is left out when the record's attribute of that name is set
  (not None: e.g. numbers that a named device's own model replaces);
- ``select``: of the nested record only these fields or properties, in this order;
- ``flatten``: the nested record's keys (or the selected ones) go into this object
  instead of under the field's key;
- ``mapping``: a tuple of ``(key, value)`` pairs is exported as an object.

``JSON_PROPERTIES`` maps a JSON key to the name of a property (or plain attribute) of
the record: derived values the object carries after its fields.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping
from enum import Enum
from typing import Any

#: Field metadata of a key that is left out when its value is None.
OMIT_IF_NONE: Mapping[str, Any] = {"omit_if_none": True}


def json_meta(*, key: str | None = None, skip: bool = False, omit_if_none: bool = False,
              omit_when: str | None = None, select: tuple[str, ...] | None = None,
              flatten: bool = False, mapping: bool = False) -> Mapping[str, Any]:
    """A field's export rules (the module docstring), as ``dataclasses.field``'s
    ``metadata``: ``x: int = field(metadata=json_meta(key="y"))``."""
    rules = {"json_key": key, "json_skip": skip, "omit_if_none": omit_if_none,
             "json_omit_when": omit_when, "json_select": select, "json_flatten": flatten,
             "json_mapping": mapping}
    return {k: v for k, v in rules.items() if v}


def json_key(key: str) -> Mapping[str, Any]:
    """The rules of a field exported under another ``key``."""
    return json_meta(key=key)


#: Field metadata of a field that is not exported.
NOT_IN_JSON: Mapping[str, Any] = json_meta(skip=True)


def _item(item: Any, meta: Mapping[str, Any]) -> Any:
    """One field's value as its rules export it."""
    if item is not None and meta.get("json_select"):
        return {name: as_json(getattr(item, name)) for name in meta["json_select"]}
    if meta.get("json_mapping"):
        return {str(as_json(k)): as_json(v) for k, v in item}
    return as_json(item)


def _omitted(record: Any, item: Any, meta: Mapping[str, Any]) -> bool:
    if meta.get("json_skip") or (meta.get("omit_if_none") and item is None):
        return True
    when = meta.get("json_omit_when")
    return when is not None and getattr(record, when) is not None


def _record(value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(value):
        item = getattr(value, f.name)
        meta = f.metadata
        if _omitted(value, item, meta):
            continue
        if meta.get("json_flatten"):
            out.update(_item(item, meta))
        else:
            out[meta.get("json_key", f.name)] = _item(item, meta)
    for key, name in getattr(type(value), "JSON_PROPERTIES", {}).items():
        out[key] = as_json(getattr(value, name))
    return out


def as_json(value: Any) -> Any:
    """``value`` as JSON-able data (see the module docstring)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _record(value)
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return {name: as_json(v) for name, v in zip(value._fields, value)}
    if isinstance(value, (list, tuple)):
        return [as_json(v) for v in value]
    if isinstance(value, dict):
        return {str(as_json(k)): as_json(v) for k, v in value.items()}
    np = sys.modules.get("numpy")  # numpy values exist only where numpy was imported
    if np is not None and isinstance(value, (np.ndarray, np.generic)):
        return as_json(value.tolist())
    return value
