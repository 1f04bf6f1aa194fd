"""The classical lattice A* and the per-grid tables the segments read, against
independent references: the exact lattice Dijkstra, build_tables, enumeration."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.classical import lattice_astar as lattice_astar_module
from qlattice_planner.classical.lattice_astar import LoopEngine, SuccessorTable, lattice_astar
from qlattice_planner.lattice import Configuration, Lattice, build_tables
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, costtogo, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.costtogo import (
    METRIC_ERROR,
    SearchEngine,
    free_space_distance,
    goal_directed_cost_to_go,
    grid_cost_to_go,
    lattice_cost_to_go,
    request_cost_to_go,
)
from qlattice_planner.mapplan.goals import goal_region
from qlattice_planner.mapplan.motions import MoveTable, reach, reach_tables, successor_table
from qlattice_planner.mapplan.segment import make_window
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.maps.model import MapData
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import ErrorCode
from qlattice_planner.scenario import Goal, config_dir, load_primitive_file

DATA = Path(__file__).parent / "data"
NAV2 = config_dir() / "primitives" / "nav2"
DIFF = NAV2 / "5cm_resolution_0.5m_turning_radius_diff.json"
ACKERMANN = NAV2 / "5cm_resolution_0.5m_turning_radius_ackermann.json"


@pytest.fixture(scope="module")
def diff():
    return load_primitive_file(DIFF)


@pytest.fixture(scope="module")
def smoothers():
    data = load_map_yaml(DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml")
    return data, map_to_occupied(data, 0.1, robot_radius_m=0.1)


def random_grid(seed: int, size: int = 36, density: float = 0.15) -> np.ndarray:
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < density
    occ[:, :3] = occ[:, -3:] = False
    return occ


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), heading=st.integers(0, 15), yaw_class=st.integers(0, 15))
def test_astar_cost_is_the_exact_lattice_optimum(diff, seed, heading, yaw_class):
    """Against the exact (x, y, heading) Dijkstra on the reversed move graph: equal with
    the Euclidean heuristic; with the grid cost-to-go heuristic never cheaper than the
    optimum and within the grid's metric error of it."""
    occ = random_grid(seed)
    free = np.argwhere(~occ)
    rng = np.random.default_rng(seed + 1)
    (sy, sx), (gy, gx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
    goals = np.zeros((16,) + occ.shape, dtype=bool)
    goals[yaw_class, gy, gx] = True
    exact = lattice_cost_to_go(MoveTable(occ, diff), goals)[heading, sy, sx]
    start = Configuration(int(sx), int(sy), heading)
    plain = lattice_astar(occ, diff, start, goals)
    assert plain.found == math.isfinite(exact)
    if not plain.found:
        return
    assert plain.cost == pytest.approx(exact, abs=1e-9)
    # the path it returns is valid move by move and costs what it says
    assert sum(p.cost for _, p in plain.steps) == pytest.approx(plain.cost)
    assert plain.end == Configuration(int(gx), int(gy), yaw_class)
    h = grid_cost_to_go(occ, goals.any(axis=0))
    guided = lattice_astar(occ, diff, start, goals, heuristic=h)
    assert exact - 1e-9 <= guided.cost <= exact * METRIC_ERROR[16] + 1e-9


def test_successor_table_is_build_tables_on_every_cell(diff):
    """Every primitive's validity (and weighted cost) at every cell, against the V/P/cost
    tables the oracle is generated from."""
    occ = random_grid(3, size=30, density=0.2)
    cost = np.random.default_rng(4).random(occ.shape)
    table = SuccessorTable(occ, diff, cost, 0.5)
    tabs = build_tables(Lattice(30, 30, diff.classes), diff, occ, cost, 0.5)
    n = 30 * 30
    for c in range(16):
        for y in range(30):
            for x in range(30):
                got = {(table.cell(i), c2, round(w, 9))
                       for i, c2, w, _ in table.successors(table.index(x, y), c)}
                conf = c * n + y * 30 + x
                want = set()
                for code in np.flatnonzero(tabs.valid[1:, conf]) + 1:
                    c2, cell = divmod(int(tabs.next[code, conf]), n)
                    ny, nx = divmod(cell, 30)
                    want.add(((nx, ny), c2, round(float(tabs.cost[code, conf]), 9)))
                assert got == want, (x, y, c)


def test_reach_window_holds_every_valid_sequence(diff, smoothers):
    """The window of a segment (the box its valid sequences sweep, tables filled where
    they pass) marks exactly the sequences of the primitives' full reach box."""
    _, grid = smoothers
    table = successor_table(grid, diff)
    rng = np.random.default_rng(7)
    free = np.argwhere(~grid.occupied)
    for _ in range(6):
        y, x = free[rng.integers(len(free))]
        cur = Configuration(int(x), int(y), int(rng.integers(16)))
        small = make_window(grid, diff, cur, 4, 0.0, table=table)
        full = make_window(grid, diff, cur, 4, 0.0)
        assert small.grid.width <= full.grid.width and small.grid.height <= full.grid.height
        # a goal set of random configurations, in global cells
        goals = [(int(gx), int(gy), int(c)) for gx, gy, c in zip(
            rng.integers(full.offset[0], full.offset[0] + full.grid.width, 400),
            rng.integers(full.offset[1], full.offset[1] + full.grid.height, 400),
            rng.integers(0, 16, 400))]
        marked = []
        for win in (small, full):
            ox, oy = win.offset
            local = tuple(Goal(gx - ox, gy - oy, c) for gx, gy, c in goals
                          if 0 <= gx - ox < win.grid.width and 0 <= gy - oy < win.grid.height)
            scen = win.scenario.with_changes(goals=local).use_tables(win.tables)
            marked.append(enumerate_sequences(scen).marked)
        assert np.array_equal(marked[0], marked[1])
        # the tables equal build_tables wherever a valid prefix can be
        got = reach(table, cur, 4)
        ox, oy = small.offset
        w, h = small.grid.width, small.grid.height
        ref = build_tables(Lattice(w, h, diff.classes), diff, small.grid.occupied)
        confs = np.unique(np.concatenate([xs - ox + w * (ys - oy + h * cs)
                                          for xs, ys, cs, _ in got.moves]))
        mine = reach_tables(table, got, (ox, oy), w, h, diff)
        assert np.array_equal(mine.valid[:, confs], ref.valid[:, confs])
        assert np.array_equal(mine.next[:, confs], ref.next[:, confs])


def test_grid_cost_to_go_16_connected_metric_and_no_corner_cutting():
    free = np.zeros((41, 41), dtype=bool)
    goal = np.zeros_like(free)
    goal[20, 20] = True
    h = grid_cost_to_go(free, goal)
    ys, xs = np.mgrid[0:41, 0:41]
    euclid = np.hypot(xs - 20, ys - 20)
    assert np.all(h >= euclid - 1e-9) and np.all(h <= euclid * METRIC_ERROR[16] + 1e-9)
    assert h[21, 22] == pytest.approx(math.sqrt(5))       # one knight move
    assert h[20, 30] == pytest.approx(10.0) and h[30, 30] == pytest.approx(10 * math.sqrt(2))
    # two blocked cells touching at a corner: no diagonal, no knight move between them
    occ = np.zeros((5, 5), dtype=bool)
    occ[1, 2] = occ[2, 1] = True
    g = np.zeros_like(occ)
    g[1, 1] = True
    assert grid_cost_to_go(occ, g)[2, 2] > math.sqrt(2) + 1e-9
    # the request's goal-directed search agrees with the full one where it settled, and
    # every cell it left has a key (distance + free-space distance to the start) beyond its bound
    occ = random_grid(11, size=60)
    goal = np.zeros_like(occ)
    goal[30, 55] = True
    bounded, _, bound = request_cost_to_go(occ, goal, (5, 30))
    full = grid_cost_to_go(occ, goal)
    settled = np.isfinite(bounded)
    assert math.isfinite(bounded[30, 5]) and np.allclose(bounded[settled], full[settled])
    key = full + free_space_distance(occ.shape, (5, 30))
    assert np.all(key[~settled] >= bound - 1e-9) and np.all(key[settled] <= bound + 1e-9)


def test_astar_on_map_answers_like_the_grover_planner(diff, smoothers):
    """Same goal semantics and JSON shape: it reaches the goal region at the goal heading,
    its path is never longer than the Grover planner's by cost, and it says what it is."""
    _, grid = smoothers
    s, g = Pose2D(1.0, 1.0, 0.0), Pose2D(13.0, 13.0, 1.57)
    options = MapPlanOptions(diff, config=PlannerConfig(backend="ideal", seed=1))
    a = plan_astar_on_map(grid, s, g, options)
    q = plan_on_map(grid, s, g, options)
    assert a.reached and q.reached and a.planner.value == "lattice-astar"
    assert a.cost <= q.cost + 1e-9 and not a.segments and a.expansions > 0
    assert a.accounting.oracle_calls == 0 and a.accounting.fidelities == ()
    region = goal_region(grid, diff, g, options.goal_tolerance_m, 0.0)
    end = grid.world_to_cell(*a.path[-1][:2])
    assert region.cells[end[1], end[0]] and a.final_yaw_error_rad <= math.radians(12)
    assert set(q.to_dict()) == set(a.to_dict())
    # a goal no primitive reaches: forward-only primitives facing a wall at the border
    ack = load_primitive_file(ACKERMANN)
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 20] = True
    data = MapData(np.where(occ, 100, 0).astype(np.int8), 0.1)
    walled = map_to_occupied(data, 0.1)
    r = plan_astar_on_map(walled, Pose2D(1.0, 2.0, 0.0), Pose2D(3.5, 2.0, 0.0),
                          replace(options, primitives=ack))
    assert r.code is ErrorCode.NO_VALID_PATH and not r.reached


