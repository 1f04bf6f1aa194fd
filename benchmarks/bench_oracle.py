#!/usr/bin/env python3
"""Oracle benchmark: width, gates and build time, this tree against main's oracle.

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md
between the ``bench_oracle`` markers.

    python -m benchmarks.bench_oracle [--repeats 3] [--windows 40] [--pairs 3] [--quick]
                                      [--baseline COMMIT] [--write]

"new" is this tree; "old" is the oracle of ``--baseline`` (default
:data:`BASELINE_COMMIT`, main before issue 16), taken with ``git archive`` into a
temporary folder and run in a subprocess in the same run (nothing of it is kept).
Both count CX the same way: ``transpile(oracle.circuit(), basis cx+u, level 1,
qubits_initially_zero=False)`` (``quantum/resources.py`` of each tree).

Tables:

1. **Before / after**: qubits, CX and transpiled depth per oracle: the reference
   scenario at depth 2..6 (4x8, {low, high}, goal (1,5)), the cost-bounded
   reference (cost < 5.3), and one receding-horizon segment of the Nav2 diff lattice
   (16 headings, 5 cm cells) at depth 2..4 on the TurtleBot3 world (the window the
   primitives can reach from TurtleBot3's spawn pose, goals every free window cell
   closer to a far goal by 0.6 x depth x the longest step). New rows are verified bit
   by bit against the classical enumeration.
2. **Real maps, random windows**: ``--windows`` depth-4 Nav2 diff segments per
   shared map (random free start cell, heading and far goal, seed 1): circuit
   qubits new and old, and how many fit 24 qubits and the 20 of ``auto``'s
   gate-level limit.
3. **Real maps, the map planner's own segments**: ``--pairs`` start/goal pairs
   (about 5 m apart, seed 3) on three maps none of the tests uses, planned with
   ``plan_on_map`` (ideal backend, depth 4, Nav2 diff lattice, planner.yaml's
   0.1 m cells): the circuit width of every Grover run, new and old.

Rows on the shared maps are skipped when the data set is absent.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.common import ROOT, archived_tree, run_in_checkout, shared_data
from qlattice_planner.lattice import Configuration, Lattice
from qlattice_planner.scenario import (
    Goal,
    Scenario,
    default_scenario_path,
    load_primitive_file,
    load_scenario,
)

#: main before issue 16 (the oracle of issue 13: bit-field conf, one flag per step).
BASELINE_COMMIT = "740d42dd35a2425d26b0472be1211ad406bbcc03"
NAV2_DIFF = ROOT / "config" / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"
MAP_YAML = Path("maps") / "turtlebot3_world" / "map.yaml"
RESOLUTION_M = 0.05
START_XY_M = (-2.0, -0.5)
FAR_GOAL_XY_M = (2.0, -0.5)
GOAL_MARGIN = 0.6
REFERENCE_COST_BELOW = 5.3
#: Maps of the shared data set surveyed with random windows.
SURVEY_MAPS = ("turtlebot3_world/map.yaml", "nav2_depot/depot.yaml",
               "nav2_warehouse/warehouse.yaml", "f1tenth_vegas/vegas.yaml",
               "lse_arena/lse_arena.yaml", "nav2_smoothers_world/smoothers_world.yaml")
#: Maps of the planner survey: none of them is used by the test suite.
PLAN_MAPS = ("nav2_depot/depot.yaml", "nav2_warehouse/warehouse.yaml",
             "f1tenth_vegas/vegas.yaml")


def _grid(path: Path, resolution_m: float = RESOLUTION_M):
    from qlattice_planner.maps import load_map_yaml, map_to_occupied
    return map_to_occupied(load_map_yaml(path), resolution_m)


def nav2_segment(depth: int, data: Path) -> Scenario:
    """The fixed Nav2 segment of the TurtleBot3 world (see the module doc)."""
    grid = _grid(data / MAP_YAML)
    return segment_on(grid, depth, grid.world_to_cell(*START_XY_M), 0,
                      grid.world_to_cell(*FAR_GOAL_XY_M))


def segment_on(grid, depth: int, start: tuple[int, int], heading: int,
               far: tuple[int, int]) -> Scenario:
    """The segment of ``depth`` steps from lattice cell ``start`` towards cell ``far``."""
    from qlattice_planner.maps.lattice_builder import reach_box, window

    prims = load_primitive_file(NAV2_DIFF)
    step = prims.max_step_cells
    x0, y0, x1, y1 = reach_box(grid, start, depth, step)
    sub, (ox, oy) = window(grid, [(x0, y0), (x1, y1)], x1 - x0 + 1, y1 - y0 + 1)
    limit = math.dist(start, far) - GOAL_MARGIN * depth * step
    goals = tuple(Goal(x, y) for y in range(sub.height) for x in range(sub.width)
                  if not sub.occupied[y, x] and math.dist((x + ox, y + oy), far) <= limit)
    return Scenario(Lattice(sub.width, sub.height, prims.classes), prims,
                    Configuration(start[0] - ox, start[1] - oy, heading), goals, depth,
                    sub.occupied, f"nav2-diff-d{depth}")


def case_names(data: Path | None) -> list[str]:
    out = [f"reference d{d}" for d in (2, 3, 4, 5, 6)] + ["reference d3, cost < 5.3"]
    if data is not None:
        out += [f"nav2 diff d{d}" for d in (2, 3, 4)]
    return out


def case_scenario(name: str, data: Path | None) -> tuple[Scenario, float | None]:
    if name.startswith("nav2"):
        assert data is not None
        return nav2_segment(int(name[-1]), data), None
    depth = int(name.split()[1][1])
    bound = REFERENCE_COST_BELOW if "cost" in name else None
    return load_scenario(default_scenario_path()).with_changes(depth=depth), bound


# ---------------------------------------------------------------------------- one tree

def measure_case(name: str, data: Path | None, repeats: int, verify: bool) -> dict:
    """Width, gates, transpiled depth and build time of one oracle, in this process's tree."""
    from qlattice_planner.quantum.oracle import build_oracle, builder
    from qlattice_planner.quantum.resources import transpile_counts

    times = []
    for _ in range(repeats):
        scenario, bound = case_scenario(name, data)
        _ = scenario.tables
        builder._COVER_CACHE.clear()   # every build from scratch, as the old one in its process
        t0 = time.perf_counter()
        oracle = build_oracle(scenario, bound)
        times.append(time.perf_counter() - t0)
    counts = transpile_counts(oracle.circuit())
    out = {"qubits": oracle.num_qubits, "gates": len(oracle.gates), "cx": counts["cx"],
           "depth": counts["depth"], "build": statistics.median(times),
           "space": scenario.search_space,
           "registers": [[n, len(q)] for n, q in oracle.register_names]}
    if verify:
        out["verified"] = _verified(scenario, oracle, bound)
    return out


