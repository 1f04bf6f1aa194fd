"""Offline fake IBM devices (``qiskit_ibm_runtime.fake_provider``): lookup by name.

Nothing here touches the network: the fake backends carry a snapshot of a
device's coupling map, basis gates and calibration (gate errors, T1/T2,
readout), from which Aer builds a noise model. Names are the provider's
(``fake_torino``); ``torino`` is accepted too.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

from .errors import NoiseSpecError

#: Shown first when a name is unknown: current 127-qubit Eagle and 133/156-qubit Heron devices.
SUGGESTED = ("fake_sherbrooke", "fake_brisbane", "fake_torino", "fake_fez", "fake_marrakesh")


@lru_cache(maxsize=1)
def _provider():
    try:
        from qiskit_ibm_runtime.fake_provider import FakeProviderForBackendV2
    except ImportError:
        raise NoiseSpecError("device noise needs qiskit-ibm-runtime (offline fake devices): "
                             "pip install 'qlattice_planner[noise]'") from None
    with warnings.catch_warnings():  # e.g. "properties of fake_nighthawk are not typical"
        warnings.simplefilter("ignore")
        return FakeProviderForBackendV2()


@lru_cache(maxsize=1)
def device_names() -> tuple[str, ...]:
    """Every fake device name, sorted."""
    return tuple(sorted(b.name for b in _provider().backends()))


def canonical_device_name(name: str) -> str:
    """``torino`` or ``fake_torino`` -> ``fake_torino``; NoiseSpecError (one line, with a few
    valid names) when there is no such fake device."""
    names = device_names()
    key = name.strip().lower()
    for candidate in (key, f"fake_{key}"):
        if candidate in names:
            return candidate
    shown = [n for n in SUGGESTED if n in names] + [n for n in names if n not in SUGGESTED][:3]
    raise NoiseSpecError(f"unknown device {name!r}: the offline fake devices include "
                         f"{', '.join(shown)} ({len(names)} in all, "
                         "qiskit_ibm_runtime.fake_provider)")


def fake_backend(name: str):
    """The fake BackendV2 of that name (the provider's one instance; treat it as read-only)."""
    canonical = canonical_device_name(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _provider().backend(canonical)


def two_qubit_gate_names(backend) -> tuple[str, ...]:
    """Names of the device's native two-qubit gates (``ecr``, ``cz``, ``cx``, ...)."""
    target = backend.target
    return tuple(sorted(name for name in target.operation_names
                        if getattr(target.operation_from_name(name), "num_qubits", 0) == 2))
