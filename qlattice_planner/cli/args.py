"""Argument types shared by the command families, and options made from the parameter
declarations (:mod:`qlattice_planner.params.schema`).

Each raises :class:`argparse.ArgumentTypeError`, so a bad value is one line from
argparse and exit status 2, before anything is computed.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from ..params import PARAMETERS, Kind, Param

N = TypeVar("N", int, float)

#: Picture formats every plot command writes (matplotlib picks the format from the suffix).
PLOT_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def plot_file(text: str) -> Path:
    """A picture file to write: a name with a picture suffix, not an existing directory."""
    if not text.strip():
        raise argparse.ArgumentTypeError("needs a file name, got an empty string")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory; name the picture file, "
                                         f"e.g. {str(path / 'plot.png')!r}")
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise argparse.ArgumentTypeError(f"{text!r} has no picture suffix "
                                         f"({', '.join(PLOT_SUFFIXES)})")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r}: {str(parent)!r} is not a directory")
    return path


def check_written(path: Path) -> None:
    """Raise OSError unless the plot really is a file now (never report a file not written)."""
    if not path.is_file():
        raise OSError(f"the plot {str(path)!r} was not written")


def checked_number(text: str, convert: Callable[[str], N], accept: Callable[[N], bool],
                   wanted: str) -> N:
    """``convert(text)`` where it parses and ``accept`` holds it, else one argparse line
    ``expected <wanted>, got '<text>'`` (the one parse-and-check every number type shares)."""
    try:
        value = convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from None
    if not accept(value):
        raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    return checked_number(text, int, lambda v: v >= 1, "a positive integer")


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    return checked_number(text, int, lambda v: v >= 0, "an integer >= 0")


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    return checked_number(text, float, lambda v: math.isfinite(v) and v >= 0,
                          "a finite number >= 0")


def positive_float(text: str) -> float:
    """A finite number > 0."""
    return checked_number(text, float, lambda v: math.isfinite(v) and v > 0,
                          "a finite number > 0")


def int_list(text: str) -> list[int]:
    """Comma-separated integers >= 0, e.g. ``1,2,4``."""
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None
    if not values or any(v < 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected non-negative integers, got {text!r}") from None
    return values


def int_range(text: str) -> list[int]:
    """A range ``1-7`` (inclusive) or a list like :func:`int_list`."""
    if "-" in text:
        lo, _, hi = text.partition("-")
        try:
            a, b = int(lo), int(hi)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a range like 1-7, got {text!r}") from None
        if a < 0 or b < a:
            raise argparse.ArgumentTypeError(f"expected a range like 1-7, got {text!r}") from None
        return list(range(a, b + 1))
    return int_list(text)


def declared_type(param: Param) -> Callable[[str], Any]:
    """The argparse type of a declared setting (a node parameter or a CommonRoad option):
    its declaration's parse and check, so the command line refuses exactly what the
    declaration refuses, with the same message."""

    def parse(text: str) -> Any:
        try:
            return param.parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    parse.__name__ = param.name  # argparse names the type in "invalid <name> value" messages
    return parse


def param_type(name: str) -> Callable[[str], Any]:
    """The argparse type of the node parameter ``name`` (:func:`declared_type`)."""
    return declared_type(PARAMETERS[name])


def param_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup, flag: str,
                 name: str, **kwargs: Any) -> None:
    """An option for the node parameter ``name``: type, choices, default (from
    ``config/planner.yaml``) and help from its declaration, its value stored under the
    parameter's name (:func:`~.config.parameter_values`); ``kwargs`` override."""
    param = PARAMETERS[name]
    options: dict[str, Any] = {"default": param.default, "help": param.description,
                               "dest": name}
    if param.kind is Kind.BOOL:
        options["action"] = "store_true"
    elif param.choices:
        options["choices"] = param.choices
        if param.rename is not None:  # a deprecated value is taken as its new one
            options["type"] = param.rename
    else:
        options["type"] = param_type(name)
    options.update(kwargs)
    parser.add_argument(flag, **options)


def pose_values(text: str) -> tuple[float, ...]:
    """X,Y[,YAW]: two or three finite numbers (``--start``, ``--goal``)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y[,YAW], got {text!r}") from None
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y[,YAW] with finite numbers, got {text!r}")
    return values


def footprint_polygon(text: str) -> tuple[tuple[float, float], ...]:
    """``--footprint``: Nav2's ``"[[x, y], [x, y], ...]"``, at least 3 finite points (m)."""
    import json

    from ..maps.map_server import MapError
    from ..maps.swept import check_polygon
    try:
        return check_polygon(json.loads(text))
    except (ValueError, MapError) as exc:
        message = str(exc) if isinstance(exc, MapError) else "not of the form [[x, y], ...]"
        raise argparse.ArgumentTypeError(f"{text!r}: {message}") from None


#: Options that take X,Y[,YAW] values, which often start with a minus sign.
POSE_FLAGS = ("--start", "--goal")


def join_negative_values(argv: list[str], flags: tuple[str, ...] = POSE_FLAGS) -> list[str]:
    """``--start -3.5,2.1`` as ``--start=-3.5,2.1``: argparse takes a value that starts
    with ``-`` and is not a plain number for an option (most map_server maps have a
    negative origin)."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg in flags and i + 1 < len(argv) and argv[i + 1].startswith("-") \
                and _looks_numeric(argv[i + 1]):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


def _looks_numeric(text: str) -> bool:
    """``-3.5,2.1`` or ``-.5,1``: a minus sign before a number, not an option name."""
    return len(text) > 1 and (text[1].isdigit() or text[1] == ".")
