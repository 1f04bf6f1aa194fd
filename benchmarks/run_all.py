#!/usr/bin/env python3
"""Run every benchmark in one go and record their tables in docs/benchmarks.md.

    python -m benchmarks.run_all [--quick]

Each script prints a markdown table; this runs them one after the other (so
that their figures share one machine state) and replaces each script's
section of docs/benchmarks.md between ``<!-- NAME:begin/end -->`` markers.
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys

from benchmarks.common import ROOT, write_section

SCRIPTS = {
    "bench_grover": ["--repeats", "3"],
    "bench_ros": ["--goals", "20"],
    "bench_maps": ["--runs", "5"],
    "bench_mapplan": ["--pairs", "20", "--policies", "bbht,adaptive", "--auto-maps",
                      "turtlebot3_world", "--sweep", "--gate-level"],
    # about 25 min on the 2-core machine (resumable: --checkpoint keeps what was planned)
    "bench_nav2_protocol": ["--pairs", "100", "--real-pairs", "20", "--pictures", "docs/images"],
    "bench_mapplan_profile": ["--repeats", "3"],
    "bench_oracle": ["--repeats", "3"],
    "bench_aer_settings": ["--repeats", "3"],
    "bench_oracle_calls": ["--runs", "200"],
    "bench_auto": ["--seeds", "5"],
    "bench_step_tables": ["--repeats", "5"],
    "bench_moving": ["--repeats", "5", "--maps"],
    "bench_noise": ["--ref-trajectories", "128"],  # about 15 min on the 2-core machine
    "bench_advantage": [],
    "bench_tasks": ["--repeats", "3"],   # 1 vs 2 workers: wants a quiet machine
    "bench_cold_start": ["--repeats", "9"],
    "bench_commonroad": [],               # skips without CommonRoad scenarios
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer repeats, no largest-plan ladder (a smoke run)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    status = 0
    for name, extra in SCRIPTS.items():
        if args.quick:
            extra = {"bench_grover": ["--repeats", "1", "--no-ladder"],
                     "bench_ros": ["--goals", "5"], "bench_maps": ["--runs", "1"],
                     "bench_mapplan": ["--quick"], "bench_oracle": ["--quick"],
                     "bench_nav2_protocol": ["--pairs", "5", "--real-pairs", "2",
                                             "--checkpoint", "out/nav2_protocol_quick.jsonl"],
                     "bench_mapplan_profile": ["--repeats", "1"],
                     "bench_tasks": ["--repeats", "1", "--spin", "4", "--no-protocol"],
                     "bench_commonroad": ["--limit", "2"],
                     "bench_aer_settings": ["--repeats", "1", "--max-qubits", "20"],
                     "bench_oracle_calls": ["--runs", "40", "--gate-level-runs", "5",
                                            "--scenarios", "5"],
                     "bench_auto": ["--seeds", "2"],
                     "bench_step_tables": ["--repeats", "1", "--quick"],
                     "bench_moving": ["--repeats", "1", "--quick"],
                     "bench_noise": ["--quick"], "bench_advantage": ["--quick"],
                     "bench_cold_start": ["--repeats", "1"]}[name]
        print(f"== {name} {' '.join(extra)}", flush=True)
        proc = subprocess.run([sys.executable, "-m", f"benchmarks.{name}", *extra],
                              capture_output=True, text=True, cwd=ROOT)
        print(proc.stdout, end="")
        if proc.returncode != 0:
            print(proc.stderr, file=sys.stderr)
            status = 1
            continue
        if not args.no_write:
            stamp = datetime.date.today().isoformat()
            write_section(f"Recorded {stamp} by `python -m benchmarks.run_all` "
                          f"(`benchmarks.{name} {' '.join(extra)}`).\n\n{proc.stdout}", marker=name)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
