"""``qlattice-plan``: the entry point, the parser and the one-line errors.

Every subcommand takes a scenario file (default: the embedded reference scenario),
``plan --map`` a map instead; each prints readable text, or one JSON object with
``--json``. Bad input ends with a one-line error on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from ..backends import BudgetError
from ..params import DeprecatedNameWarning
from ..scenario import Scenario, ScenarioError, default_scenario_path, load_scenario
from .advantage import add_advantage_args, cmd_advantage
from .args import join_negative_values
from .commonroad import add_commonroad_args, cmd_commonroad
from .noise_sweep import add_noise_sweep_args, cmd_noise_sweep
from .output import EXIT_USAGE, UsageError
from .scenario import COMMANDS as SCENARIO_COMMANDS

Command = tuple[Callable[[Scenario, argparse.Namespace], int], str,
                Callable[[argparse.ArgumentParser], None] | None]

#: Every subcommand: name -> (run, help, options).
COMMANDS: dict[str, Command] = {
    **SCENARIO_COMMANDS,
    "noise-sweep": (cmd_noise_sweep,
                    "P(valid) under noise vs t, P2 and fake devices; the threshold P2",
                    add_noise_sweep_args),
    "advantage": (cmd_advantage,
                  "Grover vs A* and random sampling: oracle calls, fault-tolerant time, the "
                  "break-even per classical expansion; --curve over growing problems",
                  add_advantage_args),
    "commonroad": (lambda _scenario, _args: EXIT_USAGE,   # dispatched before any YAML is read
                   "plan a CommonRoad scenario XML on the road lattice; the drivability "
                   "checker's verdict (the commonroad extra)", add_commonroad_args),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="qlattice-plan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (_, help_text, options) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("scenario", nargs="?", type=Path, default=None,
                       help="scenario YAML file (default: the embedded reference scenario)")
        p.add_argument("--json", action="store_true", help="print one JSON object")
        if options is not None:
            options(p)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings meant for users (a deprecated name) as one line on stderr."""
    if issubclass(category, DeprecatedNameWarning):
        print(f"qlattice-plan: warning: {message}", file=sys.stderr)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    argv = join_negative_values(list(sys.argv[1:] if argv is None else argv))
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: list[str]) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.command in ("plan", "astar") and args.map is not None:
            from .map_plan import cmd_plan_map
            return cmd_plan_map(args)
        if args.command == "commonroad":
            return cmd_commonroad(args)
        scenario = load_scenario(args.scenario or default_scenario_path())
        return COMMANDS[args.command][0](scenario, args)
    except (ScenarioError, UsageError, BudgetError, ValueError) as exc:
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. piped into head: stop quietly, like other tools
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - stdout for the rest of the process
        return 0
    except OSError as exc:  # e.g. --plot into a folder that cannot be written
        print(f"qlattice-plan: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "),
              file=sys.stderr)
        return EXIT_USAGE
