"""``qlattice-plan``: the command line of the ROS-free core.

Every subcommand takes a scenario file (default: the embedded reference
scenario) and prints readable text, or one JSON object with ``--json``.
Bad input ends with a one-line error on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable

from .classical import astar, enumerate_sequences
from .scenario import Scenario, ScenarioError, default_scenario_path, load_scenario

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad command-line value; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _print_json(obj) -> None:
    print(json.dumps(obj, separators=(", ", ": ")))


def _configs(confs) -> list[list[int]]:
    return [[c.x, c.y, c.c] for c in confs]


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
              f"end {_configs(traj.configurations)[-1]}")
    return 0


def cmd_astar(scenario: Scenario, args) -> int:
    res = astar(scenario)
    if args.json:
        _print_json({"found": res.found, "cost": res.cost if res.found else None,
                     "primitives": res.primitives, "configurations": _configs(res.configurations),
                     "expansions": res.expansions})
        return 0
    if not res.found:
        print(f"no trajectory reaches a goal within {scenario.depth} primitives "
              f"({res.expansions} expansions)")
        return 0
    print(f"cheapest trajectory: cost {res.cost:.3f}, primitives {res.primitives}, "
          f"{res.expansions} expansions")
    names = scenario.lattice.classes
    for c in res.configurations:
        print(f"  ({c.x}, {c.y}, {names[c.c]})")
    return 0


COMMANDS: dict[str, tuple[Callable, str]] = {
    "solutions": (cmd_solutions, "enumerate every valid code sequence (classical reference)"),
    "astar": (cmd_astar, "cheapest trajectory by A* within the depth (classical reference)"),
}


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


#: Subcommand-specific options, filled in by the modules that add commands.
EXTRA_ARGS: dict[str, Callable[[argparse.ArgumentParser], None]] = {}


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        scenario = load_scenario(args.scenario or default_scenario_path())
        return COMMANDS[args.command][0](scenario, args)
    except (ScenarioError, UsageError) as exc:
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE

