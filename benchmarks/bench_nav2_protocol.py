#!/usr/bin/env python3
"""Nav2's own planner benchmark protocol: the Grover planner beside our lattice A*.

    python -m benchmarks.bench_nav2_protocol [--pairs 100] [--real-pairs 20]
        [--maps 100by100_10,100by100_15,100by100_20] [--real-maps ...]
        [--checkpoint out/nav2_protocol.jsonl] [--workers N | --cluster ADDRESS] [--seed 0]
        [--json] [--busy-core]
        [--baseline /work/main --baseline-pairs 20] [--report] [--pictures docs/images]

The pairs follow Nav2's ``tools/planner_benchmarking/metrics.py`` (navigation2
main, read from the source): Python's ``random`` seeded with ``seed(33)``; a
start is a uniformly drawn (row, col) with ``randint(side_buffer, size -
side_buffer)`` (100 cells) on the global costmap whose cost is below 210, at
``(col * res, row * res)`` with yaw ``uniform(0, 1) * 2 pi``; a goal likewise,
more than 3 m from the start. The costmap is Nav2's global costmap of
``nav2_bringup/params/nav2_params.yaml`` computed here the way
``nav2_costmap_2d`` does it: a static layer (occupied 254) and an inflation
layer (robot_radius 0.22 m inscribed, inflation_radius 0.7 m,
cost_scaling_factor 3.0: cost 253 within the inscribed radius, else
``252 * exp(-3 * (d - 0.22))``). The planners see it as Nav2 publishes it
(``global_costmap/costmap``, an OccupancyGrid: 0..252 scaled to 0..98, 253 ->
99, 254 -> 100), read with the defaults of ``config/planner.yaml``. Nav2 keeps
a pair only when every planner succeeds; here a pair is redrawn only when its
start or goal cell is occupied on our lattice (both planners refuse it alike),
and the number redrawn is reported.

Columns as Nav2's ``process_data.py``: average path length, planning time,
average and maximum cost (the costmap's raw cost under every path pose); plus
success, length and time against our lattice A* on the same pair in the same
run, loops (a revisit within 0.15 m of a place the path left more than 1 m
before), and the share of oracle calls that ran gate-level. On the shared
real maps (``../shared/data/maps``) 20 pairs per distance band are drawn with
the same rule (seeded per map and band).

Every job (one planner on one pair) is a task of ``qlattice_planner.tasks``: ``--workers N``
plans on a local Dask cluster (default: the cores; 1: in this process), ``--cluster`` on an
existing scheduler; each pair's Grover seed comes from ``--seed`` and the job's key. Each
row is appended to ``--checkpoint`` (JSON lines, fsynced) as it arrives, so an interrupted
run resumes where it stopped; ``--report`` prints the tables from what was recorded, and
``--json`` prints the rows in job order without the measured times (the same output for
any worker count). With ``--busy-core`` a second process keeps one core busy for the whole
run (the 2-core machine under load). Each worker process first warms up as the node's
planning processes do (``server.process``: a tiny plan on aer-statevector and on ideal),
so that no pair pays the one-time import of Qiskit's transpiler plugins (~1.4 s) that the
node pays at start.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.common import ROOT, SHARED_DATA, popen_in_checkout
from benchmarks.nav2_protocol_metrics import (
    MAX_COST,
    MIN_DISTANCE,
    SEED,
    SIDE_BUFFER,
    costmap_map,
    loops,
    nav2_costmap,
    path_costs,
    planners,
    setup,
)
from benchmarks.nav2_protocol_tasks import ROW_CODEC, PairJob, PairRow, job_key, plan_pair
from qlattice_planner.tasks import Checkpoint, EngineOptions, Task, TaskEngine, task_seed

SHARED = SHARED_DATA
NAV2_MAPS = ("100by100_10", "100by100_15", "100by100_20")
REAL_MAPS = {"turtlebot3_world": "map.yaml", "nav2_smoothers_world": "smoothers_world.yaml",
             "nav2_depot": "depot.yaml", "nav2_warehouse": "warehouse.yaml",
             "lse_arena": "lse_arena.yaml"}
BANDS = (("2 m", 2.0), ("5 m", 5.0), ("20 m", 20.0))


# ------------------------------------------------------------------ pairs

def nav2_pairs(cost: np.ndarray, res: float, n: int, usable) -> tuple[list, int]:
    """metrics.py's pairs (module docstring); ``usable(x, y)`` says whether our lattice
    can hold a pose there (else the pair is drawn again); returns pairs and redraws."""
    rng = random.Random(SEED)
    pairs, redrawn = [], 0
    rows, cols = cost.shape
    while len(pairs) < n:
        while True:
            row = rng.randint(SIDE_BUFFER, rows - SIDE_BUFFER)
            col = rng.randint(SIDE_BUFFER, cols - SIDE_BUFFER)
            if cost[row, col] < MAX_COST:
                start = (col * res, row * res, rng.uniform(0, 1) * 2 * math.pi)
                break
        while True:
            row = rng.randint(SIDE_BUFFER, rows - SIDE_BUFFER)
            col = rng.randint(SIDE_BUFFER, cols - SIDE_BUFFER)
            gx, gy = col * res, row * res
            if cost[row, col] < MAX_COST and math.hypot(gx - start[0], gy - start[1]) > MIN_DISTANCE:
                goal = (gx, gy, rng.uniform(0, 1) * 2 * math.pi)
                break
        if usable(*start[:2]) and usable(*goal[:2]):
            pairs.append((start, goal))
        else:
            redrawn += 1
    return pairs, redrawn


def band_pairs(cost: np.ndarray, map_data, band_m: float, n: int, usable, seed: str) -> list:
    """Pairs on a real map: the same rule (cost below 210, random yaws), straight-line
    distance within 25 % of the band, seeded per map and band."""
    rng = random.Random(seed)
    res = map_data.resolution_m
    ox, oy = map_data.origin_xy_m
    ok = np.argwhere(cost < MAX_COST)
    pairs, tries = [], 0
    while len(pairs) < n and tries < 2000 * n:
        tries += 1
        (r1, c1), (r2, c2) = ok[rng.randrange(len(ok))], ok[rng.randrange(len(ok))]
        s = (ox + (c1 + 0.5) * res, oy + (r1 + 0.5) * res)
        g = (ox + (c2 + 0.5) * res, oy + (r2 + 0.5) * res)
        if not 0.75 * band_m <= math.dist(s, g) <= 1.25 * band_m:
            continue
        if usable(*s) and usable(*g):
            pairs.append(((*s, rng.uniform(0, 1) * 2 * math.pi), (*g, rng.uniform(0, 1) * 2 * math.pi)))
    return pairs


# ------------------------------------------------------------------ the runs

def _burn() -> None:  # pragma: no cover - a busy core
    while True:
        pass


def load_results(path: Path) -> dict[tuple[str, str, int, str], PairRow]:
    """The rows a run recorded in its checkpoint, by (map, band, pair, planner)."""
    rows = [ROW_CODEC.decode(v) for v in Checkpoint.stored_results(path).values()]
    return {(r.map, r.band, r.pair, r.planner): r for r in rows}


def map_jobs(name: str, band: str, yaml: Path, costmap: bool, pairs, timeout_s: float | None,
             seed: int) -> list[PairJob]:
    """Both planners on every pair of one map (and band), each job with its own seed."""
    jobs = []
    for k, (s, g) in enumerate(pairs):
        for pname in planners():
            key = job_key(name, band, k, pname)
            jobs.append(PairJob(name, band, k, pname, str(yaml), costmap, tuple(s), tuple(g),
                                timeout_s, task_seed(seed, key)))
    return jobs


def _log(task, row: PairRow) -> None:
    print(f"{row.map} {row.band} #{row.pair} {row.planner}: {row.status} "
          f"{row.length_m:.1f} m {row.time_s:.2f} s", file=sys.stderr, flush=True)


BASELINE_CHILD = r"""
import json, sys, time
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.mapplan import MapPlanError, MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.params import config_dir, default
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.scenario import load_primitive_file
from benchmarks import nav2_protocol_metrics as B   # numpy/scipy only
job = json.load(open(sys.argv[1]))
prims = load_primitive_file(config_dir() / default("primitives_file"))
for item in job:
    m = load_map_yaml(item["yaml"])
    if item["costmap"]:
        m = B.costmap_map(m, B.nav2_costmap(m))
    grid = map_to_occupied(m, max(0.1, m.resolution_m), item["threshold"], False, item["radius"])
    opts = MapPlanOptions(prims, config=PlannerConfig(), timeout_s=item["timeout"])
    for k, (s, g) in item["pairs"]:
        try:
            r = plan_on_map(grid, Pose2D(*s), Pose2D(*g), opts)
            row = {"reached": bool(r.reached), "status": r.status.value, "length_m": r.length_m,
                   "time_s": r.planning_time_s, "segments": len(r.segments),
                   "oracle_calls": r.accounting.oracle_calls, "path": r.path,
                   "gate_level_oracle_calls": sum(x.accounting.oracle_calls for q in r.segments
                       for x in q.runs if x.accounting.fidelity == "gate-level")}
        except MapPlanError as exc:
            row = {"reached": False, "status": str(exc.code), "message": exc.message}
        row.update(map=item["map"], band=item["band"], pair=k)
        print(json.dumps(row), flush=True)
