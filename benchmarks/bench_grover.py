#!/usr/bin/env python3
"""Grover planner benchmark: reference sweep per backend, and the largest plan per backend.

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md
between the ``bench_grover`` markers. All variants run in one process, one
after the other, so their ratios are comparable on this shared machine.

    python -m benchmarks.bench_grover [--repeats 3] [--ladder-timeout 60] [--write]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import ROOT, median_time, write_section
from qlattice_planner.backends import make_backend
from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.scenario import default_scenario_path, load_scenario

BACKENDS = ["aer-statevector", "aer-mps", "emulated-oracle", "ideal"]
TARGETS_S = {"aer-statevector": 30.0, "aer-mps": 120.0, "emulated-oracle": 1.0, "ideal": 0.05}
TS = list(range(1, 8))
SHOTS = 1000
#: Statevector needs 16 B per amplitude: refuse wider circuits on a 24 GiB machine.
STATEVECTOR_MAX_QUBITS = 29


def reference_sweep(repeats: int) -> list[dict]:
    scenario = load_scenario(default_scenario_path())
    enum_t, enum = median_time(lambda: enumerate_sequences(scenario), max(5, repeats))
    astar_t, _ = median_time(lambda: astar(scenario), max(5, repeats))
    marked = enum.marked
    rows = [{"variant": "classical reference (enumeration + A*)", "seconds": enum_t + astar_t,
             "detail": f"enumeration {enum_t * 1e3:.2f} ms, A* {astar_t * 1e3:.2f} ms"}]
    for name in BACKENDS:
        cfg = PlannerConfig(backend=name)
        build_t, backend = median_time(lambda: make_backend(name, scenario, cfg.limits), 1)

        def one_simulation():
            return make_backend(name, scenario, cfg.limits).sweep(TS, SHOTS, seed=1)

        sweep_t, counts = median_time(one_simulation, repeats)
        valid = [sum(k for i, k in c.items() if marked[i]) for c in counts]
        rows.append({"variant": f"{name}: sweep, one simulation", "seconds": sweep_t,
                     "target": TARGETS_S[name], "qubits": backend.circuit_qubits,
                     "simulated": backend.simulated_qubits,
                     "detail": f"valid shots t=1..7: {valid}; backend build {build_t:.3f} s"})
        if name != "ideal":
            reps = 1 if name == "aer-mps" else repeats

            def seven_runs():
                b = make_backend(name, scenario, cfg.limits)
                run = getattr(b, "run_shots", b.sample)  # Aer's own measurement where it has one
                return [run(t, SHOTS, seed=t) for t in TS]

            runs_t, counts = median_time(seven_runs, reps)
            valid = [sum(k for i, k in c.items() if marked[i]) for c in counts]
            rows.append({"variant": f"{name}: 7 separate runs, simulator shots",
                         "seconds": runs_t, "target": TARGETS_S[name],
                         "qubits": backend.circuit_qubits, "simulated": backend.simulated_qubits,
                         "detail": f"valid shots: {valid}"})
    return rows


def ladder_scenarios(directory: Path) -> list[tuple[str, Path]]:
    """Growing problems with the reference primitives: lattice, depth (open lattices)."""
    prims = ROOT / "config" / "primitives" / "paper_velocity.yaml"
    out = []
    for width, height, depth in [(4, 8, 3), (8, 16, 3), (4, 8, 4), (2, 8, 5), (2, 16, 5),
                                 (4, 16, 4), (8, 16, 4), (16, 16, 4),
                                 (16, 32, 4), (32, 32, 4), (4, 16, 5), (8, 32, 5), (4, 32, 6),
                                 (8, 32, 7), (8, 32, 8)]:
        goal_y = min(height - 1, 2 + 3 * (depth - 1) - 1)
        text = (f"name: w{width}h{height}d{depth}\n"
                f"lattice: {{width: {width}, height: {height}, classes: [low, high]}}\n"
                f"primitives: {prims}\nstart: [0, 0, low]\ngoals: [[1, {goal_y}]]\n"
                f"depth: {depth}\n")
        path = directory / f"w{width}h{height}d{depth}.yaml"
        path.write_text(text)
        out.append((path.stem, path))
    return out


def one_plan(path: str, backend: str) -> None:
    """Worker: plan once with the default policy (bbht), print the JSON (run in a
    subprocess with a timeout)."""
    from qlattice_planner.planning import plan
    scenario = load_scenario(path)
    t0 = time.perf_counter()
    res = plan(scenario, PlannerConfig(backend=backend, seed=1, max_qubits=64,
                                       max_memory_mb=20000))
    wall = time.perf_counter() - t0
    print(json.dumps({"status": res.status_name, "circuit": res.accounting.circuit_qubits,
                      "simulated": res.accounting.simulated_qubits, "fidelity": res.accounting.fidelity,
                      "space": res.accounting.search_space, "calls": res.accounting.oracle_calls,
                      "iterations": res.accounting.iterations_used, "seconds": wall}))


def ladder(timeout_s: float) -> list[dict]:
    """One default plan per rung, in order of circuit width, until one takes too long."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        rungs = []
        for name, path in ladder_scenarios(Path(tmp)):
            sc = load_scenario(path)
            rungs.append((build_oracle(sc).num_qubits, sc.search_space, name, path))
        rungs.sort()
        for backend in BACKENDS:
            for circuit, space, name, path in rungs:
                row = {"backend": backend, "scenario": name, "space": space, "circuit": circuit}
                if backend == "aer-statevector" and circuit > STATEVECTOR_MAX_QUBITS:
                    rows.append({**row, "result": f"skipped: {circuit} qubits exceed memory"})
                    break
                try:
                    proc = subprocess.run(
                        [sys.executable, "-m", "benchmarks.bench_grover", "--one", str(path),
                         backend],
                        capture_output=True, text=True, timeout=timeout_s, cwd=ROOT)
                except subprocess.TimeoutExpired:
                    rows.append({**row, "result": f"> {timeout_s:.0f} s"})
                    break
                if proc.returncode != 0:
                    last = (proc.stderr.strip().splitlines() or ["?"])[-1]
                    rows.append({**row, "result": f"failed: {last[:80]}"})
                    break
                out = json.loads(proc.stdout.strip().splitlines()[-1])
                rows.append({**row, "simulated": out["simulated"], "fidelity": out["fidelity"],
                             "result": f"{out['status']} in {out['seconds']:.2f} s, "
                                       f"{out['calls']} oracle calls"})
    return rows