@st.composite
def grid_requests(draw):
    """A random grid, goal cells, a free start, cell costs or none, 8 or 16 moves."""
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    h, w = draw(st.integers(2, 30)), draw(st.integers(2, 30))
    occ = rng.random((h, w)) < draw(st.floats(0.0, 0.45))
    goal = np.zeros((h, w), dtype=bool)
    for _ in range(draw(st.integers(1, 4))):
        goal[rng.integers(h), rng.integers(w)] = True
    occ[rng.integers(h), rng.integers(w)] = False
    free = np.argwhere(~occ)
    sy, sx = free[rng.integers(len(free))]
    weighted = draw(st.booleans())
    cost = rng.random((h, w)) * 3.0 if weighted else None
    return occ, goal, (int(sx), int(sy)), cost, 0.7 if weighted else 0.0, \
        draw(st.sampled_from([8, 16]))


@pytest.mark.skipif(costtogo._gridsearch is None, reason="the compiled grid search is not built")
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grid_requests())
def test_compiled_grid_search_equals_the_scipy_fallback_and_the_full_dijkstra(request_):
    """Same distances on the cells both settle (those of the whole-grid scipy Dijkstra), the
    same settled cells up to ties at the bound, the start settled exactly when it is
    connected, next cells on shortest paths, and a lower bound everywhere."""
    occ, goal, start, cost, weight, conn = request_
    factor = 1.2 if weight > 0 else 1.0    # both corridors in use
    a = goal_directed_cost_to_go(occ, goal, start, cost, weight, connectivity=conn,
                                 engine=SearchEngine.COMPILED, corridor_factor=factor)
    b = goal_directed_cost_to_go(occ, goal, start, cost, weight, connectivity=conn,
                                 engine=SearchEngine.SCIPY, corridor_factor=factor)
    full = grid_cost_to_go(occ, goal, cost, weight, conn)
    assert a.engine is SearchEngine.COMPILED and b.engine is SearchEngine.SCIPY
    assert not a.stopped and not b.stopped and a.bound == pytest.approx(b.bound, abs=1e-9)
    sx, sy = start
    assert math.isfinite(a.h[sy, sx]) == math.isfinite(full[sy, sx])
    fa, fb = np.isfinite(a.h), np.isfinite(b.h)
    key = full + free_space_distance(occ.shape, start, conn)
    assert np.all(np.abs(key[fa != fb] - a.bound) < 1e-9)
    assert np.allclose(a.h[fa], full[fa], atol=1e-9) and np.allclose(b.h[fb], full[fb], atol=1e-9)
    assert np.all(a.lower_bound() <= full + 1e-9) and np.all(b.lower_bound() <= full + 1e-9)
    written = goal_directed_cost_to_go(occ, goal, start, cost, weight, connectivity=conn,
                                       engine=SearchEngine.COMPILED, corridor_factor=factor,
                                       with_lower_bound=True)
    assert written.lower is not None and np.allclose(written.lower, a.lower_bound(), atol=1e-9)
    flat = a.h.ravel()
    moving = np.flatnonzero(fa.ravel() & (a.next_cell >= 0))
    assert np.all(flat[a.next_cell[moving]] < flat[moving])
    assert np.all(a.next_cell[np.flatnonzero(~fa.ravel())] == -1)


