"""Independent reference for the tests: a naive lattice validator and spec builders.

Nothing here uses the project's tables, ``follow`` or enumeration. A *spec*
is a plain description of a planning problem taken straight from the
scenario-file contract (issue 2); the naive functions walk its primitive
definitions step by step:

- code 0 stays put, costs 0 and is always valid;
- code j in 1..n is the j-th primitive listed for the current class; any
  other code is invalid;
- a primitive is valid when every swept cell and the end cell lie inside the
  lattice and are free; swept cells default to the straight-segment formula,
  cost to the Euclidean length.

Builders turn a spec into a scenario file (YAML) or into project objects, and
``lattice_specs`` is a hypothesis strategy of small random specs.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import yaml
from hypothesis import strategies as st

Conf = tuple[int, int, int]


@dataclass
class PrimSpec:
    """One primitive as written in a scenario file (``to`` as a class index)."""

    dx: int
    dy: int
    to: int
    cells: list[tuple[int, int]] | None = None
    cost: float | None = None


@dataclass
class Spec:
    """A planning problem; ``classes`` None means the no-classes file form."""

    width: int
    height: int
    classes: list[str] | None
    prims: list[list[PrimSpec]]          # per start class, code order 1..n
    start: Conf
    goals: list[tuple[int, int, int | None]]
    depth: int
    obstacles: set[tuple[int, int]] = field(default_factory=set)

    @property
    def num_classes(self) -> int:
        return len(self.prims)

    @property
    def class_names(self) -> list[str]:
        return self.classes if self.classes is not None else ["default"]


# ---------------------------------------------------------------- naive model

def expected_cells(dx: int, dy: int) -> list[tuple[int, int]]:
    """Default swept cells by the issue's formula, in exact rational arithmetic."""
    n = max(abs(dx), abs(dy))
    half = Fraction(1, 2)
    return [(math.floor(Fraction(dx * k, n) + half), math.floor(Fraction(dy * k, n) + half))
            for k in range(1, n + 1)]


def prim_cells(p: PrimSpec) -> list[tuple[int, int]]:
    return list(p.cells) if p.cells is not None else expected_cells(p.dx, p.dy)


def prim_cost(p: PrimSpec) -> float:
    return float(p.cost) if p.cost is not None else math.sqrt(p.dx * p.dx + p.dy * p.dy)


def bits_per_step(spec: Spec) -> int:
    """Bits holding codes 0..n_max (at least one)."""
    n_max = max(len(lst) for lst in spec.prims)
    return max(1, n_max.bit_length())


def free(spec: Spec, x: int, y: int) -> bool:
    return 0 <= x < spec.width and 0 <= y < spec.height and (x, y) not in spec.obstacles


def naive_step(spec: Spec, conf: Conf, code: int) -> tuple[Conf, float] | None:
    """One step from ``conf``; None when the code is unused or the move is blocked.

    Meant for configurations on free cells (the only ones a trajectory visits).
    """
    x, y, c = conf
    if code == 0:
        return conf, 0.0
    if not 1 <= code <= len(spec.prims[c]):
        return None
    p = spec.prims[c][code - 1]
    for cx, cy in prim_cells(p):
        if not free(spec, x + cx, y + cy):
            return None
    if not free(spec, x + p.dx, y + p.dy):
        return None
    return (x + p.dx, y + p.dy, p.to), prim_cost(p)


def naive_walk(spec: Spec, codes) -> tuple[list[Conf], float, list[int]] | None:
    """Configurations visited (start + one per non-null code), total cost, non-null codes."""
    conf = spec.start
    confs, cost, kept = [conf], 0.0, []
    for code in codes:
        res = naive_step(spec, conf, int(code))
        if res is None:
            return None
        if code != 0:
            conf, c = res
            confs.append(conf)
            cost += c
            kept.append(int(code))
    return confs, cost, kept


def is_goal(spec: Spec, conf: Conf) -> bool:
    x, y, c = conf
    return any(gx == x and gy == y and (gc is None or gc == c) for gx, gy, gc in spec.goals)


