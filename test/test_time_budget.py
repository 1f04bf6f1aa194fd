"""Issue 15's time budget: the faster pieces give what the slow ones gave (brute force),
and the lattice A* stops by its deadline however its time is spent (no timing asserts:
the deadline is already over, or so close that any search must stop)."""

import itertools
import math
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qlattice_planner.classical.lattice_astar import (
    FREE_S_PER_STATE,
    FREE_SHARE,
    _stop_reason,
    lattice_astar,
)
from qlattice_planner.lattice import Configuration, LatticeTables
from qlattice_planner.mapplan import MapPlanOptions, Pose2D
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.motions import successor_table
from qlattice_planner.mapplan.segment import _goal_prefixes
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.maps.model import MapData
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.quantum.oracle.order import _collision_constraints, feasible_orders
from qlattice_planner.results import ErrorCode
from qlattice_planner.scenario import config_dir, load_primitive_file, load_scenario

DATA = Path(__file__).parent / "data"
DIFF = config_dir() / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"


# ------------------------------------------------------------------ the in-place bit orders

def _brute_orders(word, target):
    """Every order of the changing bits whose every prefix set keeps the words distinct."""
    diff = word ^ target
    changing = int(np.bitwise_or.reduce(diff)) if diff.size else 0
    bits = [b for b in range(changing.bit_length()) if changing >> b & 1]
    out = []
    for order in itertools.permutations(bits):
        mask, ok = 0, True
        for b in order:
            mask |= 1 << b
            moved = word ^ (diff & mask)
            if len(set(moved.tolist())) != len(moved):
                ok = False
                break
        if ok:
            out.append(order)
    return out


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), bits=st.integers(2, 5), size=st.integers(2, 12))
def test_feasible_orders_are_exactly_the_brute_force_ones(data, bits, size):
    size = min(size, 1 << bits)
    word = np.array(data.draw(st.permutations(range(1 << bits)))[:size], dtype=np.int64)
    target = np.array(data.draw(st.permutations(range(1 << bits)))[:size], dtype=np.int64)
    want = _brute_orders(word, target)
    got = feasible_orders(word, target, max_orders=10**6)
    assert sorted(got) == sorted(want)
    assert bool(feasible_orders(word, target, max_orders=1)) == bool(want)


@settings(max_examples=40, deadline=None)
@given(data=st.data(), bits=st.integers(2, 6), size=st.integers(2, 20))
def test_collision_constraints_are_the_pairwise_ones(data, bits, size):
    size = min(size, 1 << bits)
    word = np.array(data.draw(st.permutations(range(1 << bits)))[:size], dtype=np.int64)
    target = np.array(data.draw(st.lists(st.integers(0, (1 << bits) - 1), min_size=size,
                                         max_size=size)), dtype=np.int64)
    changing = int(np.bitwise_or.reduce(word ^ target))
    want = set()
    for i in range(size):
        for j in range(i + 1, size):
            low, high = int(word[i] ^ word[j]), int(target[i] ^ target[j])
            if low & high == 0 and low & ~changing == 0:
                want.add((low, high))
    low, high = _collision_constraints(word, target, changing)
    assert set(zip(low.tolist(), high.tolist())) == want
    assert len(low) == len(want)


# ------------------------------------------------------------------ prefixes into the goal

def test_goal_prefixes_equal_following_each_prefix():
    """Cut from the followed sequence, the goal prefixes are what following each prefix
    gives (codes, configurations, cost from the scenario's tables), on the paper's
    reference and on a window with costmap traversal costs."""
    scen = load_scenario(config_dir() / "scenarios" / "paper.yaml")
    rng = np.random.default_rng(3)
    tabs = scen.with_changes().static_tables
    extra = np.where(tabs.valid, rng.random(tabs.cost.shape), 0.0)  # traversal costs
    weighted = scen.with_changes().use_tables(LatticeTables(tabs.valid, tabs.next,
                                                            tabs.cost + extra))
    checked = 0
    for s in (scen, weighted):
        n = s.primitives.num_codes
        for _ in range(400):
            codes = rng.integers(0, n, size=s.depth).tolist()
            traj = s.follow(codes)
            if traj is None:
                continue
            want = []
            for j in range(1, len(traj.codes) + 1):
                p = s.follow(traj.codes[:j])
                if s.goal_mask[s.lattice.index(p.configurations[-1])]:
                    want.append(p)
            got = _goal_prefixes(s, traj)
            assert got == want
            checked += bool(want)
    assert checked > 10


# ------------------------------------------------------------------ the A* deadline

def test_stop_reason_counts_the_time_to_free_the_search():
    now = time.perf_counter()
    assert _stop_reason(None, None, 10**9) == ""
    assert _stop_reason(None, now + 3600, 0) == ""
    assert _stop_reason(None, now - 1, 0) == "deadline"
    held = int(3600 / FREE_S_PER_STATE) + 1          # an hour to free: stop now
    assert _stop_reason(None, now + 3600, held) == "deadline"
    assert _stop_reason(lambda: True, now + 3600, 0) == "should_stop"
    assert _stop_reason(None, now + 3600, 0, 7200.0 / FREE_SHARE) == "deadline"  # loaded
    assert _stop_reason(None, now + 3600, 0, 1.0) == ""


@pytest.fixture(scope="module")
def smoothers():
    data = load_map_yaml(DATA / "maps" / "nav2_smoothers_world" / "smoothers_world.yaml")
    return map_to_occupied(data, 0.1, robot_radius_m=0.1)