"""


def run_baseline(args, jobs: list[dict], checkpoint: Checkpoint) -> None:
    """The Grover planner of another checkout (``--baseline``, e.g. main) on the same
    pairs and lattice grid (its own defaults otherwise), in a subprocess; rows are
    recorded as planner ``main``."""
    import tempfile

    from qlattice_planner.maps import load_map_yaml
    todo = []
    for item in jobs:
        pairs = [(k, p) for k, p in item["pairs"]
                 if job_key(item["map"], item["band"], k, "main") not in checkpoint.done]
        if pairs:
            todo.append({**item, "pairs": pairs})
    if not todo:
        return
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(todo, fh)
    proc = popen_in_checkout(Path(args.baseline), ["-c", BASELINE_CHILD, fh.name], ROOT,
                             stdout=subprocess.PIPE)
    maps = {}
    assert proc.stdout is not None
    for line in proc.stdout:
        row = json.loads(line)
        item = next(i for i in todo if i["map"] == row["map"] and i["band"] == row["band"])
        if row["map"] not in maps:
            m = load_map_yaml(item["yaml"])
            maps[row["map"]] = (m, nav2_costmap(m))
        m, cost = maps[row["map"]]
        if row["reached"]:
            row["avg_cost"], row["max_cost"] = path_costs(row["path"], cost, m)
            row["loops"] = loops(row["path"])
        s, g = dict(item["pairs"])[row["pair"]]
        row.update(planner="main", start=list(s), goal=list(g), distance_m=math.dist(s[:2], g[:2]))
        row["path"] = [[round(v, 3) for v in p] for p in row.get("path", [])]
        typed = PairRow.from_dict(row)
        checkpoint.record(job_key(typed.map, typed.band, typed.pair, "main"),
                          ROW_CODEC.encode(typed))
        _log(None, typed)
    proc.wait()


def checkpoint_arguments(args) -> dict:
    """What the recorded rows depend on: a checkpoint written with others is refused."""
    return {"pairs": args.pairs, "real_pairs": args.real_pairs, "maps": args.maps,
            "real_maps": args.real_maps, "timeout": args.timeout, "seed": args.seed}


def collect_jobs(args, out: Path) -> tuple[list[PairJob], list[dict]]:
    """Every job of the run (maps in order, pairs in order, both planners) and the
    baseline's work items."""
    from qlattice_planner.maps import load_map_yaml
    jobs: list[PairJob] = []
    baseline: list[dict] = []
    for name in [m for m in args.maps.split(",") if m]:
        path = SHARED / "nav2" / "planner_benchmarking" / f"{name}.yaml"
        if not path.is_file():
            print(f"skipped {name}: {path} absent", file=sys.stderr)
            continue
        map_data = load_map_yaml(path)
        cost = nav2_costmap(map_data)
        grid, options, notes = setup(costmap_map(map_data, cost), True)
        pairs, redrawn = nav2_pairs(cost, map_data.resolution_m, args.pairs,
                                    lambda x, y, grid=grid: _usable(grid, x, y))
        print(f"{name}: {len(pairs)} pairs, {redrawn} redrawn; {'; '.join(notes)}", file=sys.stderr)
        _write_meta(out, name, redrawn, notes, args)
        jobs += map_jobs(name, "nav2", path, True, pairs, args.timeout, args.seed)
        baseline.append({"map": name, "band": "nav2", "yaml": str(path), "costmap": True,
                         "threshold": 99, "radius": 0.0, "timeout": args.timeout,
                         "pairs": list(enumerate(pairs))[:args.baseline_pairs]})
    for name in [m for m in args.real_maps.split(",") if m]:
        path = SHARED / "maps" / name / REAL_MAPS.get(name, "")
        if name not in REAL_MAPS or not path.is_file():
            print(f"skipped {name}: ../shared/data/maps/{name} absent", file=sys.stderr)
            continue
        map_data = load_map_yaml(path)
        cost = nav2_costmap(map_data)
        grid, options, notes = setup(map_data, False)
        for band, dist in BANDS:
            pairs = band_pairs(cost, map_data, dist, args.real_pairs,
                               lambda x, y, grid=grid: _usable(grid, x, y), f"{name}|{band}")
            jobs += map_jobs(name, band, path, False, pairs, args.timeout, args.seed)
            baseline.append({"map": name, "band": band, "yaml": str(path), "costmap": False,
                             "threshold": options_threshold(), "radius": options_radius(),
                             "timeout": args.timeout,
                             "pairs": list(enumerate(pairs))[:args.baseline_pairs]})
    return jobs, baseline


