"""Trajectories: a code sequence followed step by step from the start.

This walks the primitives themselves (not the tables), so it doubles as the
classical check of every measured sequence.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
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
    step_codes : tuple of int
        The code of every time step, nulls (waits) included, where the timing
        matters (a scenario with moving obstacles: a null's position changes
        when the vehicle is where); empty otherwise, since without moving
        obstacles sequences that differ only in a null's position are one
        trajectory.
    """

    codes: tuple[int, ...]
    primitives: tuple[MotionPrimitive, ...]
    configurations: tuple[Configuration, ...]
    cost: float
    step_codes: tuple[int, ...] = ()

    @property
    def num_primitives(self) -> int:
        return len(self.codes)

    @property
    def identity(self) -> tuple[int, ...]:
        """What tells two trajectories apart: the timed codes where timing matters
        (``step_codes``), else the non-null codes."""
        return self.step_codes or self.codes

    @property
    def arrival_steps(self) -> tuple[int, ...]:
        """The step boundary at which each configuration is reached: 0 for the start,
        then the boundary after each non-null primitive (consecutive without
        ``step_codes``). Times are these times the scenario's ``step_duration_s``."""
        if not self.step_codes:
            return tuple(range(len(self.configurations)))
        return (0,) + tuple(k + 1 for k, code in enumerate(self.step_codes) if code != 0)

    def as_lists(self, class_names: Sequence[str | None] | None = None
                 ) -> list[list[int | str | None]]:
        """Configurations as ``[x, y, class]`` lists (for JSON); the class as its
        name when ``class_names`` is given (None entries for class-less lattices)."""
        return configuration_lists(self.configurations, class_names)


def configuration_lists(configurations: Iterable[Configuration],
                        class_names: Sequence[str | None] | None = None
                        ) -> list[list[int | str | None]]:
    """``[x, y, class]`` per configuration, with the class name where names are given."""
    if class_names is None:
        return [[c.x, c.y, c.c] for c in configurations]
    return [[c.x, c.y, class_names[c.c]] for c in configurations]


def follow(lattice: Lattice, primitives: PrimitiveSet, occupied: np.ndarray,
           start: Configuration, codes: Iterable[int]) -> Trajectory | None:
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
