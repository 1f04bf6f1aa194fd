"""Car-like motion primitives: the kinematic single-track (KS) model of CommonRoad with the
published vehicle parameters, and the road-aligned primitive set built from it.

May import: nothing

- :mod:`.ks`          KS parameters and integration (RK4 at fixed inputs per dt)
- :mod:`.primitives`  the road-aligned primitive set (station, lateral offset, speed class),
                      generated from the KS model and cached as JSON files
"""

from .ks import KSParameters, VehicleType, integrate_ks
from .primitives import (
    MoveKind,
    RoadLatticeSpec,
    RoadPrimitive,
    RoadPrimitiveSet,
    generate_primitives,
    load_primitives,
    save_primitives,
)

__all__ = ["KSParameters", "MoveKind", "RoadLatticeSpec", "RoadPrimitive", "RoadPrimitiveSet",
           "VehicleType", "generate_primitives", "integrate_ks", "load_primitives",
           "save_primitives"]