def run(args) -> list[PairRow]:
    """Plan every job as a task (``--workers``, ``--cluster``), recording each row in the
    checkpoint as it arrives; returns the rows in job order."""
    out = Path(args.checkpoint)
    out.parent.mkdir(parents=True, exist_ok=True)
    checkpoint = Checkpoint(out, "nav2-protocol", checkpoint_arguments(args))
    burner = None
    if args.busy_core:
        burner = multiprocessing.Process(target=_burn, daemon=True)
        burner.start()
    try:
        jobs, baseline = collect_jobs(args, out)
        options = EngineOptions(workers=args.workers, cluster=args.cluster, label="nav2-protocol")
        with TaskEngine(options, checkpoint) as engine:
            rows = engine.run([Task(j.key, plan_pair, (j,)) for j in jobs], ROW_CODEC,
                              None if args.json else _log)
        if args.baseline:
            run_baseline(args, baseline, checkpoint)
    finally:
        if burner is not None:
            burner.terminate()
    return rows


def _usable(grid, x: float, y: float) -> bool:
    cell = grid.world_to_cell(x, y)
    return cell is not None and not grid.occupied[cell[1], cell[0]]


def options_threshold() -> int:
    from qlattice_planner.params import default
    return int(default("occupied_threshold"))


def options_radius() -> float:
    from qlattice_planner.params import default
    return float(default("robot_radius"))