def test_astar_past_its_deadline_expands_nothing(smoothers):
    prims = load_primitive_file(DIFF)
    table = successor_table(smoothers, prims)
    goals = np.zeros((len(prims.classes), smoothers.height, smoothers.width), dtype=bool)
    free = np.argwhere(~smoothers.occupied)
    (sy, sx), (gy, gx) = free[0], free[-1]
    goals[:, gy, gx] = True
    start = Configuration(int(sx), int(sy), 0)
    late = lattice_astar(table, None, start, goals, deadline=time.perf_counter() - 1.0)
    assert (late.found, late.stopped, late.expansions) == (False, "deadline", 0)
    canceled = lattice_astar(table, None, start, goals, should_stop=lambda: True)
    assert (canceled.stopped, canceled.expansions) == ("should_stop", 0)
    free_run = lattice_astar(table, None, start, goals, deadline=time.perf_counter() + 3600)
    assert free_run.stopped == "" and free_run.expansions > 0


def test_astar_map_plan_with_a_spent_budget_answers_timeout(smoothers):
    """A timeout that the cost-to-go alone uses up: TIMEOUT, no search, a message
    naming the limit (the node's job reads it as a timeout)."""
    opts = MapPlanOptions(load_primitive_file(DIFF), config=PlannerConfig(), timeout_s=1e-9)
    free = np.argwhere(~smoothers.occupied)
    (sy, sx), (gy, gx) = free[len(free) // 4], free[3 * len(free) // 4]
    start = Pose2D(*smoothers.cell_center(int(sx), int(sy)), 0.0)
    goal = Pose2D(*smoothers.cell_center(int(gx), int(gy)), 0.0)
    r = plan_astar_on_map(smoothers, start, goal, opts)
    assert r.code is ErrorCode.TIMEOUT and not r.reached
    assert r.message.startswith("planning exceeded")
    assert math.isfinite(r.planning_time_s)


# ------------------------------------------------------------------ the kept pass manager

@pytest.mark.aer
def test_kept_pass_manager_gives_what_transpile_gives():
    """plain_block's kept pass manager against a fresh ``transpile`` call, on the paper's
    scenarios and on two windows of a map segment: the same circuit."""
    from qiskit import transpile

    from qlattice_planner.backends.aer import _simulator, aer_options
    from qlattice_planner.mapplan.segment import make_window
    from qlattice_planner.quantum.grover import grover_iteration, plain_block
    from qlattice_planner.quantum.oracle import build_oracle
    scens = [load_scenario(config_dir() / "scenarios" / n) for n in ("paper.yaml",
                                                                    "paper_depth2.yaml")]
    grid = map_to_occupied(load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml"), 0.1)
    prims = load_primitive_file(DIFF)
    table = successor_table(grid, prims)
    free = np.argwhere(~grid.occupied)
    for y, x in (free[len(free) // 3], free[2 * len(free) // 3]):
        win = make_window(grid, prims, Configuration(int(x), int(y), 3), 2, 0.0, "w", table)
        scens.append(win.scenario)
    for scen in scens:
        oracle = build_oracle(scen)
        sim = _simulator(**aer_options("statevector", oracle.num_qubits, "CPU"))
        want = transpile(grover_iteration(oracle, native=True), sim, optimization_level=1,
                         seed_transpiler=0, qubits_initially_zero=False)
        for _ in range(2):   # built, then kept
            assert plain_block(oracle, sim).body == want


# ------------------------------------------------------------------ per-grid caches

def test_per_grid_tables_are_kept_for_primitives_sent_again(smoothers):
    """A planning process receives the primitives pickled with every job: the successor
    table and the lattice graph built for an equal set are reused, not rebuilt."""
    import pickle

    from qlattice_planner.mapplan import costtogo
    from qlattice_planner.mapplan.costtogo import grid_lattice_cost_to_go
    prims = load_primitive_file(DIFF)
    again = pickle.loads(pickle.dumps(prims))
    assert again is not prims and again == prims
    assert successor_table(smoothers, again) is successor_table(smoothers, prims)
    goals = np.zeros((len(prims.classes), smoothers.height, smoothers.width), dtype=bool)
    free = np.argwhere(~smoothers.occupied)
    goals[:, free[0][0], free[0][1]] = True
    first = grid_lattice_cost_to_go(smoothers.occupied, prims, None, 0.0, goals)
    graphs = {k: id(v[1]) for k, v in costtogo._GRAPHS.items() if k[0] == "lattice"}
    second = grid_lattice_cost_to_go(smoothers.occupied, again, None, 0.0, goals)
    assert np.array_equal(first, second)
    assert {k: id(v[1]) for k, v in costtogo._GRAPHS.items() if k[0] == "lattice"} == graphs


def test_moving_obstacle_rasterising_polls_the_stop_token():
    """rasterise polls should_stop before every obstacle and step: true raises
    RasterStoppedError (no partial raster, which would miss obstacles); false changes
    nothing against no token."""
    from qlattice_planner.maps.moving import RasterStoppedError, parse_moving_obstacles, rasterise
    grid = map_to_occupied(MapData(np.zeros((40, 40), dtype=np.int8), 0.1), 0.1)
    obstacles = parse_moving_obstacles({"moving_obstacles": [
        {"radius": 0.3, "position": [1.0, 1.0], "velocity": [0.5, 0.2]},
        {"radius": 0.2, "position": [3.0, 2.0], "velocity": [-0.3, 0.0]}]})
    polls = []

    def stop() -> bool:
        polls.append(1)
        return len(polls) > 5

    with pytest.raises(RasterStoppedError):
        rasterise(grid, obstacles, 0.1, 1.0, 4, should_stop=stop)
    assert len(polls) == 6
    plain = rasterise(grid, obstacles, 0.1, 1.0, 4)
    assert plain.any() and np.array_equal(
        rasterise(grid, obstacles, 0.1, 1.0, 4, should_stop=lambda: False), plain)