def naive_solutions(spec: Spec) -> dict[tuple[int, ...], float]:
    """Every valid goal-reaching code sequence of length ``depth`` -> its cost (itertools loop)."""
    m = bits_per_step(spec)
    out = {}
    for codes in itertools.product(range(1 << m), repeat=spec.depth):
        walk = naive_walk(spec, codes)
        if walk is not None and is_goal(spec, walk[0][-1]):
            out[codes] = walk[1]
    return out


def pack(codes, m: int) -> int:
    """Sequence index with step 0's code in the lowest bits."""
    index = 0
    for k, code in enumerate(codes):
        index |= int(code) << (m * k)
    return index


# ---------------------------------------------------------------- builders

def _prim_entry(p: PrimSpec, spec: Spec) -> dict:
    entry = {"dx": p.dx, "dy": p.dy}
    if spec.classes is not None:
        entry["to"] = spec.classes[p.to]
    if p.cells is not None:
        entry["cells"] = [[a, b] for a, b in p.cells]
    if p.cost is not None:
        entry["cost"] = p.cost
    return entry


def primitives_value(spec: Spec):
    """The ``primitives`` value of a file: a mapping per class, or a plain list."""
    if spec.classes is None:
        return [_prim_entry(p, spec) for p in spec.prims[0]]
    return {name: [_prim_entry(p, spec) for p in lst]
            for name, lst in zip(spec.classes, spec.prims) if lst}


def scenario_dict(spec: Spec, primitives=None, null_goal_class: bool = False) -> dict:
    """Scenario file contents; ``primitives`` overrides the inline value (e.g. a path)."""
    with_class = spec.classes is not None
    lattice = {"width": spec.width, "height": spec.height}
    if with_class:
        lattice["classes"] = list(spec.classes)
    sx, sy, sc = spec.start
    goals = []
    for gx, gy, gc in spec.goals:
        if gc is not None:
            goals.append([gx, gy, spec.classes[gc]])
        elif with_class and null_goal_class:
            goals.append([gx, gy, None])
        else:
            goals.append([gx, gy])
    return {
        "lattice": lattice,
        "primitives": primitives_value(spec) if primitives is None else primitives,
        "start": [sx, sy, spec.classes[sc]] if with_class else [sx, sy],
        "goals": goals,
        "depth": spec.depth,
        "obstacles": [[x, y] for x, y in sorted(spec.obstacles)],
    }


def write_scenario(spec: Spec, directory: Path, separate_primitives: bool = False,
                   null_goal_class: bool = False, name: str = "scenario") -> Path:
    """Write the spec as a scenario file (primitives inline or in their own file)."""
    directory = Path(directory)
    primitives = None
    if separate_primitives:
        prim_dir = directory / "prims"
        prim_dir.mkdir(exist_ok=True)
        value = primitives_value(spec)
        content = value if spec.classes is None else {"classes": list(spec.classes),
                                                       "primitives": value}
        (prim_dir / f"{name}_primitives.yaml").write_text(yaml.safe_dump(content))
        primitives = f"prims/{name}_primitives.yaml"
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(scenario_dict(spec, primitives, null_goal_class),
                                   sort_keys=False))
    return path


def build_scenario(spec: Spec):
    """The same problem as project objects, via ``Scenario.from_obstacles``."""
    from qlattice_planner.lattice import Configuration, Lattice, PrimitiveSet, make_primitive
    from qlattice_planner.scenario import Goal, Scenario

    names = tuple(spec.class_names)
    lattice = Lattice(spec.width, spec.height, names)
    by_class = tuple(tuple(make_primitive(p.dx, p.dy, c, p.to, p.cells, p.cost) for p in lst)
                     for c, lst in enumerate(spec.prims))
    prims = PrimitiveSet(names, by_class)
    return Scenario.from_obstacles(lattice, prims, Configuration(*spec.start),
                                   [Goal(*g) for g in spec.goals], spec.depth,
                                   sorted(spec.obstacles))


