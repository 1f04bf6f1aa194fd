"""Trajectories: a code sequence followed step by step from the start.

This walks the primitives themselves (not the tables), so it doubles as the
classical check of every measured sequence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Configuration, Lattice, MotionPrimitive, PrimitiveSet


@dataclass(frozen=True)
class Trajectory:
    """A decoded, valid trajectory.

    Attributes
    ----------
    codes : tuple of int
        Non-null primitive codes, in order.
    primitives : tuple of MotionPrimitive
    configurations : tuple of Configuration
        Start, then the configuration after each non-null primitive.
    cost : float
    """

    codes: tuple[int, ...]
    primitives: tuple[MotionPrimitive, ...]
    configurations: tuple[Configuration, ...]
    cost: float

    @property
    def num_primitives(self) -> int:
        return len(self.codes)

    def as_lists(self, class_names=None) -> list[list]:
        """Configurations as ``[x, y, class]`` lists (for JSON); the class as its
        name when ``class_names`` is given (None entries for class-less lattices)."""
        return configuration_lists(self.configurations, class_names)


def configuration_lists(configurations, class_names=None) -> list[list]:
    """``[x, y, class]`` per configuration, with the class name where names are given."""
    if class_names is None:
        return [[c.x, c.y, c.c] for c in configurations]
    return [[c.x, c.y, class_names[c.c]] for c in configurations]


def follow(lattice: Lattice, primitives: PrimitiveSet, occupied: np.ndarray,
           start: Configuration, codes) -> Trajectory | None:
    """Apply codes from ``start``; None when any step is invalid.

    A step is invalid when its code is unused for the current class, or when
    the primitive leaves the lattice or sweeps an occupied cell.
    """
    conf = start
    kept_codes, prims, confs, cost = [], [], [start], 0.0
    for code in codes:
        code = int(code)
        prim = primitives.primitive(conf.c, code)
        if prim is None:
            return None
        if code == 0:
            continue
        for cx, cy in prim.cells:
            x, y = conf.x + cx, conf.y + cy
            if not lattice.contains(x, y) or occupied[y, x]:
                return None
        nx, ny = conf.x + prim.dx, conf.y + prim.dy
        if not lattice.contains(nx, ny):
            return None
        conf = Configuration(nx, ny, prim.end_class)
        kept_codes.append(code)
        prims.append(prim)
        confs.append(conf)
        cost += prim.cost
    return Trajectory(tuple(kept_codes), tuple(prims), tuple(confs), cost)
