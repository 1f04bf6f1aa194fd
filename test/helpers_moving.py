"""Independent spatiotemporal reference for the moving-obstacle tests (issue 17).

Nothing here uses the project's obstacle model, tables, ``follow`` or enumeration:
occupancy comes straight from the scenario contract ("Semantics" of issue 17), with
exact rational arithmetic for the straight-line cells, and sequences are walked
step by step with ``itertools``:

- during step k an obstacle occupies its cells at boundaries k and k+1 and, for the
  velocity form, per cell the offsets floor(v*j/n + 1/2), j = 1..n-1, n = max(|vx|, |vy|);
  a schedule's last entry holds afterwards; cells outside the lattice occupy nothing;
- during step k the vehicle occupies its cell at boundary k and the swept cells of
  its primitive (the null primitive: its cell);
- a sequence is valid when every step is valid on the static lattice (helpers_lattice)
  and meets no occupied cell of that step, and it ends in a goal.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import yaml
from helpers_lattice import (
    Spec,
    bits_per_step,
    is_goal,
    naive_solutions,
    naive_step,
    prim_cells,
    scenario_dict,
)
from hypothesis import strategies as st

Cell = tuple[int, int]


@dataclass
class ObstacleSpec:
    """One moving obstacle as written in a scenario file."""

    cells: list[Cell] | None = None          # velocity form: cells at boundary 0
    velocity: Cell | None = None
    schedule: list[list[Cell]] | None = None  # schedule form
    name: str | None = None

    def entry(self) -> dict:
        """Its ``moving_obstacles`` entry."""
        out: dict = {} if self.name is None else {"name": self.name}
        if self.schedule is not None:
            out["schedule"] = [[[x, y] for x, y in cells] for cells in self.schedule]
        else:
            out["cells"] = [[x, y] for x, y in self.cells]
            out["velocity"] = list(self.velocity)
        return out


def at_boundary(o: ObstacleSpec, b: int) -> set[Cell]:
    """Its cells at step boundary b."""
    if o.schedule is not None:
        return set(o.schedule[min(b, len(o.schedule) - 1)])
    vx, vy = o.velocity
    return {(x + b * vx, y + b * vy) for x, y in o.cells}


def line_offsets(vx: int, vy: int) -> list[Cell]:
    """Offsets floor(v*j/n + 1/2), j = 1..n-1, exactly."""
    n = max(abs(vx), abs(vy))
    half = Fraction(1, 2)
    return [(math.floor(Fraction(vx * j, n) + half), math.floor(Fraction(vy * j, n) + half))
            for j in range(1, n)]


def occupied_during(o: ObstacleSpec, k: int) -> set[Cell]:
    """Every cell (inside the lattice or not) the obstacle occupies during step k."""
    cells = at_boundary(o, k) | at_boundary(o, k + 1)
    if o.schedule is None:
        offsets = line_offsets(*o.velocity)
        cells |= {(x + ox, y + oy) for x, y in at_boundary(o, k) for ox, oy in offsets}
    return cells


def vehicle_cells(spec: Spec, conf, code: int) -> set[Cell]:
    """What the vehicle occupies during a step that starts at ``conf`` with ``code``."""
    x, y, c = conf
    if code == 0:
        return {(x, y)}
    p = spec.prims[c][code - 1]
    return {(x, y), (x + p.dx, y + p.dy)} | {(x + a, y + b) for a, b in prim_cells(p)}


def naive_timed_walk(spec: Spec, obstacles: list[ObstacleSpec], codes):
    """(configurations at every boundary, cost) or None when some step is invalid."""
    conf, cost, confs = spec.start, 0.0, [spec.start]
    for k, code in enumerate(codes):
        step = naive_step(spec, conf, int(code))
        if step is None:
            return None
        busy = set().union(*(occupied_during(o, k) for o in obstacles)) if obstacles else set()
        if vehicle_cells(spec, conf, int(code)) & busy:
            return None
        conf, c = step
        confs.append(conf)
        cost += c
    return confs, cost


def naive_timed_solutions(spec: Spec, obstacles: list[ObstacleSpec]) -> dict[tuple, float]:
    """Every valid goal-reaching sequence of ``depth`` codes -> its cost."""
    m = bits_per_step(spec)
    out = {}
    for codes in itertools.product(range(1 << m), repeat=spec.depth):
        walk = naive_timed_walk(spec, obstacles, codes)
        if walk is not None and is_goal(spec, walk[0][-1]):
            out[codes] = walk[1]
    return out


def start_blocked(spec: Spec, obstacles: list[ObstacleSpec]) -> bool:
    """A moving obstacle sits on the start cell at boundary 0."""
    return any((spec.start[0], spec.start[1]) in at_boundary(o, 0) for o in obstacles)


def write_moving_scenario(spec: Spec, obstacles: list[ObstacleSpec], directory: Path,
                          step_duration_s: float | None = None,
                          name: str = "moving") -> Path:
    """The spec with its moving obstacles as a scenario file."""
    data = scenario_dict(spec)
    data["moving_obstacles"] = [o.entry() for o in obstacles]
    if step_duration_s is not None:
        data["step_duration_s"] = step_duration_s
    path = Path(directory) / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def load_moving_case(case: tuple[Spec, list[ObstacleSpec]], tmp_path_factory):
    """A :func:`moving_cases` draw as ``(spec, obstacles, scenario)``: the scenario loaded by
    the package from the file :func:`write_moving_scenario` writes (the package is imported
    here only, so the brute force above stays independent of it)."""
    from qlattice_planner.scenario import load_scenario
    spec, obstacles = case
    path = write_moving_scenario(spec, obstacles, tmp_path_factory.mktemp("moving"))
    return spec, obstacles, load_scenario(path)


# ---------------------------------------------------------------- strategies

@st.composite
def obstacle_specs(draw, width: int, height: int, depth: int) -> ObstacleSpec:
    """Either form; a cell lies on the lattice two times in three, else up to two cells
    outside it (entering, leaving)."""
    inside = st.tuples(st.integers(0, width - 1), st.integers(0, height - 1))
    cell = inside | inside | st.tuples(st.integers(-2, width + 1), st.integers(-2, height + 1))
    if draw(st.booleans()):
        cells = draw(st.lists(cell, min_size=1, max_size=3))
        velocity = draw(st.tuples(st.integers(-3, 3), st.integers(-3, 3)))
        return ObstacleSpec(cells=cells, velocity=velocity)
    schedule = draw(st.lists(st.lists(cell, min_size=draw(st.integers(0, 1)), max_size=3),
                             min_size=1, max_size=depth + 2))
    return ObstacleSpec(schedule=schedule)


@st.composite
def crossing_specs(draw, spec: Spec) -> list[ObstacleSpec]:
    """An obstacle that is near a static solution's route when the vehicle is: at some
    boundary k it sits within a cell of where that solution is at boundary k (none when
    the problem has no solution)."""
    solutions = sorted(naive_solutions(spec))
    if not solutions:
        return []
    codes = draw(st.sampled_from(solutions))
    conf, where = spec.start, [spec.start]
    for code in codes:
        conf = naive_step(spec, conf, code)[0]
        where.append(conf)
    k = draw(st.integers(0, spec.depth))
    x = where[k][0] + draw(st.integers(-1, 1))
    y = where[k][1] + draw(st.integers(-1, 1))
    vx, vy = draw(st.tuples(st.integers(-2, 2), st.integers(-2, 2)))
    if draw(st.booleans()):
        return [ObstacleSpec(cells=[(x - k * vx, y - k * vy)], velocity=(vx, vy))]
    return [ObstacleSpec(schedule=[[(x + (b - k) * vx, y + (b - k) * vy)]
                                   for b in range(spec.depth + 1)])]


@st.composite
def moving_cases(draw, lattice_strategy) -> tuple[Spec, list[ObstacleSpec]]:
    """A random lattice problem with 1..4 random moving obstacles (one of them, half the
    time, crossing a static solution's route), the start free at boundary 0."""
    spec = draw(lattice_strategy)
    obstacles = draw(st.lists(obstacle_specs(spec.width, spec.height, spec.depth),
                              min_size=1, max_size=3))
    if draw(st.booleans()):
        obstacles += draw(crossing_specs(spec))
    here = (spec.start[0], spec.start[1])
    return spec, [o for o in obstacles if here not in at_boundary(o, 0)]
