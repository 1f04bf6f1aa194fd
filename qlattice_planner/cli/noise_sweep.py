"""``qlattice-plan noise-sweep``: when does Grover lattice planning stop beating random?

P(valid) of the gate-level circuit under depolarizing noise against t and the
two-qubit error P2, per offline fake IBM device, and the largest P2 that still
beats random guessing, beside M/N, the noiseless sin^2 law and the error budget.
Every point is a task (``--workers``, ``--cluster``, ``--checkpoint``: :mod:`qlattice_planner.tasks`); the
``--json`` output is the same for any worker count. Progress goes to stderr when it is a
terminal (tqdm), never into ``--json`` output.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..noise.spec import DEFAULT_P1_RATIO
from ..params import Device
from ..results import as_json
from ..scenario import Scenario
from .args import check_written, checked_number, int_range, plot_file, positive_int
from .output import print_json
from .tasks import add_task_args, study_seed, task_engine

if TYPE_CHECKING:
    from ..studies.noise_report import NoiseSweepReport

#: Fake devices of the default sweep: a 127-qubit Eagle and a 133-qubit Heron.
DEFAULT_DEVICES = "fake_sherbrooke,fake_torino"


def _probability_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated probabilities, got "
                                         f"{text!r}") from None
    if not values or any(not 0.0 < v <= 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"expected probabilities in (0, 1], got {text!r}")
    return values


def _probability(text: str) -> float:
    return checked_number(text, float, lambda v: 0.0 <= v <= 1.0, "a probability in 0..1")


def _names(text: str) -> list[str]:
    return [] if text.strip().lower() in ("", "none") else [
        n.strip() for n in text.split(",") if n.strip()]


def add_noise_sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--p2", type=_probability_list, default=None,
                   help="two-qubit errors of the curves, e.g. 1e-4,1e-3,1e-2 (default: the "
                        "log grid of --per-decade from 1e-5 to 1e-1)")
    p.add_argument("--per-decade", type=positive_int, default=2,
                   help="points per factor 10 of the default P2 grid")
    p.add_argument("--threshold-per-decade", type=positive_int, default=4,
                   help="points per factor 10 of the threshold's binary-search grid")
    p.add_argument("--threshold-batch", type=positive_int, default=2,
                   help="grid points per round of the threshold search (1: binary search); "
                        "fixed, not the worker count, so every run visits the same points")
    p.add_argument("--no-threshold", action="store_true", help="skip the threshold search")
    p.add_argument("--p1-ratio", type=_probability, default=DEFAULT_P1_RATIO,
                   help="one-qubit error P1 = ratio x P2")
    p.add_argument("--readout", type=_probability, default=0.0,
                   help="readout flip probability of every point of the P2 grid")
    p.add_argument("--devices", type=_names, default=_names(DEFAULT_DEVICES),
                   help="fake devices, comma-separated, or none")
    p.add_argument("--trajectories", type=positive_int, default=100,
                   help="noise trajectories per point (each one shot's worth, or better)")
    p.add_argument("--shots", type=positive_int, default=1000,
                   help="measured shots behind the interval of exact (density-matrix) points")
    p.add_argument("--iterations", dest="iterations_range", type=int_range, default=None,
                   help="iteration counts, e.g. 0-6 (default 0..T+2)")
    p.add_argument("--seed", type=int, default=-1,
                   help="seed of the sweep; each point's seed is drawn from it and the "
                        "model's text (-1: random, reported; a resumed checkpoint's)")
    p.add_argument("--device", choices=Device.values(), default="CPU", help="Aer device")
    p.add_argument("--plot", type=plot_file, default=None,
                   help="write the figure to this picture file (.png, .svg, .pdf, ...)")
    add_task_args(p)


def cmd_noise_sweep(scenario: Scenario, args: argparse.Namespace) -> int:
    from ..noise.devices import canonical_device_name
    from ..studies.noise_report import run_report  # Qiskit: when run
    from ..studies.noise_sweep import NoiseSweep, log_grid
    devices = [canonical_device_name(n) for n in args.devices]
    p2_values = args.p2 or log_grid(per_decade=args.per_decade)
    grid = None if args.no_threshold else log_grid(per_decade=args.threshold_per_decade)
    seed = study_seed(args)
    sweep = NoiseSweep(scenario, args.iterations_range, args.trajectories, args.shots,
                       seed, args.device)
    arguments = {"scenario": scenario.name, "setup": sweep.setup.digest, "seed": seed,
                 "trajectories": args.trajectories, "shots": args.shots,
                 "iterations": list(sweep.iterations),
                 "p2": p2_values, "devices": devices, "threshold_grid": grid,
                 "threshold_batch": args.threshold_batch, "p1_ratio": args.p1_ratio,
                 "readout": args.readout}
    with task_engine(args, "noise-sweep", arguments, "noise-sweep") as engine:
        report = run_report(sweep, p2_values, devices, grid, args.p1_ratio, args.readout,
                            seed, engine, args.threshold_batch)
    if args.plot:
        from ..plots.noise import plot_noise_sweep
        plot_noise_sweep(report, args.plot, title=f"{scenario.name}: {report.circuit_qubits} "
                                                  f"qubits, {args.trajectories} trajectories")
        check_written(args.plot)
    if args.json:
        print_json(as_json(report))
        return 0
    _print_report(report)
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


def _print_report(report: NoiseSweepReport) -> None:
    b = report.baseline
    print(f"scenario {report.scenario}: {report.circuit_qubits}-qubit circuit, gate-level "
          f"(cx+u, depolarizing) on Aer; M = {b.num_solutions} of N = {b.search_space} "
          f"(classical reference), M/N = {b.random_guess:.4f}, T = {b.optimal_t}; "
          f"{report.trajectories} noise trajectories per point; seed {report.seed}")
    print("  P2        " + "".join(f"  t={t:<6d}" for t in b.iterations) + "  best")
    print("  sin^2     " + "".join(f"  {p:<8.4f}" for p in b.sin2))
    print("  noiseless " + "".join(f"  {p:<8.4f}" for p in b.gate_level))
    for point in report.points + report.devices:
        v = point.verdict
        name = f"{point.p2:<9.3g}" if point.p2 is not None else point.label[7:][:9]
        cells = "".join(f"  {r.p_valid:<8.4f}" for r in point.rows)
        print(f"  {name:<9} {cells}  t={v.best_t} "
              f"{'beats random' if v.beats_random else 'does not beat random'} "
              f"[{v.estimate.low:.4f}, {v.estimate.high:.4f}] p = {v.p_value:.2g} "
              f"({point.seconds:.1f} s)")
    for point in report.devices:
        row, noise = point.best_row, point.noise
        print(f"  {point.label}: {noise.get('device_qubits')}-qubit device, "
              f"{point.simulated_qubits} qubits simulated; at t={row.iterations}: "
              f"depth {row.depth}, {row.two_qubit_gates} two-qubit gates "
              f"({', '.join(noise.get('two_qubit_gates', []))}), budget F = "
              f"{row.budget_fidelity:.3g}")
    th = report.threshold
    if th is not None:
        budget = th.budget_p2
        print(f"threshold: {th.text}; error budget alone: "
              f"{'below the grid' if budget is None else f'{budget:.2g}'}; "
              f"{len(th.evaluated)} grid points in {th.rounds} rounds"
              f"{'' if th.monotone else ' (verdicts not monotone in P2: see JSON)'}")
    print(f"wall time {report.seconds:.1f} s, {report.compute_seconds:.1f} s of point "
          f"computation")
