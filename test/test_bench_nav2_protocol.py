"""The Nav2 benchmark protocol of benchmarks/bench_nav2_protocol.py against its rules
(Nav2's metrics.py) and Nav2's costmap formulas, recomputed by brute force."""

import math
from pathlib import Path

import numpy as np
import pytest

from benchmarks import bench_nav2_protocol as bench
from benchmarks import nav2_protocol_metrics as metrics
from qlattice_planner.maps.model import MapData


def brute_costmap(occ: np.ndarray, res: float) -> np.ndarray:
    """nav2_costmap_2d's static + inflation layer, cell by cell (nav2_params.yaml values)."""
    out = np.zeros(occ.shape, dtype=np.int32)
    obst = np.argwhere(occ)
    cells = math.ceil(metrics.INFLATION_RADIUS / res - 1e-9)
    for y, x in np.ndindex(occ.shape):
        d_cells = float(np.min(np.hypot(obst[:, 0] - y, obst[:, 1] - x)))
        d = d_cells * res
        if d_cells == 0:
            out[y, x] = 254
        elif d_cells > cells:
            out[y, x] = 0
        elif d <= metrics.ROBOT_RADIUS:
            out[y, x] = 253
        else:
            out[y, x] = int(252 * math.exp(-metrics.COST_SCALING * (d - metrics.ROBOT_RADIUS)))
    return out


def test_costmap_is_nav2s_inflation_and_published_values():
    rng = np.random.default_rng(1)
    occ = np.zeros((40, 40), dtype=bool)
    occ[rng.integers(0, 40, 12), rng.integers(0, 40, 12)] = True
    data = MapData(np.where(occ, 100, 0).astype(np.int8), 0.05)
    cost = metrics.nav2_costmap(data)
    assert np.array_equal(cost, brute_costmap(occ, 0.05))
    values = metrics.occupancy_grid_values(cost)
    assert set(np.unique(values[cost == 254])) == {100} and set(np.unique(values[cost == 253])) == {99}
    assert values[cost == 0].max(initial=0) == 0 and values[(cost > 0) & (cost < 253)].min() >= 1


def test_pairs_follow_metrics_py():
    occ = np.zeros((400, 400), dtype=bool)
    occ[150:250, 150:250] = True
    cost = metrics.nav2_costmap(MapData(np.where(occ, 100, 0).astype(np.int8), 0.05))
    pairs, redrawn = bench.nav2_pairs(cost, 0.05, 30, lambda x, y: True)
    again, _ = bench.nav2_pairs(cost, 0.05, 30, lambda x, y: True)
    assert pairs == again and redrawn == 0           # seed(33): the same pairs every run
    for (sx, sy, syaw), (gx, gy, gyaw) in pairs:
        for x, y in ((sx, sy), (gx, gy)):
            row, col = round(y / 0.05), round(x / 0.05)
            assert 100 <= row <= 300 and 100 <= col <= 300 and cost[row, col] < 210
        assert math.hypot(gx - sx, gy - sy) > 3.0
        assert 0 <= syaw < 2 * math.pi and 0 <= gyaw < 2 * math.pi
    # a pair our lattice cannot hold is drawn again (and counted)
    pairs, redrawn = bench.nav2_pairs(cost, 0.05, 5, lambda x, y: x < 10.0)
    assert redrawn > 0 and all(s[0] < 10.0 and g[0] < 10.0 for s, g in pairs)


def test_loops_and_path_costs():
    straight = [(0.1 * i, 0.0, 0.0) for i in range(40)]
    assert metrics.loops(straight) == 0
    circle = [(math.cos(t), math.sin(t), 0.0) for t in np.linspace(0, 2.2 * math.pi, 200)]
    assert metrics.loops(circle) > 0
    cost = np.zeros((10, 10), dtype=np.int32)
    cost[0, 3] = 200
    avg, mx = metrics.path_costs([(0.025 + 0.05 * i, 0.025, 0.0) for i in range(10)], cost,
                               MapData(np.zeros((10, 10), dtype=np.int8), 0.05))
    assert mx == 200 and avg == pytest.approx(20.0)


@pytest.mark.slow
def test_a_small_protocol_run_is_byte_identical_on_one_and_two_workers(tmp_path):
    """Issue 18: the protocol's jobs are tasks; their rows (measured times aside) in job
    order are the same JSON for 1 and 2 workers, and a cut checkpoint resumes to them."""
    import json

    from benchmarks.nav2_protocol_tasks import ROW_CODEC, plan_pair
    from qlattice_planner.maps import load_map_yaml
    from qlattice_planner.tasks import Checkpoint, EngineOptions, Task, TaskEngine
    yaml = Path(__file__).resolve().parent / "data" / "maps" / "lse_arena" / "lse_arena.yaml"
    map_data = load_map_yaml(yaml)
    cost = metrics.nav2_costmap(map_data)
    grid, _, _ = metrics.setup(map_data, False)
    pairs = bench.band_pairs(cost, map_data, 2.0, 2, lambda x, y: bench._usable(grid, x, y),
                             "lse|2 m")
    jobs = bench.map_jobs("lse_arena", "2 m", yaml, False, pairs, None, 4)
    tasks = [Task(j.key, plan_pair, (j,)) for j in jobs]
    outputs = {}
    for workers in (1, 2):
        with TaskEngine(EngineOptions(workers=workers, progress=False),
                        Checkpoint(tmp_path / f"w{workers}.jsonl", "nav2-protocol", {})) as e:
            rows = e.run(tasks, ROW_CODEC)
        outputs[workers] = json.dumps([r.to_dict(measured=False) for r in rows])
    assert outputs[1] == outputs[2]
    assert len(rows) == 4 and all(r.reached for r in rows)
    assert {r.planner for r in rows} == {"grover", "astar"}
    lines = (tmp_path / "w1.jsonl").read_text().splitlines()
    (tmp_path / "w1.jsonl").write_text("\n".join(lines[:2]) + "\n")     # one job recorded
    with TaskEngine(EngineOptions(workers=1, progress=False),
                    Checkpoint(tmp_path / "w1.jsonl", "nav2-protocol", {})) as e:
        resumed = e.run(tasks, ROW_CODEC)
    assert json.dumps([r.to_dict(measured=False) for r in resumed]) == outputs[1]
    assert resumed[0].time_s == ROW_CODEC.decode(json.loads(lines[1])["result"]).time_s
