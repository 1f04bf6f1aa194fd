#!/usr/bin/env python3
"""Where ``auto`` stops simulating gate-level: plan time by circuit width on aer-statevector.

One default plan (policy bbht, a fresh backend each time: oracle synthesis,
transpile and simulation, as a node request pays them) per seed, for open
lattices of growing circuit width with the reference primitives. The
default ``gate_level_max_qubits`` in ``config/planner.yaml`` is the widest
circuit whose median plan takes at most ``--budget`` seconds (2 s).

Beside it, the case that decides ``gate_level_max_seconds``: one plan whose
goal cannot be reached (y = 0 is left by every primitive), where BBHT runs to
its bound, and the backend's own estimate of BBHT's whole range (sqrt(N)
simulated iterations) that ``auto`` compares with ``gate_level_max_seconds``.

    python -m benchmarks.bench_auto [--seeds 5] [--budget 2.0]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from qlattice_planner.backends.aer import AerStatevectorBackend
from qlattice_planner.lattice import Lattice
from qlattice_planner.params import default
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.scenario import Goal, default_scenario_path, load_scenario

LATTICES = [(4, 8, 3), (8, 8, 3), (8, 16, 3), (4, 16, 4), (8, 16, 4), (16, 16, 4), (16, 32, 4)]


def scenario_for(width: int, height: int, depth: int):
    sc = load_scenario(default_scenario_path())
    goal_y = min(height - 1, 2 + 3 * (depth - 1) - 1)
    return sc.with_changes(lattice=Lattice(width, height, sc.lattice.classes),
                           occupied=np.zeros((height, width), dtype=bool), depth=depth,
                           goals=(Goal(1, goal_y),))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--budget", type=float, default=2.0)
    parser.add_argument("--stop-after", type=float, default=30.0,
                        help="stop at the first width whose median exceeds this (s)")
    args = parser.parse_args(argv)
    rows, widest_ok = [], 0
    for w, h, d in LATTICES:
        sc = scenario_for(w, h, d)
        width = build_oracle(sc).num_qubits
        times, calls, simulated = [], [], 0
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            res = plan(sc, PlannerConfig(backend="aer-statevector", policy="bbht", seed=seed,
                                         max_qubits=64))
            times.append(time.perf_counter() - t0)
            calls.append(res.accounting.oracle_calls)
            simulated = res.accounting.simulated_qubits
        est = AerStatevectorBackend(sc).estimate(math.ceil(math.sqrt(sc.search_space))).time_s
        t0 = time.perf_counter()
        none = plan(sc.with_changes(goals=(Goal(w - 1, 0),)),
                    PlannerConfig(backend="aer-statevector", policy="bbht", seed=0, max_qubits=64))
        none_s = time.perf_counter() - t0
        med = statistics.median(times)
        if med <= args.budget:
            widest_ok = max(widest_ok, width)
        rows.append((f"{w}x{h} d{d}", width, simulated, sc.search_space, med, max(times),
                     statistics.median(calls), none_s, none.accounting.oracle_calls, est))
        if med > args.stop_after:
            break
    limit = default("gate_level_max_seconds")
    lines = ["| lattice | circuit qubits | simulated qubits | search space | median plan (s) "
             "| max plan (s) | median oracle calls | no solution: plan (s) | its oracle calls "
             "| estimate of BBHT's range (s) | auto |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name, width, sim, space, med, worst, calls, none_s, none_calls, est in rows:
        auto = ("gate-level" if width <= default("gate_level_max_qubits") and est <= limit
                else "emulated")
        lines.append(f"| {name} | {width} | {sim} | {space} | {med:.2f} | {worst:.2f} | "
                     f"{calls:g} | {none_s:.2f} | {none_calls} | {est:.2f} | {auto} |")
    lines.append("")
    lines.append(f"Widest circuit with a median plan within {args.budget:g} s: {widest_ok} qubits "
                 f"(config/planner.yaml gate_level_max_qubits = {default('gate_level_max_qubits')}, "
                 f"gate_level_max_seconds = {limit:g}).")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
