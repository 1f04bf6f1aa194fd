"""The scenario commands: solutions, astar, plan, sweep, resources, verify.

Each takes a scenario file (default: the embedded reference scenario) and prints
readable text, or one JSON object with ``--json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..classical import astar, enumerate_sequences
from ..lattice import configuration_lists
from ..planning import plan
from ..results import as_json
from ..scenario import Scenario
from .args import check_written, int_range, param_option, plot_file
from .config import backend_options, planner_config
from .map_plan import add_map_plan_args
from .output import print_accounting, print_json


def _configs(scenario: Scenario, confs) -> list[list]:
    """``[x, y, class name]`` per configuration, as in scenario files."""
    return configuration_lists(confs, scenario.json_class_names)


def _print_configurations(scenario: Scenario, confs) -> None:
    names = scenario.lattice.classes
    for c in confs:
        print(f"  ({c.x}, {c.y}, {names[c.c]})")


def _moving_fields(scenario: Scenario) -> dict:
    """What a scenario with moving obstacles adds to the JSON of solutions and astar."""
    return {"moving_obstacles": [o.name for o in scenario.moving_obstacles],
            "step_duration_s": scenario.step_duration_s}


def cmd_solutions(scenario: Scenario, args) -> int:
    enum = enumerate_sequences(scenario)
    solutions = enum.solutions
    out = {"depth": scenario.depth, "bits_per_step": scenario.bits_per_step,
           "search_space": enum.search_space, "num_solutions": enum.num_solutions,
           "solutions": solutions}
    moving = bool(scenario.moving_obstacles)
    # without moving obstacles a null's position changes nothing: one path in space
    paths = len({tuple(c for c in codes if c != 0) for codes in solutions})
    if moving:
        out.update(_moving_fields(scenario), paths_in_space=paths)
    if args.json:
        print_json(out)
        return 0
    print(f"scenario {scenario.name}: depth {scenario.depth}, {scenario.bits_per_step} bits per step, "
          f"search space {enum.search_space}, {enum.num_solutions} valid sequences")
    if moving:
        print(f"  {len(scenario.moving_obstacles)} moving obstacle(s), steps of "
              f"{scenario.step_duration_s:g} s: {enum.num_solutions} timed trajectories "
              f"(code 0 = wait one step) over {paths} path(s) in space")
    for codes in solutions:
        traj = scenario.follow(codes)
        assert traj is not None  # the enumeration lists valid sequences only
        arrival = (f", arrives at step {traj.arrival_steps[-1]}" if moving else "")
        print(f"  codes {codes}  ->  {len(traj.codes)} primitives, cost {traj.cost:.3f}, "
              f"end {_configs(scenario, traj.configurations)[-1]}{arrival}")
    return 0


def cmd_astar(scenario: Scenario, args) -> int:
    res = astar(scenario)
    moving = bool(scenario.moving_obstacles)
    if args.json:
        out = {"found": res.found, "cost": res.cost if res.found else None,
               "primitives": res.primitives,
               "configurations": _configs(scenario, res.configurations),
               "expansions": res.expansions}
        if moving:
            out.update(_moving_fields(scenario), codes=res.codes,
                       arrival_steps=res.arrival_steps)
        print_json(out)
        return 0
    if not res.found:
        within = f"{scenario.depth} {'time steps' if moving else 'primitives'}"
        print(f"no trajectory reaches a goal within {within} ({res.expansions} expansions)")
        return 0
    print(f"cheapest trajectory: cost {res.cost:.3f}, primitives {res.primitives}, "
          f"{res.expansions} expansions")
    if not moving:
        _print_configurations(scenario, res.configurations)
        return 0
    print("  spatiotemporal A* over (configuration, step)")
    _print_timed(scenario, res.codes, res.configurations, res.arrival_steps)
    return 0


def cmd_plan(scenario: Scenario, args: argparse.Namespace) -> int:
    result = plan(scenario, planner_config(args), timeout_s=args.planning_timeout or None)
    if args.json:
        print_json(as_json(result))
        return 0 if result.found else 1
    print_accounting(result.accounting, result.backend_reason, result.noise)
    if result.counting is not None:
        cnt = result.counting
        print(f"  quantum counting: M ~ {cnt.estimate:.3g} (+- {cnt.precision:.2g}: "
              f"{cnt.confidence:.0%} interval [{cnt.interval_low}, {cnt.interval_high}]), "
              f"{cnt.counting_qubits} phase bits, {cnt.oracle_calls} oracle calls, "
              f"{cnt.circuit_qubits}-qubit circuit")
    acc = result.accounting
    print(f"policy {result.policy}, search space {acc.search_space}, iterations "
          f"{list(acc.iterations_used)}, {acc.attempts} attempt(s), {acc.shots} "
          f"measurement(s), {result.valid_shots} valid in the last, {acc.oracle_calls} "
          f"oracle calls, {result.planning_time_s:.3f} s")
    if result.trajectory is None:
        print(f"no trajectory: {result.message}")
    else:
        traj = result.trajectory
        print(f"trajectory: primitives {list(traj.codes)}, cost {traj.cost:.3f}")
        if traj.step_codes:
            _print_timed(scenario, traj.step_codes, traj.configurations, traj.arrival_steps)
        else:
            _print_configurations(scenario, traj.configurations)
        if getattr(args, "plot", None) is not None:
            codes = traj.step_codes or traj.codes
            write_spacetime(scenario, codes, args.plot,
                            f"{scenario.name}: {result.accounting.backend}, codes per step "
                            f"{list(codes)}")
            print(f"space-time figure written to {args.plot}")
    return 0 if result.found else 1


def write_spacetime(scenario: Scenario, step_codes, path, title: str = "") -> None:
    """The space-time figure (plots.spacetime) of a trajectory given by its code per step."""
    import numpy as np

    from ..plots.spacetime import SpaceTime, plot_spacetime
    lat, prims = scenario.lattice, scenario.primitives
    conf = scenario.start
    positions, cells = [(conf.x + 0.5, conf.y + 0.5)], []
    for code in step_codes:
        prim = prims.primitive(conf.c, code) if code else None
        here = [(conf.x, conf.y)]
        if prim is not None and not prim.is_null:
            here += [(conf.x + cx, conf.y + cy) for cx, cy in prim.cells]
            conf = type(conf)(conf.x + prim.dx, conf.y + prim.dy, prim.end_class)
        cells.append(here)
        positions.append((conf.x + 0.5, conf.y + 0.5))
    static = np.zeros((lat.height, lat.width), dtype=bool)
    for x, y in scenario.obstacles:
        static[y, x] = True
    goal = np.nonzero(scenario.goal_mask.reshape(lat.num_classes, lat.height, lat.width).any(0))
    plot_spacetime(SpaceTime(static, scenario.moving_occupancy(len(step_codes)), positions, cells,
                             scenario.step_duration_s,
                             goal_cells=list(zip(goal[1].tolist(), goal[0].tolist()))),
                   path, title or f"{scenario.name}: codes per step {list(step_codes)}")
    check_written(path)


def _print_timed(scenario: Scenario, codes, confs, steps) -> None:
    """A spatiotemporal trajectory: its codes per step, each configuration with its time."""
    dt = scenario.step_duration_s
    print(f"  codes per step {list(codes)} (0 = wait one step of {dt:g} s)")
    names = scenario.lattice.classes
    for c, k in zip(confs, steps):
        print(f"  ({c.x}, {c.y}, {names[c.c]}) at step {k} ({k * dt:g} s)")


def cmd_sweep(scenario: Scenario, args: argparse.Namespace) -> int:
    from ..studies.t_sweep import t_sweep
    sweep = t_sweep(scenario, planner_config(args), args.iterations_range, args.shots)
    if args.plot:
        from ..plots.sweep import plot_sweep
        plot_sweep(sweep, args.plot, title=f"{scenario.name}: {sweep.accounting.backend}")
        check_written(args.plot)
    if args.json:
        print_json(as_json(sweep))
        return 0
    print_accounting(sweep.accounting, sweep.backend_reason, sweep.noise)
    print(f"M = {sweep.num_solutions} of N = {sweep.accounting.search_space} (classical "
          f"reference), {args.shots} shots per t")
    print("   t  valid  expected")
    for r in sweep.rows:
        print(f"  {r.iterations:2d}  {r.valid_shots:5d}  {r.expected_valid:8.1f}")
    print(f"trajectories at t = {sweep.best.iterations}:")
    for tc in sweep.trajectory_counts:
        print(f"  {list(tc.primitives)}: {tc.count}")
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


def cmd_resources(scenario: Scenario, args) -> int:
    from ..quantum import fault_tolerant as ft
    from ..quantum.oracle import build_oracle
    from ..quantum.resources import export_qasm
    from ..studies.costs import plan_cost
    assumptions = ft.Assumptions(args.qubit_model, args.qec_scheme, args.error_budget)
    oracle = build_oracle(scenario)
    cost = plan_cost(scenario, assumptions, oracle, fault_tolerant=not args.no_fault_tolerant)
    written = None
    if args.qasm is not None:
        version = export_qasm(oracle, args.qasm, args.qasm_version)
        written = {"path": str(args.qasm), "openqasm": version}
    if args.json:
        print_json({**as_json(cost), "qasm": written})
        return 0
    r = cost.resources
    print(f"qubits {r.qubits} (registers: {dict(r.registers)}; mark: {r.mark})")
    print(f"oracle:    {r.oracle.cx} CX, {r.oracle.u} U, depth {r.oracle.depth}")
    print(f"iteration: {r.iteration.cx} CX, depth {r.iteration.depth}  (transpiled to cx+u, "
          f"optimization_level=1)")
    calls = cost.calls
    if calls.bbht is not None:
        print(f"expected oracle calls: BBHT {calls.bbht:.3g}, with M known {calls.known_m:.3g}; "
              f"random sampling {calls.random:.3g} guesses ({calls.basis})")
    _print_fault_tolerant(cost)
    if written is not None:
        print(f"OpenQASM {written['openqasm']} of the counted circuit written to {args.qasm}")
    return 0


def _print_fault_tolerant(cost) -> None:
    ftc = cost.fault_tolerant
    if ftc is None:
        print(f"fault-tolerant: {cost.fault_tolerant_note}")
        return
    a = ftc.assumptions
    print(f"fault-tolerant ({cost.fault_tolerant_note}; {a.qubit_model}, {a.qec_scheme}, "
          f"error budget {a.error_budget:g}):")
    for e in (ftc.oracle_call, ftc.iteration, ftc.search):
        if e is not None:
            print(f"  {e.what}: {e.physical_qubits:,} physical qubits, {e.runtime_s:.3g} s, "
                  f"{e.logical_qubits} logical qubits, code distance {e.code_distance}, "
                  f"T {e.t_count:,}, Toffoli {e.toffoli_count:,}, T states {e.t_states:,}")


def resources_options(p: argparse.ArgumentParser) -> None:
    from ..quantum import fault_tolerant as ft
    p.add_argument("--qasm", type=Path, default=None, metavar="FILE",
                   help="write the oracle as counted (the transpiled cx+u circuit) to FILE")
    p.add_argument("--qasm-version", type=int, choices=(2, 3), default=None,
                   help="OpenQASM version (default: 3 for a .qasm3 file, else 2)")
    p.add_argument("--no-fault-tolerant", action="store_true",
                   help="skip the fault-tolerant estimate")
    p.add_argument("--qubit-model", choices=ft.QUBIT_MODELS, default="qubit_gate_ns_e3",
                   help="physical qubit model of the estimate")
    p.add_argument("--qec-scheme", choices=ft.QEC_SCHEMES, default="surface_code",
                   help="error-correction scheme of the estimate")
    p.add_argument("--error-budget", type=float, default=1e-3,
                   help="total failure probability the estimate allows")


def cmd_verify(scenario: Scenario, args) -> int:
    from ..quantum.resources import verify_oracle
    report = verify_oracle(scenario)
    if args.json:
        print_json(as_json(report))
    else:
        state = "OK" if report.ok else "MISMATCH"
        print(f"{state}: oracle marks {report.marked} of {report.search_space} sequences, "
              f"classical reference {report.num_solutions}; "
              f"{report.missing} missing, {report.extra} extra; "
              f"dirty qubits: {list(report.dirty_qubits) or 'none'}; "
              f"inputs with a phase left: {report.phase_errors}")
    return 0 if report.ok else 1


def plan_options(p: argparse.ArgumentParser) -> None:
    backend_options(p)
    param_option(p, "--policy", "iteration_policy")
    param_option(p, "--iterations", "iterations", help="Grover iterations for --policy fixed")
    param_option(p, "--schedule", "schedule",
                 help="iterations per attempt for --policy schedule, e.g. 1,2,4")
    param_option(p, "--max-attempts", "max_attempts")
    param_option(p, "--timeout", "planning_timeout",
                 help="seconds; runs estimated to take longer are refused, 0: no limit")
    add_map_plan_args(p)


def astar_options(p: argparse.ArgumentParser) -> None:
    param_option(p, "--timeout", "planning_timeout",
                 help="seconds (with --map: the search stops there, TIMEOUT), 0: no limit")
    add_map_plan_args(p)


def sweep_options(p: argparse.ArgumentParser) -> None:
    backend_options(p)
    p.add_argument("--iterations", dest="iterations_range", type=int_range,
                   default=list(range(1, 8)), help="iteration counts, e.g. 1-7 or 1,2,4")
    p.add_argument("--plot", type=plot_file, default=None,
                   help="write the bar chart to this picture file (.png, .svg, .pdf)")
    p.set_defaults(iteration_policy="fixed", iterations=1, schedule=[1], max_attempts=1)
