#!/usr/bin/env python3
"""A footprint polygon against its circumscribed disc, both planners, on Nav2's benchmark maps.

    python -m benchmarks.bench_footprint [--maps 100by100_20] [--pairs 30]
        [--planners astar,grover] [--record]

The pairs are Nav2's ``metrics.py`` pairs (``bench_nav2_protocol.nav2_pairs``: random poses
with a Nav2 costmap cost below 210, at least 3 m apart, seed 33) on each map of
``planner_benchmarking`` (a map_server map, thresholded and inflated by the planners'
own rules). Two robots: a 0.5 m x 0.3 m rectangle (``footprint``), planned with its
polygon (primitives sweep its cells, the grid not inflated), and the disc of its
circumradius (0.292 m, ``robot_radius``: the disc a planner without footprints must use
to be safe for that rectangle). The disc case runs the code main runs (the primitives
unchanged, only the grid inflated). Per planner and robot: pairs reached, median path
length (m), Nav2's path cost (``process_data.py``'s mean raw costmap cost under the poses,
on Nav2's global costmap of the map with nav2_bringup's inflation), median of each path's
minimum clearance (distance from a pose's centre to the nearest lethal map cell, m), the
poses the costmap's own IsPathValid footprint check (``costmap.check_path``, the rectangle)
rejects, and planning CPU time (median and p90, ``time.process_time``: on a loaded machine
wall time measures the other jobs). Defaults otherwise (``config/planner.yaml``: 0.1 m
lattice, smoothing on) but the wall-clock limit: ``--timeout`` (30 s), so that a loaded
machine does not decide which pairs are reached.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import replace

import numpy as np

from benchmarks.bench_nav2_protocol import nav2_pairs
from benchmarks.common import markdown_table, shared_data, write_section
from benchmarks.nav2_protocol_metrics import nav2_costmap, path_costs

RECT = ((0.25, 0.15), (0.25, -0.15), (-0.25, -0.15), (-0.25, 0.15))
RECT_TEXT = "[[0.25, 0.15], [0.25, -0.15], [-0.25, -0.15], [-0.25, 0.15]]"
CIRCUMRADIUS_M = math.hypot(0.25, 0.15)
MARKER = "bench_footprint"


def _robots():
    """(name, grid radius, options changes) of the two robots."""
    return (("disc r=0.292 m", CIRCUMRADIUS_M, {"robot_radius_m": CIRCUMRADIUS_M}),
            ("rectangle 0.5x0.3 m", 0.0, {"footprint_m": RECT, "robot_radius_m": 0.0}))


def _clearance(path, dist_m: np.ndarray, res: float) -> float:
    h, w = dist_m.shape
    out = math.inf
    for x, y, *_ in path:
        r, c = math.floor(y / res), math.floor(x / res)
        out = min(out, float(dist_m[r, c]) if 0 <= r < h and 0 <= c < w else 0.0)
    return out


def run_map(name: str, n_pairs: int, planners: list[str], timeout_s: float) -> list[list[object]]:
    from scipy.ndimage import distance_transform_edt

    from qlattice_planner.cli.map_plan import default_grid, default_options
    from qlattice_planner.costmap import CostmapSettings, build_costmap, check_path, footprint_from_string
    from qlattice_planner.mapplan import MapPlanError, Pose2D, plan_on_map
    from qlattice_planner.mapplan.astar import plan_astar_on_map
    from qlattice_planner.maps import load_map_yaml

    data_dir = shared_data("nav2/planner_benchmarking")
    assert data_dir is not None
    md = load_map_yaml(data_dir / "nav2" / "planner_benchmarking" / f"{name}.yaml")
    cost = nav2_costmap(md)
    lethal = np.asarray(md.occupancy) >= 65
    dist_m = distance_transform_edt(~lethal) * md.resolution_m
    fp = footprint_from_string(RECT_TEXT)
    checker = build_costmap(md, CostmapSettings(fp, plugins=("static_layer",)))
    grids = {r: default_grid(md, robot_radius=radius, map_type="occupancy")[0]
             for r, radius, _ in _robots()}
    disc_grid = grids[_robots()[0][0]]

    def usable(x: float, y: float) -> bool:   # a pose the disc can hold (so both can)
        cell = disc_grid.world_to_cell(x, y)
        return cell is not None and not disc_grid.occupied[cell[1], cell[0]]

    pairs, _ = nav2_pairs(cost, md.resolution_m, n_pairs, usable)
    fns = {"astar": ("LatticeAStar", plan_astar_on_map), "grover": ("GridBased", plan_on_map)}
    rows = []
    base = replace(default_options(), timeout_s=timeout_s)
    for key in planners:
        label, fn = fns[key]
        for robot, _, changes in _robots():
            options = replace(base, **changes)
            options.primitives_on(grids[robot].lattice_resolution_m)   # build the swept cells once
            reached, lengths, costs, clear, bad, cpu = 0, [], [], [], 0, []
            for (sx, sy, syaw), (gx, gy, gyaw) in pairs:
                t0 = time.process_time()
                try:
                    result = fn(grids[robot], Pose2D(sx, sy, syaw), Pose2D(gx, gy, gyaw), options)
                except MapPlanError:
                    cpu.append(time.process_time() - t0)
                    continue
                cpu.append(time.process_time() - t0)
                if not result.reached:
                    continue
                reached += 1
                lengths.append(result.length_m)
                costs.append(path_costs(result.path, cost, md)[0])
                clear.append(_clearance(result.path, dist_m, md.resolution_m))
                poses = [tuple(p) for p in result.path]
                bad += len(check_path(checker, poses, fp, True).invalid_pose_indices)
            cpu_sorted = sorted(cpu)
            rows.append([name, label, robot, f"{reached}/{len(pairs)}",
                         f"{statistics.median(lengths):.2f}" if lengths else "-",
                         f"{statistics.mean(costs):.1f}" if costs else "-",
                         f"{statistics.median(clear):.3f}" if clear else "-", bad,
                         f"{statistics.median(cpu):.3f}",
                         f"{cpu_sorted[int(0.9 * (len(cpu_sorted) - 1))]:.3f}"])
            print(" | ".join(map(str, rows[-1])), flush=True)
    return rows


HEADER = ["map", "planner", "robot", "reached", "median length m", "Nav2 path cost (mean)",
          "median min clearance m", "poses invalid (rectangle)", "CPU s median", "CPU s p90"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", default="100by100_20")
    parser.add_argument("--pairs", type=int, default=30)
    parser.add_argument("--planners", default="astar,grover")
    parser.add_argument("--timeout", type=float, default=30.0, help="wall-clock limit per plan (s)")
    parser.add_argument("--record", action="store_true", help="write docs/benchmarks.md's section")
    args = parser.parse_args(argv)
    if shared_data("nav2/planner_benchmarking") is None:
        print("skipped: Nav2's planner_benchmarking maps are not in the shared data")
        return 0
    rows = []
    for name in args.maps.split(","):
        rows += run_map(name, args.pairs, args.planners.split(","), args.timeout)
    table = markdown_table(HEADER, rows, "llllrrrrrr")
    print(table)
    if args.record:
        write_section(table, MARKER)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
