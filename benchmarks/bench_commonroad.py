#!/usr/bin/env python3
"""CommonRoad benchmark: the road lattice's A* and Grover planners on real scenarios, every
trajectory checked by the drivability checker.

    python -m benchmarks.bench_commonroad [--scenarios DIR] [--planners astar,grover]
        [--timeout 30] [--depth 3] [--limit N] [--json]

Scenarios are the ``*.xml`` files of ``--scenarios`` (default: ``$QLATTICE_COMMONROAD_DIR``,
else ``commonroad/`` of the developers' data set, :data:`benchmarks.common.SHARED_DATA`);
none there: the benchmark says so and exits 0. No scenario is bundled (their licences and
sources belong with the data).

Per planner: scenarios planned (files without a planning problem are listed, not counted),
solved (found a trajectory), checker-valid (every check of
``commonroad_dc.feasibility.solution_checker`` passed), planning time median / p95 (the
planner's own time, scenario loading and the checker not included; loading is shown
apart; one tiny plan warms the process up first), JB1 cost median of the valid ones; for
Grover the circuit widths of its segments and the share that ran gate-level. The table per
scenario says why each failed (which check, or what the planner reported).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from benchmarks.common import SHARED_DATA

DEFAULT_DIR = SHARED_DATA / "commonroad"


def scenario_dir(arg: Path | None) -> Path:
    if arg is not None:
        return arg
    env = os.environ.get("QLATTICE_COMMONROAD_DIR")
    return Path(env) if env else DEFAULT_DIR


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(0.95 * (len(ordered) - 1))))]


def run_one(path: Path, planner: str, timeout_s: float, depth: int, seed: int) -> dict:
    from qlattice_planner.commonroad import planner as crp
    from qlattice_planner.planning import PlannerConfig
    t0 = time.perf_counter()
    try:
        problem = crp.load_problem(path)
    except ValueError as exc:
        return {"scenario": path.stem, "planner": planner, "status": "input_error",
                "message": str(exc), "load_s": time.perf_counter() - t0}
    load_s = time.perf_counter() - t0
    try:
        result, _ = crp.plan_problem(problem, crp.RoadPlannerKind(planner), depth,
                                     PlannerConfig(seed=seed), timeout_s)
    except ValueError as exc:
        return {"scenario": path.stem, "planner": planner, "status": "input_error",
                "message": str(exc), "load_s": load_s}
    row = result.to_dict()
    row.pop("steps")
    row["load_s"] = load_s
    row["gate_level_segments"] = sum(1 for s in result.segments
                                     if s.backend == "aer-statevector")
    return row


def summary(rows: list[dict], planner: str) -> dict:
    mine = [r for r in rows if r["planner"] == planner and r["status"] != "input_error"]
    timed = [r["planning_time_s"] for r in mine if "planning_time_s" in r]
    valid = [r for r in mine if r["status"] == "solved"]
    found = [r for r in mine if r["status"] in ("solved", "invalid")]
    segs = [s for r in mine for s in r.get("segments", [])]
    widths = [s["circuit_qubits"] for s in segs if s["circuit_qubits"]]
    return {
        "planner": planner, "scenarios": len(mine), "found": len(found),
        "checker_valid": len(valid),
        "time_median_s": statistics.median(timed) if timed else None,
        "time_p95_s": p95(timed) if timed else None,
        "cost_JB1_median": statistics.median([r["cost_JB1"] for r in valid
                                              if r.get("cost_JB1") is not None])
        if valid else None,
        "segments": len(segs),
        "widths": f"{min(widths)}..{max(widths)}" if widths else "-",
        "gate_level_share": (sum(r.get("gate_level_segments", 0) for r in mine) / len(segs))
        if segs else None,
    }


def _fmt(v) -> str:
    if v is None:
        return "-"
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenarios", type=Path, default=None)
    ap.add_argument("--planners", default="astar,grover")
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--depth", type=int, default=3)
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    folder = scenario_dir(args.scenarios)
    files = sorted(folder.glob("*.xml")) if folder.is_dir() else []
    if args.limit:
        files = files[:args.limit]
    if not files:
        print(f"bench_commonroad: no CommonRoad scenarios in {folder}: skipped")
        return 0
    try:
        import commonroad_dc.feasibility.solution_checker  # noqa: F401
    except ImportError:
        print("bench_commonroad: the commonroad extra is not installed: skipped")
        return 0
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    from qlattice_planner.server.process import warm_up
    warm_up()    # the imports and caches of the first plan are not any scenario's time
    rows = []
    for path in files:
        for planner in planners:
            row = run_one(path, planner, args.timeout, args.depth, args.seed)
            rows.append(row)
            if not args.json:
                print(f"{row['scenario']:28s} {planner:6s} {row['status']:10s} "
                      f"plan {_fmt(row.get('planning_time_s'))} s  load {row['load_s']:.1f} s  "
                      f"JB1 {_fmt(row.get('cost_JB1'))}  q {_fmt(row.get('segment_qubits'))}  "
                      f"{row.get('message', '')[:90]}", flush=True)
    sums = [summary(rows, p) for p in planners]
    if args.json:
        print(json.dumps({"rows": rows, "summary": sums}, default=str))
        return 0
    print()
    print("| planner | scenarios | found | checker-valid | time median / p95 (s) | JB1 median "
          "| Grover segments | widths (qubits) | gate-level share |")
    print("|---|---|---|---|---|---|---|---|---|")
    for s in sums:
        print(f"| {s['planner']} | {s['scenarios']} | {s['found']} | {s['checker_valid']} | "
              f"{_fmt(s['time_median_s'])} / {_fmt(s['time_p95_s'])} | "
              f"{_fmt(s['cost_JB1_median'])} | {s['segments']} | {s['widths']} | "
              f"{_fmt(s['gate_level_share'])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