@pytest.mark.parametrize("engine", [SearchEngine.COMPILED, SearchEngine.SCIPY])
def test_grid_search_polls_the_stop_token(engine):
    """A stop token that is true stops the compiled search at its first poll (after
    STOP_POLL_CELLS settled cells) and the fallback before its Dijkstra, marked stopped; a
    false one changes nothing. The start is walled off: the search would settle the whole
    component of the goal."""
    if engine is SearchEngine.COMPILED and costtogo._gridsearch is None:
        pytest.skip("the compiled grid search is not built")
    occ = np.zeros((400, 400), dtype=bool)
    occ[190:211, 20] = occ[190:211, 0] = occ[190, 0:21] = occ[210, 0:21] = True
    goal = np.zeros_like(occ)
    goal[200, 390] = True
    calls = []

    def stop() -> bool:
        calls.append(1)
        return True

    got = goal_directed_cost_to_go(occ, goal, (5, 200), should_stop=stop, engine=engine)
    assert got.stopped and len(calls) == 1 and got.settled <= costtogo.STOP_POLL_CELLS
    free = goal_directed_cost_to_go(occ, goal, (5, 200), should_stop=lambda: False,
                                    engine=engine)
    assert not free.stopped and not math.isfinite(free.h[200, 5])
    assert free.settled == int(np.count_nonzero(~occ)) - 19 * 19


