"""``as_json``: every export rule of a record, checked against the object written out by
hand, and numpy values as the plain numbers ``json`` accepts."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar, NamedTuple

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from qlattice_planner.results import NOT_IN_JSON, OMIT_IF_NONE, as_json, json_key, json_meta


class Colour(str, Enum):
    RED = "red"


class Pair(NamedTuple):
    left: int
    right: str


@dataclass(frozen=True)
class Inner:
    a: int
    b: float

    @property
    def doubled(self) -> int:
        return 2 * self.a


@dataclass(frozen=True)
class Outer:
    JSON_PROPERTIES: ClassVar[dict[str, str]] = {"total": "total"}

    renamed: int = field(metadata=json_key("other_name"))
    hidden: str = field(metadata=NOT_IN_JSON)
    maybe: int | None = field(metadata=OMIT_IF_NONE)
    device: str | None
    number: float = field(metadata=json_meta(omit_when="device"))
    inner: Inner
    picked: Inner = field(metadata=json_meta(select=("doubled", "a")))
    merged: Inner = field(metadata=json_meta(flatten=True))
    pairs: tuple[tuple[str, int], ...] = field(metadata=json_meta(mapping=True))
    colour: Colour
    named: Pair
    items: tuple[Inner, ...]

    @property
    def total(self) -> int:
        return self.renamed + self.inner.a


def _outer(maybe: int | None, device: str | None) -> Outer:
    return Outer(1, "secret", maybe, device, 2.5, Inner(3, 0.5), Inner(4, 1.0), Inner(5, 2.0),
                 (("x", 1), ("y", 2)), Colour.RED, Pair(6, "z"), (Inner(7, 0.0),))


def test_every_rule_gives_the_object_written_by_hand():
    expected = {"other_name": 1, "maybe": 9, "device": None, "number": 2.5,
                "inner": {"a": 3, "b": 0.5}, "picked": {"doubled": 8, "a": 4},
                "a": 5, "b": 2.0, "pairs": {"x": 1, "y": 2}, "colour": "red",
                "named": {"left": 6, "right": "z"}, "items": [{"a": 7, "b": 0.0}], "total": 4}
    assert as_json(_outer(9, None)) == expected
    assert list(as_json(_outer(9, None))) == list(expected)   # fields in order, then properties


def test_omitted_keys_leave_the_rest_alone():
    out = as_json(_outer(None, "fake_device"))
    assert "maybe" not in out and "number" not in out and "hidden" not in out
    assert out["device"] == "fake_device" and out["other_name"] == 1


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=6),
       st.integers(-2**40, 2**40))
def test_numpy_values_become_plain_json_numbers(values, number):
    data = {"array": np.array(values), "scalar": np.int64(number), "flag": np.bool_(True),
            "nested": [np.float32(0.5)]}
    out = as_json(data)
    assert json.loads(json.dumps(out)) == {"array": values, "scalar": number, "flag": True,
                                           "nested": [0.5]}
    assert type(out["scalar"]) is int and type(out["flag"]) is bool
