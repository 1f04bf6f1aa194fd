"""The closed sets a parameter chooses from: backends, iteration policies, devices, map types."""

from __future__ import annotations

import warnings
from enum import Enum


class _Choice(str, Enum):
    """A closed set of strings: a member is its value, as text, in JSON and as a dict key
    (``hash`` of the value, so a table keyed by the strings finds the member too)."""

    _value_: str   # every member's value is its text (so mypy types ``value`` as str)

    __hash__ = str.__hash__

    def __str__(self) -> str:
        return self.value

    @classmethod
    def values(cls) -> tuple[str, ...]:
        return tuple(m.value for m in cls)


class BackendName(_Choice):
    """Simulation backends by registry name; ``auto`` picks one of the others per problem."""

    AUTO = "auto"
    STATEVECTOR = "aer-statevector"   #: every gate on Aer's statevector (CPU or GPU)
    MPS = "aer-mps"                   #: every gate on Aer's matrix product state
    EMULATED_ORACLE = "emulated-oracle"  #: the oracle circuit run bit by bit, Grover exact
    IDEAL = "ideal"                   #: exact Grover statistics of the enumerated marked set


#: Old backend names, still accepted (with :class:`DeprecatedNameWarning`): old -> new.
DEPRECATED_BACKENDS = {"aer-compiled": BackendName.EMULATED_ORACLE.value}


class DeprecatedNameWarning(FutureWarning):
    """A deprecated name was given and its new name used.

    A :class:`FutureWarning`, so that it is shown to the users of the command line and
    of the node (Python hides DeprecationWarning outside ``__main__``).
    """


def canonical_backend(name: str) -> str:
    """The backend name to use for ``name``: itself, or the new name of a deprecated one
    (with a :class:`DeprecatedNameWarning`)."""
    new = DEPRECATED_BACKENDS.get(name)
    if new is None:
        return name
    warnings.warn(f"backend {name!r} is deprecated (it runs no Aer: the oracle circuit is "
                  f"emulated); use {new!r}", DeprecatedNameWarning, stacklevel=3)
    return new


class IterationPolicy(_Choice):
    """How many Grover iterations each attempt uses."""

    FIXED = "fixed"        #: the given ``iterations``
    OPTIMAL = "optimal"    #: T = floor(pi / (4 asin(sqrt(M/N)))), M from the classical reference
    BBHT = "bbht"          #: Boyer-Brassard-Hoyer-Tapp, M unknown, lambda = 6/5
    SCHEDULE = "schedule"  #: attempt i uses ``schedule[i]``
    ADAPTIVE = "adaptive"  #: Grover adaptive search: BBHT, then only cheaper trajectories marked
    COUNTING = "counting"  #: quantum counting estimates M, then T from the estimate


class Device(_Choice):
    """Aer device of the statevector backend."""

    CPU = "CPU"
    GPU = "GPU"
    AUTO = "auto"   #: the GPU when the installed Aer has one


class MapType(_Choice):
    """How a map's values are read (``maps.lattice_grid``)."""

    AUTO = "auto"            #: a costmap when the Nav2 values 99 and 1..98 occur, else occupancy
    OCCUPANCY = "occupancy"  #: a map_server map: threshold, inflate by the robot radius
    COSTMAP = "costmap"      #: a Nav2 costmap: inflated already, >= 99 (inscribed) blocks


class ResolutionPolicy(_Choice):
    """What a whole-map plan does when a primitive file was made for another cell size than
    the lattice's."""

    RESCALE = "rescale"   #: keep the cells, scale the metric geometry, and warn
    REFUSE = "refuse"     #: refuse the request (INVALID_PARAMETER)


__all__ = ["DEPRECATED_BACKENDS", "BackendName", "DeprecatedNameWarning", "Device",
           "IterationPolicy", "MapType", "ResolutionPolicy", "canonical_backend"]
