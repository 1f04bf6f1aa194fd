#!/usr/bin/env python3
"""Oracle synthesis benchmark: build time, circuit width and gate counts, old vs new.

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md
between the ``bench_oracle`` markers.

    python benchmarks/bench_oracle.py [--repeats 3] [--old-timeout 120] [--segments 20]
                                      [--quick] [--write]

Oracles: the reference scenario (plain and cost-bounded), and one receding-horizon
segment of the Nav2 diff lattice (16 headings, 6-7 primitives each, 5 cm cells) at
depth 2, 3 and 4 on the TurtleBot3 world map: the window is the box the primitives
can reach from the start (``ros.windowing.reach_box``), the start is TurtleBot3's
spawn pose (-2.0, -0.5) m heading +x, and the goals are every free window cell (any
heading) whose straight-line distance to a far goal at (2.0, -0.5) m is smaller than
the start's by at least 0.6 x depth x the largest primitive step. The map comes from
the shared data set; those rows are skipped when it is absent. On the same map,
``--segments`` random segments per depth (3 and 4; free start cell, heading and far
goal drawn with a fixed seed) are built and verified, for the spread of build times.

"new" is this tree; "old" is the implementation of commit ``BASELINE_COMMIT`` (dense
2^n truth tables, in-place bit orders by ``itertools.permutations``), taken with
``git archive`` and run in a subprocess with a time limit. Build times are medians of
``--repeats`` builds from fresh scenarios (new) and one build in a fresh process (old).
The bit-level run is ``bitsim.run_oracle`` over every input of the primitive
registers, checked against ``classical.enumerate_sequences``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if "--old-worker" in sys.argv:
    sys.path.insert(0, sys.argv[sys.argv.index("--old-worker") + 1])
else:
    sys.path.insert(0, str(ROOT))

from qlattice_planner.lattice import Configuration, Lattice  # noqa: E402
from qlattice_planner.scenario import (  # noqa: E402
    Goal,
    Scenario,
    default_scenario_path,
    load_primitive_file,
    load_scenario,
)

#: The implementation before sparse synthesis (dense tables, permutation search).
BASELINE_COMMIT = "f5045e7cafad9657c5eb960b3252d5eaf24e0f5f"
NAV2_DIFF = ROOT / "config" / "primitives" / "nav2" / "5cm_resolution_0.5m_turning_radius_diff.json"
MAP_YAML = Path("maps") / "turtlebot3_world" / "map.yaml"
RESOLUTION_M = 0.05
START_XY_M = (-2.0, -0.5)
FAR_GOAL_XY_M = (2.0, -0.5)
GOAL_MARGIN = 0.6
REFERENCE_COST_BELOW = 5.3


def shared_data() -> Path | None:
    """The shared data set: $QLATTICE_SHARED_DATA, ../shared/data or ../../shared/data."""
    env = os.environ.get("QLATTICE_SHARED_DATA")
    candidates = [Path(env)] if env else []
    candidates += [ROOT.parent / "shared" / "data", ROOT.parent.parent / "shared" / "data"]
    return next((c for c in candidates if (c / MAP_YAML).is_file()), None)


def nav2_segment(depth: int, data: Path, start_xy_m: tuple[float, float] = START_XY_M,
                 heading: int = 0, far_xy_m: tuple[float, float] = FAR_GOAL_XY_M) -> Scenario:
    """One receding-horizon segment of the Nav2 diff lattice (see the module doc)."""
    from qlattice_planner.maps import load_map_yaml, map_to_occupied

    grid = map_to_occupied(load_map_yaml(data / MAP_YAML), RESOLUTION_M)
    return segment_on(grid, depth, grid.world_to_cell(*start_xy_m), heading,
                      grid.world_to_cell(*far_xy_m))


def segment_on(grid, depth: int, start: tuple[int, int], heading: int,
               far: tuple[int, int]) -> Scenario:
    """The segment of ``depth`` steps from lattice cell ``start`` towards cell ``far``."""
    from qlattice_planner.maps.lattice_builder import reach_box, window

    prims = load_primitive_file(NAV2_DIFF)
    step = prims.max_step_cells
    x0, y0, x1, y1 = reach_box(grid, start, depth, step)
    sub, (ox, oy) = window(grid, [(x0, y0), (x1, y1)], x1 - x0 + 1, y1 - y0 + 1)
    limit = math.dist(start, far) - GOAL_MARGIN * depth * step
    goals = tuple(Goal(x, y) for y in range(sub.height) for x in range(sub.width)
                  if not sub.occupied[y, x] and math.dist((x + ox, y + oy), far) <= limit)
    return Scenario(Lattice(sub.width, sub.height, prims.classes), prims,
                    Configuration(start[0] - ox, start[1] - oy, heading), goals, depth,
                    sub.occupied, f"nav2-diff-d{depth}")


def random_segments(data: Path, depth: int, count: int, seed: int = 1) -> dict:
    """Build and verify ``count`` segments from random free cells, headings and far goals."""
    import numpy as np

    from qlattice_planner.classical import enumerate_sequences
    from qlattice_planner.maps import load_map_yaml, map_to_occupied
    from qlattice_planner.quantum.bitsim import run_oracle
    from qlattice_planner.quantum.oracle import UpdateKind, build_oracle, oracle_layout

    grid = map_to_occupied(load_map_yaml(data / MAP_YAML), RESOLUTION_M)
    free = np.argwhere(~grid.occupied)
    rng = np.random.default_rng(seed)
    times, qubits, out_of_place, verified = [], [], 0, 0
    for _ in range(count):
        (sy, sx), (fy, fx) = free[rng.integers(len(free), size=2)]
        scenario = segment_on(grid, depth, (int(sx), int(sy)), int(rng.integers(16)),
                              (int(fx), int(fy)))
        _ = scenario.tables
        t0 = time.perf_counter()
        oracle = build_oracle(scenario)
        times.append(time.perf_counter() - t0)
        layout = oracle_layout(scenario)
        qubits.append(oracle.num_qubits)
        out_of_place += UpdateKind.OUT_OF_PLACE in layout.updates
        check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
        verified += (layout == oracle.layout and check.clean
                     and bool(np.array_equal(check.marked, enumerate_sequences(scenario).marked)))
    return {"depth": depth, "count": count, "median": statistics.median(times),
            "max": max(times), "qubits": (min(qubits), max(qubits)),
            "out_of_place": out_of_place, "verified": verified}


@dataclass(frozen=True)
class Case:
    """One oracle to build: a scenario maker and an optional cost bound."""

    name: str
    depth: int
    cost_below: float | None = None

    def scenario(self, data: Path | None) -> Scenario:
        if self.name.startswith("nav2"):
            return nav2_segment(self.depth, data)
        return load_scenario(default_scenario_path())


def cases(data: Path | None) -> list[Case]:
    out = [Case("reference", 3), Case(f"reference, cost < {REFERENCE_COST_BELOW:g}", 3,
                                      REFERENCE_COST_BELOW)]
    if data is not None:
        out += [Case(f"nav2 diff, depth {d}", d) for d in (2, 3, 4)]
    return out


def gate_counts(oracle) -> dict:
    from qlattice_planner.quantum.boolean import mcx_cost
    from qlattice_planner.quantum.resources import transpile_counts

    gates = oracle.gates
    return {"qubits": oracle.num_qubits, "mcx": sum(1 for g in gates if g.controls),
            "est_cx": sum(mcx_cost(len(g.controls)) for g in gates),
            "cx": transpile_counts(oracle.circuit())["cx"]}


def measure_new(case: Case, data: Path | None, repeats: int) -> dict:
    import numpy as np

    from qlattice_planner.classical import enumerate_sequences
    from qlattice_planner.quantum.bitsim import run_oracle
    from qlattice_planner.quantum.oracle import build_oracle, oracle_layout

    rows = []
    for _ in range(repeats):
        scenario = case.scenario(data)
        t0 = time.perf_counter()
        _ = scenario.tables  # built once per map by the node; timed on its own here
        t1 = time.perf_counter()
        layout = oracle_layout(scenario, case.cost_below)
        t2 = time.perf_counter()
        oracle = build_oracle(scenario, case.cost_below)
        t3 = time.perf_counter()
        circuit = oracle.circuit()
        t4 = time.perf_counter()
        if layout.num_qubits != oracle.num_qubits:
            raise AssertionError(f"{case.name}: oracle_layout says {layout.num_qubits} qubits, "
                                 f"the oracle has {oracle.num_qubits}")
        rows.append({"tables": t1 - t0, "layout": t2 - t1, "build": t3 - t2,
                     "circuit": t4 - t3, **oracle.build_time_s})
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    t0 = time.perf_counter()
    check = run_oracle(circuit, oracle.layout.prim_qubits, oracle.layout.phase)
    med["bitsim"] = time.perf_counter() - t0
    enum = enumerate_sequences(scenario)
    if case.cost_below is not None:
        expected = enum.marked & (enum.cost < case.cost_below - 1e-9)
    else:
        expected = enum.marked
    verified = check.clean and bool(np.array_equal(check.marked, expected))
    return {**med, **gate_counts(oracle), "space": scenario.search_space,
            "solutions": int(expected.sum()), "verified": verified,
            "updates": [u.value for u in layout.updates]}


def old_worker(tree: str, name: str, data: str) -> None:
    """Build one case with the old implementation (run in a subprocess)."""
    from qlattice_planner.quantum.oracle import build_oracle

    case = next(c for c in cases(Path(data) if data else None) if c.name == name)
    scenario = case.scenario(Path(data) if data else None)
    _ = scenario.tables
    t0 = time.perf_counter()
    oracle = build_oracle(scenario, case.cost_below)
    build = time.perf_counter() - t0
    print(json.dumps({"build": build, **gate_counts(oracle)}))


def baseline_tree(directory: Path) -> Path | None:
    """The baseline commit's package and config, extracted with git archive (None without git)."""
    try:
        blob = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE_COMMIT,
                               "qlattice_planner", "config"], capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(directory, filter="data")
    return directory