def _verified(scenario, oracle, bound) -> bool:
    import numpy as np

    from qlattice_planner.classical import enumerate_sequences
    from qlattice_planner.quantum.bitsim import run_oracle
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    enum = enumerate_sequences(scenario)
    expected = enum.marked if bound is None else enum.marked & (enum.cost < bound - 1e-9)
    return check.clean and bool(np.array_equal(check.marked, expected))


def window_widths(data: Path, maps: list[str], count: int, seed: int = 1) -> dict:
    """Circuit qubits of ``count`` random depth-4 windows per map (oracle_layout)."""
    import numpy as np

    from qlattice_planner.quantum.oracle import oracle_layout
    out = {}
    for name in maps:
        path = data / "maps" / name
        if not path.is_file():
            continue
        grid = _grid(path)
        free = np.argwhere(~grid.occupied)
        rng = np.random.default_rng(seed)
        widths = []
        for _ in range(count):
            (sy, sx), (fy, fx) = free[rng.integers(len(free), size=2)]
            scenario = segment_on(grid, 4, (int(sx), int(sy)), int(rng.integers(16)),
                                  (int(fx), int(fy)))
            widths.append(oracle_layout(scenario).num_qubits)
        out[name] = widths
    return out


def plan_widths(data: Path, maps: list[str], pairs: int, seed: int = 3) -> dict:
    """Circuit qubits of every Grover run of ``plan_on_map`` (ideal backend, depth 4)."""
    import numpy as np

    from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
    from qlattice_planner.maps import load_map_yaml, map_to_occupied
    from qlattice_planner.planning import PlannerConfig
    prims = load_primitive_file(NAV2_DIFF)
    out = {}
    for name in maps:
        path = data / "maps" / name
        if not path.is_file():
            continue
        map_data = load_map_yaml(path)
        grid = map_to_occupied(map_data, 0.1)
        free = np.argwhere(~grid.occupied)
        rng = np.random.default_rng(seed)
        widths, segments, reached = [], 0, 0
        for _ in range(pairs):
            for _ in range(200):   # a free pair about 5 m apart
                (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
                if 4.0 <= 0.1 * math.dist((sx, sy), (gx, gy)) <= 6.0:
                    break
            ox, oy = grid.origin_xy_m
            start = Pose2D(ox + (sx + 0.5) * 0.1, oy + (sy + 0.5) * 0.1,
                           float(rng.uniform(-math.pi, math.pi)))
            goal = Pose2D(ox + (gx + 0.5) * 0.1, oy + (gy + 0.5) * 0.1, None)
            config = PlannerConfig(backend="ideal", policy="bbht", shots=8, seed=5)
            options = MapPlanOptions(prims, depth=4, config=config, max_segments=40)
            try:
                result = plan_on_map(grid, start, goal, options)
            except Exception as exc:  # an unplannable pair: say so, go on
                print(f"{name}: pair skipped ({exc})", file=sys.stderr)
                continue
            runs = [r for s in result.segments for r in s.runs] + list(result.unused_runs)
            widths += [r.accounting.circuit_qubits for r in runs]
            segments += len(result.segments)
            reached += bool(result.reached)
        out[name] = {"widths": widths, "segments": segments, "reached": reached}
    return out


def old_worker(tree: str, job: str) -> None:
    """Run one job with the old tree (``job``: JSON with ``kind`` and its arguments)."""
    spec = json.loads(job)
    data = Path(spec["data"]) if spec.get("data") else None
    if spec["kind"] == "case":
        result = measure_case(spec["name"], data, 1, verify=False)
    elif spec["kind"] == "windows":
        assert data is not None
        result = window_widths(data, spec["maps"], spec["count"])
    else:
        assert data is not None
        result = plan_widths(data, spec["maps"], spec["pairs"])
    print(json.dumps(result))


def run_old(tree: Path | None, job: dict, timeout_s: float) -> dict | None:
    if tree is None:
        return None
    try:
        proc = run_in_checkout(tree, ["-m", "benchmarks.bench_oracle", "--old-worker",
                                      str(tree), json.dumps(job)], ROOT, timeout_s=timeout_s)
    except subprocess.TimeoutExpired:
        return {"error": f"> {timeout_s:.0f} s"}
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1][:100]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------- tables