@pytest.mark.skipif(lattice_astar_module._latticesearch is None,
                    reason="the compiled lattice A* loop is not built")
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), ackermann=st.booleans(), weighted=st.booleans(),
       density=st.floats(0.0, 0.35), goals=st.integers(1, 3))
def test_compiled_lattice_loop_equals_the_python_loop(diff, seed, ackermann, weighted, density,
                                                       goals):
    """The compiled loop and the Python one, step for step: the same found, cost (to the
    bit), expansions, steps, end and stop reason on random maps, costs and goal sets (an
    unreachable goal included, and a max_expansions stop)."""
    prims = load_primitive_file(ACKERMANN) if ackermann else diff
    rng = np.random.default_rng(seed)
    occ = rng.random((30, 30)) < density
    free = np.argwhere(~occ)
    if len(free) == 0:
        return
    y1, x1 = free[rng.integers(len(free))]
    goal = np.zeros((len(prims.classes),) + occ.shape, dtype=bool)
    for _ in range(goals):
        y2, x2 = free[rng.integers(len(free))]
        goal[rng.integers(len(prims.classes)), y2, x2] = True
    cost = rng.random(occ.shape) * 2.0 if weighted else None
    table = SuccessorTable(occ, prims, cost, 0.4 if weighted else 0.0)
    start = Configuration(int(x1), int(y1), int(rng.integers(len(prims.classes))))
    for limit in (5_000_000, int(rng.integers(1, 50))):
        a = lattice_astar(table, None, start, goal, max_expansions=limit,
                          engine=LoopEngine.COMPILED)
        b = lattice_astar(table, None, start, goal, max_expansions=limit,
                          engine=LoopEngine.PYTHON)
        assert (a.found, a.cost, a.expansions, a.end, a.stopped) == \
            (b.found, b.cost, b.expansions, b.end, b.stopped)
        assert a.steps == b.steps


def test_compiled_lattice_loop_polls_the_stop_token(diff):
    """A stop token that turns true ends the compiled loop at the next poll with its
    reason, like the Python loop."""
    occ = np.zeros((120, 120), dtype=bool)
    occ[10:110, 60] = True
    goal = np.zeros((len(diff.classes),) + occ.shape, dtype=bool)
    goal[:, 60, 115] = True
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) > 3

    for engine in LoopEngine:
        calls.clear()
        got = lattice_astar(occ, diff, Configuration(5, 60, 0), goal, should_stop=stop,
                            engine=engine)
        assert not got.found and got.stopped == "should_stop"
        assert got.expansions == 2 * lattice_astar_module.STOP_POLL_EXPANSIONS
