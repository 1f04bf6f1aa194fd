#!/usr/bin/env python3
"""Oracle calls to the first valid trajectory: BBHT, counting + optimal, random sampling, A*.

On the reference scenario and on 20 seeded random-obstacle variants of it
(4x8, {low, high}, start (0,0,low), goal (1,5), depth 3, each obstacle cell
with probability 0.2, kept when a solution exists):

- **bbht**: mean oracle calls (Grover iterations, one measurement per round)
  until the first valid measurement, over ``--runs`` seeds, beside BBHT's exact
  expectation for that M (a small dynamic program over its rounds) and the
  published bound (9/2) sqrt(N/M);
- **counting + optimal**: quantum counting (2**c - 1 calls) then single
  measurements after T(M~) iterations;
- **random sampling**: classical guessing, N/M evaluations expected;
- **A\\***: classical node expansions of the lattice A* (``qlattice-plan astar``).

The quantum rows run on the ``ideal`` emulator, whose output law is exactly
the gate-level circuit's (the test suite checks this against aer-statevector);
one row repeats the reference on aer-statevector, gate-level, as a check.

    python -m benchmarks.bench_oracle_calls [--runs 200] [--gate-level-runs 40]
"""

from __future__ import annotations

import argparse
import math
import statistics

import numpy as np

from qlattice_planner.backends import make_backend
from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.planning.bbht import bbht_expected_bound, bbht_expected_calls
from qlattice_planner.scenario import default_scenario_path, load_scenario


def scenarios(count: int, density: float = 0.2) -> list:
    base = load_scenario(default_scenario_path())
    out = [("reference", base)]
    rng = np.random.default_rng(2026)
    while len(out) < count + 1:
        occ = rng.random(base.occupied.shape) < density
        occ[base.start.y, base.start.x] = False
        for g in base.goals:
            occ[g.y, g.x] = False
        sc = base.with_changes(occupied=occ)
        if enumerate_sequences(sc).num_solutions:
            out.append((f"random {len(out)}", sc))
    return out


def mean_calls(scenario, backend: str, policy: str, runs: int,
               with_error: bool = False) -> tuple[float, float] | tuple[float, float, float]:
    config = PlannerConfig(backend=backend, policy=policy)
    runner = make_backend(backend, scenario, config.limits)  # one oracle for all seeds
    calls, found = [], 0
    for seed in range(runs):
        res = plan(scenario, PlannerConfig(backend=backend, policy=policy, seed=seed),
                   backend=runner)
        calls.append(res.accounting.oracle_calls)
        found += res.found
    mean = statistics.mean(calls)
    if with_error:
        return mean, statistics.stdev(calls) / math.sqrt(runs), found / runs
    return mean, found / runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--gate-level-runs", type=int, default=200,
                        help="seeds of the reference on both samplers (the same seeds)")
    parser.add_argument("--scenarios", type=int, default=20)
    args = parser.parse_args(argv)
    rows = []
    for name, sc in scenarios(args.scenarios):
        enum = enumerate_sequences(sc)
        n, m = enum.search_space, enum.num_solutions
        bbht, ok_b = mean_calls(sc, "ideal", "bbht", args.runs)
        count, ok_c = mean_calls(sc, "ideal", "counting", args.runs)
        rows.append({"name": name, "N": n, "M": m, "bbht": bbht, "ok_b": ok_b,
                     "exact": bbht_expected_calls(m, n), "bound": bbht_expected_bound(m, n),
                     "counting": count, "ok_c": ok_c, "random": n / m,
                     "astar": astar(sc).expansions})
    ref = load_scenario(default_scenario_path())
    k = args.gate_level_runs
    gate, gate_se, ok_g = mean_calls(ref, "aer-statevector", "bbht", k, with_error=True)
    emu, emu_se, _ = mean_calls(ref, "ideal", "bbht", k, with_error=True)
    exact_ref = bbht_expected_calls(16, 512)
    lines = ["| scenario | N | M | BBHT mean calls | BBHT exact expectation | (9/2) sqrt(N/M) "
             "| counting + optimal mean calls | random sampling N/M | A* expansions |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['N']} | {r['M']} | {r['bbht']:.2f} | {r['exact']:.2f} "
                     f"| {r['bound']:.2f} | {r['counting']:.1f} | {r['random']:.1f} | "
                     f"{r['astar']} |")
    rnd = rows[1:]
    lines.append(f"| median of the {len(rnd)} random | | "
                 f"{statistics.median(r['M'] for r in rnd):g} | "
                 f"{statistics.median(r['bbht'] for r in rnd):.2f} | "
                 f"{statistics.median(r['exact'] for r in rnd):.2f} | "
                 f"{statistics.median(r['bound'] for r in rnd):.2f} | "
                 f"{statistics.median(r['counting'] for r in rnd):.1f} | "
                 f"{statistics.median(r['random'] for r in rnd):.1f} | "
                 f"{statistics.median(r['astar'] for r in rnd):g} |")
    found = min(min(r["ok_b"], r["ok_c"]) for r in rows)
    text = "\n".join(lines) + (
        f"\n\nBBHT and counting rows: {args.runs} seeds each on `ideal` (the same seeds for every "
        f"scenario, so scenarios with equal M and N give equal rows: BBHT's behaviour depends on "
        f"nothing else); the worst scenario found a valid trajectory in {found:.0%} of its runs.\n\n"
        f"Reference, seeds 0..{k - 1} on both samplers: BBHT's exact expectation "
        f"{exact_ref:.2f} oracle calls; measured {gate:.2f} ± {gate_se:.2f} on aer-statevector "
        f"(gate-level, found in {ok_g:.0%}) and {emu:.2f} ± {emu_se:.2f} on ideal (emulated); "
        f"± is the standard error of the mean. The two samplers draw different outcomes from "
        f"the same exact distribution (seeded differently), so their means differ by sampling "
        f"error only.\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
