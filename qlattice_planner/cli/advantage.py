"""``qlattice-plan advantage``: would Grover planning beat classical search, and where?

For a scenario (default: the reference), a ``--map`` segment, or ``--curve`` (growing
lattices and depths of the reference primitives): N, M, b_max and b_avg (the paper's
condition b_avg > sqrt(b_max)), expected oracle calls against A* expansions and random
sampling, and in time: BBHT's calls x the fault-tolerant runtime of one Grover
iteration against the measured classical times, with Babbush et al.'s break-even
time per classical expansion. ``--plot`` draws the curve.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..quantum import fault_tolerant as ft
from ..results import as_json
from ..scenario import Scenario
from ..studies.advantage import (
    NAV2_DIFF,
    AdvantageCurve,
    AdvantageRow,
    ProblemSpec,
    Spread,
    advantage_curve,
    default_specs,
    map_segment,
)
from .args import (
    check_written,
    int_range,
    plot_file,
    pose_values,
    positive_float,
    positive_int,
)
from .output import UsageError, print_json
from .tasks import add_task_args, task_engine


def _sizes(text: str) -> list[tuple[int, int]]:
    out = []
    for part in text.split(","):
        try:
            w, h = (int(v) for v in part.lower().split("x"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected WxH[,WxH...], got {text!r}") from None
        if w < 1 or h < 1:
            raise argparse.ArgumentTypeError(f"lattice sizes must be positive, got {part!r}")
        out.append((w, h))
    return out


def add_advantage_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("what to compare")
    g.add_argument("--curve", action="store_true",
                   help="growing lattices and depths of the reference primitives instead of "
                        "the scenario")
    g.add_argument("--depths", type=int_range, default=list(range(2, 9)),
                   help="depths of --curve, e.g. 2-8")
    g.add_argument("--sizes", type=_sizes, default=[(4, 8), (8, 16), (16, 32)],
                   help="lattice sizes of --curve, e.g. 4x8,8x16")
    g.add_argument("--density", type=float, default=0.15,
                   help="obstacle probability per cell of --curve")
    g.add_argument("--seed", type=int, default=0, help="seed of --curve's obstacles and goals")
    g.add_argument("--map", type=Path, default=None,
                   help="a map (map_server YAML or Moving AI .map): its first segment")
    g.add_argument("--start", type=pose_values, help="--map: X,Y[,YAW] in metres")
    g.add_argument("--goal", type=pose_values, help="--map: X,Y in metres")
    g.add_argument("--depth", type=positive_int, default=4, help="--map: segment depth")
    g.add_argument("--resolution", type=positive_float, default=0.05,
                   help="--map: lattice cell size in metres")
    g.add_argument("--robot-radius", type=float, default=0.0, help="--map: inflation, metres")
    g.add_argument("--primitives", type=Path, default=NAV2_DIFF,
                   help="--map: primitive file (default: Nav2's diff lattice)")
    e = p.add_argument_group("fault-tolerant estimate")
    e.add_argument("--qubit-model", choices=ft.QUBIT_MODELS, default="qubit_gate_ns_e3")
    e.add_argument("--qec-scheme", choices=ft.QEC_SCHEMES, default="surface_code")
    e.add_argument("--error-budget", type=float, default=1e-3)
    p.add_argument("--repeats", type=positive_int, default=5,
                   help="timing rounds per point at least (more until the verdicts are "
                        "stable; median and interquartile range)")
    add_task_args(p)
    p.add_argument("--plot", type=plot_file, default=None,
                   help="write the figure to this picture file (.png, .svg, .pdf)")


def _specs(scenario: Scenario, args: argparse.Namespace) -> list[ProblemSpec | Scenario]:
    if args.curve and args.map is not None:
        raise UsageError("qlattice-plan advantage: --curve and --map exclude each other")
    if args.curve:
        return list(default_specs(args.depths, args.sizes, args.density, args.seed))
    if args.map is not None:
        if args.start is None or args.goal is None:
            raise UsageError("qlattice-plan advantage: --map needs --start and --goal")
        start = (args.start[0], args.start[1], args.start[2] if len(args.start) == 3 else None)
        return [map_segment(args.map, start, (args.goal[0], args.goal[1]), args.depth,
                            args.resolution, args.robot_radius, args.primitives)]
    return [scenario]


def _fmt(x: float | None, unit: str = "") -> str:
    return "-" if x is None else f"{x:.3g}{unit}"


def _spread(s: Spread | None) -> str:
    return "-" if s is None else f"{s.median:.3g} s (IQR {s.q1:.3g}-{s.q3:.3g} s)"


def _print_row(r: AdvantageRow) -> None:
    cond = ">" if r.paper_condition else "<="
    print(f"{r.label}: N = {r.search_space:,} ({r.codes_per_step} codes per step), M = "
          f"{r.num_solutions:,}; b_avg {r.b_avg:.2f} {cond} sqrt(b_max) = "
          f"{math.sqrt(r.b_max):.2f} (b_max = {r.b_max} primitives leaving a configuration); "
          f"circuit {r.circuit_qubits} qubits, {r.iteration_cx:,} CX per iteration")
    print(f"  work: BBHT {_fmt(r.bbht_calls)} oracle calls (M known {_fmt(r.known_m_calls)}), "
          f"A* {r.astar_expansions:,} expansions, random sampling "
          f"{_fmt(r.random_guesses)} guesses; the oracle is built from {r.oracle_states:,} "
          "reachable states")
    print(f"  time: Grover {_fmt(r.quantum_s, ' s')} ({_fmt(r.iteration_runtime_s, ' s')} per "
          f"iteration, {r.physical_qubits or '-'} physical qubits), A* "
          f"{_spread(r.astar_spread_s)}, random {_spread(r.random_spread_s)}; "
          f"{r.timing_rounds} timing rounds")
    print(f"  verdict: against A* {r.verdict_astar.value}, against random sampling "
          f"{r.verdict_random.value}")
    if r.break_even_s is not None:
        print(f"  break-even time per A* expansion {_fmt(r.break_even_s, ' s')} (measured "
              f"{_fmt(r.astar_s_per_expansion, ' s')}, x {_fmt(r.astar_speedup)})")


def _print_curve(curve: AdvantageCurve) -> None:
    for row in curve.rows:
        _print_row(row)
    for c in (curve.astar, curve.random):
        where = c.measured or "at none of these points"
        if c.slopes is None:
            ext = "too few search-space sizes to extrapolate"
        elif c.extrapolated_n is None:
            ext = (f"the fitted lines (log time vs log N, slopes quantum {c.slopes[0]:.2f}, "
                   f"classical {c.slopes[1]:.2f}) do not cross beyond the data")
        else:
            ext = (f"the fitted lines (slopes {c.slopes[0]:.2f} vs {c.slopes[1]:.2f}) would "
                   f"cross at N ~ {c.extrapolated_n:.3g} (an extrapolation)")
        print(f"crossover against {c.against}: {where}; {ext}")


def _point_key(spec: ProblemSpec | Scenario) -> str:
    """What identifies a point in a checkpoint's header."""
    if isinstance(spec, ProblemSpec):
        return repr(spec)
    return f"{spec.name} {spec.lattice.width}x{spec.lattice.height} d{spec.depth} " \
           f"{spec.start} {spec.goals} {int(spec.occupied.sum())} occupied"


def cmd_advantage(scenario: Scenario, args: argparse.Namespace) -> int:
    assumptions = ft.Assumptions(args.qubit_model, args.qec_scheme, args.error_budget)
    specs = _specs(scenario, args)
    progress = None
    if not args.json and sys.stderr.isatty() and len(specs) > 1:
        def progress(label: str) -> None:
            print(f"advantage: {label}", file=sys.stderr, flush=True)
    arguments = {"points": [_point_key(s) for s in specs], "assumptions": as_json(assumptions),
                 "estimator": ft.estimator_version()}
    with task_engine(args, "advantage", arguments, "advantage") as engine:
        curve = advantage_curve(specs, assumptions, args.repeats, progress, engine)
    if args.plot:
        from ..plots.advantage import plot_advantage
        plot_advantage(curve, args.plot)
        check_written(args.plot)
    if args.json:
        print_json({**as_json(curve), "estimator": ft.estimator_version(),
                    "plot": None if args.plot is None else str(args.plot)})
        return 0
    if not ft.available():
        print("fault-tolerant estimates skipped: the resource estimator is not installed "
              "(pip install 'qlattice_planner[ft]')")
    _print_curve(curve)
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


__all__ = ["add_advantage_args", "cmd_advantage"]
