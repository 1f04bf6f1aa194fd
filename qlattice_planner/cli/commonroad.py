"""``qlattice-plan commonroad SCENARIO.xml``: plan a CommonRoad planning problem on the road
lattice and check it with the drivability checker (the ``commonroad`` extra).

Exit status 0 only when a trajectory was found and the checker accepts it, 1 when none
was found or the checker rejects it (the failed check is printed), 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .output import EXIT_USAGE, UsageError, print_json


def add_commonroad_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--planning-problem", type=int, default=None, metavar="ID",
                   help="planning problem id (default: the lowest)")
    p.add_argument("--planner", choices=("grover", "astar"), default="grover",
                   help="Grover segments (default) or the classical lattice A*")
    p.add_argument("--depth", type=int, default=None,
                   help="lattice steps per Grover segment (default 3; 3 qubits a step)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="planning time limit in seconds (default 30)")
    p.add_argument("--seed", type=int, default=None, help="seed of Grover's sampling")
    p.add_argument("--solution", type=Path, default=None, metavar="FILE.xml",
                   help="write the CommonRoad solution file")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE",
                   help="write a time-sliced figure of scenario, trajectory and traffic")


def cmd_commonroad(args: argparse.Namespace) -> int:
    """Run the command (module doc); raises ValueError / UsageError on bad input."""
    if args.scenario is None:
        raise UsageError("commonroad: a scenario XML file is required")
    if args.depth is not None and args.depth < 1:
        raise UsageError(f"--depth must be >= 1, got {args.depth}")
    if args.timeout is not None and not args.timeout > 0:
        raise UsageError(f"--timeout must be > 0, got {args.timeout}")
    try:
        from ..commonroad import planner as crp
    except ImportError as exc:
        raise UsageError(f"commonroad needs the commonroad extra "
                         f"(pip install qlattice_planner[commonroad]): {exc}") from None
    from ..planning import PlannerConfig
    problem = crp.load_problem(args.scenario, args.planning_problem)
    config = PlannerConfig() if args.seed is None else PlannerConfig(seed=args.seed)
    result, solution = crp.plan_problem(
        problem, crp.RoadPlannerKind(args.planner), args.depth or crp.DEFAULT_DEPTH, config,
        args.timeout or crp.DEFAULT_TIMEOUT_S)
    if args.solution is not None and solution is not None:
        from ..commonroad.solution import write_solution
        write_solution(solution, args.solution)
    if args.plot is not None:
        from ..commonroad.plot import plot_result
        plot_result(problem, result, args.plot)
    if args.json:
        print_json(result.to_dict())
    else:
        _print(result, args)
    return 0 if result.solved else 1


def _print(result, args: argparse.Namespace) -> None:
    print(f"{result.scenario}, planning problem {result.planning_problem_id}: "
          f"{result.status.value} by {result.planner.value} in {result.planning_time_s:.2f} s"
          + (f" (checker {result.check_time_s:.1f} s)" if result.verdict else ""))
    print(f"  {result.message}")
    print(f"  start {result.start_speed_mps:.2f} m/s (lattice class "
          f"{result.lattice_start_speed_mps:g} m/s), {len(result.steps)} lattice steps, "
          f"{result.num_states} states, lattice cost {result.lattice_cost:.2f}"
          + ("" if result.cost_jb1 is None else f", JB1 cost {result.cost_jb1:.2f}"))
    if result.verdict is not None:
        print("  checks: " + ", ".join(f"{c.check.value} {'pass' if c.passed else 'FAIL'}"
                                       for c in result.verdict.checks))
        for c in result.verdict.failed:
            print(f"    {c.check.value}: {c.detail}")
    if result.segments:
        widths = result.widths()
        backends: dict[str, int] = {}
        for s in result.segments:
            key = f"{s.backend} ({s.fidelity})" if s.backend else "none run"
            backends[key] = backends.get(key, 0) + 1
        print(f"  grover segments {len(result.segments)}: circuit widths "
              + (f"{min(widths)}..{max(widths)} qubits" if widths else "-")
              + ", " + ", ".join(f"{k} x{v}" for k, v in backends.items())
              + f", {sum(s.oracle_calls for s in result.segments)} oracle calls; reach and "
              "goal sets classical")
    elif result.expansions:
        print(f"  classical A*: {result.expansions} expansions")
    if args.solution is not None:
        print(f"  solution: {args.solution}" if result.num_states else
              "  solution: none written (no trajectory)")


__all__ = ["EXIT_USAGE", "add_commonroad_args", "cmd_commonroad"]
