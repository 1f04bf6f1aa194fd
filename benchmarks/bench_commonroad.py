#!/usr/bin/env python3
"""CommonRoad benchmark: the road lattice's A* and Grover planners and CommonRoad's reactive
planner as the reference, on the same real scenarios in the same run, every trajectory
checked by the same drivability-checker verdict.

    python -m benchmarks.bench_commonroad [--scenarios DIR] [--planners astar,grover,reactive]
        [--timeout S] [--depth N] [--limit N] [--seed N] [--json]

Scenarios are the ``*.xml`` files of ``--scenarios`` (default: ``$QLATTICE_COMMONROAD_DIR``,
else ``commonroad/`` of the developers' data set, :data:`benchmarks.common.SHARED_DATA`);
none there: the benchmark says so and exits 0. No scenario is bundled (their licences and
sources belong with the data). ``--timeout`` and ``--depth`` default to
``config/commonroad.yaml``'s. ``reactive`` (the reference,
:mod:`benchmarks.commonroad_reference`) runs where ``commonroad-reactive-planner`` is
installed (the ``commonroad-reference`` extra), else it is listed as skipped.

Each run's time limit covers its loading (scenario, route, obstacles) and its planning.
Per planner: scenarios planned (files without a plannable problem are listed, not
counted), found (a trajectory), checker-valid (every check of
``commonroad_dc.feasibility.solution_checker`` passed), planning time median / p95 (the
planner's own time; loading and the checker shown apart; one tiny plan warms the process
up first), JB1 cost median of the valid ones. For Grover, per scenario and in all: its
segments' circuit widths (min / max qubits), how many ran gate-level and how many
emulated, and the share of segments within gate-level reach (circuit width <=
``gate_level_max_qubits``). The table per scenario says why each failed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path

from benchmarks.common import SHARED_DATA

DEFAULT_DIR = SHARED_DATA / "commonroad"


class BenchPlanner(str, Enum):
    """The planners compared: the project's two on the road lattice and the reference."""

    ASTAR = "astar"
    GROVER = "grover"
    REACTIVE = "reactive"


#: Status of a file that could not be planned at all (bad input; not counted).
INPUT_ERROR = "input_error"
#: Status of a reference run where its package is not installed (not counted).
SKIPPED = "skipped"
#: Status of a problem that loaded but that the road lattice cannot take (e.g. an initial
#: heading more than 0.1 rad off the route's): counted, as a failure of the planner.
UNSUPPORTED = "unsupported"


@dataclass(frozen=True)
class Row:
    """One planner on one scenario, as printed.

    ``status`` is a :class:`~qlattice_planner.commonroad.planner.RoadPlanStatus` value,
    :data:`INPUT_ERROR`, :data:`UNSUPPORTED` or :data:`SKIPPED`; ``widths`` the circuit
    widths of the Grover segments (qubits), ``gate_level`` / ``emulated`` how many of them
    ran each way.
    """

    scenario: str
    planner: BenchPlanner
    status: str
    message: str
    load_s: float
    planning_time_s: float | None = None
    check_time_s: float | None = None
    cost_jb1: float | None = None
    widths: tuple[int, ...] = ()
    gate_level: int = 0
    emulated: int = 0

    @property
    def counted(self) -> bool:
        return self.status not in (INPUT_ERROR, SKIPPED)


@dataclass(frozen=True)
class Summary:
    """One planner over all scenarios (module doc)."""

    planner: BenchPlanner
    scenarios: int
    found: int
    checker_valid: int
    time_median_s: float | None
    time_p95_s: float | None
    cost_jb1_median: float | None
    segments: int
    width_min: int | None
    width_max: int | None
    gate_level: int
    emulated: int
    within_gate_level_reach: int


def scenario_dir(arg: Path | None) -> Path:
    if arg is not None:
        return arg
    env = os.environ.get("QLATTICE_COMMONROAD_DIR")
    return Path(env) if env else DEFAULT_DIR


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(0.95 * (len(ordered) - 1))))]


def _load(path: Path, planner: BenchPlanner, options, deadline_s: float):
    """(problem, load seconds) or the row saying why it could not be loaded."""
    from qlattice_planner.commonroad import planner as crp
    t0 = time.perf_counter()
    try:
        return crp.load_problem(path, None, options, deadline_s), time.perf_counter() - t0
    except crp.CommonRoadTimeoutError as exc:
        return Row(path.stem, planner, crp.RoadPlanStatus.TIMEOUT.value, exc.message,
                   time.perf_counter() - t0), 0.0
    except ValueError as exc:
        return Row(path.stem, planner, INPUT_ERROR, str(exc), time.perf_counter() - t0), 0.0


def run_one(path: Path, planner: BenchPlanner, options) -> Row:
    """Load and plan ``path`` with ``planner`` within ``options.timeout_s`` in all."""
    from qlattice_planner.commonroad import planner as crp
    from qlattice_planner.planning import PlannerConfig
    deadline_s = time.perf_counter() + options.timeout_s
    problem, load_s = _load(path, planner, options, deadline_s)
    if isinstance(problem, Row):
        return problem
    if planner is BenchPlanner.REACTIVE:
        from benchmarks.commonroad_reference import plan_reference
        ref = plan_reference(problem, max(0.0, deadline_s - time.perf_counter()))
        return Row(problem.name, planner, ref.status.value, ref.message, load_s,
                   ref.planning_time_s, ref.check_time_s, ref.cost_jb1)
    try:
        result, _ = crp.plan_problem(
            problem, options.replaced(planner=planner.value),
            PlannerConfig(seed=options.seed), deadline_s=deadline_s)
    except ValueError as exc:
        return Row(problem.name, planner, UNSUPPORTED, str(exc), load_s)
    segments = result.segments
    return Row(problem.name, planner, result.status.value, result.message, load_s,
               result.planning_time_s, result.check_time_s, result.cost_jb1,
               tuple(result.widths()),
               sum(1 for s in segments if s.fidelity == "gate-level"),
               sum(1 for s in segments if s.fidelity == "emulated"))