def _write_meta(out: Path, name: str, redrawn: int, notes, args) -> None:
    meta = out.with_suffix(".meta.json")
    data = json.loads(meta.read_text()) if meta.is_file() else {}
    data[name] = {"redrawn": redrawn, "notes": list(notes), "load_1min": os.getloadavg()[0],
                  "busy_core": bool(args.busy_core), "pairs": args.pairs,
                  "date": time.strftime("%Y-%m-%d %H:%M")}
    meta.write_text(json.dumps(data, indent=1))


# ------------------------------------------------------------------ the report

def _med(values) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(values) if values else math.nan


def report(results: Path) -> str:
    rows = load_results(results)
    groups: dict[tuple[str, str], dict[int, dict[str, PairRow]]] = {}
    for (m, band, k, pname), row in rows.items():
        groups.setdefault((m, band), {}).setdefault(k, {})[pname] = row
    lines = ["| map | band | pairs | planner | success | avg length m | avg time s | "
             "median time s | max time s | avg cost | max cost | loops |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ratios = ["| map | band | pairs both reached | length / A* median | worst | time / A* median "
              "| Grover faster | gate-level oracle calls | main: reached, length / A* median, time "
              "/ A* median |", "|---|---|---|---|---|---|---|---|---|"]
    for (m, band), pairs in sorted(groups.items()):
        for pname in ("grover", "astar", "main"):
            rs = [p[pname] for p in pairs.values() if pname in p]
            if not rs:
                continue
            ok = [r for r in rs if r.reached]
            times = [r.time_s for r in rs if math.isfinite(r.time_s)] or [math.nan]
            lines.append(
                f"| {m} | {band} | {len(rs)} | {pname} | {100 * len(ok) / len(rs):.0f} % | "
                f"{statistics.mean(r.length_m for r in ok) if ok else math.nan:.2f} | "
                f"{statistics.mean(times):.3f} | {_med(times):.3f} | {max(times):.3f} | "
                f"{statistics.mean(r.avg_cost for r in ok) if ok else math.nan:.1f} | "
                f"{statistics.mean(r.max_cost for r in ok) if ok else math.nan:.1f} | "
                f"{sum(r.loops > 0 for r in ok)} |")
        both = [p for p in pairs.values() if "grover" in p and "astar" in p
                and p["grover"].reached and p["astar"].reached]
        if both:
            lr = [p["grover"].length_m / p["astar"].length_m for p in both]
            tr = [p["grover"].time_s / p["astar"].time_s for p in both]
            calls = sum(p["grover"].oracle_calls for p in both)
            gate = sum(p["grover"].gate_level_oracle_calls for p in both)
            ratios.append(f"| {m} | {band} | {len(both)} | {_med(lr):.3f} | {max(lr):.3f} | "
                          f"{_med(tr):.2f} | {sum(t < 1 for t in tr)} of {len(tr)} | "
                          f"{100 * gate / max(calls, 1):.1f} % | {_main_cell(pairs)} |")
    return "\n".join(lines) + "\n\n" + "\n".join(ratios)


