#!/usr/bin/env python3
"""The spatiotemporal lattice's tables (issue 17 phase 1): what V per step costs.

- **Tables**: the static V/P/cost tables (``build_tables``) beside the V_k of every step
  (``build_step_tables``, numpy over all steps at once) on the reference (4x8x2), a window
  of the Nav2 diff lattice (81x81 cells x 16 headings, 7 primitives) and an open 256x256x16
  lattice, with 0..20 random two-cell cars (velocity up to 2 cells per step).
- **Classical reference**: the enumeration and A* on the static reference and on
  ``crossing.yaml`` (the spatiotemporal ones), and with ``--baseline PATH`` the static
  reference on another checkout (``main``) beside this one, each in fresh subprocesses
  of the same run, alternately.

    python -m benchmarks.bench_step_tables [--repeats 5] [--baseline /work/main] [--write]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

from benchmarks.common import ROOT, median_s, run_in_checkout

NAV2_DIFF = ROOT / "config" / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"


def classical_rows(repeats: int, moving: bool) -> dict:
    """Median seconds of the static tables, the enumeration and A* (the reference; with
    ``moving`` also crossing.yaml)."""
    from qlattice_planner.classical import astar, enumerate_sequences
    from qlattice_planner.lattice import build_tables
    from qlattice_planner.scenario import default_scenario_path, load_scenario

    cases = [("reference", default_scenario_path())]
    if moving:
        cases.append(("crossing", ROOT / "config" / "scenarios" / "crossing.yaml"))
    out = {}
    for name, path in cases:
        sc = load_scenario(path)
        out[name] = {
            "tables_s": median_s(lambda sc=sc: build_tables(sc.lattice, sc.primitives,
                                                            sc.occupied), repeats),
            # a fresh copy each time: its tables (per step) are built inside the timing
            "enumerate_s": median_s(lambda sc=sc: enumerate_sequences(sc.with_changes()),
                                    repeats),
            "astar_s": median_s(lambda sc=sc: astar(sc.with_changes()), repeats),
            "solutions": enumerate_sequences(sc).num_solutions,
            "expansions": astar(sc).expansions}
    return out


def cars(rng, lattice, count: int):
    from qlattice_planner.lattice import MovingObstacle

    out = []
    for i in range(count):
        x, y = int(rng.integers(lattice.width)), int(rng.integers(lattice.height))
        vx, vy = (int(v) for v in rng.integers(-2, 3, size=2))
        out.append(MovingObstacle(cells=((x, y), (x - 1, y)), velocity=(vx, vy), name=f"car{i}"))
    return tuple(out)


def table_rows(repeats: int, quick: bool) -> list[dict]:
    import numpy as np

    from qlattice_planner.lattice import Configuration, Lattice, build_step_tables, build_tables
    from qlattice_planner.scenario import Goal, Scenario, default_scenario_path, load_scenario
    from qlattice_planner.scenario.loader import load_primitive_file

    ref = load_scenario(default_scenario_path())
    nav2 = load_primitive_file(NAV2_DIFF)
    cases = [("reference 4x8x2", ref.lattice, ref.primitives, 3, (1,))]
    cases.append(("Nav2 diff window 81x81x16", Lattice(81, 81, nav2.classes), nav2, 4,
                  (0, 1, 5, 20)))
    if not quick:
        cases.append(("open 256x256x16", Lattice(256, 256, nav2.classes), nav2, 6, (5,)))
    rows = []
    rng = np.random.default_rng(17)
    for name, lattice, prims, depth, counts in cases:
        occupied = np.zeros((lattice.height, lattice.width), dtype=bool)
        static_s = median_s(lambda: build_tables(lattice, prims, occupied), repeats)
        static = build_tables(lattice, prims, occupied)
        for count in counts:
            sc = Scenario(lattice, prims, Configuration(0, 0, 0), (Goal(1, 1),), depth, occupied,
                          moving_obstacles=cars(rng, lattice, count))
            occ_s = median_s(lambda sc=sc: sc.moving_occupancy(depth), repeats)
            occ = sc.moving_occupancy(depth)
            step_s = median_s(lambda occ=occ: build_step_tables(lattice, prims, static, occ),
                              repeats)
            tables = build_step_tables(lattice, prims, static, occ)
            rows.append({"case": name, "configurations": lattice.num_configurations,
                         "steps": depth, "obstacles": count, "static_s": static_s,
                         "occupancy_s": occ_s, "step_s": step_s,
                         "entries": int(tables.valid.size) if count else 0,
                         "removed": int(np.count_nonzero(static.valid[None] & ~tables.valid))})
    return rows


def render(rows: list[dict], classical: dict, baseline: dict | None, load: str) -> str:
    lines = [f"Run of {time.strftime('%Y-%m-%d')}, {load}; medians of repeated builds.", "",
             "### V per step: static tables vs the step tables of moving obstacles", "",
             "| lattice | configurations | steps | cars | static tables (s) | occupancy (s) "
             "| V_k of all steps (s) | step / static | entries | moves removed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["step_s"] / r["static_s"] if r["static_s"] else float("nan")
        lines.append(f"| {r['case']} | {r['configurations']:,} | {r['steps']} | {r['obstacles']} "
                     f"| {r['static_s']:.4f} | {r['occupancy_s']:.5f} | {r['step_s']:.4f} "
                     f"| {ratio:.2f} | {r['entries']:,} | {r['removed']:,} |")
    lines += ["", "### Classical reference: static (this branch, and the baseline checkout) "
              "and spatiotemporal", "",
              "| scenario | code | static tables (s) | tables + enumeration (s) "
              "| tables + A* (s) | solutions | A* expansions |", "|---|---|---|---|---|---|---|"]
    named = [("this branch (in process)", classical)]
    if baseline:
        named += [(f"{code} (subprocess, median of 3)", result) for code, result in baseline.items()]
    for code, result in named:
        for name, r in result.items():
            lines.append(f"| {name} | {code} | {r['tables_s']:.5f} | {r['enumerate_s']:.5f} "
                         f"| {r['astar_s']:.5f} | {r['solutions']} | {r['expansions']} |")
    return "\n".join(lines) + "\n"


def static_in_subprocess(checkout: Path, repeats: int) -> dict:
    """:func:`classical_rows` of the static reference with another checkout's package."""
    proc = run_in_checkout(checkout, ["-m", "benchmarks.bench_step_tables", "--static-json",
                                      "--repeats", str(repeats)], ROOT, check=True)
    return json.loads(proc.stdout)


def _median_rows(results: list[dict]) -> dict:
    """Per scenario and figure, the median over several subprocess runs."""
    out: dict = {}
    for name in results[0]:
        out[name] = {key: statistics.median(r[name][key] for r in results)
                     for key in results[0][name]}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="no 256x256 lattice")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout (e.g. main) to time the static reference on")
    parser.add_argument("--static-json", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args(argv)
    if args.static_json:  # run by --baseline in the other checkout's interpreter
        print(json.dumps(classical_rows(args.repeats, moving=False)))
        return 0
    baseline = None
    if args.baseline is not None:  # both checkouts in fresh subprocesses, alternately
        runs: dict[Path, list[dict]] = {ROOT: [], args.baseline: []}
        for _ in range(3):
            for checkout, results in runs.items():
                results.append(static_in_subprocess(checkout, args.repeats))
        baseline = {"this branch": _median_rows(runs[ROOT]),
                    "baseline": _median_rows(runs[args.baseline])}
    load = f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    text = render(table_rows(args.repeats, args.quick), classical_rows(args.repeats, True),
                  baseline, load)
    print(text)
    if args.write:
        from benchmarks.common import write_section
        print(f"written to {write_section(text, 'bench_step_tables')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
