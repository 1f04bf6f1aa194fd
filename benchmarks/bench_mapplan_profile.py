#!/usr/bin/env python3
"""Where a whole-map plan's time goes, this checkout beside another (e.g. main), one run.

    python -m benchmarks.bench_mapplan_profile [--baseline /work/main] [--repeats 3]

For a ~10 m route on a real map (nav2_depot, from ../shared/data/maps; skipped when absent)
each checkout plans with its own defaults (config/planner.yaml) in a fresh subprocess:
the import time of the command line (``python -X importtime`` of ``qlattice_planner.cli``,
and whether Qiskit was imported), then the plan under cProfile, its time split by what the
profile attributes to oracle synthesis (quantum.boolean / quantum.oracle.builder),
emulation (backends.emulated), the oracle layout, the cost-to-go, the reachability check,
the window tables and the smoother. Prints one markdown table; medians over ``--repeats``
plans (the first plan of a process is a warm-up and reported apart).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from benchmarks.common import ROOT, SHARED_DATA, run_in_checkout

SHARED = SHARED_DATA
MAP = SHARED / "maps" / "nav2_depot" / "depot.yaml"
START, GOAL = (3.0, 3.0, 0.0), (12.5, 5.0, 1.57)

CHILD = r"""
import cProfile, json, pstats, statistics, sys, time
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.params import config_dir, default
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.scenario import load_primitive_file
m = load_map_yaml(sys.argv[2])
radius = float(default("robot_radius"))
grid = map_to_occupied(m, max(float(default("lattice_resolution")), m.resolution_m),
                       int(default("occupied_threshold")), False, radius)
prims = load_primitive_file(config_dir() / default("primitives_file"))
opts = MapPlanOptions(prims, config=PlannerConfig(seed=1), timeout_s=None)
s, g = json.loads(sys.argv[3]), json.loads(sys.argv[4])
GROUPS = {"synthesis": ("quantum/boolean.py", "quantum/oracle/builder.py"),
          "emulation": ("backends/emulated.py",), "layout": ("quantum/oracle/layout.py",
          "quantum/oracle/machine.py", "quantum/oracle/order.py"),
          "cost-to-go": ("costtogo.py:grid_cost_to_go", "costtogo.py:request_cost_to_go"),
          "reachability": ("_reachability_check",), "window tables": ("build_tables",
          "reach_tables", "motions.py:reach"), "smoother": ("smooth_path",)}
rows = []
for k in range(1 + int(sys.argv[5])):
    prof = cProfile.Profile()
    t = time.perf_counter()
    prof.enable()
    r = plan_on_map(grid, Pose2D(*s), Pose2D(*g), opts)
    prof.disable()
    wall = time.perf_counter() - t
    st = pstats.Stats(prof).stats
    share = {}
    for group, keys in GROUPS.items():
        best = 0.0
        for (fname, _, func), (cc, nc, tt, ct, callers) in st.items():
            label = fname.replace("\\", "/") + ":" + func
            if any(key in label for key in keys):
                # the outermost matching frame: its cumulative time, callers not matching
                if not any(any(key in (c[0] + ":" + c[2]) for key in keys) for c in callers):
                    best += ct
        share[group] = best
    total_prof = max(st[k][3] for k in st if k[2] == "plan_on_map")
    rows.append({"wall": wall, "profiled": total_prof, "reached": r.reached,
                 "length_m": r.length_m, "segments": len(r.segments),
                 "backend": sorted({x.accounting.backend for q in r.segments for x in q.runs}), **share})
print(json.dumps(rows))
"""


def run(root: str, repeats: int) -> dict:
    imp = run_in_checkout(Path(root), ["-X", "importtime", "-c", "import qlattice_planner.cli"])
    lines = [ln for ln in imp.stderr.splitlines() if ln.startswith("import time:") and "self" not in ln]
    total = sum(int(ln.split("|")[0].split(":")[1]) for ln in lines) / 1e6
    qiskit = any(ln.split("|")[-1].strip() == "qiskit" for ln in lines)
    out = run_in_checkout(Path(root), ["-c", CHILD, root, str(MAP), json.dumps(START),
                                       json.dumps(GOAL), str(repeats)], check=True)
    return {"import_s": total, "qiskit": qiskit, "plans": json.loads(out.stdout)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="", help="another checkout, e.g. /work/main")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if not MAP.is_file():
        print(f"skipped: {MAP} absent")
        return 0
    import statistics
    runs = [("this branch", str(ROOT))] + ([("baseline " + args.baseline, args.baseline)]
                                           if args.baseline else [])
    groups = ["synthesis", "emulation", "layout", "cost-to-go", "reachability",
              "window tables", "smoother"]
    print(f"nav2_depot, start {START}, goal {GOAL}, each checkout's defaults, seed 1; "
          f"seconds, median of {args.repeats} plans after a warm-up (cProfile on: about 1.5x "
          "the plain time)\n")
    print("| checkout | CLI import s (qiskit?) | reached, length m, segments | backend | plan s "
          "(first plan) | " + " | ".join(groups) + " |")
    print("|---" * (5 + len(groups)) + "|")
    for name, root in runs:
        got = run(root, args.repeats)
        plans = got["plans"]
        later = plans[1:] or plans
        med = {k: statistics.median(p[k] for p in later) for k in ["profiled"] + groups}
        p0 = later[0]
        print(f"| {name} | {got['import_s']:.2f} ({'yes' if got['qiskit'] else 'no'}) | "
              f"{p0['reached']}, {p0['length_m']:.2f}, {p0['segments']} | "
              f"{', '.join(p0['backend'])} | {med['profiled']:.2f} ({plans[0]['profiled']:.2f}) | "
              + " | ".join(f"{med[g]:.2f}" for g in groups) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
