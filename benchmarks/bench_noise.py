#!/usr/bin/env python3
"""Noisy execution benchmark: when does Grover lattice planning stop beating random?

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md
between the ``bench_noise`` markers.

    python -m benchmarks.bench_noise [--ref-trajectories 32] [--small-trajectories 400]
                                     [--devices fake_sherbrooke,fake_torino] [--quick] [--write]

Scenarios: the reference (depth 3, 6 primitives plus null per class, 13 qubits) and three
smaller ones of the same lattice: depth 2 (goal (1, 2)) and 3 primitives per
class at depth 3 (goal (0, 3)), both N = 64, M = 4; 3 primitives at depth 2
(goal (1, 2)), N = 16, M = 2. Every point is a
gate-level Aer run of K noise trajectories (cx + u, depolarizing_error(P1, 1)
after every u and depolarizing_error(P2, 2) after every cx, P1 = P2 / 10) up to
t = T + 2, the exact distribution of every trajectory saved after every t
(``qlattice_planner.noise``). Fake devices (qiskit-ibm-runtime, offline): the
whole circuit transpiled to the device and run with its noise model, on the
depth-2 scenario; on the reference only transpiled (its 13+ physical qubits with
thermal-relaxation noise take minutes per trajectory here). Verdicts: 95 %
Wilson interval of K shots, Bonferroni-corrected over the t compared, with the
p-value of random guessing (exact binomial tail).
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from dataclasses import replace

from benchmarks.common import ROOT, archived_tree, run_in_checkout
from qlattice_planner.noise.spec import NoiseSpec
from qlattice_planner.results import as_json
from qlattice_planner.scenario import Goal, default_scenario_path, load_scenario
from qlattice_planner.studies.noise_report import NoiseSweepReport, run_report
from qlattice_planner.studies.noise_sweep import NoiseSweep, log_grid

CURVE_P2 = (1e-4, 1e-3, 1e-2)


def scenarios() -> list[tuple[str, object]]:
    paper = load_scenario(default_scenario_path())
    few = replace(paper.primitives, by_class=tuple(b[:3] for b in paper.primitives.by_class))
    return [("reference (depth 3, 6 primitives + null)", paper),
            ("depth 2 (goal (1, 2))", paper.with_changes(depth=2, goals=(Goal(1, 2),),
                                                         name="paper-depth2")),
            ("3 primitives per class (goal (0, 3))",
             paper.with_changes(primitives=few, goals=(Goal(0, 3),), name="paper-3prims")),
            ("3 primitives, depth 2 (goal (1, 2))",
             paper.with_changes(primitives=few, depth=2, goals=(Goal(1, 2),),
                                name="paper-3prims-depth2"))]


def fmt(p: float, se: float | None = None) -> str:
    return f"{p:.4f}" if not se else f"{p:.4f} ± {se:.4f}"


def curve_table(name: str, report: NoiseSweepReport) -> str:
    points, b = report.points, report.baseline
    head = ["t", "sin² law", "noiseless (gate-level)"] + [f"P2 = {p.p2:g}" for p in points]
    lines = [f"#### {name}: P(valid) vs t ({report.circuit_qubits} qubits, M/N = "
             f"{b.random_guess:.4f}, K = {report.trajectories})", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, t in enumerate(b.iterations):
        cells = [str(t), fmt(b.sin2[i]), fmt(b.gate_level[i])]
        cells += [fmt(p.rows[i].p_valid, p.rows[i].stderr) for p in points]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("| best t, verdict | | | " + " | ".join(
        f"t={p.verdict.best_t}: {'**beats**' if p.verdict.beats_random else 'no'} "
        f"[{p.verdict.estimate.low:.3f}, {p.verdict.estimate.high:.3f}]" for p in points) + " |")
    lines.append("| error budget F at best t (predicted P(valid)) | | | " + " | ".join(
        f"{p.best_row.budget_fidelity:.3g} ({p.best_row.budget_p_valid:.4f})" for p in points)
        + " |")
    lines.append("| seconds per point | | | " + " | ".join(f"{p.seconds:.1f}" for p in points)
                 + " |")
    return "\n".join(lines) + "\n"


def device_rows(name: str, report: NoiseSweepReport) -> list[str]:
    out = []
    t_max = report.baseline.iterations[-1]
    for p in report.devices:
        v, e, noise, row = p.verdict, p.verdict.estimate, p.noise, p.best_row
        per = p.seconds / max(1, report.trajectories * t_max)
        out.append(f"| {name} | {p.label[7:]} ({noise['device_qubits']} q, "
                   f"{'/'.join(noise['two_qubit_gates'])}) | {p.simulated_qubits} | "
                   f"{v.best_t} | {row.depth} | {row.two_qubit_gates} | "
                   f"{fmt(e.p_valid)} [{e.low:.4f}, {e.high:.4f}] | "
                   f"{v.random_guess:.4f} | {'**beats random**' if v.beats_random else 'no'}"
                   f" | {row.budget_fidelity:.2g} | {p.seconds:.1f} ({per * 1e3:.0f} ms) |")
    return out


def transpiled_rows(name: str, sweep: NoiseSweep, devices: list[str]) -> list[str]:
    out = []
    for device in devices:
        t0 = time.perf_counter()
        info = sweep.transpiled(NoiseSpec(device=device))
        noise = info["noise"]
        for row in info["rows"]:
            if row["iterations"] in (1, sweep.baseline.optimal_t):
                out.append(f"| {name} | {device[5:]} ({noise['device_qubits']} q, "
                           f"{'/'.join(noise['two_qubit_gates'])}) | "
                           f"{info['simulated_qubits']} | {row['iterations']} | {row['depth']} | "
                           f"{row['two_qubit_gates']} | not simulated | "
                           f"{sweep.baseline.random_guess:.4f} | budget only | "
                           f"{row['fidelity']:.2g} | {time.perf_counter() - t0:.1f} "
                           f"(transpile) |")
    return out


def threshold_row(name: str, report: NoiseSweepReport, cx_per_iteration: int, k: int) -> str:
    th = report.threshold
    assert th is not None
    runs = th.evaluated
    mean_s = sum(p.seconds for _, p in runs) / len(runs)
    per = mean_s / (k * report.baseline.iterations[-1])
    last = "< grid" if th.last_beating is None else f"{th.last_beating:g}"
    first = "> grid" if th.first_failing is None else f"{th.first_failing:g}"
    estimate = "-" if th.estimate is None else f"{th.estimate:.2g} ×/ {th.factor:.2g}"
    budget = "below the grid" if th.budget_p2 is None else f"{th.budget_p2:.2g}"
    monotone = "" if th.monotone else " (not monotone)"
    at = dict(runs)

    def cell(p2: float | None) -> str:
        point = at.get(p2) if p2 is not None else None
        if point is None:
            return "–"
        v, e = point.verdict, point.verdict.estimate
        return f"t={v.best_t}: {e.p_valid:.3f} [{e.low:.3f}, {e.high:.3f}], p = {v.p_value:.2g}"
    return (f"| {name} | {report.circuit_qubits} | {cx_per_iteration} | {k} | {last} | "
            f"{first} | {estimate} | {cell(th.last_beating)} | "
            f"{cell(th.first_failing)} | {budget} | {len(runs)}{monotone} | {mean_s:.1f} "
            f"({per * 1e3:.1f} ms) |")


def baseline_section(args) -> list[str]:
    """The reference threshold of this oracle and of main's, same K, seed and grid."""
    k = args.baseline_trajectories
    rows = []
    for label, result in (("this tree", reference_threshold(k, args.seed, args.per_decade)),
                          (f"main `{args.baseline[:7]}`",
                           baseline_threshold(k, args.seed, args.per_decade, args.baseline))):
        if result is None:
            rows.append(f"| {label} | – | – | – | baseline not available | | | |")
            continue
        rep, th = result["report"], result["report"]["threshold"]
        est = "-" if th["estimate_p2"] is None else f"{th['estimate_p2']:.2g} ×/ {th['factor']:.2g}"
        rows.append(f"| {label} | {rep['circuit_qubits']} | {result['cx']} | {k} | "
                    f"{th['last_beating_p2']} | {th['first_failing_p2']} | {est} | "
                    f"{float(result['seconds']):.0f} |")
    return ["### Reference threshold, this oracle against main's (same run, same K, seed and "
            "grid)", "", "| oracle | qubits | CX per iteration | K | last P2 beating | "
            "first P2 not | threshold | seconds |", "|---|---|---|---|---|---|---|---|", *rows,
            ""]


