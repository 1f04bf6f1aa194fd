"""The closed sets of words a map plan reports: which goal set a segment searched and which
cost-to-go its segments descended."""

from __future__ import annotations

from enum import Enum


class GoalSetKind(str, Enum):
    """The configurations a segment's Grover search marks (see :mod:`.segment`)."""

    GOAL = "goal"          #: the goal region's configurations in the window
    PROGRESS = "progress"  #: ends that lower the cost-to-go by a margin (on route)
    ORIENT = "orient"      #: at a goal cell: classes closer to the goal heading
    HOLD = "hold"          #: among moving obstacles: ends no worse than here (a wait)

    def __str__(self) -> str:
        return self.value


class PotentialKind(str, Enum):
    """The cost-to-go the segments descend (see :mod:`.potential`)."""

    GRID = "grid"          #: the 16-connected grid estimate
    APPROACH = "approach"  #: the exact cost-to-go of a box around the goal (final approach)
    LATTICE = "lattice"    #: the exact lattice cost-to-go of the whole map (fallback)

    def __str__(self) -> str:
        return self.value
