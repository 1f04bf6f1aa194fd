"""``qlattice-plan noise-sweep``: when does Grover lattice planning stop beating random?

P(valid) of the gate-level circuit under depolarizing noise against t and the
two-qubit error P2, per offline fake IBM device, and the largest P2 that still
beats random guessing, beside M/N, the noiseless sin^2 law and the error budget.
Progress goes to stderr when it is a terminal (tqdm), never into ``--json`` output.
"""

from __future__ import annotations

import argparse
import sys

from ..noise.spec import DEFAULT_P1_RATIO
from ..params import Device
from ..scenario import Scenario
from .args import check_written, int_range, plot_file, positive_int
from .output import print_json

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
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a probability, got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability in 0..1, got {text!r}")
    return value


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
    p.add_argument("--seed", type=int, default=-1, help="-1: random")
    p.add_argument("--device", choices=Device.values(), default="CPU", help="Aer device")
    p.add_argument("--plot", type=plot_file, default=None,
                   help="write the figure to this picture file (.png, .svg, .pdf, ...)")


class _Progress:
    """tqdm bar over the points, on stderr, only on a terminal."""

    def __init__(self, total: int) -> None:
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="point", file=sys.stderr, desc="noise-sweep",
                            leave=False, dynamic_ncols=True)
        self.started = 0

    def __call__(self, label: str) -> None:
        if self.bar is None:
            return
        if self.started:
            self.bar.update(1)
        if self.started >= self.bar.total:
            self.bar.total = self.started + 1
        self.started += 1
        self.bar.set_postfix_str(label)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.update(1)
            self.bar.close()


def cmd_noise_sweep(scenario: Scenario, args: argparse.Namespace) -> int:
    from ..noise.devices import canonical_device_name
    from ..studies.noise_sweep import NoiseSweep, log_grid, run_report  # Qiskit: when run
    devices = [canonical_device_name(n) for n in args.devices]
    p2_values = args.p2 or log_grid(per_decade=args.per_decade)
    grid = None if args.no_threshold else log_grid(per_decade=args.threshold_per_decade)
    sweep = NoiseSweep(scenario, args.iterations_range, args.trajectories, args.shots,
                       None if args.seed < 0 else args.seed, args.device)
    progress = _Progress(len(p2_values) + len(devices) + (3 if grid else 0))
    try:
        out = run_report(sweep, p2_values, devices, grid, args.p1_ratio, args.readout, progress)
    finally:
        progress.close()
    if args.plot:
        from ..plots.noise import plot_noise_sweep
        plot_noise_sweep(out, args.plot, title=f"{scenario.name}: {out['circuit_qubits']} "
                                                f"qubits, {args.trajectories} trajectories")
        check_written(args.plot)
    if args.json:
        print_json(out)
        return 0
    _print_report(out)
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


def _print_report(out: dict) -> None:
    guess = out["random_guess"]
    print(f"scenario {out['scenario']}: {out['circuit_qubits']}-qubit circuit, gate-level "
          f"(cx+u, depolarizing) on Aer; M = {out['num_solutions']} of N = "
          f"{out['search_space']} (classical reference), M/N = {guess:.4f}, T = "
          f"{out['optimal_t']}; {out['trajectories']} noise trajectories per point")
    ts = out["iterations"]
    header = "  P2        " + "".join(f"  t={t:<6d}" for t in ts) + "  best"
    print(header)
    print("  sin^2     " + "".join(f"  {p:<8.4f}" for p in out["sin2_law"]))
    print("  noiseless " + "".join(f"  {p:<8.4f}" for p in out["noiseless_gate_level"]))
    for point in out["points"] + out["devices"]:
        v = point["verdict"]
        name = f"{point['p2']:<9.3g}" if point["p2"] is not None else point["model"][7:][:9]
        cells = "".join(f"  {r['p_valid']:<8.4f}" for r in point["rows"])
        print(f"  {name:<9} {cells}  t={v['best_t']} {v['verdict']} "
              f"[{v['low']:.4f}, {v['high']:.4f}] ({point['seconds']:.1f} s)")
    for point in out["devices"]:
        row = next(r for r in point["rows"] if r["iterations"] == point["verdict"]["best_t"])
        noise = point["noise"]
        print(f"  {point['model']}: {noise.get('device_qubits')}-qubit device, "
              f"{point['simulated_qubits']} qubits simulated; at t={row['iterations']}: "
              f"depth {row['depth']}, {row['two_qubit_gates']} two-qubit gates "
              f"({', '.join(noise.get('two_qubit_gates', []))}), budget F = "
              f"{row['budget_fidelity']:.3g}")
    if out["threshold"] is not None:
        th = out["threshold"]
        budget = th["budget_p2"]
        print(f"threshold: {out['threshold_text']}; error budget alone: "
              f"{'below the grid' if budget is None else f'{budget:.2g}'}"
              f"{'' if th['monotone'] else ' (verdicts not monotone in P2: see JSON)'}")
