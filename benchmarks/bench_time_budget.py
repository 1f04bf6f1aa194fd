#!/usr/bin/env python3
"""Nav2's time budget side by side: checkouts of the planner on the same Nav2-map pairs.

    python -m benchmarks.bench_time_budget --trees /work/main,. [--longest 30]
        [--maps 100by100_10,100by100_15,100by100_20] [--busy-core] [--astar]
        [--results out/time_budget.jsonl]

The pairs are those of ``bench_nav2_protocol`` (Nav2's ``metrics.py`` protocol
on Nav2's global costmap, 100 per map); ``--longest N`` keeps the N pairs with
the longest straight-line distance over the maps. Every checkout in
``--trees`` gets one worker process (its own ``.venv/bin/python`` when it has
one, so each runs its own code), kept for the whole run, and the workers plan
each pair in turn, the order alternating from pair to pair, so that the load of
the shared machine falls on all of them alike. Each request runs with the
default ``planning_timeout`` (5 s) as the node would. With ``--astar`` each
checkout's lattice A* plans the pair too (its time and overrun; the first
checkout's A* is the length reference). Each worker first warms up as the
node's planning processes do (``server.process``: a tiny plan on
aer-statevector and on ideal, so the first pair does not pay Qiskit's
transpiler plugins, ~1.4 s once per process). ``--busy-core`` keeps one core
busy meanwhile. The table gives, per checkout and planner: pairs reached,
reached within the timeout, median, 90th percentile and maximum time, the
largest overrun of the timeout, and length against the A*; and the CPU time of
each plan (``time.process_time`` in the worker: on a loaded machine the wall time
mostly measures the other jobs), its median, p95 and maximum, and the median over
the pairs of its ratio to the first checkout's CPU time on the same pair.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import statistics
import subprocess
import time
from pathlib import Path

from benchmarks.common import ROOT, SHARED_DATA, popen_in_checkout

WORKER = r"""
import json, math, sys, time
from dataclasses import replace
from benchmarks import bench_nav2_protocol as B   # the tree's own (PYTHONPATH, cwd)
from qlattice_planner.maps import load_map_yaml
from qlattice_planner.mapplan import MapPlanError, Pose2D, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
import qlattice_planner.server.process as P
# warm up as the node's planning process does before its first job (a tree from before
# warm_up was public names it _warm_up)
(getattr(P, "warm_up", None) or getattr(P, "_warm_up", lambda: None))()
maps = {}
def setup(name):
    if name not in maps:
        md = load_map_yaml(B.SHARED / "nav2" / "planner_benchmarking" / f"{name}.yaml")
        cost = B.nav2_costmap(md)
        grid, opts, _ = B.setup(B.costmap_map(md, cost), True)
        pairs, _ = B.nav2_pairs(cost, md.resolution_m, 100,
                                lambda x, y, g=grid: B._usable(g, x, y))
        maps[name] = (grid, opts, pairs)
    return maps[name]
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    job = json.loads(line)
    grid, opts, pairs = setup(job["map"])
    if job.get("warm"):
        print(json.dumps({"pairs": [[list(s), list(g)] for s, g in pairs]}), flush=True)
        continue
    s, g = pairs[job["pair"]]
    fn = plan_astar_on_map if job["planner"] == "astar" else plan_on_map
    try:
        cpu = time.process_time()
        r = fn(grid, Pose2D(*s), Pose2D(*g), replace(opts, timeout_s=job["timeout"]))
        row = {"reached": bool(r.reached), "status": r.status_name, "length_m": r.length_m,
               "time_s": r.planning_time_s, "cpu_s": time.process_time() - cpu,
               "segments": len(r.segments),
               "oracle_calls": r.accounting.oracle_calls if r.segments else 0,
               "loops": B.loops(r.path) if r.reached else 0,
               "emulated": sorted({x.accounting.fidelity for q in r.segments for x in q.runs})}
    except MapPlanError as exc:
        row = {"reached": False, "status": exc.code.name, "time_s": math.nan, "cpu_s": math.nan}
    print(json.dumps(row), flush=True)
"""


def _burn() -> None:  # pragma: no cover - a busy core
    while True:
        pass


class Worker:
    """One checkout's planning process."""

    def __init__(self, tree: Path) -> None:
        self.tree = tree
        self.proc = popen_in_checkout(tree, ["-c", WORKER], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE)
        self.ask_line()

    def ask_line(self, job: dict | None = None) -> dict:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        if job is not None:
            self.proc.stdin.write(json.dumps(job) + "\n")
            self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker of {self.tree} ended")
        return json.loads(line)

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=30)


def choose_pairs(worker: Worker, maps: list[str], longest: int,
                 every: int = 1) -> list[tuple[str, int, float]]:
    """(map, pair, distance m) of every ``every``-th pair of each map (Nav2's draw order), or
    the ``longest`` ones over all maps."""
    out = []
    for name in maps:
        pairs = worker.ask_line({"map": name, "warm": True})["pairs"]
        out += [(name, k, math.dist(s[:2], g[:2])) for k, (s, g) in enumerate(pairs)
                if k % every == 0]
    if longest:
        out = sorted(out, key=lambda p: -p[2])[:longest]
    return out