def measure_old(tree: Path | None, case: Case, data: Path | None, timeout_s: float) -> dict:
    if tree is None:
        return {"result": "baseline commit not available"}
    try:
        proc = subprocess.run([sys.executable, __file__, "--old-worker", str(tree), case.name,
                               str(data or "")], capture_output=True, text=True,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {"result": f"> {timeout_s:.0f} s"}
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return {"result": f"failed: {last[:80]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def render(results: list[tuple[Case, dict, dict]], repeats: int, timeout_s: float,
           data: Path | None, sweeps: list[dict]) -> str:
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; new: median of {repeats} builds; old: commit "
             f"`{BASELINE_COMMIT[:7]}`, one build in a subprocess, limit {timeout_s:.0f} s. "
             "CX after `transpile(basis cx+u, level 1)` as in `quantum/resources.py`.", ""]
    if data is None:
        lines += ["Nav2 rows skipped: the shared data set (TurtleBot3 world map) is absent.", ""]
    lines += ["### Oracle build, new vs old", "",
              "| oracle | search space | qubits new / old | build s new | build s old | "
              "speed-up | MCX new / old | est. CX new / old | CX new / old |",
              "|---|---|---|---|---|---|---|---|---|"]
    for case, new, old in results:
        if "build" in old:
            old_s, speed = f"{old['build']:.3f}", f"{old['build'] / new['build']:.0f}x"
            pair = {k: f"{new[k]} / {old[k]}" for k in ("qubits", "mcx", "est_cx", "cx")}
        else:
            old_s, speed = old["result"], ""
            pair = {k: f"{new[k]} / –" for k in ("qubits", "mcx", "est_cx", "cx")}
        lines.append(f"| {case.name} | 2^{new['space'].bit_length() - 1} | {pair['qubits']} | "
                     f"{new['build']:.3f} | {old_s} | {speed} | {pair['mcx']} | "
                     f"{pair['est_cx']} | {pair['cx']} |")
    lines += ["", "### New build: where the time goes (seconds, median)", "",
              "| oracle | tables | `oracle_layout` | build: states | build: plan | "
              "build: synthesis | `circuit()` | bit-level run (all inputs) | P updates | "
              "solutions, verified |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for case, new, _ in results:
        lines.append(f"| {case.name} | {new['tables']:.3f} | {new['layout']:.3f} | "
                     f"{new['states']:.3f} | {new['plan']:.3f} | {new['synthesis']:.3f} | "
                     f"{new['circuit']:.3f} | {new['bitsim']:.3f} (2^{new['space'].bit_length() - 1}) "
                     f"| {', '.join(new['updates']) or '–'} | {new['solutions']}, "
                     f"{'yes' if new['verified'] else '**NO**'} |")
    if sweeps:
        lines += ["", "### Random segments (new only): free start cell, heading and far goal "
                  "drawn at random on the TurtleBot3 world (seed 1)", "",
                  "| depth | segments | build s median | build s max | qubits | "
                  "with an out-of-place P | verified (bit level = enumeration, layout = build) |",
                  "|---|---|---|---|---|---|---|"]
        for s in sweeps:
            lo, hi = s["qubits"]
            lines.append(f"| {s['depth']} | {s['count']} | {s['median']:.3f} | {s['max']:.3f} | "
                         f"{lo}–{hi} | {s['out_of_place']} | {s['verified']} of {s['count']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--old-timeout", type=float, default=120.0,
                        help="seconds the old implementation may take per oracle")
    parser.add_argument("--segments", type=int, default=20,
                        help="random segments per depth (3 and 4) to build and verify")
    parser.add_argument("--quick", action="store_true",
                        help="1 repeat, old limit 30 s, 3 random segments per depth")
    parser.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    parser.add_argument("--old-worker", nargs=3, metavar=("TREE", "CASE", "DATA"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.old_worker:
        old_worker(*args.old_worker)
        return 0
    repeats, timeout_s, segments = ((1, 30.0, 3) if args.quick
                                    else (args.repeats, args.old_timeout, args.segments))
    data = shared_data()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        tree = baseline_tree(Path(tmp))
        for case in cases(data):
            new = measure_new(case, data, repeats)
            old = measure_old(tree, case, data, timeout_s)
            results.append((case, new, old))
            print(f"{case.name}: new {new['build']:.3f} s, old {old.get('build', old.get('result'))}",
                  file=sys.stderr, flush=True)
    sweeps = [] if data is None else [random_segments(data, d, segments) for d in (3, 4)]
    text = render(results, repeats, timeout_s, data, sweeps)
    print(text)
    if args.write:
        import datetime

        from bench_grover import write_section
        flags = " ".join(sys.argv[1:] if argv is None else argv)
        header = f"Recorded {datetime.date.today().isoformat()} by `bench_oracle.py {flags}`.\n\n"
        print(f"written to {write_section(header + text, marker='bench_oracle')}")
    ok = all(new["verified"] for _, new, _ in results) and all(
        s["verified"] == s["count"] for s in sweeps)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
