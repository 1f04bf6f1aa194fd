#!/usr/bin/env python3
"""Advantage benchmark: Grover lattice planning against A* and random sampling, in time.

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md
between the ``bench_advantage`` markers; ``--plot`` writes the figure.

    python -m benchmarks.bench_advantage [--depths 2-8] [--sizes 4x8,8x16,16x32]
        [--density 0.15] [--seed 0] [--maps 3] [--plot out/advantage.png] [--quick] [--write]

Points (``qlattice_planner.studies.advantage``, each an independent task): the
reference scenario; growing lattices of the reference primitives ({low, high}, the
start at the middle of the bottom row, obstacles with probability ``--density``,
the goal at the end of a seeded random walk of d primitives) at every depth; and
the first depth-4 segment of a plan on ``--maps`` shared maps (Nav2 diff lattice,
5 cm cells), skipped without the data set. Per point: N, M, b_avg against
sqrt(b_max), BBHT's expected oracle calls, A* expansions, N/M guesses, the
fault-tolerant runtime of one Grover iteration (Microsoft's resource estimator,
qubit_gate_ns_e3, surface code, error budget 1e-3), the measured classical times,
and Babbush et al.'s break-even time per classical expansion.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import sys
import time
from pathlib import Path

from benchmarks.common import ROOT, shared_data
from qlattice_planner.quantum import fault_tolerant as ft
from qlattice_planner.scenario import default_scenario_path, load_scenario
from qlattice_planner.studies.advantage import (
    advantage_curve,
    default_specs,
    map_segment,
)

#: Maps of the map rows; the start is the free cell nearest 30 % / 30 % of the map,
#: heading 0, the goal the free cell nearest 70 % / 60 %.
MAP_POINTS = ("maps/turtlebot3_world/map.yaml", "maps/nav2_depot/depot.yaml",
              "maps/nav2_warehouse/warehouse.yaml")


def _free_point(grid, fx: float, fy: float) -> tuple[float, float]:
    """Metres of the free lattice cell nearest the fractions (fx, fy) of the grid."""
    import numpy as np
    free = np.argwhere(~grid.occupied)
    target = np.array([fy * grid.height, fx * grid.width])
    y, x = free[np.argmin(((free - target) ** 2).sum(axis=1))]
    r = grid.lattice_resolution_m
    return grid.origin_xy_m[0] + (x + 0.5) * r, grid.origin_xy_m[1] + (y + 0.5) * r


def map_point(path: Path):
    from qlattice_planner.maps import load_map_yaml, map_to_occupied
    grid = map_to_occupied(load_map_yaml(path), 0.05)
    sx, sy = _free_point(grid, 0.3, 0.3)
    gx, gy = _free_point(grid, 0.7, 0.6)
    return map_segment(path, (sx, sy, 0.0), (gx, gy), 4)



def _int_range(text: str) -> list[int]:
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def _sizes(text: str) -> list[tuple[int, int]]:
    return [tuple(int(v) for v in part.split("x")) for part in text.split(",")]  # type: ignore


def _g(x: float | None, digits: int = 3) -> str:
    return "–" if x is None else f"{x:.{digits}g}"


def render(curve, seconds: float, assumptions: ft.Assumptions) -> str:
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average {os.getloadavg()[0]:.1f} at the end; "
             f"{seconds:.0f} s in all. Estimator: {ft.estimator_version()}, "
             f"{assumptions.qubit_model}, {assumptions.qec_scheme}, error budget "
             f"{assumptions.error_budget:g}. Grover = BBHT's expected oracle calls x the "
             "runtime of one Grover iteration (oracle and diffuser); A* = expansions x the "
             "measured time per expansion (heuristic precomputed); random = N/M x the "
             "measured time of one classical check. Break-even = Grover / A* expansions "
             "(Babbush et al. 2021): a classical expansion faster than that wins.", "",
             "| point | N | M | b_avg vs sqrt(b_max) | qubits | CX / iteration | BBHT calls | "
             "A* expansions | N/M | FT s / iteration | physical qubits | Grover s | A* s | "
             "random s | break-even s / expansion | A* time / expansion | A* faster by | "
             "random faster by |", "|" + "---|" * 18]
    for r in curve.rows:
        cond = ">" if r.paper_condition else "<="
        lines.append(
            f"| {r.label} | {r.search_space:,} | {r.num_solutions:,} | {r.b_avg:.2f} {cond} "
            f"{math.sqrt(r.b_max):.2f} | {r.circuit_qubits} | {r.iteration_cx:,} | "
            f"{_g(r.bbht_calls)} | {r.astar_expansions:,} | {_g(r.random_guesses)} | "
            f"{_g(r.iteration_runtime_s)} | {format(r.physical_qubits, ',') if r.physical_qubits else '–'} "
            f"| {_g(r.quantum_s)} | {_g(r.astar_s)} | {_g(r.random_s)} | {_g(r.break_even_s)} | "
            f"{_g(r.astar_s_per_expansion)} | {_g(r.astar_speedup)} | {_g(r.random_speedup)} |")
    lines += ["", "| crossover against | first point where Grover is faster | log-log fits "
              "(slope Grover, classical) | extrapolated crossing N |", "|---|---|---|---|"]
    for c in (curve.astar, curve.random):
        slopes = "–" if c.slopes is None else f"{c.slopes[0]:.2f}, {c.slopes[1]:.2f}"
        lines.append(f"| {c.against} | {c.measured or 'none'} | {slopes} | "
                     f"{_g(c.extrapolated_n) if c.extrapolated_n else 'none beyond the data'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depths", type=_int_range, default=list(range(2, 9)))
    parser.add_argument("--sizes", type=_sizes, default=[(4, 8), (8, 16), (16, 32)])
    parser.add_argument("--density", type=float, default=0.15)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--maps", type=int, default=3, help="map segments (0..3)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--plot", type=Path, default=ROOT / "out" / "advantage.png")
    parser.add_argument("--quick", action="store_true", help="4x8, depths 2-4, one map")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = parser.parse_args(argv)
    if not ft.available():
        print("bench_advantage: the resource estimator (qdk) is not installed; the quantum "
              "times are left out", file=sys.stderr)
    depths, sizes, n_maps = ((list(range(2, 5)), [(4, 8)], 1) if args.quick
                             else (args.depths, args.sizes, args.maps))
    specs: list = [load_scenario(default_scenario_path())]
    specs += default_specs(depths, sizes, args.density, args.seed)
    data = shared_data()
    if data is not None:
        for rel in MAP_POINTS[:n_maps]:
            if (data / rel).is_file():
                specs.append(map_point(data / rel))
    assumptions = ft.Assumptions()
    t0 = time.perf_counter()
    curve = advantage_curve(specs, assumptions, args.repeats,
                            progress=lambda label: print(f"  {label}", file=sys.stderr,
                                                         flush=True))
    seconds = time.perf_counter() - t0
    if args.plot:
        from qlattice_planner.plots.advantage import plot_advantage
        plot_advantage(curve, args.plot)
    text = render(curve, seconds, assumptions)
    print(text)
    if args.write:
        from benchmarks.common import write_section
        flags = " ".join(sys.argv[1:] if argv is None else argv)
        header = (f"Recorded {datetime.date.today().isoformat()} by "
                  f"`bench_advantage.py {flags}`.\n\n")
        print(f"written to {write_section(header + text, marker='bench_advantage')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