#: main before issue 16 (the 18-qubit reference oracle), for --baseline-trajectories.
BASELINE_COMMIT = "740d42dd35a2425d26b0472be1211ad406bbcc03"


def reference_threshold(k: int, seed: int, per_decade: int) -> dict:
    """The reference's threshold at K trajectories (this process's tree), as a JSON dict."""
    paper = load_scenario(default_scenario_path())
    sweep = NoiseSweep(paper, trajectories=k, seed=seed)
    t0 = time.perf_counter()
    import inspect
    newer = "batch" in inspect.signature(run_report).parameters   # main's has no rounds
    typed = run_report(sweep, CURVE_P2, [], log_grid(per_decade=per_decade),
                       **({"seed": seed, "batch": 1} if newer else {}))
    if hasattr(typed, "to_dict"):      # an older tree's report
        report = typed.to_dict()
    else:                              # a dict (older still), or a typed record
        report = typed if isinstance(typed, dict) else as_json(typed)
    first = report["points"][0]["rows"]
    return {"report": report, "seconds": time.perf_counter() - t0,
            "cx": first[1]["two_qubit_gates"] - first[0]["two_qubit_gates"]}


def baseline_threshold(k: int, seed: int, per_decade: int, commit: str) -> dict | None:
    """:func:`reference_threshold` with main's oracle: its tree from ``git archive`` in a
    temporary folder, run in a subprocess (nothing of it is kept)."""
    import json
    with archived_tree(commit) as tree:
        if tree is None:
            return None
        proc = run_in_checkout(tree, ["-m", "benchmarks.bench_noise", "--old-worker", str(tree),
                                      str(k), str(seed), str(per_decade)], ROOT)
    if proc.returncode != 0:
        print(proc.stderr[-2000:], file=sys.stderr)
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    if "--old-worker" in (argv or sys.argv):
        import json
        _, _, k, seed, per_decade = (argv or sys.argv[1:])[-5:]
        print(json.dumps(reference_threshold(int(k), int(seed), int(per_decade)), default=str))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref-trajectories", type=int, default=128)
    parser.add_argument("--small-trajectories", type=int, default=400)
    parser.add_argument("--devices", default="fake_sherbrooke,fake_torino",
                        help="fake devices, simulated on the depth-2 scenario")
    parser.add_argument("--device-trajectories", type=int, default=100)
    parser.add_argument("--per-decade", type=int, default=4, help="threshold grid")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="small scenarios only, K = 50")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    parser.add_argument("--baseline-trajectories", type=int, default=0,
                        help="also the reference threshold of main's oracle and of this one "
                             "at this K, side by side (0: skip)")
    parser.add_argument("--baseline", default=BASELINE_COMMIT, help="commit of main's oracle")
    args = parser.parse_args(argv)
    devices = [d for d in args.devices.split(",") if d]
    grid = log_grid(per_decade=args.per_decade)
    sections, device_lines, threshold_lines, scen_lines = [], [], [], []
    t_all = time.perf_counter()
    for index, (name, scenario) in enumerate(scenarios()):
        reference = index == 0
        if reference and args.quick:
            continue
        k = args.ref_trajectories if reference else (50 if args.quick else args.small_trajectories)
        sweep = NoiseSweep(scenario, trajectories=k, seed=args.seed + index)
        print(f"  {name} ...", file=sys.stderr, flush=True)
        report = run_report(sweep, CURVE_P2, [], grid, seed=args.seed + index, batch=1)
        first, b = report.points[0].rows, report.baseline
        per_iter = first[1].two_qubit_gates - first[0].two_qubit_gates
        one_iter = first[1].one_qubit_gates - first[0].one_qubit_gates
        scen_lines.append(f"| {name} | {report.circuit_qubits} | {b.search_space} | "
                          f"{b.num_solutions} | {b.random_guess:.4f} | "
                          f"{b.optimal_t} | {per_iter} | {one_iter} | "
                          f"0..{b.iterations[-1]} | {k} |")
        sections.append(curve_table(name, report))
        if reference:
            device_lines += transpiled_rows(name, sweep, devices)
        elif index == 1:
            k_dev = 20 if args.quick else args.device_trajectories
            dev_sweep = NoiseSweep(scenario, trajectories=k_dev, seed=args.seed + 10)
            device_lines += device_rows(name, run_report(dev_sweep, [], devices, None))
        threshold_lines.append(threshold_row(name, report, per_iter, k))
    text = [f"Machine: {platform.machine()}, {__import__('os').cpu_count()} cores, Python "
            f"{platform.python_version()}; shared with other work, so times are indicative. "
            f"Total {time.perf_counter() - t_all:.0f} s.", "",
            "### Scenarios", "",
            "| scenario | circuit qubits | N | M | M/N | T | CX per iteration (cx+u) | "
            "U per iteration | t | K trajectories |", "|---|---|---|---|---|---|---|---|---|---|",
            *scen_lines, "",
            "### P(valid) vs t under depolarizing noise (P1 = P2 / 10)", "",
            "Value ± standard error over the K trajectories; verdict interval: 95 % Wilson of "
            "K shots, Bonferroni over the t compared.", ""]
    for s in sections:
        text += [s]
    text += ["### Fake devices at the best t", "",
             "| scenario | device | simulated qubits | best t | depth | 2q gates | P(valid) "
             "[95 %] | M/N | verdict | budget F | seconds (per trajectory-iteration) |",
             "|---|---|---|---|---|---|---|---|---|---|---|", *device_lines, "",
             "### Threshold: largest P2 that still beats random at its best t", "",
             f"Binary search on the log grid 1e-5..1e-1, {args.per_decade} points per decade, "
             "started from the curve points; budget: the largest P2 where F (P_ideal - M/N) "
             "reaches the interval half-width of K shots at M/N.", "",
             "| scenario | qubits | CX per iteration | K | last P2 beating | first P2 not | "
             "threshold (the bracket's centre ×/ factor) | at the last win: P(valid) [95 %], "
             "p | at the first loss | error-budget prediction | points | seconds per point "
             "(per trajectory-iteration) |", "|---|---|---|---|---|---|---|---|---|---|---|---|",
             *threshold_lines, ""]
    if args.baseline_trajectories:
        text += baseline_section(args)
    out = "\n".join(text) + "\n"
    print(out)
    if args.write:
        from benchmarks.common import write_section
        stamp = datetime.date.today().isoformat()
        write_section(f"Recorded {stamp} by `benchmarks/bench_noise.py "
                      f"{' '.join(argv or sys.argv[1:])}`.\n\n{out}", marker="bench_noise")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
