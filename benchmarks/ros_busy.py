#!/usr/bin/env python3
"""The planner server on a busy computer (issue 23): deadline bursts, ten timeouts in a row,
the lifecycle storm; each one command printing its table, idle and with
:data:`BUSY_PROCESSES` busy-looping processes beside the node, side by side with the node of
another source tree (``--baseline-src``, e.g. a checkout of ``main``) where given.

    python -m benchmarks.ros_busy bursts   [--loads idle busy] [--baseline-src ../main]
    python -m benchmarks.ros_busy timeouts [--loads idle busy] [--baseline-src ../main]
    python -m benchmarks.ros_busy storm    [--loads busy] [--sequences 100] [--rate-hz 50]

- **bursts**: 50 and 200 ComputePathToPose goals sent back to back (4x8 reference map,
  ``ideal``, planning_timeout 5 s): every goal's answer time (the result's planning_time, the
  node's own clock) against its limit + 0.25 s, the largest, and whether the newest goal
  SUCCEEDED (the one the client wants planned).
- **timeouts**: normal goals (4x8, ``ideal``), then ten corridor TIMEOUTs in a row
  (4x200 on aer-statevector at planning_timeout 1 s), then normal goals again: the first
  normal goal after the timeouts against the first before them, and the medians of five;
  the target is a ratio within 0.8..1.2.
- **storm**: :func:`qlattice_planner.ros.storm.lifecycle_storm`: ``--sequences`` random
  transition sequences while two sender processes send goals at ``--rate-hz`` on each
  action; goals sent, answered, unanswered, the achieved rate per action, node alive.

Every row states the 1-minute load average at its start and end (``os.getloadavg``): on a
shared machine "idle" means no busy processes of this benchmark, not an idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from benchmarks.common import ROOT, busy_cores
from benchmarks.ros_stack import Node, cell, setup
from qlattice_planner.ros.storm import StormError

#: Busy-looping processes beside the node (the issue's "4 busy processes on 2 cores").
BUSY_PROCESSES = 4
#: Storm sequences of the baseline tree (main before the lifecycle fix died within a few).
BASELINE_STORM = 5
#: Slack the answer of a request may take past its planning_timeout (README: limit + 0.25 s).
ANSWER_SLACK_S = 0.25
#: Accepted ratio of a normal goal's time after ten timeouts to its time before them.
RATIO_BAND = (0.8, 1.2)
LOADS = {"idle": 0, "busy": BUSY_PROCESSES}


@dataclass(frozen=True)
class Load:
    """The 1-minute load average at the start and the end of a measurement."""

    start: float
    end: float

    def __str__(self) -> str:
        return f"{self.start:.1f}–{self.end:.1f}"


@dataclass(frozen=True)
class BurstRow:
    tree: str
    load: str
    loadavg: Load
    goals: int
    accepted: int
    results: int
    within: int                      #: answered within limit + slack (node clock)
    max_answer_s: float
    newest_succeeded: bool
    drain_s: float


@dataclass(frozen=True)
class TimeoutsRow:
    tree: str
    load: str
    loadavg: Load
    timeouts: int
    codes: tuple[str, ...]
    timeout_max_s: float
    before_s: tuple[float, ...]      #: normal goals' planning times before the timeouts
    after_s: tuple[float, ...]       #: and after

    @property
    def first_ratio(self) -> float:
        return self.after_s[0] / self.before_s[0] if self.before_s and self.after_s else float("nan")

    @property
    def median_ratio(self) -> float:
        if not self.before_s or not self.after_s:
            return float("nan")
        return statistics.median(self.after_s) / statistics.median(self.before_s)


@dataclass(frozen=True)
class StormRow:
    tree: str
    load: str
    loadavg: Load
    sequences: int
    transitions: int
    failed: int
    sent: int
    answered: int
    unanswered: int
    rejected: int
    results: int
    hz: tuple[tuple[str, float, int], ...]   #: (action, achieved Hz, send slots throttled)
    alive: bool
    seconds: float


@dataclass(frozen=True)
class FailedRow:
    """A measurement whose node did not start or died (a baseline's crash): a row either way."""

    tree: str
    load: str
    loadavg: Load
    error: str


def _answer_s(result: Any) -> float:
    t = result.result.planning_time
    return int(t.sec) + int(t.nanosec) * 1e-9


def deadline_burst(src: Path, env: dict, goals: int, limit_s: float = 5.0) -> dict:
    """``goals`` ComputePathToPose goals back to back on ``ideal`` at planning_timeout
    ``limit_s``: how many are answered within limit + slack (node clock), the largest
    answer, whether the newest SUCCEEDED."""
    from qlattice_planner.ros.burst import send_burst
    node = Node(src, env, extra=["-p", "backend:=ideal", "-p", f"planning_timeout:={limit_s}"])
    try:
        setup(node.client)
        b = send_burst(node.client, *cell(1, 5), goals, 60.0, 120.0)
        answers = [_answer_s(r) for r in b.results if r is not None]
        return dict(goals=goals, accepted=b.accepted, results=b.finished,
                    within=sum(a <= limit_s + ANSWER_SLACK_S for a in answers),
                    max_answer_s=max(answers, default=float("nan")),
                    newest_succeeded=b.newest_succeeded, drain_s=b.drain_s)
    finally:
        node.close()


def _normal_times(c: Any, n: int) -> list[float]:
    times = []
    for _ in range(n):
        status, _ = c.request(*cell(1, 5), timeout_s=60.0)
        if status["error_code"] == "NONE":
            times.append(status["planning_time_s"])
    return times


def timeouts_in_a_row(src: Path, env: dict, timeouts: int = 10, normals: int = 5) -> dict:
    """Normal goals (4x8, ``ideal``), ``timeouts`` corridor TIMEOUTs in a row
    (aer-statevector, 1 s), normal goals again: their planning times."""
    node = Node(src, env)
    c = node.client
    try:
        setup(c)
        c.set_parameters({"backend": "ideal", "planning_timeout": 5.0})
        before = _normal_times(c, normals)
        setup(c, corridor=True)
        c.set_parameters({"backend": "aer-statevector", "planning_timeout": 1.0})
        codes, answers = [], []
        for _ in range(timeouts):
            status, _ = c.request(*cell(1, 195), timeout_s=30.0)
            codes.append(status["error_code"])
            answers.append(status["planning_time_s"])
        setup(c)
        c.set_parameters({"backend": "ideal", "planning_timeout": 5.0})
        after = _normal_times(c, normals)
        return dict(timeouts=timeouts, codes=tuple(sorted(set(codes))),
                    timeout_max_s=max(answers), before_s=tuple(before), after_s=tuple(after))
    finally:
        node.close()


def storm(src: Path, env: dict, sequences: int, rate_hz: float) -> dict:
    """:func:`~qlattice_planner.ros.storm.lifecycle_storm` on a node of ``src``."""
    from qlattice_planner.ros.storm import lifecycle_storm
    node = Node(src, env, extra=["-p", "backend:=ideal"])
    c = node.client
    try:
        c.wait_for_action(60.0, through_poses=True)
        setup(c)
        report = lifecycle_storm(
            c, sequences, cell(1, 5), [(*cell(1, 5), 0.0)], rate_hz=rate_hz, seed=sequences,
            on_sequence=lambda done, n: print(f"storm: {done} of {sequences} sequences, {n} "
                                              f"transitions, load {os.getloadavg()[0]:.1f}",
                                              file=sys.stderr, flush=True))
        alive = node.proc.poll() is None
        return dict(sequences=report.sequences, transitions=report.transitions,
                    failed=len(report.failed_transitions), sent=report.goals_sent,
                    answered=report.answered, unanswered=report.unanswered,
                    rejected=report.rejected, results=report.results,
                    hz=tuple((s.action, s.rate_hz, s.throttled) for s in report.senders),
                    alive=alive, seconds=report.seconds)
    finally:
        node.close()


def _measure(row_type: type, tree: str, load: str, fn: Any, *args: Any) -> Any:
    """One measurement as a row of ``row_type`` (a :class:`FailedRow` where the node did not
    start or died), shown at once on stderr (a long run's partial results)."""
    start = os.getloadavg()[0]
    try:
        values = fn(*args)
        row = row_type(tree=tree, load=load, loadavg=Load(start, os.getloadavg()[0]), **values)
    except (RuntimeError, AssertionError, TimeoutError, StormError) as exc:
        row = FailedRow(tree, load, Load(start, os.getloadavg()[0]),
                        " ".join(str(exc).split())[:120])
    print(json.dumps(asdict(row)), file=sys.stderr, flush=True)
    return row


def run(what: str, loads: list[str], trees: list[tuple[str, Path]], env: dict,
        sequences: int = 100, rate_hz: float = 50.0) -> list[Any]:
    """The rows of one measurement (``bursts``, ``timeouts`` or ``storm``) per load and tree."""
    rows: list[Any] = []
    for load in loads:
        with busy_cores(LOADS[load]):
            for name, src in trees:
                if what == "bursts":
                    rows += [_measure(BurstRow, name, load, deadline_burst, src, env, goals)
                             for goals in (50, 200)]
                elif what == "timeouts":
                    rows.append(_measure(TimeoutsRow, name, load, timeouts_in_a_row, src, env))
                else:
                    n = sequences if name == "branch" else min(BASELINE_STORM, sequences)
                    rows.append(_measure(StormRow, name, load, storm, src, env, n, rate_hz))
    return rows


def _failed(row: FailedRow, columns: int) -> str:
    return (f"| {row.tree} | {row.load} | {row.loadavg} | {row.error} |"
            + " - |" * (columns - 4))


def burst_table(rows: list[Any]) -> str:
    out = ["| tree | load | load avg | goals | results / accepted | answered within 5.25 s "
           "| largest answer (s) | newest SUCCEEDED | drain (s) |",
           "|---|---|---|---:|---:|---:|---:|---|---:|"]
    for r in rows:
        out.append(_failed(r, 9) if isinstance(r, FailedRow) else
                   f"| {r.tree} | {r.load} | {r.loadavg} | {r.goals} | {r.results} / {r.accepted} "
                   f"| {r.within} / {r.goals} | {r.max_answer_s:.2f} | "
                   f"{'yes' if r.newest_succeeded else 'no'} | {r.drain_s:.1f} |")
    return "\n".join(out) + "\n"


def timeouts_table(rows: list[Any]) -> str:
    out = ["| tree | load | load avg | timeout codes | largest timeout answer (s) | first normal "
           "before / after (s) | after / before | medians of 5 before / after (s) | after / "
           "before | normal goals NONE |", "|---|---|---|---|---:|---|---:|---|---:|---|"]
    for r in rows:
        if isinstance(r, FailedRow):
            out.append(_failed(r, 10))
            continue
        first = (f"{r.before_s[0]:.3f} / {r.after_s[0]:.3f}" if r.before_s and r.after_s
                 else "-")
        meds = (f"{statistics.median(r.before_s):.3f} / {statistics.median(r.after_s):.3f}"
                if r.before_s and r.after_s else "-")
        out.append(f"| {r.tree} | {r.load} | {r.loadavg} | {', '.join(r.codes)} | "
                   f"{r.timeout_max_s:.2f} | {first} | {r.first_ratio:.2f} | {meds} | "
                   f"{r.median_ratio:.2f} | {len(r.before_s)}+{len(r.after_s)} |")
    return "\n".join(out) + "\n"


def storm_table(rows: list[Any]) -> str:
    out = ["| tree | load | load avg | sequences | transitions (failed) | goals sent | answered "
           "(rejected + results) | unanswered | achieved Hz: to pose / through poses | node "
           "alive | seconds |", "|---|---|---|---:|---:|---:|---:|---:|---|---|---:|"]
    for r in rows:
        if isinstance(r, FailedRow):
            out.append(_failed(r, 11))
            continue
        hz = " / ".join(f"{h:.1f}" + (f" ({t} throttled)" if t else "") for _, h, t in r.hz)
        out.append(f"| {r.tree} | {r.load} | {r.loadavg} | {r.sequences} | {r.transitions} "
                   f"({r.failed}) | {r.sent} | {r.answered} ({r.rejected} + {r.results}) | "
                   f"{r.unanswered} | {hz} | {'yes' if r.alive else 'NO'} | {r.seconds:.0f} |")
    return "\n".join(out) + "\n"


TABLES = {"bursts": burst_table, "timeouts": timeouts_table, "storm": storm_table}
TITLES = {"bursts": "Bursts against their deadline (ComputePathToPose, 4x8, ideal, "
                    "planning_timeout 5 s)",
          "timeouts": "Ten TIMEOUTs in a row, then normal goals (corridor on aer-statevector "
                      "at 1 s; normal: 4x8, ideal)",
          "storm": "Random lifecycle transition sequences, goals on both actions from two "
                   "sender processes"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=tuple(TABLES))
    ap.add_argument("--loads", nargs="+", choices=tuple(LOADS), default=None,
                    help="idle: no busy processes of this benchmark; busy: "
                         f"{BUSY_PROCESSES} busy-looping processes (default: both; storm: busy)")
    ap.add_argument("--baseline-src", type=Path, default=None,
                    help="source tree of the baseline node run side by side (e.g. ../main)")
    ap.add_argument("--sequences", type=int, default=100, help="storm: transition sequences")
    ap.add_argument("--rate-hz", type=float, default=50.0, help="storm: goals per second "
                    "on each action")
    args = ap.parse_args(argv)
    from qlattice_planner.ros.client import ros_environment
    env = ros_environment()
    os.environ.update(env)
    loads = args.loads or (["busy"] if args.what == "storm" else ["idle", "busy"])
    trees = [("branch", ROOT)] + ([("main", args.baseline_src)] if args.baseline_src else [])
    t0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = run(args.what, loads, trees, env, args.sequences, args.rate_hz)
    print(f"\n### {TITLES[args.what]}\n\n{t0}, {os.cpu_count()} cores; busy: {BUSY_PROCESSES} "
          "busy-looping processes beside the node; load avg: 1-minute load average at the "
          "row's start–end\n")
    print(TABLES[args.what](rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
