#!/usr/bin/env python3
"""Cold start of ``qlattice-plan``: ``--help`` wall time, and the CPU a cold ``plan --map`` /
``astar --map`` spends before it starts planning, side by side with another checkout.

Prints a markdown table and, with ``--write``, records it in docs/benchmarks.md between the
``bench_cold_start`` markers.

    python -m benchmarks.bench_cold_start [--repeats 9] [--baseline ../main] [--write]

Every sample is a fresh interpreter (``python -c``) with ``PYTHONPATH`` naming the tree
measured, so the two trees never share one process; the samples of both trees alternate,
so a change of the machine's load hits both alike. ``--help`` is the wall time of the whole
process (the target: <= 0.3 s on an idle machine), and its CPU time, which is what an idle
machine's wall time would be. "CPU before planning" is the process's
CPU time (``time.process_time``: interpreter start, imports, map loading, lattice building)
at the moment the planner function is called, and whether Qiskit was imported by then.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import time
from pathlib import Path

from benchmarks.common import (
    ROOT,
    archived_tree,
    compared_trees,
    markdown_table,
    run_in_checkout,
    write_section,
)

LSE = ROOT / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml"
MAP_ARGS = ["--map", str(LSE), "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57",
            "--robot-radius", "0.1", "--json"]

#: Runs ``qlattice-plan argv...`` and prints, as the last stdout line, the CPU time and the
#: Qiskit modules at the moment the map planner was called.
PROBE = """
import json, sys, time
import qlattice_planner.cli.map_plan as mp
import qlattice_planner.mapplan.astar as ma
seen = {}
def hook(fn):
    def run(*a, **k):
        seen.setdefault('cpu_s', time.process_time())
        seen.setdefault('qiskit', any(m.split('.')[0] == 'qiskit' for m in sys.modules))
        return fn(*a, **k)
    return run
mp.plan_on_map = hook(mp.plan_on_map)
ma.plan_astar_on_map = hook(ma.plan_astar_on_map)
from qlattice_planner.cli import main
rc = main(sys.argv[1:])
print(json.dumps({'rc': rc, **seen}))
"""

COMMANDS = {
    "plan --map": ["plan", *MAP_ARGS, "--backend", "ideal", "--shots", "8", "--seed", "2"],
    "astar --map": ["astar", *MAP_ARGS],
}


def help_s(tree: Path) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one fresh ``python -m qlattice_planner
    --help``: on a loaded machine the CPU time is what an idle one would take."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run_in_checkout(tree, ["-m", "qlattice_planner", "--help"], check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def before_planning(tree: Path, argv: list[str]) -> tuple[float, bool]:
    """CPU seconds of a fresh ``qlattice-plan argv`` before planning, and whether Qiskit
    was imported by then."""
    done = run_in_checkout(tree, ["-c", PROBE, *argv], check=True)
    probe = json.loads(done.stdout.strip().splitlines()[-1])
    if probe["rc"] != 0 or "cpu_s" not in probe:
        raise RuntimeError(f"{tree}: {' '.join(argv[:2])} did not plan: {done.stderr[-300:]}")
    return float(probe["cpu_s"]), bool(probe["qiskit"])


def _spread(values: list[float]) -> str:
    q = statistics.quantiles(values, n=4) if len(values) > 1 else [values[0]] * 3
    return f"{statistics.median(values):.3f} ({q[0]:.3f}-{q[2]:.3f})"


def measure(trees: dict[str, Path], repeats: int) -> list[list[str]]:
    """Rows: what, then per tree the median (interquartile range) of ``repeats`` samples."""
    rows = []
    helps: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
    for _ in range(repeats):
        for name, tree in trees.items():
            helps[name].append(help_s(tree))
    rows.append(["`--help`, wall s"] + [_spread([h[0] for h in helps[n]]) for n in trees])
    rows.append(["`--help`, CPU s"] + [_spread([h[1] for h in helps[n]]) for n in trees])
    for label, argv in COMMANDS.items():
        cpu: dict[str, list[float]] = {name: [] for name in trees}
        qiskit: dict[str, bool] = {}
        for _ in range(repeats):
            for name, tree in trees.items():
                s, q = before_planning(tree, argv)
                cpu[name].append(s)
                qiskit[name] = qiskit.get(name, False) or q
        rows.append([f"`{label}`, CPU s before planning"] + [
            f"{_spread(cpu[n])}, Qiskit {'imported' if qiskit[n] else 'not imported'}"
            for n in trees])
    return rows


def table(trees: dict[str, Path], rows: list[list[str]], repeats: int) -> str:
    load = os.getloadavg()
    return (f"Median (interquartile range) of {repeats} fresh processes per cell, the trees "
            f"alternating; load average at the end {load[0]:.1f} / {load[1]:.1f} on "
            f"{os.cpu_count()} cores.\n\n" + markdown_table(["", *trees], rows))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout measured side by side (e.g. ../main)")
    parser.add_argument("--baseline-commit", default=None,
                        help="a commit of this repository measured side by side (git archive)")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args(argv)
    trees = compared_trees(args.baseline)
    with archived_tree(args.baseline_commit or "HEAD") as old:
        if args.baseline_commit is not None and old is not None:
            trees[f"commit {args.baseline_commit[:10]}"] = old
        text = table(trees, measure(trees, args.repeats), args.repeats)
    print(text)
    if args.write:
        doc = write_section(text, "bench_cold_start")
        print(f"written to {doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
