#!/usr/bin/env python3
"""``qlattice-plan plan --timeout``: how long after its limit a command answers, idle and with
busy processes beside it, side by side with another checkout.

Prints a markdown table and, with ``--write``, records it in docs/benchmarks.md between the
``bench_cli_timeout`` markers.

    python -m benchmarks.bench_cli_timeout [--runs 5] [--limit 2] [--busy 0,4]
        [--baseline ../main] [--write]

Each run is a fresh ``python -m qlattice_planner plan --map`` of a free corridor 4 x 1000
cells of 0.5 m (the reference primitives, depth 3) on the slow gate-level backend
``aer-statevector``, which plans for far longer than the limit. Per tree and load: the
wall time from launching the process to its exit (this benchmark's clock), how many runs
answered within the limit + 0.25 s, the exit status, and the time the command reported
itself. The trees alternate run by run, so a change of load hits both alike.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.common import (
    busy_cores,
    checkout_env,
    checkout_python,
    compared_trees,
    markdown_table,
    write_section,
)

MARGIN_S = 0.25


def corridor(folder: Path, cells: int = 1000) -> Path:
    """A free corridor 4 cells wide, ``cells`` long, 0.5 m cells (map_server files)."""
    (folder / "corridor.pgm").write_bytes(b"P5\n4 %d\n255\n" % cells + bytes([254]) * (4 * cells))
    (folder / "corridor.yaml").write_text(
        "image: corridor.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return folder / "corridor.yaml"


def command(tree: Path, map_yaml: Path, limit_s: float) -> list[str]:
    prims = tree / "config" / "primitives" / "paper_velocity.yaml"
    return [checkout_python(tree), "-m", "qlattice_planner", "plan", "--map", str(map_yaml),
            "--start", "1.25,0.75", "--goal", "0.75,497.5", "--primitives", str(prims),
            "--lattice-resolution", "0.5", "--robot-radius", "0", "--depth", "3",
            "--goal-tolerance", "0", "--seed", "1", "--backend", "aer-statevector",
            "--timeout", f"{limit_s:g}", "--json"]


Run = tuple[float, int, float | None, str, float | None]


def one_run(tree: Path, map_yaml: Path, limit_s: float) -> Run:
    """Wall seconds launch to exit, exit status, the reported total time, the status, and
    when the work started (this tree's answer only; None otherwise)."""
    t0 = time.perf_counter()
    done = subprocess.run(command(tree, map_yaml, limit_s), env=checkout_env(tree), cwd=tree,
                          capture_output=True, text=True, timeout=600)
    wall = time.perf_counter() - t0
    try:
        doc = json.loads(done.stdout)
    except json.JSONDecodeError:
        return wall, done.returncode, None, "no JSON: " + done.stderr.strip()[-120:], None
    times = doc.get("time") or {}
    return (wall, done.returncode, times.get("total_s"), str(doc.get("status")),
            times.get("work_started_s"))


def measure(trees: dict[str, Path], busy: list[int], runs: int, limit_s: float
            ) -> list[list[object]]:
    rows: list[list[object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        map_yaml = corridor(Path(tmp))
        for n_busy in busy:
            results: dict[str, list[Run]] = {t: [] for t in trees}
            with busy_cores(n_busy):
                load = os.getloadavg()[0]
                for _ in range(runs):
                    for name, tree in trees.items():
                        results[name].append(one_run(tree, map_yaml, limit_s))
            for name, res in results.items():
                walls = [r[0] for r in res]
                reported = [r[2] for r in res if r[2] is not None]
                within = sum(w <= limit_s + MARGIN_S for w in walls)
                started = [r[4] for r in res if r[4] is not None]
                late = sum(1 for r in res if r[3] == "TIMEOUT" and r[4] is None and name ==
                           "this tree")
                rows.append([name, n_busy, f"{load:.1f}", f"{statistics.median(walls):.2f}",
                             f"{max(walls):.2f}", f"{within} / {len(walls)}",
                             f"{statistics.median(reported):.2f} / {max(reported):.2f}"
                             if reported else "-",
                             f"{statistics.median(started):.2f}, {late} never" if started
                             else (f"{late} never" if late else "-"),
                             ", ".join(sorted({f"{r[3]} (exit {r[1]})" for r in res}))])
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--limit", type=float, default=2.0, help="the --timeout, seconds")
    parser.add_argument("--busy", default="0,4",
                        help="busy processes beside the runs, per condition, e.g. 0,4")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout measured side by side (e.g. ../main)")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args(argv)
    trees = compared_trees(args.baseline)
    busy = [int(b) for b in args.busy.split(",")]
    rows = measure(trees, busy, args.runs, args.limit)
    text = (f"`plan --map` of a 4 x 1000-cell corridor on aer-statevector with `--timeout "
            f"{args.limit:g}`, {args.runs} fresh processes per cell, the trees alternating, "
            f"{os.cpu_count()} cores; wall = launch to exit (this benchmark's clock), "
            f"reported = the command's own `time.total_s`; work started = when the command "
            f"forked its work (`time.work_started_s`; never: the limit had passed while the "
            f"interpreter started).\n\n"
            + markdown_table(["tree", "busy processes", "load at start", "wall median s",
                              "wall max s", f"within {args.limit:g} + {MARGIN_S} s",
                              "reported median / max s", "work started median s",
                              "answers"], rows, "lrrrrrrrl"))
    print(text)
    if args.write:
        doc = write_section(text, "bench_cli_timeout")   # its section: ## bench_cli_timeout
        print(f"written to {doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