def _main_cell(pairs: dict[int, dict[str, PairRow]]) -> str:
    """The baseline checkout's Grover planner on the pairs it ran: reached, ratios to A*."""
    ran = [p for p in pairs.values() if "main" in p and "astar" in p]
    if not ran:
        return "–"
    ok = [p for p in ran if p["main"].reached and p["astar"].reached]
    lr = [p["main"].length_m / p["astar"].length_m for p in ok]
    tr = [p["main"].time_s / p["astar"].time_s for p in ran if p["astar"].time_s]
    return (f"{sum(p['main'].reached for p in ran)} of {len(ran)}, "
            f"{_med(lr):.3f}, {_med(tr):.1f}")


def _map_of(name: str):
    from qlattice_planner.maps import load_map_yaml
    if name in NAV2_MAPS:
        return load_map_yaml(SHARED / "nav2" / "planner_benchmarking" / f"{name}.yaml")
    return load_map_yaml(SHARED / "maps" / name / REAL_MAPS[name])


def pictures(results: Path, outdir: Path, typical: int = 3, worst: int = 3) -> list[str]:
    """PNGs of the ``typical`` pairs nearest the median length ratio and the ``worst``
    ones (Grover blue, lattice A* orange, start green, goal red); returns their names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = load_results(results)
    both = []
    for (m, band, k, pname), row in rows.items():
        other = rows.get((m, band, k, "astar"))
        if pname == "grover" and other and row.reached and other.reached:
            both.append((row.length_m / other.length_m, m, band, k, row, other))
    if not both:
        return []
    both.sort(key=lambda b: b[0])
    med = both[len(both) // 2][0]
    chosen = [("typical", b) for b in sorted(both, key=lambda b: abs(b[0] - med))[:typical]]
    chosen += [("worst", b) for b in both[::-1][:worst]]
    outdir.mkdir(parents=True, exist_ok=True)
    names = []
    for i, (kind, (ratio, m, band, k, g, a)) in enumerate(chosen):
        data = _map_of(m)
        occ = np.asarray(data.occupancy) >= 65
        res, (ox, oy) = data.resolution_m, data.origin_xy_m
        pts = np.asarray([p[:2] for p in g.path + a.path])
        lo, hi = pts.min(axis=0) - 1.0, pts.max(axis=0) + 1.0
        fig, ax = plt.subplots(figsize=(4.2, 4.2), dpi=80)
        ax.imshow(~occ, cmap="gray", origin="lower", vmin=0, vmax=1,
                  extent=(ox, ox + occ.shape[1] * res, oy, oy + occ.shape[0] * res))
        for path, color, label in ((a.path, "tab:orange", "lattice A*"),
                                   (g.path, "tab:blue", "Grover")):
            xy = np.asarray(path)
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.4,
                    label=f"{label} {sum(np.hypot(*np.diff(xy[:, :2], axis=0).T)):.1f} m")
        for pose, color in ((g.start, "green"), (g.goal, "red")):
            ax.arrow(pose[0], pose[1], 0.4 * math.cos(pose[2]), 0.4 * math.sin(pose[2]),
                     color=color, width=0.04, length_includes_head=True)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(f"{kind}: {m} {band} #{k}, length x{ratio:.3f}", fontsize=8)
        ax.legend(fontsize=7, loc="best")
        ax.tick_params(labelsize=6)
        name = f"nav2_protocol_{kind}_{i % max(typical, 1) + 1 if kind == 'typical' else i - typical + 1}.png"
        fig.tight_layout()
        fig.savefig(outdir / name)
        plt.close(fig)
        names.append(name)
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100, help="pairs per Nav2 benchmark map")
    ap.add_argument("--real-pairs", type=int, default=20, help="pairs per band on real maps")
    ap.add_argument("--maps", default=",".join(NAV2_MAPS))
    ap.add_argument("--real-maps", default=",".join(REAL_MAPS))
    ap.add_argument("--checkpoint", default=str(ROOT / "out" / "nav2_protocol.jsonl"),
                    help="JSON lines of every planned pair, fsynced (a rerun with the same "
                         "arguments resumes; out/ is not committed)")
    ap.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: the cores; 1: in this process)")
    ap.add_argument("--cluster", default=None, help="address of an existing Dask scheduler")
    ap.add_argument("--seed", type=int, default=0,
                    help="the run's seed: each pair's Grover seed is drawn from it and the "
                         "pair's key")
    ap.add_argument("--json", action="store_true",
                    help="print every row in job order as JSON, without the measured times "
                         "(the same for any worker count), instead of the tables")
    ap.add_argument("--timeout", type=float, default=None,
                    help="planning timeout per pair (default: planning_timeout of planner.yaml; "
                         "0: none)")
    ap.add_argument("--busy-core", action="store_true", help="keep one core busy meanwhile")
    ap.add_argument("--baseline", default="", help="checkout whose Grover planner runs the same "
                    "pairs (e.g. /work/main), recorded as planner 'main'")
    ap.add_argument("--baseline-pairs", type=int, default=20,
                    help="pairs per map (and band) for --baseline")
    ap.add_argument("--report", action="store_true",
                    help="print the tables of --checkpoint only")
    ap.add_argument("--pictures", default="", help="write PNGs of 3 typical and the 3 worst "
                    "pairs into this folder")
    args = ap.parse_args(argv)
    if args.timeout is None:
        from qlattice_planner.params import default
        args.timeout = float(default("planning_timeout"))
    args.timeout = args.timeout or None        # 0: no limit
    if not args.report:
        t0 = time.perf_counter()
        rows = run(args)
        if args.json:
            print(json.dumps([r.to_dict(measured=False) for r in rows]))
            return 0
        print(f"run: {time.perf_counter() - t0:.0f} s")
    print(report(Path(args.checkpoint)))
    if args.pictures:
        for name in pictures(Path(args.checkpoint), Path(args.pictures)):
            print(f"picture {Path(args.pictures) / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
