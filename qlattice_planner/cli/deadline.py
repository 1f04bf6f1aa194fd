"""``--timeout`` as a bound on the whole command: the work runs in a forked child that the
command abandons at its deadline.

The planners check their deadline between stages, but a stage (a gate-level simulation,
a cost-to-go over a big map) can run far past it on a busy machine: a plan limited to 5 s
once answered after 12.5 s. Here the command's own process only waits: the child plans
(its standard output captured), and at the deadline - the limit counted from the
process's start (:func:`process_started_s`: interpreter start and imports included;
else from ``main``'s start) - the child is killed and the command answers TIMEOUT at
once, with the time it measured itself. Where ``fork`` is not available
(Windows) the work runs in this process, bounded only by the planners' own checks.
"""

from __future__ import annotations

import io
import multiprocessing
import os
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, NoReturn

from ..results import NOT_IN_JSON, ErrorCode, json_key

#: Exit status of a command stopped at its ``--timeout`` (as for a plan that reports
#: TIMEOUT itself: no path).
EXIT_TIMEOUT = 1


@dataclass(frozen=True)
class CommandTime:
    """Where a stopped command's time went (its own clock, from its start).

    Attributes
    ----------
    total_s : float
        Seconds until it stopped the work.
    work_started_s : float or None
        Seconds until the work's child was started (None: the limit had passed before,
        e.g. while the interpreter started on a busy machine).
    """

    total_s: float
    work_started_s: float | None


@dataclass(frozen=True)
class CommandTimeout:
    """A command stopped at its ``--timeout``: what it prints (its ``as_json`` is the
    ``--json`` object: ``status`` TIMEOUT, ``reached`` false, the message, the limit as
    ``timeout_s`` and the ``time``).

    Attributes
    ----------
    command : str
        The subcommand (``plan``, ``astar``).
    limit_s : float
        The ``--timeout``.
    time : CommandTime
    """

    JSON_PROPERTIES: ClassVar[dict[str, str]] = {
        "status": "status", "reached": "reached", "message": "message"}

    command: str = field(metadata=NOT_IN_JSON)
    limit_s: float = field(metadata=json_key("timeout_s"))
    time: CommandTime

    @property
    def status(self) -> ErrorCode:
        return ErrorCode.TIMEOUT

    @property
    def reached(self) -> bool:
        """Never: no path was planned."""
        return False

    @property
    def message(self) -> str:
        return (f"planning exceeded {self.limit_s:g} s: the {self.command} command stopped "
                f"its work at its --timeout, {self.time.total_s:.3f} s after it started")


def process_started_s() -> float | None:
    """When this process started, on the ``time.perf_counter`` clock (Linux: from
    ``/proc/self/stat``, to 10 ms); None where that cannot be read."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        age_s = time.clock_gettime(time.CLOCK_BOOTTIME) - int(fields[19]) / os.sysconf(
            "SC_CLK_TCK")
    except (OSError, AttributeError, IndexError, ValueError):
        return None
    return time.perf_counter() - max(0.0, age_s)


def exit_now(status: int) -> NoReturn:
    """End this process at once with ``status``, its output flushed: a command that has
    answered at its deadline does not wait for the interpreter's teardown (on a busy
    machine that took up to 0.75 s more)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def fork_available() -> bool:
    """Whether the work can run in a forked child (Linux, macOS)."""
    return "fork" in multiprocessing.get_all_start_methods()


def run_within(work: Callable[[], int], deadline_s: float, started_s: float, command: str,
               limit_s: float) -> int | CommandTimeout:
    """``work()``'s exit status, its standard output and error replayed here; or, when
    it has not answered by ``deadline_s`` (``time.perf_counter``), :class:`CommandTimeout`
    after the child running it was killed."""
    if not fork_available():
        return work()
    if time.perf_counter() >= deadline_s:  # e.g. the interpreter started too slowly
        return CommandTimeout(command, limit_s, CommandTime(time.perf_counter() - started_s, None))
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(work, send), daemon=True)
    child.start()
    work_started_s = time.perf_counter() - started_s
    send.close()
    try:
        if receive.poll(max(0.0, deadline_s - time.perf_counter())):
            return _replay(receive, child.pid)
        child.kill()
        return CommandTimeout(command, limit_s,
                              CommandTime(time.perf_counter() - started_s, work_started_s))
    finally:
        child.join(1.0)
        receive.close()


def _replay(receive: Any, pid: int | None) -> int:
    """Write the child's output here and return its exit status."""
    try:
        status, out, err = receive.recv()
    except EOFError:
        print(f"qlattice-plan: error: the planning process {pid} ended without an answer",
              file=sys.stderr)
        return 1
    sys.stderr.write(err)
    sys.stdout.write(out)
    sys.stdout.flush()
    return int(status)


def _child(work: Callable[[], int], send: Any) -> None:
    """In the child: run the work with standard output and error captured, then send
    (status, output, errors); an unexpected exception is its traceback and status 1."""
    out, err = io.StringIO(), io.StringIO()
    sys.stdout, sys.stderr = out, err
    status = 1
    try:
        status = work()
    except BaseException:  # reported to the parent, never lost
        traceback.print_exc(file=err)
    send.send((status, out.getvalue(), err.getvalue()))
    send.close()
