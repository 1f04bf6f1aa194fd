"""``qlattice-plan commonroad SCENARIO.xml``: plan a CommonRoad planning problem on the road
lattice and check it with the drivability checker (the ``commonroad`` extra).

Exit status 0 only when a trajectory was found and the checker accepts it, 1 when none
was found or the checker rejects it (the failed check is printed), 2 on bad input.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .args import declared_type
from .deadline import EXIT_TIMEOUT
from .output import EXIT_USAGE, UsageError, print_json


def _option_type(name: str) -> Callable[[str], Any]:
    """The argparse type of a CommonRoad setting: its declaration's parse and check."""
    from ..commonroad.options import PARAMETERS
    return declared_type(PARAMETERS[name])


def add_commonroad_args(p: argparse.ArgumentParser) -> None:
    """The command's options; every default is ``config/commonroad.yaml``'s (an option not
    given stays None here and the file's value is used)."""
    from ..commonroad.options import PARAMETERS, default

    def option(flag: str, name: str, metavar: str | None = None) -> None:
        param = PARAMETERS[name]
        p.add_argument(flag, type=_option_type(name), default=None, metavar=metavar,
                       dest=name,
                       help=f"{param.description} (default {default(name)})")
    p.add_argument("--planning-problem", type=int, default=None, metavar="ID",
                   help="planning problem id (default: the lowest)")
    option("--planner", "planner", "{" + ",".join(PARAMETERS["planner"].choices) + "}")
    option("--depth", "depth", "N")
    option("--timeout", "timeout_s", "S")
    option("--seed", "seed", "N")
    p.add_argument("--solution", type=Path, default=None, metavar="FILE.xml",
                   help="write the CommonRoad solution file")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE",
                   help="write a time-sliced figure of scenario, trajectory and traffic")


def cmd_commonroad(args: argparse.Namespace, deadline_s: float | None = None) -> int:
    """Run the command (module doc); raises ValueError / UsageError on bad input.

    ``deadline_s`` (``time.perf_counter``) is the whole command's: every stage checks it
    (reading, route, obstacles, search, checker) and a plan past it is a TIMEOUT."""
    if args.scenario is None:
        raise UsageError("commonroad: a scenario XML file is required")
    try:
        from ..commonroad import planner as crp
    except ImportError as exc:
        raise UsageError(f"commonroad needs the commonroad extra "
                         f"(pip install qlattice_planner[commonroad]): {exc}") from None
    options = crp.RoadPlanOptions.defaults().replaced(
        planner=args.planner, depth=args.depth, timeout_s=args.timeout_s, seed=args.seed)
    if deadline_s is None:  # not bounded by the command's fork: the limit counts from here
        deadline_s = time.perf_counter() + options.timeout_s
    try:
        problem = crp.load_problem(args.scenario, args.planning_problem, options, deadline_s)
    except crp.CommonRoadTimeoutError as exc:
        if args.json:
            print_json({"status": "TIMEOUT", "reached": False, "message": exc.message})
        else:
            print(f"no trajectory: TIMEOUT: {exc.message}")
        return EXIT_TIMEOUT
    result, solution = crp.plan_problem(problem, options, deadline_s=deadline_s)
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
    return 0 if result.solved else 1   # 1 is EXIT_TIMEOUT too: no trajectory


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
