"""A planning problem on a state lattice: lattice, primitives, C_obs, moving obstacles,
start, goals, depth."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..lattice import (
    Cell,
    Configuration,
    Lattice,
    LatticeTables,
    MovingObstacle,
    PrimitiveSet,
    StepTables,
    Trajectory,
    build_step_tables,
    build_tables,
    follow,
    occupancy_during,
    occupancy_grid,
)
from .values import DEFAULT_CLASS

#: Duration of one time step when a scenario gives none (seconds).
DEFAULT_STEP_DURATION_S = 1.0
#: Sequences whose :meth:`Scenario.follow` answer one scenario keeps.
FOLLOW_MEMO_SIZE = 4096


#: The fields that step tables are built from: a copy that changes one drops adopted ones.
STEP_TABLE_INPUTS = frozenset({"lattice", "primitives", "occupied", "depth", "moving_obstacles",
                               "prebuilt_tables"})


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
    moving_obstacles : tuple of MovingObstacle
        Obstacles that move, known at every step boundary (:mod:`qlattice_planner.lattice.moving`).
        With any, the validity of a move depends on the time step: read
        :meth:`step_tables` (V_k) instead of :attr:`tables`.
    step_duration_s : float
        Duration of one time step: every primitive, the null one included, takes one step.
    prebuilt_tables : LatticeTables or None
        Static tables of the same lattice, primitives and C_obs built elsewhere (e.g. once
        per map, with a costmap's traversal costs) that :attr:`static_tables` adopts
        instead of building them (:meth:`use_tables`); None: built from the fields.
    prebuilt_step_tables : StepTables or None
        V_k of the steps 0..d-1 built elsewhere over the static tables (e.g. traffic tested
        on the obstacles' real shapes: :meth:`use_step_tables`); None: built from the
        moving obstacles.
    """

    lattice: Lattice
    primitives: PrimitiveSet
    start: Configuration
    goals: tuple[Goal, ...]
    depth: int
    occupied: np.ndarray = field(compare=False, repr=False)
    name: str = "scenario"
    terminal_cost: np.ndarray | None = field(default=None, compare=False, repr=False)
    moving_obstacles: tuple[MovingObstacle, ...] = ()
    step_duration_s: float = DEFAULT_STEP_DURATION_S
    prebuilt_tables: LatticeTables | None = field(default=None, compare=False, repr=False)
    prebuilt_step_tables: StepTables | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "moving_obstacles", tuple(self.moving_obstacles))
        expected = (self.primitives.num_codes, self.lattice.num_configurations)
        if self.prebuilt_tables is not None and self.prebuilt_tables.valid.shape != expected:
            raise ValueError(f"tables of shape {self.prebuilt_tables.valid.shape} do not fit "
                             f"{expected}")
        steps = self.prebuilt_step_tables
        if steps is not None and steps.valid.shape != (self.depth, *expected):
            raise ValueError(f"step tables of shape {steps.valid.shape} do not fit "
                             f"{(self.depth, *expected)}")
        if not (isinstance(self.step_duration_s, (int, float))
                and math.isfinite(self.step_duration_s) and self.step_duration_s > 0):
            raise ValueError(f"step_duration_s must be a finite number > 0, got "
                             f"{self.step_duration_s!r}")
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
                       goals: Iterable[Goal], depth: int, obstacles: Iterable[Cell] = (),
                       name: str = "scenario",
                       moving_obstacles: Iterable[MovingObstacle] = (),
                       step_duration_s: float = DEFAULT_STEP_DURATION_S) -> Scenario:
        return Scenario(lattice, primitives, start, tuple(goals), depth,
                        occupancy_grid(lattice, obstacles), name,
                        moving_obstacles=tuple(moving_obstacles), step_duration_s=step_duration_s)

    @cached_property
    def static_tables(self) -> LatticeTables:
        """V on the static C_obs, P and cost: :attr:`prebuilt_tables`, or built once."""
        if self.prebuilt_tables is not None:
            return self.prebuilt_tables
        return build_tables(self.lattice, self.primitives, self.occupied)

    @property
    def tables(self) -> LatticeTables:
        """The V/P/cost tables when V is the same in every step (no moving obstacle touches
        the lattice). When V depends on the step there is no one V: ValueError naming
        :meth:`step_tables`, so that no caller silently plans on the static V."""
        if self.time_tables.time_dependent:
            raise ValueError(f"scenario {self.name!r}: V depends on the time step (moving "
                             "obstacles); read Scenario.step_tables(k)")
        return self.static_tables

    def use_tables(self, tables: LatticeTables) -> Scenario:
        """A copy that adopts prebuilt static tables of the same lattice, primitives and
        C_obs (e.g. built once per map by the node) instead of building them again; the
        step tables of moving obstacles build on them. This scenario is left as it is."""
        return self.with_changes(prebuilt_tables=tables)

    def use_step_tables(self, steps: StepTables) -> Scenario:
        """A copy that adopts V_k of the steps 0..d-1 built by the caller over the static
        tables (e.g. a road lattice whose traffic test runs on the obstacles' real shapes at
        their own time steps, not on cells). :meth:`follow`, the enumeration and the oracle
        then read them, nulls included, as they read the tables of moving obstacles. This
        scenario is left as it is."""
        return self.with_changes(prebuilt_step_tables=steps)

    def moving_occupancy(self, num_steps: int) -> np.ndarray:
        """``occupied[k, y, x]``: a moving obstacle occupies (x, y) during step k < num_steps."""
        return occupancy_during(self.lattice, self.moving_obstacles, num_steps)

    @cached_property
    def time_tables(self) -> StepTables:
        """V_k for the steps 0..d-1 of the trajectory (:mod:`qlattice_planner.lattice.spacetime`):
        :attr:`prebuilt_step_tables`, or built once."""
        if self.prebuilt_step_tables is not None:
            return self.prebuilt_step_tables
        return build_step_tables(self.lattice, self.primitives, self.static_tables,
                                 self.moving_occupancy(self.depth))

    def time_tables_over(self, num_steps: int) -> StepTables:
        """V_k for steps 0..num_steps-1 (:attr:`time_tables` for the depth; another horizon,
        e.g. for A*, is built each time)."""
        if num_steps == self.depth:
            return self.time_tables
        if self.prebuilt_step_tables is not None:
            raise ValueError(f"scenario {self.name!r}: adopted step tables cover {self.depth} "
                             f"steps, not {num_steps}")
        return build_step_tables(self.lattice, self.primitives, self.static_tables,
                                 self.moving_occupancy(num_steps))

    def step_tables(self, step: int) -> LatticeTables:
        """The tables of time step ``step`` (0..d-1): V_k (validity during step k, moving
        obstacles included) with the static P and cost. Without moving obstacles every step
        gets the static tables themselves. The one source of validity with time for
        follow, the enumeration, A* and the oracle."""
        return self.time_tables.at(step)

    def start_occupied_by(self) -> list[str]:
        """Names of the moving obstacles on the start cell at step boundary 0 (the request
        is then START_OCCUPIED)."""
        here = (self.start.x, self.start.y)
        return [o.name for o in self.moving_obstacles if here in o.cells_at(0)]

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
    def json_class_names(self) -> tuple[str | None, ...]:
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

    def with_changes(self, **changes: Any) -> Scenario:
        """Copy with some fields replaced (tables are rebuilt lazily). Adopted step tables
        stay only while nothing they were built from changes."""
        values = {k: getattr(self, k) for k in
                  ("lattice", "primitives", "start", "goals", "depth", "occupied", "name",
                   "terminal_cost", "moving_obstacles", "step_duration_s", "prebuilt_tables",
                   "prebuilt_step_tables")}
        if STEP_TABLE_INPUTS.intersection(changes):
            values["prebuilt_step_tables"] = None
        values.update(changes)
        return Scenario(**values)

    @cached_property
    def _followed(self) -> dict[tuple[int, ...], Trajectory | None]:
        """:meth:`follow`'s answers so far (at most :data:`FOLLOW_MEMO_SIZE`)."""
        return {}

    def follow(self, codes: Iterable[int]) -> Trajectory | None:
        """Decode a code sequence (nulls allowed); None if any step is invalid.

        The primitives are walked on the static C_obs; with moving obstacles every
        step k (nulls included) must also be valid in V_k of :meth:`step_tables`,
        and the trajectory keeps its timing (``step_codes``). The cost is always that
        of :attr:`static_tables` (:meth:`sequence_cost`), so that traversal costs of
        adopted tables (a costmap, ``cost_weight``) count in every cost comparison, as
        they do in the cost-bounded oracle, whatever was built before.

        A scenario is immutable, so the answer for a sequence is kept and returned again
        (the classical check of a Grover search follows the same measured sequences in
        attempt after attempt; the trajectory is immutable too).
        """
        key = tuple(int(c) for c in codes)
        memo = self._followed
        if key in memo:
            return memo[key]
        traj = self._follow(list(key))
        if len(memo) < FOLLOW_MEMO_SIZE:
            memo[key] = traj
        return traj

    def _follow(self, codes: list[int]) -> Trajectory | None:
        """:meth:`follow` without its memo."""
        traj = follow(self.lattice, self.primitives, self.occupied, self.start, codes)
        if traj is not None and (self.moving_obstacles or self.prebuilt_step_tables is not None):
            if not self._valid_in_time(codes):
                return None
            traj = replace(traj, step_codes=tuple(codes))
        if traj is None:
            return None
        return replace(traj, cost=self.sequence_cost(traj.codes, traj.configurations))

    def sequence_cost(self, codes: Sequence[int], configurations: Sequence[Configuration],
                      steps: int | None = None) -> float:
        """The cost of the first ``steps`` (all) moves: the sum of the static tables' cost of
        each code at the configuration it starts from, in order. The one place a
        trajectory's cost is computed (:meth:`follow`, prefixes of it)."""
        cost = self.static_tables.cost
        n = len(codes) if steps is None else steps
        return float(sum(float(cost[code, self.lattice.index(conf)])
                         for code, conf in zip(codes[:n], configurations[:n])))

    def _valid_in_time(self, codes: list[int]) -> bool:
        """Every step k valid in V_k (the walk on the static C_obs succeeded already)."""
        tables = (self.time_tables if len(codes) <= self.depth
                  else self.time_tables_over(len(codes)))
        state = self.start_index
        for k, code in enumerate(codes):
            if not tables.valid[k, code, state]:
                return False
            state = int(tables.static.next[code, state])
        return True

    def terminal(self, config: Configuration) -> float:
        """The terminal cost of ending in ``config`` (0 without ``terminal_cost``)."""
        if self.terminal_cost is None:
            return 0.0
        return float(self.terminal_cost[self.lattice.index(config)])

    def total_cost(self, trajectory: Trajectory) -> float:
        """Cost of a trajectory plus the terminal cost of its last configuration: what the
        cost-bounded oracle compares with its bound."""
        return trajectory.cost + self.terminal(trajectory.configurations[-1])

    def is_solution(self, codes: Iterable[int]) -> bool:
        """Valid and ends in a goal: the classical check of a measured sequence."""
        traj = self.follow(codes)
        return traj is not None and bool(self.goal_mask[self.lattice.index(traj.configurations[-1])])
