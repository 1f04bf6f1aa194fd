"""Noise models as the user writes them: ``--noise`` terms and the ``noise_model`` parameter.

A noise model is one or more terms, separated by ``;`` or spaces (the CLI's
``--noise`` may also be repeated):

- ``depolarizing:P1,P2``: Qiskit's ``depolarizing_error(P1, 1)`` after every
  one-qubit gate and ``depolarizing_error(P2, 2)`` after every two-qubit gate of
  the circuit transpiled to ``cx`` + ``u`` (P = 1 is the fully depolarizing channel);
- ``readout:P``: every measured bit flips with probability P;
- ``device:NAME``: an offline fake IBM device of ``qiskit-ibm-runtime``: its
  coupling map, basis gates and noise model (readout included). It brings its
  own noise, so it is not combined with the other two terms.

``""`` or ``none`` is no noise. Every bad term is refused with one line that
names it (:class:`NoiseSpecError`, a ValueError).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import ClassVar

from ..results import json_meta
from .devices import canonical_device_name
from .errors import NoiseSpecError

#: One-qubit error as a share of the two-qubit error on a noise sweep's P2 grid (typical of
#: superconducting devices, whose one-qubit gates err about ten times less).
DEFAULT_P1_RATIO = 0.1

#: What the terms look like, for error messages.
SYNTAX = "depolarizing:P1,P2, readout:P or device:NAME"


@dataclass(frozen=True)
class NoiseSpec:
    """One noise model.

    Attributes
    ----------
    p1, p2 : float
        Depolarizing parameters of one- and two-qubit gates (0..1).
    readout : float
        Flip probability of every measured bit (0..1).
    device : str or None
        Name of a fake device of ``qiskit_ibm_runtime.fake_provider`` (e.g.
        ``fake_torino``); its own noise model replaces the three numbers (left out of
        its JSON object, which is ``model``, the canonical text, and the numbers or the
        device).
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {"model": "text"}

    p1: float = field(default=0.0, metadata=json_meta(omit_when="device"))
    p2: float = field(default=0.0, metadata=json_meta(omit_when="device"))
    readout: float = field(default=0.0, metadata=json_meta(omit_when="device"))
    device: str | None = None

    @property
    def is_zero(self) -> bool:
        """No error anywhere: the noiseless simulation is this model, exactly."""
        return self.device is None and self.p1 == 0.0 and self.p2 == 0.0 and self.readout == 0.0

    @property
    def text(self) -> str:
        """The canonical spelling, accepted by :func:`parse_noise`."""
        if self.device is not None:
            return f"device:{self.device}"
        terms = []
        if self.p1 or self.p2 or not self.readout:
            terms.append(f"depolarizing:{self.p1:.6g},{self.p2:.6g}")
        if self.readout:
            terms.append(f"readout:{self.readout:.6g}")
        return ";".join(terms)

    def with_p2(self, p2: float, p1_ratio: float) -> NoiseSpec:
        """The same readout with two-qubit error ``p2`` and one-qubit error ``p1_ratio * p2``."""
        return replace(self, p1=p1_ratio * p2, p2=p2, device=None)


def _probability(term: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise NoiseSpecError(f"noise term {term!r}: {text!r} is not a number") from None
    if not math.isfinite(value) or not 0.0 <= value <= 1.0:
        raise NoiseSpecError(f"noise term {term!r}: a probability must lie in 0..1, got {text}")
    return value


def _terms(texts: Iterable[str]) -> list[str]:
    out: list[str] = []
    for text in texts:
        out.extend(t for t in text.replace(";", " ").split() if t)
    return out


def parse_noise(texts: str | Iterable[str] | None) -> NoiseSpec | None:
    """Parse noise terms (one string, or several as from repeated ``--noise``).

    Returns None for no noise (``""``, ``none``). Raises NoiseSpecError with one
    line on a malformed term, a probability outside 0..1, a repeated term, a
    device combined with other terms, or an unknown device name.
    """
    if texts is None:
        return None
    terms = _terms([texts] if isinstance(texts, str) else list(texts))
    if not terms or terms == ["none"]:
        return None
    fields: dict = {}
    for term in terms:
        kind, sep, value = term.partition(":")
        kind = kind.lower()
        if not sep or not value:
            raise NoiseSpecError(f"noise term {term!r} is not one of {SYNTAX}")
        if kind in fields or (kind == "depolarizing" and "p1" in fields):
            raise NoiseSpecError(f"noise term {kind!r} is given twice")
        if kind == "depolarizing":
            parts = value.split(",")
            if len(parts) != 2:
                raise NoiseSpecError(f"noise term {term!r}: expected depolarizing:P1,P2 "
                                     "(one- and two-qubit error)")
            fields["p1"], fields["p2"] = (_probability(term, p) for p in parts)
        elif kind == "readout":
            fields["readout"] = _probability(term, value)
        elif kind == "device":
            fields["device"] = canonical_device_name(value)
        else:
            raise NoiseSpecError(f"unknown noise term {term!r}: expected {SYNTAX}")
    if "device" in fields and len(fields) > 1:
        raise NoiseSpecError("device:NAME brings the device's own noise model (readout "
                             "included); do not combine it with depolarizing or readout")
    return NoiseSpec(**fields)


@lru_cache(maxsize=64)
def parse_noise_cached(text: str) -> NoiseSpec | None:
    """:func:`parse_noise` of one string, memoised (configurations parse it often)."""
    return parse_noise(text)