def render(sweep_rows: list[dict], ladder_rows: list[dict]) -> str:
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; median of the stated repeats.", "",
             "### Reference sweep (t = 1..7, 1000 shots each)", "",
             "| variant | circuit qubits | simulated qubits | seconds | target | detail |",
             "|---|---|---|---|---|---|"]
    for r in sweep_rows:
        target = f"≤ {r['target']:g} s" if "target" in r else ""
        lines.append(f"| {r['variant']} | {r.get('qubits', '')} | {r.get('simulated', '')} | "
                     f"{r['seconds']:.3f} | {target} | {r['detail']} |")
    lines += ["", "### Largest plan per backend (default policy bbht, seed 1, one plan, "
              "whole process in a subprocess with a time limit)", "",
              "| backend | scenario | search space | circuit qubits | simulated qubits | fidelity "
              "| result |", "|---|---|---|---:|---:|---|---|"]
    for r in ladder_rows:
        lines.append(f"| {r['backend']} | {r['scenario']} | 2^{r['space'].bit_length() - 1} | "
                     f"{r['circuit']} | {r.get('simulated', '')} | {r.get('fidelity', '')} | "
                     f"{r['result']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ladder-timeout", type=float, default=60.0)
    parser.add_argument("--no-ladder", action="store_true")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    parser.add_argument("--one", nargs=2, metavar=("SCENARIO", "BACKEND"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        one_plan(*args.one)
        return 0
    sweep_rows = reference_sweep(args.repeats)
    ladder_rows = [] if args.no_ladder else ladder(args.ladder_timeout)
    text = render(sweep_rows, ladder_rows)
    print(text)
    if args.write:
        print(f"written to {write_section(text, 'bench_grover')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
