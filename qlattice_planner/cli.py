"""``qlattice-plan``: the command line of the ROS-free core.

Every subcommand takes a scenario file (default: the embedded reference
scenario) and prints readable text, or one JSON object with ``--json``.
Bad input ends with a one-line error on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Callable

from .backends import BudgetError, check_budget, make_backend, success_probability
from .cli_args import (check_written, int_list, int_range, non_negative_float, non_negative_int,
                       plot_file, positive_int)
from .classical import astar, enumerate_sequences, unpack_codes
from .lattice import configuration_lists
from .planning import BACKENDS, IterationPolicy, PlannerConfig, PlanStatus, plan
from .planning.config import DEVICES
from .params import default
from .scenario import Scenario, ScenarioError, default_scenario_path, load_scenario

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad command-line value; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _print_json(obj) -> None:
    print(json.dumps(obj, separators=(", ", ": ")))


def _configs(scenario: Scenario, confs) -> list[list]:
    """``[x, y, class name]`` per configuration, as in scenario files."""
    return configuration_lists(confs, scenario.json_class_names)


def _print_configurations(scenario: Scenario, confs) -> None:
    names = scenario.lattice.classes
    for c in confs:
        print(f"  ({c.x}, {c.y}, {names[c.c]})")


def cmd_solutions(scenario: Scenario, args) -> int:
    enum = enumerate_sequences(scenario)
    out = {"depth": scenario.depth, "bits_per_step": scenario.bits_per_step,
           "search_space": enum.search_space, "num_solutions": enum.num_solutions,
           "solutions": enum.solutions}
    if args.json:
        _print_json(out)
        return 0
    print(f"scenario {scenario.name}: depth {scenario.depth}, {scenario.bits_per_step} bits per step, "
          f"search space {enum.search_space}, {enum.num_solutions} valid sequences")
    for codes in enum.solutions:
        traj = scenario.follow(codes)
        print(f"  codes {codes}  ->  {len(traj.codes)} primitives, cost {traj.cost:.3f}, "
              f"end {_configs(scenario, traj.configurations)[-1]}")
    return 0


def cmd_astar(scenario: Scenario, args) -> int:
    res = astar(scenario)
    if args.json:
        _print_json({"found": res.found, "cost": res.cost if res.found else None,
                     "primitives": res.primitives, "configurations": _configs(scenario, res.configurations),
                     "expansions": res.expansions})
        return 0
    if not res.found:
        print(f"no trajectory reaches a goal within {scenario.depth} primitives "
              f"({res.expansions} expansions)")
        return 0
    print(f"cheapest trajectory: cost {res.cost:.3f}, primitives {res.primitives}, "
          f"{res.expansions} expansions")
    _print_configurations(scenario, res.configurations)
    return 0


def _noise_model(args) -> str:
    """The ``--noise`` terms as one ``noise_model`` string (validated: one line on error)."""
    from .noise import NoiseSpecError, parse_noise
    try:
        spec = parse_noise(args.noise or [default("noise_model")])
    except NoiseSpecError as exc:
        raise UsageError(f"--noise: {exc}") from None
    return "" if spec is None else spec.text


def _planner_config(args) -> PlannerConfig:
    return PlannerConfig(backend=args.backend, policy=args.policy, iterations=args.iterations,
                         schedule=tuple(args.schedule), shots=args.shots,
                         seed=None if args.seed is None or args.seed < 0 else args.seed,
                         max_attempts=args.max_attempts, max_qubits=args.max_qubits,
                         gate_level_max_qubits=args.gate_level_max_qubits,
                         gate_level_max_seconds=args.gate_level_max_seconds,
                         max_memory_mb=args.max_memory_mb, counting_qubits=args.counting_qubits,
                         device=args.device, noise_model=_noise_model(args))


def _print_accounting(out: dict) -> None:
    """What ran: backend and why, widths, fidelity, classical inputs."""
    why = "" if out["backend_reason"] == "requested" else f" ({out['backend_reason']})"
    print(f"backend {out['backend']}{why}")
    print(f"  circuit {out['circuit_qubits']} qubits (full gate-level width), simulated "
          f"{out['simulated_qubits']} qubits, {out['fidelity']}")
    for item in out["classical_inputs"]:
        print(f"  classical input: {item}")
    noise = out.get("noise")
    if noise:
        print(f"  noise {noise['model']}: {noise['simulation']}")
        transpiled = noise.get("transpiled") or {}
        if transpiled:
            last = transpiled[max(transpiled, key=int)]
            print(f"  transpiled up to t={last['iterations']}: depth {last['depth']}, "
                  f"{last['two_qubit_gates']} two-qubit gates, {last['one_qubit_gates']} "
                  f"one-qubit gates, error-budget fidelity {last['fidelity']:.3g}")


def cmd_plan(scenario: Scenario, args) -> int:
    result = plan(scenario, _planner_config(args), timeout_s=args.timeout or None)
    out = result.to_dict()
    if args.json:
        _print_json(out)
    else:
        _print_accounting(out)
        if result.counting is not None:
            cnt = result.counting
            print(f"  quantum counting: M ~ {cnt['estimate']:.3g} (+- {cnt['precision']:.2g}), "
                  f"{cnt['counting_qubits']} phase bits, {cnt['oracle_calls']} oracle calls, "
                  f"{cnt['circuit_qubits']}-qubit circuit")
        print(f"policy {result.policy}, search space {result.search_space}, iterations "
              f"{result.iterations_used}, {result.attempts} attempt(s), {result.shots} "
              f"measurement(s), {result.valid_shots} valid in the last, {result.oracle_calls} "
              f"oracle calls, {result.planning_time_s:.3f} s")
        if result.trajectory is None:
            print(f"no trajectory: {result.message}")
        else:
            traj = result.trajectory
            print(f"trajectory: primitives {list(traj.codes)}, cost {traj.cost:.3f}")
            _print_configurations(scenario, traj.configurations)
    return 0 if result.status is PlanStatus.FOUND else 1


def cmd_sweep(scenario: Scenario, args) -> int:
    config = _planner_config(args)
    backend = make_backend(config.backend, scenario, config.limits)
    enum = enumerate_sequences(scenario)
    ts = list(args.iterations_range)
    estimate = check_budget(backend, config.limits, max(ts), None).to_dict()
    counts = backend.sweep(ts, args.shots, config.seed)
    rows = []
    for t, c in zip(ts, counts):
        valid = sum(k for idx, k in c.items() if enum.marked[idx])
        rows.append({"iterations": t, "shots": args.shots, "valid_shots": valid,
                     "expected_valid": args.shots * success_probability(
                         t, enum.num_solutions, enum.search_space)})
    best = max(range(len(rows)), key=lambda i: rows[i]["valid_shots"])
    split: dict[tuple[int, ...], int] = {}
    for idx, k in counts[best].items():
        if enum.marked[idx]:
            traj = scenario.follow(unpack_codes(idx, scenario.bits_per_step, scenario.depth))
            split[traj.codes] = split.get(traj.codes, 0) + k
    traj_counts = [{"primitives": list(codes), "count": k}
                   for codes, k in sorted(split.items(), key=lambda kv: (-kv[1], kv[0]))]
    out = {"backend": backend.name, "backend_requested": backend.requested,
           "backend_reason": backend.reason, "qubits": backend.circuit_qubits,
           "circuit_qubits": backend.circuit_qubits, "simulated_qubits": backend.simulated_qubits,
           "fidelity": backend.fidelity.value, "classical_inputs": backend.classical_inputs,
           "simulation": backend.description, "estimate": estimate,
           "num_solutions": enum.num_solutions,
           "search_space": enum.search_space, "rows": rows, "trajectory_counts": traj_counts,
           "noise": backend.noise}
    if args.plot:
        from .plots.sweep import plot_sweep
        plot_sweep(out, args.plot, title=f"{scenario.name}: {backend.name}")
        check_written(args.plot)
    if args.json:
        _print_json(out)
        return 0
    _print_accounting(out)
    print(f"M = {enum.num_solutions} of N = {enum.search_space} (classical reference), "
          f"{args.shots} shots per t")
    print("   t  valid  expected")
    for r in rows:
        print(f"  {r['iterations']:2d}  {r['valid_shots']:5d}  {r['expected_valid']:8.1f}")
    print(f"trajectories at t = {rows[best]['iterations']}:")
    for tc in traj_counts:
        print(f"  {tc['primitives']}: {tc['count']}")
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


def cmd_resources(scenario: Scenario, args) -> int:
    from .quantum.resources import circuit_resources
    out = circuit_resources(scenario)
    if args.json:
        _print_json(out)
        return 0
    o, it = out["oracle"], out["iteration"]
    print(f"qubits {out['qubits']} (registers: {out['registers']})")
    print(f"oracle:    {o['cx']} CX, {o['u']} U, depth {o['depth']}")
    print(f"iteration: {it['cx']} CX, depth {it['depth']}  (transpiled to cx+u, "
          f"optimization_level=1)")
    return 0


def cmd_verify(scenario: Scenario, args) -> int:
    from .quantum.resources import verify_oracle
    report = verify_oracle(scenario)
    if args.json:
        _print_json(report)
    else:
        state = "OK" if report["ok"] else "MISMATCH"
        print(f"{state}: oracle marks {report['marked']} of {report['search_space']} sequences, "
              f"classical reference {report['num_solutions']}; "
              f"{report['missing']} missing, {report['extra']} extra; "
              f"dirty qubits: {report['dirty_qubits'] or 'none'}")
    return 0 if report["ok"] else 1


def _cmd_noise_sweep(scenario: Scenario, args) -> int:
    from .cli_noise import cmd_noise_sweep
    return cmd_noise_sweep(scenario, args)


COMMANDS: dict[str, tuple[Callable, str]] = {
    "solutions": (cmd_solutions, "enumerate every valid code sequence (classical reference)"),
    "astar": (cmd_astar, "cheapest trajectory by A* within the depth (classical reference)"),
    "plan": (cmd_plan, "plan a trajectory by Grover search"),
    "sweep": (cmd_sweep, "valid shots per Grover iteration count, against the sin^2 law"),
    "resources": (cmd_resources, "qubits and transpiled gate counts of the oracle"),
    "verify": (cmd_verify, "bit-level check of the oracle against the classical reference"),
    "noise-sweep": (_cmd_noise_sweep,
                    "P(valid) under noise vs t, P2 and fake devices; the threshold P2"),
}


def _noise_sweep_args(p: argparse.ArgumentParser) -> None:
    from .cli_noise import add_noise_sweep_args
    add_noise_sweep_args(p)


def _backend_args(p: argparse.ArgumentParser) -> PlannerConfig:
    """Options shared by plan and sweep; defaults from config/planner.yaml."""
    d = PlannerConfig()
    p.add_argument("--backend", choices=BACKENDS, default=d.backend,
                   help="auto: gate-level statevector up to --gate-level-max-qubits, else emulated")
    p.add_argument("--shots", type=positive_int, default=d.shots)
    p.add_argument("--seed", type=int, default=default("seed"), help="-1: random")
    p.add_argument("--device", choices=DEVICES, default=d.device)
    p.add_argument("--max-qubits", type=positive_int, default=d.max_qubits,
                   help="refuse problems whose full gate-level circuit is wider")
    p.add_argument("--gate-level-max-qubits", type=non_negative_int, default=d.gate_level_max_qubits)
    p.add_argument("--gate-level-max-seconds", type=non_negative_float,
                   default=d.gate_level_max_seconds,
                   help="auto: gate-level only when the run is estimated within this; 0: any")
    p.add_argument("--max-memory-mb", type=non_negative_float, default=d.max_memory_mb,
                   help="refuse runs estimated above this; 0: 75%% of the free memory")
    p.add_argument("--counting-qubits", type=non_negative_int, default=d.counting_qubits,
                   help="phase bits of --policy counting; 0: automatic")
    p.add_argument("--noise", action="append", default=[], metavar="TERM",
                   help="gate-level noise, repeatable: depolarizing:P1,P2, readout:P or "
                        "device:NAME (offline fake IBM device); default: noise_model of "
                        "config/planner.yaml (none)")
    return d


def _plan_args(p: argparse.ArgumentParser) -> None:
    from .cli_map import add_map_plan_args
    d = _backend_args(p)
    p.add_argument("--policy", choices=[x.value for x in IterationPolicy], default=d.policy.value)
    p.add_argument("--iterations", type=non_negative_int, default=d.iterations,
                   help="Grover iterations for --policy fixed")
    p.add_argument("--schedule", type=int_list, default=list(d.schedule),
                   help="iterations per attempt for --policy schedule, e.g. 1,2,4")
    p.add_argument("--max-attempts", type=positive_int, default=d.max_attempts)
    p.add_argument("--timeout", type=non_negative_float, default=default("planning_timeout"),
                   help="seconds; runs estimated to take longer are refused, 0: no limit")
    add_map_plan_args(p)


def _sweep_args(p: argparse.ArgumentParser) -> None:
    _backend_args(p)
    p.add_argument("--iterations", dest="iterations_range", type=int_range, default=list(range(1, 8)),
                   help="iteration counts, e.g. 1-7 or 1,2,4")
    p.add_argument("--plot", type=plot_file, default=None,
                   help="write the bar chart to this picture file (.png, .svg, .pdf)")
    p.set_defaults(policy="fixed", iterations=1, schedule=[1], max_attempts=1)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="qlattice-plan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (_, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("scenario", nargs="?", type=Path, default=None,
                       help="scenario YAML file (default: the embedded reference scenario)")
        p.add_argument("--json", action="store_true", help="print one JSON object")
        EXTRA_ARGS.get(name, lambda _p: None)(p)
    return parser


#: Subcommand-specific options.
EXTRA_ARGS: dict[str, Callable[[argparse.ArgumentParser], None]] = {
    "plan": _plan_args,
    "sweep": _sweep_args,
    "noise-sweep": _noise_sweep_args,
}


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.command == "plan" and args.map is not None:
            from .cli_map import cmd_plan_map
            return cmd_plan_map(args, _planner_config, UsageError)
        scenario = load_scenario(args.scenario or default_scenario_path())
        return COMMANDS[args.command][0](scenario, args)
    except (ScenarioError, UsageError, BudgetError) as exc:
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. piped into head: stop quietly, like other tools
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:  # e.g. --plot into a folder that cannot be written
        print(f"qlattice-plan: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "),
              file=sys.stderr)
        return EXIT_USAGE