def run(args) -> list[dict]:
    trees = [Path(t).resolve() for t in args.trees.split(",") if t]
    maps = [m for m in args.maps.split(",") if m]
    rows: list[dict] = []
    burner = None
    if args.busy_core:
        burner = multiprocessing.Process(target=_burn, daemon=True)
        burner.start()
    workers = [Worker(t) for t in trees]
    try:
        pairs = choose_pairs(workers[0], maps, args.longest, args.every)
        for w in workers[1:]:
            choose_pairs(w, maps, 0)          # every worker loads the maps before timing
        out = Path(args.results)
        out.parent.mkdir(parents=True, exist_ok=True)
        with out.open("a") as fh:
            for n, (name, k, dist) in enumerate(pairs):
                order = list(range(len(workers)))
                if n % 2:
                    order.reverse()
                jobs = [] if args.astar_only else [(i, "grover") for i in order]
                if args.astar or args.astar_only:
                    jobs += [(i, "astar") for i in order]
                for i, planner in jobs:
                    row = workers[i].ask_line({"map": name, "pair": k, "planner": planner,
                                               "timeout": args.timeout})
                    row.update(tree=str(trees[i]), planner=planner, map=name, pair=k,
                               distance_m=dist, load_1min=os.getloadavg()[0],
                               busy_core=bool(args.busy_core))
                    rows.append(row)
                    fh.write(json.dumps(row) + "\n")
                    fh.flush()
                    print(f"{name} #{k} {dist:.0f} m {trees[i].name} {planner}: {row['status']} "
                          f"{row['time_s']:.2f} s, {row['cpu_s']:.2f} s CPU "
                          f"(load {row['load_1min']:.1f})", flush=True)
    finally:
        for w in workers:
            w.close()
        if burner is not None:
            burner.terminate()
    return rows


def _pct(values: list[float], q: float) -> float:
    values = sorted(v for v in values if math.isfinite(v))
    if not values:
        return math.nan
    return values[min(len(values) - 1, int(math.ceil(q * len(values))) - 1)]


def report(rows: list[dict], timeout: float) -> str:
    """One line per checkout and planner: wall and CPU times (median, p90, p95, max), the
    CPU median against the first checkout's on the same pairs, lengths against the first
    checkout's A*."""
    first = rows[0]["tree"] if rows else ""
    astar = {(r["map"], r["pair"]): r for r in rows
             if r["planner"] == "astar" and r["tree"] == first}
    by_job = {(r["tree"], r["planner"], r["map"], r["pair"]): r for r in rows}
    lines = ["| checkout | planner | pairs | reached | within timeout | median s | p90 s | "
             "p95 s | max s | CPU median s | CPU p95 s | CPU max s | CPU / first checkout "
             "(median of pair ratios) | max overrun s | length / A* median | worst | loops | "
             "load 1 min |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["tree"], r["planner"]) for r in rows}, key=lambda k: (k[1], k[0]))
    for tree, planner in keys:
        rs = [r for r in rows if r["tree"] == tree and r["planner"] == planner]
        ok = [r for r in rs if r["reached"]]
        times = [r["time_s"] for r in rs]
        cpus = [r.get("cpu_s", math.nan) for r in rs]
        speed = [r["cpu_s"] / base["cpu_s"] for r in rs
                 if (base := by_job.get((first, planner, r["map"], r["pair"])))
                 and base.get("cpu_s", 0) > 0 and math.isfinite(r.get("cpu_s", math.nan))]
        within = sum(r["reached"] and r["time_s"] <= timeout for r in rs)
        over = max((t - timeout for t in times if math.isfinite(t)), default=math.nan)
        ratios = [r["length_m"] / astar[(r["map"], r["pair"])]["length_m"] for r in ok
                  if astar.get((r["map"], r["pair"]), {}).get("reached")]
        loads = [r["load_1min"] for r in rs]
        lines.append(
            f"| {Path(tree).name} | {planner} | {len(rs)} | {len(ok)} | {within} | "
            f"{_med(times):.2f} | {_pct(times, 0.9):.2f} | {_pct(times, 0.95):.2f} | "
            f"{max(times):.2f} | {_med(cpus):.3f} | {_pct(cpus, 0.95):.3f} | "
            f"{max(cpus):.3f} | {_med(speed):.2f} | {max(over, 0.0):.2f} | "
            f"{_med(ratios):.3f} | {max(ratios) if ratios else math.nan:.3f} | "
            f"{sum(r.get('loops', 0) > 0 for r in ok)} | {min(loads):.1f}-{max(loads):.1f} |")
    return "\n".join(lines)


def _med(values: list[float]) -> float:
    values = [v for v in values if math.isfinite(v)]
    return statistics.median(values) if values else math.nan


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", default=str(ROOT), help="checkouts, comma-separated")
    ap.add_argument("--maps", default="100by100_10,100by100_15,100by100_20")
    ap.add_argument("--longest", type=int, default=30, help="the N longest pairs (0: all)")
    ap.add_argument("--every", type=int, default=1,
                    help="every K-th pair of each map (with --longest 0: a sample of all)")
    ap.add_argument("--timeout", type=float, default=None,
                    help="planning timeout per pair (default: planning_timeout of planner.yaml)")
    ap.add_argument("--busy-core", action="store_true", help="keep one core busy meanwhile")
    ap.add_argument("--astar", action="store_true", help="each checkout's lattice A* too")
    ap.add_argument("--astar-only", action="store_true",
                    help="only each checkout's lattice A* (no Grover plans)")
    ap.add_argument("--results", default=str(ROOT / "out" / "time_budget.jsonl"))
    args = ap.parse_args(argv)
    if args.timeout is None:
        from qlattice_planner.params import default
        args.timeout = float(default("planning_timeout"))
    if not (SHARED_DATA / "nav2" / "planner_benchmarking").is_dir():
        print("skipped: ../shared/data/nav2/planner_benchmarking absent")
        return 0
    t0 = time.perf_counter()
    rows = run(args)
    print(f"run: {time.perf_counter() - t0:.0f} s, busy core: {bool(args.busy_core)}")
    print(report(rows, args.timeout))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
