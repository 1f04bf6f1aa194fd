"""``qlattice-plan``: the entry point, the parser and the one-line errors.

Every subcommand takes a scenario file (default: the embedded reference scenario),
``plan --map`` a map instead; each prints readable text, or one JSON object with
``--json``. Bad input ends with a one-line error on stderr and exit status 2. A
``--timeout`` bounds the whole command (:mod:`.deadline`): at the limit it answers
TIMEOUT, exit status 1, whatever stage the work is in.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from ..params import DeprecatedNameWarning
from ..results import as_json
from .args import join_negative_values
from .output import EXIT_USAGE, UsageError, print_json


@dataclass(frozen=True)
class Command:
    """One subcommand, named by where its code lives, so that a command imports only
    what it runs (``--help`` and ``plan --map`` load no Qiskit).

    Attributes
    ----------
    help : str
        One line for ``--help``.
    module : str
        The module of this package (``qlattice_planner.cli.<module>``) holding both
        functions below.
    run : str
        ``run(scenario, args) -> exit status``.
    options : str or None
        ``options(parser)`` adding the command's options.
    """

    help: str
    module: str
    run: str
    options: str | None = None

    def function(self, name: str) -> Callable[..., Any]:
        """The function ``name`` of :attr:`module` (imported now, not before)."""
        module = importlib.import_module(f"{__package__}.{self.module}")
        return getattr(module, name)


#: Every subcommand.
COMMANDS: dict[str, Command] = {
    "solutions": Command("enumerate every valid code sequence (classical reference)",
                         "scenario", "cmd_solutions"),
    "astar": Command("cheapest trajectory by A* within the depth (classical reference); "
                     "with --map: the classical lattice A* across a whole map",
                     "scenario", "cmd_astar", "astar_options"),
    "plan": Command("plan a trajectory by Grover search", "scenario", "cmd_plan",
                    "plan_options"),
    "sweep": Command("valid shots per Grover iteration count, against the sin^2 law",
                     "scenario", "cmd_sweep", "sweep_options"),
    "resources": Command("qubits, transpiled gate counts and the fault-tolerant estimate of "
                         "the oracle and of the expected search", "scenario", "cmd_resources",
                         "resources_options"),
    "verify": Command("bit-level check of the oracle against the classical reference",
                      "scenario", "cmd_verify"),
    "noise-sweep": Command("P(valid) under noise vs t, P2 and fake devices; the threshold P2",
                           "noise_sweep", "cmd_noise_sweep", "add_noise_sweep_args"),
    "advantage": Command("Grover vs A* and random sampling: oracle calls, fault-tolerant time, "
                         "the break-even per classical expansion; --curve over growing problems",
                         "advantage", "cmd_advantage", "add_advantage_args"),
    "commonroad": Command("plan a CommonRoad scenario XML on the road lattice; the drivability "
                          "checker's verdict (the commonroad extra)", "commonroad",
                          "cmd_commonroad", "add_commonroad_args"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of ``qlattice-plan``: every command's options, or with ``argv`` only
    those of the command it names (the others' modules are not imported)."""
    parser = _Parser(prog="qlattice-plan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    chosen = None if argv is None else next((a for a in argv if not a.startswith("-")), "")
    for name, command in COMMANDS.items():
        p = sub.add_parser(name, help=command.help, description=command.help)
        if chosen is not None and name != chosen:
            continue
        p.add_argument("scenario", nargs="?", type=Path, default=None,
                       help="scenario YAML file (default: the embedded reference scenario)")
        p.add_argument("--json", action="store_true", help="print one JSON object")
        if command.options is not None:
            command.function(command.options)(p)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings meant for users (a deprecated name) as one line on stderr."""
    if issubclass(category, DeprecatedNameWarning):
        print(f"qlattice-plan: warning: {message}", file=sys.stderr)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    """Run ``qlattice-plan`` with ``argv`` (None: this process's arguments, the command
    being the process: a ``--timeout`` then counts from the process's start)."""
    args = join_negative_values(list(sys.argv[1:] if argv is None else argv))
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(args, argv is None)


def _main(argv: list[str], from_process: bool) -> int:
    started_s = time.perf_counter()
    return _answer(lambda: _parse_and_run(argv, started_s, from_process))


def _answer(work: Callable[[], int]) -> int:
    """``work()``'s exit status; a bad input is one line on stderr and exit status 2."""
    try:
        return work()
    except (UsageError, ValueError) as exc:  # ScenarioError, BudgetError are ValueErrors
        print(f"qlattice-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. piped into head: stop quietly, like other tools
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - stdout for the rest of the process
        return 0
    except OSError as exc:  # e.g. --plot into a folder that cannot be written
        print(f"qlattice-plan: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "),
              file=sys.stderr)
        return EXIT_USAGE


def _parse_and_run(argv: list[str], started_s: float, from_process: bool) -> int:
    """Parse, then run the command; with ``--timeout`` (plan, astar, commonroad) in a child, forked
    before the command's imports, that is abandoned at the limit counted from
    ``started_s``, or from the process's start when the command is the process
    (:mod:`.deadline`)."""
    limit_s = timeout_option(argv)
    if limit_s is None:
        return _run(build_parser(argv).parse_args(argv))
    from .deadline import EXIT_TIMEOUT, CommandTimeout, exit_now, process_started_s, run_within
    if from_process:  # the command is this process: its limit counts from its start
        started_s = min(started_s, process_started_s() or started_s)
    deadline_s = started_s + limit_s
    answer = run_within(lambda: _answer(lambda: _run(build_parser(argv).parse_args(argv),
                                                     deadline_s)),
                        deadline_s, started_s, _command_of(argv), limit_s)
    if not isinstance(answer, CommandTimeout):
        return answer
    if "--json" in argv:
        print_json(as_json(answer))
    else:
        print(f"no trajectory: TIMEOUT: {answer.message}")
    if from_process:  # answered: end now, not after the interpreter's teardown
        exit_now(EXIT_TIMEOUT)
    return EXIT_TIMEOUT


#: The commands whose ``--timeout`` bounds the whole command.
BOUNDED_COMMANDS = ("plan", "astar", "commonroad")


def _command_of(argv: list[str]) -> str:
    return next((a for a in argv if not a.startswith("-")), "")


def timeout_option(argv: list[str]) -> float | None:
    """The ``--timeout`` seconds of a plan, astar or commonroad command line, read before
    parsing (so that the bound covers the command's imports too); None without a positive
    finite one (the parser then reports a bad value itself). A commonroad command
    without ``--timeout`` is bounded by ``config/commonroad.yaml``'s ``timeout_s``."""
    command = _command_of(argv)
    if command not in BOUNDED_COMMANDS:
        return None
    text = None
    for i, arg in enumerate(argv):
        if arg == "--timeout" and i + 1 < len(argv):
            text = argv[i + 1]
        elif arg.startswith("--timeout="):
            text = arg.split("=", 1)[1]
    if text is None and command == "commonroad":
        from ..commonroad.options import default
        return float(default("timeout_s"))
    try:
        value = float(text) if text is not None else math.nan
    except ValueError:
        return None
    return value if math.isfinite(value) and value > 0 else None


def _run(args: argparse.Namespace, deadline_s: float | None = None) -> int:
    """Run the parsed command (its module imported only now); ``deadline_s``: the bounded
    command's deadline (``time.perf_counter``), for the commands whose stages check it."""
    if args.command in ("plan", "astar") and args.map is not None:
        from .map_plan import cmd_plan_map
        return cmd_plan_map(args)
    if args.command == "commonroad":  # a CommonRoad XML, not a scenario YAML
        from .commonroad import cmd_commonroad
        return cmd_commonroad(args, deadline_s)
    from ..scenario import default_scenario_path, load_scenario
    scenario = load_scenario(args.scenario or default_scenario_path())
    command = COMMANDS[args.command]
    return int(command.function(command.run)(scenario, args))
