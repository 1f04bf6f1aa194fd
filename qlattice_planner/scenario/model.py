"""A planning problem on a state lattice: lattice, primitives, C_obs, start, goals, depth."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..lattice import (
    Cell,
    Configuration,
    Lattice,
    LatticeTables,
    PrimitiveSet,
    Trajectory,
    build_tables,
    follow,
    occupancy_grid,
)
from .values import DEFAULT_CLASS


@dataclass(frozen=True)
class Goal:
    """A goal cell; ``c`` None means any class."""

    x: int
    y: int
    c: int | None = None


@dataclass(frozen=True)
class Scenario:
    """Everything the planners need; immutable, tables derived on demand.

    Attributes
    ----------
    lattice : Lattice
    primitives : PrimitiveSet
    start : Configuration
    goals : tuple of Goal
    depth : int
        Number of primitive steps d of a trajectory (nulls allowed).
    occupied : ndarray of bool, shape (height, width)
        C_obs as a grid (``occupied[y, x]``).
    name : str
    terminal_cost : ndarray of float, shape (num_configurations,), or None
        A cost added at the end of a trajectory, per compact configuration index
        of its last configuration (e.g. a cost-to-go h of a receding-horizon
        segment). It enters only cost comparisons: the cost-bounded oracle of
        Grover adaptive search marks a solution when cost + terminal_cost(end)
        is below the bound, and the cheapest measured sequence is the one with
        the least such total (:meth:`total_cost`); +inf: never cheap enough.
        None: zero everywhere.
    """

    lattice: Lattice
    primitives: PrimitiveSet
    start: Configuration
    goals: tuple[Goal, ...]
    depth: int
    occupied: np.ndarray = field(compare=False, repr=False)
    name: str = "scenario"
    terminal_cost: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.terminal_cost is None:
            return
        cost = np.array(self.terminal_cost, dtype=np.float64, copy=True)
        if cost.shape != (self.lattice.num_configurations,):
            raise ValueError(f"terminal_cost must have one value per configuration "
                             f"({self.lattice.num_configurations}), got shape {cost.shape}")
        if np.isnan(cost).any() or (cost == -np.inf).any():
            raise ValueError("terminal_cost must hold numbers or +inf (never accepted), "
                             "not NaN or -inf")
        cost.setflags(write=False)
        object.__setattr__(self, "terminal_cost", cost)

    @staticmethod
    def from_obstacles(lattice: Lattice, primitives: PrimitiveSet, start: Configuration,
                       goals, depth: int, obstacles=(), name: str = "scenario") -> Scenario:
        return Scenario(lattice, primitives, start, tuple(goals), depth,
                        occupancy_grid(lattice, obstacles), name)

    @cached_property
    def tables(self) -> LatticeTables:
        return build_tables(self.lattice, self.primitives, self.occupied)

    def use_tables(self, tables: LatticeTables) -> Scenario:
        """Adopt prebuilt tables of the same lattice, primitives and C_obs (e.g. built
        once per map by the node) instead of building them again."""
        expected = (self.primitives.num_codes, self.lattice.num_configurations)
        if tables.valid.shape != expected:
            raise ValueError(f"tables of shape {tables.valid.shape} do not fit {expected}")
        self.__dict__["tables"] = tables
        return self

    @property
    def obstacles(self) -> list[Cell]:
        ys, xs = np.nonzero(self.occupied)
        return [(int(x), int(y)) for x, y in zip(xs, ys)]

    @property
    def start_index(self) -> int:
        return self.lattice.index(self.start)

    @cached_property
    def goal_mask(self) -> np.ndarray:
        """Boolean mask over compact configuration indices."""
        lat = self.lattice
        mask = np.zeros(lat.num_configurations, dtype=bool)
        if not self.goals:
            return mask
        xs = np.array([g.x for g in self.goals], dtype=np.int64)
        ys = np.array([g.y for g in self.goals], dtype=np.int64)
        cs = np.array([-1 if g.c is None else g.c for g in self.goals], dtype=np.int64)
        cell = xs + lat.width * ys
        per_class = lat.width * lat.height
        fixed = cs >= 0
        mask[cell[fixed] + per_class * cs[fixed]] = True
        for c in range(lat.num_classes):  # a goal without a class accepts every class
            mask[cell[~fixed] + per_class * c] = True
        return mask

    @property
    def json_class_names(self) -> tuple:
        """Class of a configuration as written in JSON output: its name, or None
        when the lattice has no classes (mirroring the scenario file)."""
        if self.lattice.classes == (DEFAULT_CLASS,):
            return (None,)
        return self.lattice.classes

    @property
    def bits_per_step(self) -> int:
        return self.primitives.bits_per_step

    @property
    def search_space(self) -> int:
        """Number of primitive-code sequences, 2**(m*d)."""
        return 1 << (self.bits_per_step * self.depth)

    def with_changes(self, **changes) -> Scenario:
        """Copy with some fields replaced (tables are rebuilt lazily)."""
        values = {k: getattr(self, k) for k in
                  ("lattice", "primitives", "start", "goals", "depth", "occupied", "name",
                   "terminal_cost")}
        values.update(changes)
        return Scenario(**values)

    def follow(self, codes) -> Trajectory | None:
        """Decode a code sequence (nulls allowed); None if any step is invalid.

        The cost is read from the scenario's tables once they exist, so that
        traversal costs of adopted tables (a costmap, ``cost_weight``) count
        in every cost comparison, as they do in the cost-bounded oracle.
        """
        traj = follow(self.lattice, self.primitives, self.occupied, self.start, codes)
        tables = self.__dict__.get("tables")
        if traj is None or tables is None:
            return traj
        cost = sum(float(tables.cost[code, self.lattice.index(conf)])
                   for code, conf in zip(traj.codes, traj.configurations[:-1]))
        return replace(traj, cost=cost)

    def terminal(self, config: Configuration) -> float:
        """The terminal cost of ending in ``config`` (0 without ``terminal_cost``)."""
        if self.terminal_cost is None:
            return 0.0
        return float(self.terminal_cost[self.lattice.index(config)])

    def total_cost(self, trajectory: Trajectory) -> float:
        """Cost of a trajectory plus the terminal cost of its last configuration: what the
        cost-bounded oracle compares with its bound."""
        return trajectory.cost + self.terminal(trajectory.configurations[-1])

    def is_solution(self, codes) -> bool:
        """Valid and ends in a goal: the classical check of a measured sequence."""
        traj = self.follow(codes)
        return traj is not None and bool(self.goal_mask[self.lattice.index(traj.configurations[-1])])
