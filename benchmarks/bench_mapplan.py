#!/usr/bin/env python3
"""Whole-map plans on real maps: success, length vs lattice A* and Dijkstra, time, segments.

    python -m benchmarks.bench_mapplan [--pairs 20] [--policies bbht,adaptive]
        [--auto-maps turtlebot3_world] [--quick] [--sweep] [--gate-level]

For each map of ../shared/data/maps (and the Moving AI arena with its .scen
pairs; maps that are absent are skipped with a note) and each distance band
(2 m, 5 m, 20 m, across the map), seeded random start/goal pairs in free space
(straight-line distance within 25 % of the band; "across": at least 60 % of the
free area's extent), random start and goal yaw. Each pair is planned with
plan_on_map and with a classical (x, y, heading) lattice A* over the same
primitives (its optimum), and the 8-connected Dijkstra distance is recorded.
Prints markdown tables (medians over the pairs; ratios as means over pairs that
both reached).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
import zlib

import numpy as np

from benchmarks.common import ROOT, SHARED_DATA
from qlattice_planner.lattice import PrimitiveSet, make_primitive
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.mapplan.astar import plan_astar_on_map
from qlattice_planner.mapplan.costtogo import grid_cost_to_go
from qlattice_planner.mapplan.goals import goal_region
from qlattice_planner.maps import load_map_yaml, load_movingai_map, load_scenarios, map_to_occupied
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.scenario import config_dir, load_primitive_file

#: ../shared/data beside the checkout (QLATTICE_SHARED_DATA overrides, e.g. for a worktree)
SHARED = SHARED_DATA
NAV2 = config_dir() / "primitives" / "nav2"
SETS = {"diff": "5cm_resolution_0.5m_turning_radius_diff.json",
        "ackermann": "5cm_resolution_0.5m_turning_radius_ackermann.json",
        "omni": "5cm_resolution_1m_turning_radius_omni.json"}
#: map folder -> (yaml, lattice resolution m, robot radius m)
MAPS = {"turtlebot3_world": ("map.yaml", 0.1, 0.1), "nav2_smoothers_world": ("smoothers_world.yaml",
        0.1, 0.1), "nav2_depot": ("depot.yaml", 0.1, 0.15),
        "nav2_warehouse": ("warehouse.yaml", 0.12, 0.15), "lse_arena": ("lse_arena.yaml", 0.1, 0.1),
        "f1tenth_vegas": ("vegas.yaml", 0.25, 0.2)}
BANDS = (("2 m", 2.0), ("5 m", 5.0), ("20 m", 20.0), ("across", None))


def sample_pairs(grid, h_of, n: int, band: float | None, rng) -> list:
    free = np.argwhere(~grid.occupied)
    res = grid.lattice_resolution_m
    pts = (free[:, ::-1] + 0.5) * res + np.asarray(grid.origin_xy_m)
    extent = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
    lo, hi = ((0.75 * band, 1.25 * band) if band is not None else (0.6 * extent, math.inf))
    if lo > extent:
        return []
    pairs, tries = [], 0
    while len(pairs) < n and tries < 400 * n:
        tries += 1
        i, j = rng.integers(0, len(pts), 2)
        d = float(np.hypot(*(pts[i] - pts[j])))
        if not lo <= d <= hi:
            continue
        s, g = tuple(free[i][::-1]), tuple(free[j][::-1])
        if not math.isfinite(h_of(g)[s[1], s[0]]):
            continue
        pairs.append((Pose2D(*pts[i], float(rng.uniform(-math.pi, math.pi))),
                      Pose2D(*pts[j], float(rng.uniform(-math.pi, math.pi)))))
    return pairs


def run_pair(grid, prims, s, g, options, with_astar: bool) -> dict:
    r = plan_on_map(grid, s, g, options)
    out = {"reached": r.reached, "length": r.length_m, "time": r.planning_time_s,
           "classical": r.classical_time_s, "simulation": r.simulation_time_s,
           "segments": len(r.segments), "oracle": r.accounting.oracle_calls,
           "qubits": max((seg.accounting.circuit_qubits for seg in r.segments), default=0),
           "fallbacks": len(r.fallbacks), "status": r.status_name}
    tol = options.goal_tolerance_m
    if r.reached:
        hdr = prims.class_headings_rad
        ok_yaw = True
        if hdr and g.yaw_rad is not None:
            classes = sorted(range(len(hdr)), key=lambda c: prims.heading_gap_rad(c, g.yaw_rad))
            # within +-1 heading class of the nearest one
            end_c = min(range(len(hdr)), key=lambda c: abs(math.remainder(r.path[-1][2] - hdr[c],
                                                                            2 * math.pi)))
            n = len(hdr)
            ok_yaw = min((end_c - classes[0]) % n, (classes[0] - end_c) % n) <= 1
        out["pose_ok"] = bool(r.final_position_error_m <= tol + 1e-9 and ok_yaw)
    region = goal_region(grid, prims, g, tol, options.goal_yaw_tolerance_rad)
    h = grid_cost_to_go(grid.occupied, region.cells)
    sx, sy = grid.world_to_cell(s.x_m, s.y_m)
    out["dijkstra"] = float(h[sy, sx]) * grid.lattice_resolution_m
    if with_astar:
        a = plan_astar_on_map(grid, s, g, options)   # the same lattice, options and smoother
        out["astar_time"] = a.planning_time_s
        out["astar_expansions"] = a.expansions or 0
        if a.reached:
            out["astar"] = a.length_m
    return out


def summarize(name: str, band: str, backend: str, rows: list[dict]) -> str:
    if not rows:
        return f"| {name} | {band} | {backend} | 0 | – | – | – | – | – | – | – | – | – |"
    both = [r for r in rows if r["reached"] and "astar" in r]
    has_astar = [r for r in rows if "astar" in r]
    succ = sum(r["reached"] for r in has_astar) / len(has_astar) if has_astar else \
        sum(r["reached"] for r in rows) / len(rows)
    ratio_a = statistics.mean(r["length"] / r["astar"] for r in both) if both else math.nan
    ok = [r for r in rows if r["reached"]]
    ratio_d = statistics.mean(r["length"] / max(r["dijkstra"], 1e-9) for r in ok) if ok else math.nan
    pose = sum(r.get("pose_ok", False) for r in ok) / len(ok) if ok else math.nan
    med = lambda k, rs=rows: statistics.median(r[k] for r in rs)  # noqa: E731
    exp = statistics.median(r["astar_expansions"] for r in has_astar) if has_astar else math.nan
    return (f"| {name} | {band} | {backend} | {len(rows)} | {100 * succ:.0f} % "
            f"({len(has_astar)} A*) | {ratio_a:.3f} | {ratio_d:.3f} | {100 * pose:.0f} % | "
            f"{med('time'):.2f} ({med('classical'):.2f} / {med('simulation'):.2f}) | "
            f"{med('segments'):.0f} | {med('oracle'):.0f} / {exp:.0f} | {med('qubits'):.0f} | "
            f"{sum(r['fallbacks'] for r in rows)} |")


HEADER = ("| map | band | backend / policy | pairs | success (pairs with A*) | length / A* | "
          "length / Dijkstra | pose ok | time s median (classical / simulation) | segments | "
          "oracle calls / A* expansions | circuit qubits | fallbacks |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def four_connected() -> PrimitiveSet:
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return PrimitiveSet(("default",), (tuple(make_primitive(dx, dy, 0, 0) for dx, dy in moves),))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--quick", action="store_true", help="3 pairs, two maps, no sweep")
    ap.add_argument("--backends", default="ideal")
    ap.add_argument("--auto-maps", default="",
                    help="maps also planned with the default backend auto (comma-separated)")
    ap.add_argument("--policies", default="bbht", help="comma-separated: bbht,adaptive")
    ap.add_argument("--maps", default=",".join(MAPS))
    ap.add_argument("--bands", default=",".join(b for b, _ in BANDS),
                    help="distance bands to run (comma-separated)")
    ap.add_argument("--sweep", action="store_true", help="set x resolution x depth table")
    ap.add_argument("--gate-level", action="store_true", help="one all-gate-level plan")
    ap.add_argument("--no-astar-over", type=float, default=40.0,
                    help="skip the lattice A* for pairs farther apart than this (m)")
    args = ap.parse_args(argv)
    pairs = 3 if args.quick else args.pairs
    maps = ["nav2_smoothers_world", "lse_arena"] if args.quick else args.maps.split(",")
    diff = load_primitive_file(NAV2 / SETS["diff"])
    print("Nav2 diff lattice (16 headings), depth 4, goal tolerance 0.25 m, nearest goal "
          f"heading, candidate shots 32 (bbht), planning timeout 30 s; {pairs} seeded pairs "
          "per band.\n")
    print(HEADER)
    for name in maps:
        folder = SHARED / "maps" / name
        if name not in MAPS or not folder.is_dir():
            print(f"| {name} | skipped: ../shared/data/maps/{name} absent |")
            continue
        yaml_name, res, radius = MAPS[name]
        grid = map_to_occupied(load_map_yaml(folder / yaml_name), res, robot_radius_m=radius)
        cache = {}

        def h_of(cell, grid=grid, cache=cache):
            if cell not in cache:
                m = np.zeros(grid.occupied.shape, dtype=bool)
                m[cell[1], cell[0]] = True
                cache[cell] = grid_cost_to_go(grid.occupied, m)
            return cache[cell]
        for band, dist in BANDS:
            if band not in args.bands.split(","):
                continue
            rng = np.random.default_rng(zlib.crc32(f"{name}|{band}".encode()))
            prs = sample_pairs(grid, h_of, pairs, dist, rng)
            backends = args.backends.split(",")
            if name in args.auto_maps.split(",") and "auto" not in backends:
                backends.append("auto")
            for backend in backends:
                for policy in args.policies.split(","):
                    rows = []
                    for k, (s, g) in enumerate(prs):
                        cfg = PlannerConfig(backend=backend, policy=policy, shots=8, seed=k)
                        opts = MapPlanOptions(diff, depth=4, config=cfg, timeout_s=30.0)
                        far = math.hypot(s.x_m - g.x_m, s.y_m - g.y_m) > args.no_astar_over
                        rows.append(run_pair(grid, diff, s, g, opts, not far))
                    print(summarize(name, band, f"{backend} / {policy}", rows), flush=True)
    scen = SHARED / "movingai" / "arena.map.scen"
    for policy in args.policies.split(",") if scen.is_file() and not args.quick else ():
        m = load_movingai_map(SHARED / "movingai" / "arena.map")
        grid = map_to_occupied(m, 1.0)
        probs = [p for p in load_scenarios(scen) if p.optimal_length >= 10][:pairs]
        rows = []
        for k, p in enumerate(probs):
            rng = np.random.default_rng(k)
            sx, sy = p.start_cell
            gx, gy = p.goal_cell
            s = Pose2D(sx + 0.5, sy + 0.5, float(rng.uniform(-math.pi, math.pi)))
            g = Pose2D(gx + 0.5, gy + 0.5, float(rng.uniform(-math.pi, math.pi)))
            opts = MapPlanOptions(diff, depth=3, goal_tolerance_m=1.0,
                                  config=PlannerConfig(backend="ideal", policy=policy,
                                                       shots=8, seed=k))
            rows.append(run_pair(grid, diff, s, g, opts, True))
        print(summarize("movingai arena (.scen, >= 10 cells, depth 3, tol 1 cell)", "scen",
                        f"ideal / {policy}", rows))
    if args.sweep:
        sweep(pairs, args.policies.split(",")[0])
    if args.gate_level:
        gate_level()
    return 0


def sweep(pairs: int, policy: str) -> None:
    """Which set, lattice resolution and depth: 5 m pairs on turtlebot3_world and smoothers."""
    print(f"\nSweep (5 m pairs on nav2_smoothers_world and turtlebot3_world, ideal, {policy}):\n")
    print("| set | lattice m | depth | pairs | success (pairs with A*) | length / A* | "
          "time s median | "
          "segments | circuit qubits |\n|---|---|---|---|---|---|---|---|---|")
    for set_name in ("diff", "ackermann", "omni"):
        prims = load_primitive_file(NAV2 / SETS[set_name])
        for res in (0.05, 0.1, 0.2):
            for depth in (3, 4):
                rows = []
                for name in ("nav2_smoothers_world", "turtlebot3_world"):
                    folder = SHARED / "maps" / name
                    if not folder.is_dir():
                        continue
                    grid = map_to_occupied(load_map_yaml(folder / MAPS[name][0]), res,
                                           robot_radius_m=0.1)

                    def h_of(cell, grid=grid):
                        m = np.zeros(grid.occupied.shape, dtype=bool)
                        m[cell[1], cell[0]] = True
                        return grid_cost_to_go(grid.occupied, m)
                    rng = np.random.default_rng(7)
                    for k, (s, g) in enumerate(sample_pairs(grid, h_of, pairs, 5.0, rng)):
                        cfg = PlannerConfig(backend="ideal", policy=policy, shots=8, seed=k)
                        opts = MapPlanOptions(prims, depth=depth, config=cfg, timeout_s=30.0)
                        rows.append(run_pair(grid, prims, s, g, opts, True))
                if not rows:
                    continue
                both = [r for r in rows if r["reached"] and "astar" in r]
                ratio = statistics.mean(r["length"] / r["astar"] for r in both) if both else math.nan
                withastar = [r for r in rows if "astar" in r]
                succ = sum(r["reached"] for r in withastar) / max(1, len(withastar))
                print(f"| {set_name} | {res} | {depth} | {len(rows)} | {100 * succ:.0f} % "
                      f"({len(withastar)} A*) | "
                      f"{ratio:.3f} | {statistics.median(r['time'] for r in rows):.2f} | "
                      f"{statistics.median(r['segments'] for r in rows):.0f} | "
                      f"{statistics.median(r['qubits'] for r in rows):.0f} |", flush=True)


def gate_level() -> None:
    """One plan whose every segment runs gate-level on aer-statevector."""
    path = ROOT / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml"
    grid = map_to_occupied(load_map_yaml(path), 0.25, robot_radius_m=0.1)
    prims = four_connected()
    cfg = PlannerConfig(backend="aer-statevector", policy="bbht", shots=8, seed=1)
    t = time.perf_counter()
    r = plan_on_map(grid, Pose2D(0.4, 0.4), Pose2D(3.6, 2.6), MapPlanOptions(prims, depth=2,
                                                                           config=cfg))
    el = time.perf_counter() - t
    runs = [x for s in r.segments for x in s.runs]
    print(f"\nGate-level plan (aer-statevector, every segment): lse_arena, 4-connected moves, "
          f"lattice 0.25 m, depth 2: {r.status_name}, {len(r.segments)} segments, "
          f"{len(runs)} Grover runs, circuit qubits max {max(x.accounting.circuit_qubits for x in runs)}, "
          f"fidelity {sorted({x.accounting.fidelity for x in runs})}, {r.length_m:.2f} m, {el:.2f} s "
          f"(simulation {r.simulation_time_s:.2f} s).")


if __name__ == "__main__":
    raise SystemExit(main())