def summary(rows: list[Row], planner: BenchPlanner, gate_level_max_qubits: int) -> Summary:
    mine = [r for r in rows if r.planner is planner and r.counted]
    timed = [r.planning_time_s for r in mine if r.planning_time_s is not None]
    valid = [r for r in mine if r.status == "solved"]
    costs = [r.cost_jb1 for r in valid if r.cost_jb1 is not None]
    widths = [w for r in mine for w in r.widths]
    return Summary(
        planner, len(mine), sum(1 for r in mine if r.status in ("solved", "invalid")),
        len(valid), statistics.median(timed) if timed else None,
        p95(timed) if timed else None, statistics.median(costs) if costs else None,
        len(widths), min(widths, default=None), max(widths, default=None),
        sum(r.gate_level for r in mine), sum(r.emulated for r in mine),
        sum(1 for w in widths if w <= gate_level_max_qubits))


def _fmt(v) -> str:
    if v is None:
        return "-"
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def _widths_text(row: Row) -> str:
    if not row.widths:
        return "-"
    return (f"{min(row.widths)}..{max(row.widths)} q, {row.gate_level} gate-level / "
            f"{row.emulated} emulated")


def _print_row(row: Row) -> None:
    print(f"{row.scenario:28s} {row.planner.value:8s} {row.status:11s} "
          f"plan {_fmt(row.planning_time_s)} s  load {row.load_s:.1f} s  "
          f"JB1 {_fmt(row.cost_jb1)}  segments {_widths_text(row)}  {row.message[:90]}",
          flush=True)


def _print_tables(sums: list[Summary], rows: list[Row], limit_q: int) -> None:
    print()
    print("| planner | scenarios | found | checker-valid | time median / p95 (s) | JB1 median |")
    print("|---|---|---|---|---|---|")
    for s in sums:
        print(f"| {s.planner.value} | {s.scenarios} | {s.found} | {s.checker_valid} | "
              f"{_fmt(s.time_median_s)} / {_fmt(s.time_p95_s)} | {_fmt(s.cost_jb1_median)} |")
    grover = [r for r in rows if r.planner is BenchPlanner.GROVER and r.widths]
    if not grover:
        return
    print()
    print(f"| scenario | Grover segments | qubits min / max | gate-level | emulated | "
          f"within gate-level reach (<= {limit_q} q) |")
    print("|---|---|---|---|---|---|")
    for r in grover:
        within = sum(1 for w in r.widths if w <= limit_q)
        print(f"| {r.scenario} | {len(r.widths)} | {min(r.widths)} / {max(r.widths)} | "
              f"{r.gate_level} | {r.emulated} | {within} |")
    for s in sums:
        if s.segments:
            print(f"| all ({s.planner.value}) | {s.segments} | {s.width_min} / {s.width_max} | "
                  f"{s.gate_level} | {s.emulated} | {s.within_gate_level_reach} "
                  f"({s.within_gate_level_reach / s.segments:.0%}) |")


def _parser():
    from qlattice_planner.commonroad.options import default
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--scenarios", type=Path, default=None)
    ap.add_argument("--planners", default=",".join(p.value for p in BenchPlanner))
    ap.add_argument("--timeout", type=float, default=default("timeout_s"))
    ap.add_argument("--depth", type=int, default=default("depth"))
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    folder = scenario_dir(args.scenarios)
    files = sorted(folder.glob("*.xml")) if folder.is_dir() else []
    if args.limit:
        files = files[:args.limit]
    if not files:
        print(f"bench_commonroad: no CommonRoad scenarios in {folder}: skipped")
        return 0
    try:
        import commonroad_dc.feasibility.solution_checker  # noqa: F401
    except ImportError:
        print("bench_commonroad: the commonroad extra is not installed: skipped")
        return 0
    from benchmarks.commonroad_reference import reference_available
    from qlattice_planner.commonroad.options import RoadPlanOptions
    from qlattice_planner.planning import PlannerConfig
    from qlattice_planner.server.process import warm_up
    planners = [BenchPlanner(p.strip()) for p in args.planners.split(",") if p.strip()]
    options = RoadPlanOptions.defaults().replaced(timeout_s=args.timeout, depth=args.depth,
                                                  seed=args.seed)
    have_reference = reference_available()
    warm_up()    # the imports and caches of the first plan are not any scenario's time
    rows = []
    for path in files:
        for planner in planners:
            if planner is BenchPlanner.REACTIVE and not have_reference:
                row = Row(path.stem, planner, SKIPPED, "commonroad-reactive-planner is not "
                          "installed (the commonroad-reference extra)", 0.0)
            else:
                row = run_one(path, planner, options)
            rows.append(row)
            if not args.json:
                _print_row(row)
    limit_q = PlannerConfig().gate_level_max_qubits
    sums = [summary(rows, p, limit_q) for p in planners]
    if args.json:
        print(json.dumps({"rows": [asdict(r) for r in rows],
                          "summary": [asdict(s) for s in sums],
                          "gate_level_max_qubits": limit_q}, default=str))
        return 0
    _print_tables(sums, rows, limit_q)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
