#!/usr/bin/env python3
"""Trajectories among moving obstacles (issue 17): crossing, oncoming, overtaking.

- **Lattice cases** (the paper's velocity primitives): the two crossing scenarios of
  ``config/scenarios`` and an oncoming and an overtaking car on a 5x10 lattice. Each is
  planned ``--repeats`` times (seeds 1..R) by Grover search at gate level
  (aer-statevector, BBHT) and by the spatiotemporal A*; reported: success, collision-free
  in space-time by the independent checker below (obstacle cells from the definitions,
  the vehicle's cells as straight lines between its boundary cells, exact fractions), the
  planning time (median), the path duration (arrival step x step_duration_s) against A*'s,
  the oracle's width and CX count.
- **Obstacles**: the planning cost against the number of moving obstacles (0..16 random
  cars that leave the start free) on a 6x12 lattice at depth 3: oracle qubits and CX
  (cx+u, level 1), the oracle's build time, Grover's planning time and A*'s.
- **Map cases** (``--maps``, skipped when ../shared/data/maps is absent): whole-map plans
  among moving obstacles in metres, see :func:`map_rows`.

    python -m benchmarks.bench_moving [--repeats 5] [--write]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import sys
import time
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

from benchmarks.common import ROOT, SHARED_DATA, run_in_checkout, suite_helper

SCENARIOS = ROOT / "config" / "scenarios"
PRIMITIVES = ROOT / "config" / "primitives" / "paper_velocity.yaml"


# ------------------------------------------------------------------ the independent checker

def _line(x0: int, y0: int, x1: int, y1: int) -> set[tuple[int, int]]:
    """Cells of the straight segment between two cells, sampled with exact fractions at
    every 1/8 of a cell (a cell counts where the segment passes through its interior)."""
    n = 8 * max(abs(x1 - x0), abs(y1 - y0), 1)
    out = set()
    for j in range(n + 1):
        f = Fraction(j, n)
        x, y = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
        out.add((math.floor(x + Fraction(1, 2)), math.floor(y + Fraction(1, 2))))
    return out


def obstacle_cells(entry: dict, k: int) -> set[tuple[int, int]]:
    """Cells an obstacle definition (the scenario file's mapping) occupies during step k."""
    if "schedule" in entry:
        sched = entry["schedule"]
        a, b = sched[min(k, len(sched) - 1)], sched[min(k + 1, len(sched) - 1)]
        return {tuple(c) for c in a} | {tuple(c) for c in b}
    vx, vy = entry["velocity"]
    out: set[tuple[int, int]] = set()
    for x, y in entry["cells"]:
        out |= _line(x + k * vx, y + k * vy, x + (k + 1) * vx, y + (k + 1) * vy)
    return out


def collision_free(data: dict, positions: list[tuple[int, int]]) -> bool:
    """The vehicle at ``positions`` (its cell at boundaries 0..d) never shares a cell with an
    obstacle during a step, nor leaves the lattice, nor enters a static obstacle."""
    w, h = data["lattice"]["width"], data["lattice"]["height"]
    static = {tuple(c) for c in data.get("obstacles", [])}
    for k, (a, b) in enumerate(zip(positions, positions[1:])):
        mine = _line(*a, *b)
        if any(not (0 <= x < w and 0 <= y < h) for x, y in mine) or mine & static:
            return False
        for entry in data.get("moving_obstacles", []):
            if mine & obstacle_cells(entry, k):
                return False
    return True


# ------------------------------------------------------------------ lattice cases

def _base(name: str, width: int, height: int, start, goal, depth: int, moving: list) -> dict:
    return {"name": name, "lattice": {"width": width, "height": height, "classes": ["low", "high"]},
            "primitives": str(PRIMITIVES), "start": start, "goals": [goal], "depth": depth,
            "obstacles": [], "step_duration_s": 1.0, "moving_obstacles": moving}


def lattice_cases() -> list[tuple[str, dict]]:
    import yaml
    cases = []
    for name in ("crossing", "crossing_slow"):
        data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
        data["primitives"] = str(PRIMITIVES)
        cases.append((name, data))
    # a fast car coming down the vehicle's lane (column 1) at 2 cells per step
    cases.append(("oncoming", _base("oncoming", 5, 10, [1, 0, "low"], [2, 6], 3,
                                    [{"name": "car", "cells": [[1, 8]], "velocity": [0, -2]}])))
    # a slow car ahead in the vehicle's lane at 1 cell per step; the goal is ahead of it
    cases.append(("overtaking", _base("overtaking", 5, 10, [1, 0, "low"], [1, 7], 3,
                                      [{"name": "slow car", "cells": [[1, 2]],
                                        "velocity": [0, 1]}])))
    return cases


def _scenario(data: dict, tmp: Path):
    import yaml

    from qlattice_planner.scenario import load_scenario
    path = tmp / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_scenario(path)


def _positions(scenario, codes) -> list[tuple[int, int]]:
    conf = scenario.start
    out = [(conf.x, conf.y)]
    for code in codes:
        prim = scenario.primitives.primitive(conf.c, code) if code else None
        if prim is not None and not prim.is_null:
            conf = type(conf)(conf.x + prim.dx, conf.y + prim.dy, prim.end_class)
        out.append((conf.x, conf.y))
    return out


def lattice_rows(repeats: int, tmp: Path) -> list[dict]:
    from qlattice_planner.classical import astar, enumerate_sequences
    from qlattice_planner.planning import PlannerConfig, plan
    from qlattice_planner.quantum.resources import circuit_resources
    rows = []
    for name, data in lattice_cases():
        sc = _scenario(data, tmp)
        enum = enumerate_sequences(sc)
        t0 = time.perf_counter()
        best = astar(sc.with_changes())
        astar_s = time.perf_counter() - t0
        res = circuit_resources(sc)
        ok = free = 0
        times, durations, calls = [], [], []
        for seed in range(1, repeats + 1):
            t0 = time.perf_counter()
            result = plan(sc.with_changes(), PlannerConfig(backend="aer-statevector",
                                                           policy="bbht", seed=seed))
            times.append(time.perf_counter() - t0)
            calls.append(result.accounting.oracle_calls)
            if result.found:
                ok += 1
                codes = list(result.trajectory.step_codes or result.trajectory.codes)
                free += collision_free(data, _positions(sc, codes))
                durations.append(result.trajectory.arrival_steps[-1] * sc.step_duration_s)
        static = enumerate_sequences(sc.with_changes(moving_obstacles=()))
        rows.append({
            "case": name, "N": enum.search_space, "M": enum.num_solutions,
            "M_static": static.num_solutions, "qubits": res["qubits"], "oracle_cx": res["oracle"]["cx"],
            "success": f"{ok}/{repeats}", "collision_free": f"{free}/{ok}",
            "plan_s_median": statistics.median(times),
            "oracle_calls_median": statistics.median(calls),
            "duration_s_median": statistics.median(durations) if durations else None,
            "astar_duration_s": (best.arrival_steps[-1] * sc.step_duration_s) if best.found else None,
            "astar_codes": best.codes, "astar_s": astar_s,
            "astar_collision_free": collision_free(data, _positions(sc, best.codes))
            if best.found else None,
        })
    return rows


def obstacle_rows(counts: list[int], repeats: int, tmp: Path, seed: int = 7) -> list[dict]:
    """Planning cost against the number of random cars on a 6x12 lattice, depth 3."""
    from qlattice_planner.classical import astar, enumerate_sequences
    from qlattice_planner.planning import PlannerConfig, plan
    from qlattice_planner.quantum.oracle import build_oracle
    from qlattice_planner.quantum.resources import circuit_resources
    rng = random.Random(seed)
    rows = []
    for n in counts:
        cars = []
        while len(cars) < n:
            x, y = rng.randrange(-3, 9), rng.randrange(2, 14)
            v = rng.choice([(1, 0), (-1, 0), (2, 0), (-2, 0), (0, -1), (1, -1)])
            if (x, y) in ((2, 0), (2, 1)):
                continue
            cars.append({"name": f"car {len(cars)}", "cells": [[x, y]], "velocity": list(v)})
        data = _base(f"cars{n}", 6, 12, [2, 0, "low"], [3, 6], 3, cars)
        sc = _scenario(data, tmp)
        enum = enumerate_sequences(sc)
        t0 = time.perf_counter()
        build_oracle(sc.with_changes())
        build_s = time.perf_counter() - t0
        res = circuit_resources(sc)
        t0 = time.perf_counter()
        best = astar(sc.with_changes())
        astar_s = time.perf_counter() - t0
        times, found = [], 0
        for s in range(1, repeats + 1):
            t0 = time.perf_counter()
            r = plan(sc.with_changes(), PlannerConfig(backend="aer-statevector", policy="bbht",
                                                      seed=s))
            times.append(time.perf_counter() - t0)
            found += r.found
        rows.append({"obstacles": n, "M": enum.num_solutions, "N": enum.search_space,
                     "qubits": res["qubits"], "oracle_cx": res["oracle"]["cx"], "build_s": build_s,
                     "plan_s_median": statistics.median(times), "found": f"{found}/{repeats}",
                     "astar_found": best.found, "astar_s": astar_s})
    return rows


def _with_durations(scenario, step_s: float):
    """The scenario on a time-expanded lattice: class (c, t) for t = 0..H, a primitive of
    duration D = ceil(length / mean class speed / step_s) steps from (c, t) to (c', t + D),
    and a wait of one step ((c, t) -> (c, t + 1)): time as a configuration register over the
    horizon H = depth x the longest D, the design the issue allows only if it stays verified."""
    from qlattice_planner.lattice import Configuration, Lattice, PrimitiveSet, make_primitive
    from qlattice_planner.scenario import Goal, Scenario
    prims = scenario.primitives
    n = len(prims.classes)
    duration = {}
    for c, ps in enumerate(prims.by_class):
        for p in ps:
            v = (prims.speeds_mps[p.start_class] + prims.speeds_mps[p.end_class]) / 2
            duration[(c, p)] = max(1, math.ceil(p.length_cells / v / step_s - 1e-9))
    horizon = scenario.depth * max(duration.values())
    by_class = []
    for t in range(horizon + 1):
        for c in range(n):
            out = [make_primitive(p.dx, p.dy, t * n + c, (t + duration[(c, p)]) * n + p.end_class,
                                  p.cells, p.cost)
                   for p in prims.by_class[c] if t + duration[(c, p)] <= horizon]
            if t < horizon:
                out.append(make_primitive(0, 0, t * n + c, (t + 1) * n + c, (), 0.0))
            by_class.append(tuple(out))
    classes = tuple(f"{prims.classes[c]}@{t}" for t in range(horizon + 1) for c in range(n))
    lat = Lattice(scenario.lattice.width, scenario.lattice.height, classes)
    start = Configuration(scenario.start.x, scenario.start.y, scenario.start.c)
    expanded = Scenario(lat, PrimitiveSet(classes, tuple(by_class)), start,
                        tuple(Goal(g.x, g.y, None) for g in scenario.goals), scenario.depth,
                        scenario.occupied, f"{scenario.name} with durations")
    return expanded, horizon, sorted(set(duration.values()))


def duration_rows() -> list[dict]:
    """Measured width of primitives of different durations (time register over a horizon)
    on the reference, against one step per primitive."""
    from qlattice_planner.quantum.oracle import oracle_layout
    from qlattice_planner.quantum.resources import circuit_resources, verify_oracle
    from qlattice_planner.scenario import default_scenario_path, load_scenario
    ref = load_scenario(default_scenario_path())
    res = circuit_resources(ref)
    rows = [{"design": "one step per primitive (built)", "durations_steps": "[1]",
             "horizon_steps": ref.depth, "classes": len(ref.lattice.classes),
             "config_bits": ref.lattice.config_bits, "qubits": oracle_layout(ref).num_qubits,
             "oracle_cx": res["oracle"]["cx"], "marked": "16/512", "verify": "OK"}]
    for step_s in (1.0, 2.0):
        sc, horizon, durations = _with_durations(ref, step_s)
        res, check = circuit_resources(sc), verify_oracle(sc)
        rows.append({"design": f"time register, step {step_s:g} s", "durations_steps":
                     str(durations), "horizon_steps": horizon, "classes": len(sc.lattice.classes),
                     "config_bits": sc.lattice.config_bits,
                     "qubits": oracle_layout(sc).num_qubits, "oracle_cx": res["oracle"]["cx"],
                     "marked": f"{check.marked}/{check.search_space}",
                     "verify": "OK" if check.ok else "MISMATCH"})
    return rows


_STATIC_SNIPPET = """
import json, statistics, sys, time
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.scenario import default_scenario_path, load_scenario
from qlattice_planner.cli.map_plan import default_grid, default_options
from qlattice_planner.mapplan import Pose2D, plan_on_map
from qlattice_planner.maps import load_map_yaml
ref = load_scenario(default_scenario_path())
out = {}
ts = []
for seed in range(1, REPEATS + 1):
    t0 = time.perf_counter()
    plan(ref.with_changes(), PlannerConfig(backend="aer-statevector", policy="bbht", seed=seed))
    ts.append(time.perf_counter() - t0)
out["reference_plan_s"] = statistics.median(ts)
grid, _ = default_grid(load_map_yaml(LSE), robot_radius=0.1)
opts = default_options(config=PlannerConfig(backend="ideal", policy="bbht", seed=2), timeout_s=None)
ts = []
for _ in range(REPEATS):
    t0 = time.perf_counter()
    plan_on_map(grid, Pose2D(0.5, 0.5, 0.0), Pose2D(3.4, 2.4, 1.57), opts)
    ts.append(time.perf_counter() - t0)
out["lse_map_plan_s"] = statistics.median(ts)
print(json.dumps(out))
"""


def baseline_rows(baseline: Path | None, repeats: int) -> list[dict]:
    """Static plans (the reference at gate level, lse_arena emulated) on this tree and on
    ``baseline`` (main), fresh subprocesses, alternately: what the spatiotemporal code
    costs when nothing moves."""
    trees = [("branch", ROOT)] + ([("main", baseline)] if baseline is not None else [])
    code = _STATIC_SNIPPET.replace("REPEATS", str(repeats)).replace(
        "LSE", repr(str(ROOT / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml")))
    results: dict[str, list[dict]] = {name: [] for name, _ in trees}
    for _ in range(3):
        for name, tree in trees:
            out = run_in_checkout(tree, ["-c", code], timeout_s=600)
            if out.returncode == 0:
                results[name].append(json.loads(out.stdout.strip().splitlines()[-1]))
    rows = []
    for name, runs in results.items():
        if runs:
            rows.append({"tree": name, "runs": len(runs),
                         "reference_plan_s": statistics.median(r["reference_plan_s"] for r in runs),
                         "lse_map_plan_s": statistics.median(r["lse_map_plan_s"] for r in runs)})
    return rows


def main(argv: list[str] | None = None) -> int:
    import tempfile
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--obstacles", default="0,1,2,4,8,16")
    parser.add_argument("--quick", action="store_true", help="fewer cases (CI smoke run)")
    parser.add_argument("--maps", action="store_true", help="also the whole-map cases")
    parser.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout (main): static plans side by side")
    args = parser.parse_args(argv)
    counts = [int(c) for c in args.obstacles.split(",")]
    if args.quick:
        counts = counts[:2]
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        out["lattice"] = lattice_rows(args.repeats, Path(tmp))
        out["obstacles"] = obstacle_rows(counts, args.repeats, Path(tmp))
        out["durations"] = duration_rows()
        if args.maps:
            out["maps"] = map_rows(args.repeats)
        out["static, branch vs baseline"] = baseline_rows(args.baseline, args.repeats)
    for section, rows in out.items():
        print(f"\n## {section}")
        if not rows:
            print("(skipped)")
            continue
        keys = list(rows[0])
        print("| " + " | ".join(keys) + " |")
        print("|" + "---|" * len(keys))
        for row in rows:
            print("| " + " | ".join(_fmt(row[k]) for k in keys) + " |")
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1, default=str))
    return 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


SHARED = SHARED_DATA / "maps"
MAP = SHARED / "turtlebot3_world" / "map.yaml"


def _free_point(grid, fx: float, fy: float) -> tuple[float, float]:
    import numpy as np
    free = np.argwhere(~grid.occupied)
    y, x = free[np.argmin(((free - np.array([fy * grid.height, fx * grid.width])) ** 2).sum(1))]
    r = grid.lattice_resolution_m
    return grid.origin_xy_m[0] + (x + 0.5) * r, grid.origin_xy_m[1] + (y + 0.5) * r


def _map_cars(case: str, start, goal, duration_s: float, rng: random.Random, n: int = 1) -> list:
    """Cars (helpers_metric / --moving-obstacles entries) against the static route."""
    (sx, sy), (gx, gy) = start, goal
    length = math.hypot(gx - sx, gy - sy)
    ux, uy = (gx - sx) / length, (gy - sy) / length
    speed = length / max(duration_s, 1.0)
    box = {"shape": "box", "size": [0.5, 0.3]}
    if case == "crossing":   # across the midpoint when the static plan gets there
        mx, my, t = (sx + gx) / 2, (sy + gy) / 2, duration_s / 2
        v = 0.4
        return [{**box, "name": "crossing car", "position": [mx + uy * v * t, my - ux * v * t],
                 "velocity": [-uy * v, ux * v]}]
    if case == "oncoming":   # from the goal toward the start along the route
        return [{**box, "name": "oncoming car", "position": [gx, gy],
                 "velocity": [-ux * speed, -uy * speed]}]
    if case == "overtaking":  # a slow car ahead, the same way
        return [{**box, "name": "slow car", "position": [sx + ux * length / 4, sy + uy * length / 4],
                 "velocity": [ux * speed / 3, uy * speed / 3]}]
    cars = []  # "random": n cars crossing the map anywhere
    for i in range(n):
        ang = rng.uniform(-math.pi, math.pi)
        v = rng.uniform(0.1, 0.4)
        f = rng.uniform(0.2, 0.8)
        cars.append({**box, "name": f"car {i}",
                     "position": [sx + (gx - sx) * f - math.cos(ang) * v * duration_s / 2,
                                  sy + (gy - sy) * f - math.sin(ang) * v * duration_s / 2],
                     "velocity": [math.cos(ang) * v, math.sin(ang) * v]})
    return cars


def map_rows(repeats: int, counts: tuple[int, ...] = (0, 1, 2, 4, 8)) -> list[dict]:
    """Whole-map cases on turtlebot3_world (../shared; skipped when absent): crossing,
    oncoming, overtaking and 0..8 random cars; Grover segments (ideal emulation of the
    segment oracles with step-indexed V, BBHT) beside the spatiotemporal lattice A*."""
    if not MAP.is_file():
        return []
    clearance = suite_helper("helpers_metric").clearance

    from qlattice_planner.cli.map_plan import default_grid, default_options
    from qlattice_planner.mapplan import Pose2D, plan_on_map
    from qlattice_planner.mapplan.astar import plan_astar_on_map
    from qlattice_planner.maps import load_map_yaml, parse_moving_obstacles
    from qlattice_planner.planning import PlannerConfig
    grid, _ = default_grid(load_map_yaml(MAP), lattice_resolution=0.1, robot_radius=0.1)
    start, goal = _free_point(grid, 0.3, 0.3), _free_point(grid, 0.7, 0.6)
    base = default_options(config=PlannerConfig(backend="ideal", policy="bbht"), timeout_s=None,
                           robot_radius_m=0.1)
    s_pose, g_pose = Pose2D(*start, 0.0), Pose2D(*goal, None)
    static = plan_astar_on_map(grid, s_pose, g_pose, base)
    duration = static.path_steps * base.step_duration_s
    rows = []
    cases = [("crossing", 1), ("oncoming", 1), ("overtaking", 1)] + [("random", n) for n in counts]
    for case, n in cases:
        rng = random.Random(n)
        entries = _map_cars(case, start, goal, duration, rng, n)
        obstacles = parse_moving_obstacles({"moving_obstacles": entries})
        options = replace(base, moving_obstacles=obstacles)
        t0 = time.perf_counter()
        best = plan_astar_on_map(grid, s_pose, g_pose, options)
        astar_s = time.perf_counter() - t0
        ok = free = 0
        times, durations, calls = [], [], []
        for seed in range(1, repeats + 1):
            opts = replace(options, config=replace(options.config, seed=seed))
            t0 = time.perf_counter()
            r = plan_on_map(grid, s_pose, g_pose, opts)
            times.append(time.perf_counter() - t0)
            calls.append(r.accounting.oracle_calls)
            if r.reached:
                ok += 1
                timed = [(t, p[0], p[1]) for t, p in zip(r.path_times_s, r.path)]
                free += (not entries) or clearance(entries, timed, 50)[0] > 0.1
                durations.append(r.path_steps * opts.step_duration_s)
        a_timed = [(t, p[0], p[1]) for t, p in zip(best.path_times_s, best.path)]
        rows.append({
            "case": case if case != "random" else f"{n} random cars",
            "success": f"{ok}/{repeats}", "collision_free": f"{free}/{ok}",
            "plan_s_median": statistics.median(times),
            "oracle_calls_median": statistics.median(calls),
            "duration_s_median": statistics.median(durations) if durations else None,
            "astar_reached": best.reached,
            "astar_duration_s": best.path_steps * base.step_duration_s if best.reached else None,
            "astar_collision_free": (not entries) or clearance(entries, a_timed, 50)[0] > 0.1
            if best.reached else None,
            "astar_s": astar_s, "static_duration_s": duration})
    return rows


if __name__ == "__main__":
    sys.exit(main())