def load_paper_spec(config_dir: Path) -> Spec:
    """The shipped paper scenario, read with plain YAML (not the project's loader)."""
    scen = yaml.safe_load((config_dir / "scenarios" / "paper.yaml").read_text())
    prim_file = (config_dir / "scenarios" / scen["primitives"]).resolve()
    pdata = yaml.safe_load(prim_file.read_text())
    classes = list(scen["lattice"]["classes"])
    prims = [[PrimSpec(e["dx"], e["dy"], classes.index(e["to"]), e.get("cells"), e.get("cost"))
              for e in pdata["primitives"][name]] for name in classes]
    sx, sy, sc = scen["start"]
    goals = [(g[0], g[1], classes.index(g[2]) if len(g) > 2 and g[2] is not None else None)
             for g in scen["goals"]]
    return Spec(scen["lattice"]["width"], scen["lattice"]["height"], classes, prims,
                (sx, sy, classes.index(sc)), goals, scen["depth"],
                {tuple(o) for o in scen.get("obstacles") or []})


# ---------------------------------------------------------------- strategies

CLASS_NAMES = ["low", "high", "mid"]
COSTS = [0, 1, 2, 0.0, 0.25, 0.5, 1.5, 2.5, 4.75]


@st.composite
def prim_specs(draw, start_class: int, num_classes: int) -> PrimSpec:
    dx = draw(st.integers(-2, 2))
    dy = draw(st.integers(-2, 2))
    to = draw(st.integers(0, num_classes - 1))
    # explicit cells (sometimes): any cells of the move's bounding box
    box = st.tuples(st.integers(min(0, dx), max(0, dx)), st.integers(min(0, dy), max(0, dy)))
    cells = draw(st.none() | st.none() | st.lists(box, max_size=3))
    cost = draw(st.none() | st.sampled_from(COSTS))
    if dx == 0 and dy == 0 and to == start_class and not cells and not cost:
        cost = 1.0  # otherwise it would duplicate the implicit null primitive
    return PrimSpec(dx, dy, to, cells, cost)


@st.composite
def lattice_specs(draw, max_depth: int = 3, max_prims: int = 6, max_side: int = 6) -> Spec:
    """Small random problems: 1..max_side cells a side, 1..3 classes, depth 1..max_depth.

    Start and goals are free; about half the cases get a goal where a random valid
    walk ends, so that most cases have solutions.
    """
    width = draw(st.integers(1, max_side))
    height = draw(st.integers(1, max_side))
    n_classes = draw(st.integers(1, 3))
    plain = n_classes == 1 and draw(st.booleans())
    classes = None if plain else CLASS_NAMES[:n_classes]
    prims = [draw(st.lists(prim_specs(c, n_classes), max_size=max_prims,
                           min_size=0 if draw(st.integers(0, 3)) == 0 else 1))
             for c in range(n_classes)]
    if not any(prims):
        prims[0].append(draw(prim_specs(0, n_classes)))
    cell = st.tuples(st.integers(0, width - 1), st.integers(0, height - 1))
    sx, sy = draw(cell)
    start = (sx, sy, 0 if plain else draw(st.integers(0, n_classes - 1)))
    depth = max_depth + 1 - draw(st.integers(1, max_depth))  # leans towards max_depth
    obstacles = draw(st.sets(cell, max_size=width * height // 2)) - {(sx, sy)}
    spec = Spec(width, height, classes, prims, start, [], depth, obstacles)
    goal_class = st.none() if plain else st.none() | st.integers(0, n_classes - 1)
    goals = draw(st.lists(st.tuples(st.integers(0, width - 1), st.integers(0, height - 1),
                                    goal_class), max_size=3))
    if not goals or draw(st.booleans()):
        conf, m = start, bits_per_step(spec)
        for _ in range(depth):
            moves = [code for code in range(1, 1 << m) if naive_step(spec, conf, code)]
            code = draw(st.sampled_from(moves + [0]))
            conf = naive_step(spec, conf, code)[0]
        end_class = None if plain else draw(st.sampled_from([None, conf[2]]))
        goals.append((conf[0], conf[1], end_class))
    spec.goals = draw(st.permutations(goals))
    spec.obstacles -= {(gx, gy) for gx, gy, _ in goals}
    return spec