def _spread(values: list[int]) -> str:
    if not values:
        return "–"
    return f"{min(values)} / {statistics.median(values):g} / {max(values)}"


def render(cases: list[tuple[str, dict, dict | None]], windows: tuple[dict, dict | None],
           plans: tuple[dict, dict | None], repeats: int, commit: str,
           data: Path | None) -> str:
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average {os.getloadavg()[0]:.1f} at the end. "
             f"new: this tree, median of {repeats} builds (cover cache cleared before each); "
             f"old: commit `{commit[:7]}` (main "
             "before issue 16), same run, one build in a subprocess. CX and depth after "
             "`transpile(basis cx+u, level 1)` (`quantum/resources.py` of each tree).", ""]
    if data is None:
        lines += ["Nav2 and map rows skipped: the shared data set is absent.", ""]
    lines += ["### Before / after: the oracle", "",
              "| oracle | N | qubits new / old | CX new / old | depth new / old | "
              "build s new / old | registers new | verified (new) |",
              "|---|---|---|---|---|---|---|---|"]
    for name, new, old in cases:
        o = old if old and "qubits" in old else None
        regs = " ".join(f"{n}:{k}" for n, k in new["registers"])
        lines.append(
            f"| {name} | 2^{new['space'].bit_length() - 1} | {new['qubits']} / "
            f"{o['qubits'] if o else '–'} | {new['cx']:,} / {format(o['cx'], ',') if o else '–'} "
            f"| {new['depth']:,} / {format(o['depth'], ',') if o else '–'} | "
            f"{new['build']:.3f} / {format(o['build'], '.3f') if o else '–'} | {regs} | "
            f"{'yes' if new['verified'] else '**NO**'} |")
    new_w, old_w = windows
    if new_w:
        lines += ["", "### Real maps, random depth-4 windows of the Nav2 diff lattice", "",
                  "| map | windows | qubits new min / median / max | old | <= 24 new / old | "
                  "<= 20 new / old |", "|---|---|---|---|---|---|"]
        for name, widths in new_w.items():
            ow = (old_w or {}).get(name, [])
            lines.append(f"| {name.split('/')[0]} | {len(widths)} | {_spread(widths)} | "
                         f"{_spread(ow)} | {sum(w <= 24 for w in widths)} / "
                         f"{sum(w <= 24 for w in ow) if ow else '–'} | "
                         f"{sum(w <= 20 for w in widths)} / "
                         f"{sum(w <= 20 for w in ow) if ow else '–'} |")
    new_p, old_p = plans
    if new_p:
        lines += ["", "### Real maps the tests never use: the map planner's own segments "
                  "(depth 4, Nav2 diff, 0.1 m cells, ideal backend)", "",
                  "| map | pairs reached | segments | Grover runs | qubits new min / median / max "
                  "| old | runs <= 20 qubits new / old |", "|---|---|---|---|---|---|---|"]
        for name, p in new_p.items():
            o = (old_p or {}).get(name, {})
            ow = o.get("widths", [])
            lines.append(f"| {name.split('/')[0]} | {p['reached']} | {p['segments']} | "
                         f"{len(p['widths'])} | {_spread(p['widths'])} | {_spread(ow)} | "
                         f"{sum(w <= 20 for w in p['widths'])} / "
                         f"{sum(w <= 20 for w in ow) if ow else '–'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--windows", type=int, default=40, help="random windows per map")
    parser.add_argument("--pairs", type=int, default=3, help="planned pairs per map")
    parser.add_argument("--baseline", default=BASELINE_COMMIT, help="commit of the old oracle")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per old job")
    parser.add_argument("--quick", action="store_true", help="1 repeat, 5 windows, 1 pair")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    parser.add_argument("--old-worker", nargs=2, metavar=("TREE", "JOB"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.old_worker:
        old_worker(*args.old_worker)
        return 0
    repeats, n_windows, n_pairs = ((1, 5, 1) if args.quick
                                   else (args.repeats, args.windows, args.pairs))
    data = shared_data(MAP_YAML)
    with archived_tree(args.baseline) as tree:
        cases = []
        for name in case_names(data):
            new = measure_case(name, data, repeats, verify=True)
            old = run_old(tree, {"kind": "case", "name": name, "data": str(data or "")},
                          args.timeout)
            cases.append((name, new, old))
            print(f"{name}: new {new['qubits']} qubits / {new['cx']} CX, old "
                  f"{(old or {}).get('qubits')} / {(old or {}).get('cx')}", file=sys.stderr,
                  flush=True)
        windows: tuple[dict, dict | None] = ({}, None)
        plans: tuple[dict, dict | None] = ({}, None)
        if data is not None:
            t0 = time.perf_counter()
            windows = (window_widths(data, list(SURVEY_MAPS), n_windows),
                       run_old(tree, {"kind": "windows", "maps": list(SURVEY_MAPS),
                                      "count": n_windows, "data": str(data)}, args.timeout))
            print(f"windows: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            plans = (plan_widths(data, list(PLAN_MAPS), n_pairs),
                     run_old(tree, {"kind": "plans", "maps": list(PLAN_MAPS), "pairs": n_pairs,
                                    "data": str(data)}, args.timeout))
            print(f"plans: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    text = render(cases, windows, plans, repeats, args.baseline, data)
    print(text)
    if args.write:
        import datetime

        from benchmarks.common import write_section
        flags = " ".join(sys.argv[1:] if argv is None else argv)
        header = f"Recorded {datetime.date.today().isoformat()} by `bench_oracle.py {flags}`.\n\n"
        print(f"written to {write_section(header + text, marker='bench_oracle')}")
    return 0 if all(new["verified"] for _, new, _ in cases) else 1


if __name__ == "__main__":
    raise SystemExit(main())
