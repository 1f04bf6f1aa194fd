"""The closed sets a parameter chooses from: backends, iteration policies, devices, map types."""

from __future__ import annotations

from enum import Enum


class _Choice(str, Enum):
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
    COMPILED = "aer-compiled"         #: the oracle circuit run bit by bit, Grover exact
    IDEAL = "ideal"                   #: exact Grover statistics of the enumerated marked set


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


__all__ = ["BackendName", "Device", "IterationPolicy", "MapType"]
