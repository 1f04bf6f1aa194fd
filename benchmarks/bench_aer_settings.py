#!/usr/bin/env python3
"""Aer settings per circuit width and load: fusion on/off, 1 or all threads, old vs tuned.

Times one simulation of t Grover iterations (probabilities saved at the end)
for Grover circuits of growing width built from the reference primitives,
with every combination of fusion and threads, once on the idle machine and
once while busy-loop processes load every core. Also times the reference
sweep (t = 1..7, probabilities saved after each iteration) with Aer's default
settings on the old circuit form (MCX with control states, the whole circuit
transpiled) against the tuned settings on the native X-frame block, in the
same run. The rules in ``qlattice_planner/backends/aer_settings.py`` are read
off these tables; the last column compares the cost model of
``backends/estimates.py`` with the measurement.

    python -m benchmarks.bench_aer_settings [--repeats 3] [--max-qubits 24]
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from qiskit import transpile
from qiskit_aer import AerSimulator

from benchmarks.common import busy_cores, median_s
from qlattice_planner.backends.aer import AerStatevectorBackend
from qlattice_planner.backends.aer_settings import aer_options
from qlattice_planner.lattice import Lattice
from qlattice_planner.quantum.grover import grover_circuit, plain_block, repeated_circuit
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.scenario import default_scenario_path, load_scenario

#: (width, height, depth) of the lattices, open (no obstacles), reference primitives.
LADDER = [(4, 8, 3), (8, 8, 3), (8, 16, 4), (4, 16, 4), (16, 16, 4), (16, 32, 4)]
VARIANTS = [("fusion on, all threads", {}),
            ("fusion off, all threads", {"fusion_enable": False}),
            ("fusion on, 1 thread", {"max_parallel_threads": 1}),
            ("fusion off, 1 thread", {"fusion_enable": False, "max_parallel_threads": 1})]


def scenario_for(width: int, height: int, depth: int):
    sc = load_scenario(default_scenario_path())
    return sc.with_changes(lattice=Lattice(width, height, sc.lattice.classes),
                           occupied=np.zeros((height, width), dtype=bool), depth=depth)


def width_table(max_qubits: int, repeats: int, iterations: int, loaded: bool) -> list[dict]:
    rows = []
    for w, h, d in LADDER:
        scenario = scenario_for(w, h, d)
        oracle = build_oracle(scenario)
        backend = AerStatevectorBackend(scenario, oracle)
        if backend.simulated_qubits > max_qubits:
            continue
        row = {"lattice": f"{w}x{h} d{d}", "circuit": oracle.num_qubits,
               "simulated": backend.simulated_qubits, "times": {}}
        for label, opts in VARIANTS:
            sim = AerSimulator(method="statevector", **opts)
            block = plain_block(oracle, sim)
            qc = repeated_circuit(block, iterations, measure=False, saves=[iterations])
            row["times"][label] = median_s(lambda: sim.run(qc, shots=1).result(), repeats)
        chosen = aer_options("statevector", backend.simulated_qubits)
        row["rule"] = ("fusion " + ("on" if chosen["fusion_enable"] else "off") + ", "
                       + ("1 thread" if chosen["max_parallel_threads"] == 1 else "all threads"))
        row["estimate"] = backend.estimate(iterations).time_s
        row["loaded"] = loaded
        rows.append(row)
    return rows


def reference_sweep(repeats: int) -> dict:
    scenario = load_scenario(default_scenario_path())
    oracle = build_oracle(scenario)
    old_sim = AerSimulator(method="statevector")
    old = transpile(grover_circuit(oracle, 7, measure=False, save_each=True), old_sim,
                    optimization_level=1, seed_transpiler=0)
    tuned_backend = AerStatevectorBackend(scenario, oracle)
    tuned_sim = tuned_backend.simulator
    tuned = repeated_circuit(tuned_backend.block, 7, measure=False, save_each=True)
    t_old = median_s(lambda: old_sim.run(old, shots=1).result(), repeats)
    t_tuned = median_s(lambda: tuned_sim.run(tuned, shots=1).result(), repeats)
    ops = (sum(old.count_ops().values()), sum(tuned.count_ops().values()))
    return {"old_s": t_old, "tuned_s": t_tuned, "ops": ops,
            "tuned_options": dict(tuned_backend.options)}


def render(sweeps: list[tuple[str, dict]], rows: list[dict], iterations: int) -> str:
    lines = [f"Machine: {os.cpu_count()} cores; medians of the stated repeats.", "",
             "### Reference sweep (t = 1..7, one simulation): Aer defaults on the old circuit "
             "vs the tuned settings on the native block, same run", "",
             "| machine | old (s) | tuned (s) | speed-up | ops old / tuned | tuned settings |",
             "|---|---:|---:|---:|---|---|"]
    for state, s in sweeps:
        opts = s["tuned_options"]
        lines.append(f"| {state} | {s['old_s']:.3f} | {s['tuned_s']:.3f} | "
                     f"{s['old_s'] / s['tuned_s']:.2f}x | {s['ops'][0]} / {s['ops'][1]} | "
                     f"fusion {'on' if opts['fusion_enable'] else 'off'}, threads "
                     f"{opts.get('max_parallel_threads', 0) or 'all'} |")
    lines += ["", f"### Seconds per simulation of {iterations} iterations, native block, by "
              "width and settings", "",
              "| machine | lattice | circuit qubits | simulated qubits | "
              + " | ".join(label for label, _ in VARIANTS)
              + " | best | rule in force | estimate (s) |",
              "|---|---|---:|---:|" + "---:|" * len(VARIANTS) + "---|---|---:|"]
    for r in rows:
        best = min(r["times"], key=r["times"].get)
        lines.append(f"| {'loaded' if r['loaded'] else 'idle'} | {r['lattice']} | {r['circuit']} "
                     f"| {r['simulated']} | "
                     + " | ".join(f"{r['times'][label]:.3f}" for label, _ in VARIANTS)
                     + f" | {best} | {r['rule']} | {r['estimate']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--max-qubits", type=int, default=24)
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args(argv)
    cores = os.cpu_count() or 1
    sweeps = [("idle", reference_sweep(args.repeats))]
    rows = width_table(args.max_qubits, args.repeats, args.iterations, loaded=False)
    with busy_cores(cores):
        sweeps.append((f"loaded ({cores} busy processes)", reference_sweep(args.repeats)))
        rows += width_table(args.max_qubits, args.repeats, args.iterations, loaded=True)
    text = render(sweeps, rows, args.iterations)
    print(text)
    if args.write:
        from benchmarks.common import write_section
        write_section(text, marker="bench_aer_settings")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
