#!/usr/bin/env python3
"""Time map loading and map -> lattice on every ROS map in ../shared/data/maps.

For each map: ``load_map_yaml`` and ``map_to_occupied`` (robot radius 0.2 m,
lattice resolution 2x the map's), median of 5 runs each, printed as a markdown
table. Skips with a note when the shared data set is absent.

    python -m benchmarks.bench_maps [--runs N] [--radius M]
"""

from __future__ import annotations

import argparse
import statistics
import time

from benchmarks.common import SHARED_DATA
from qlattice_planner.maps import load_map_yaml, map_to_occupied

MAPS = SHARED_DATA / "maps"


def median_ms(fn, runs: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--radius", type=float, default=0.2, help="robot radius, metres")
    args = parser.parse_args(argv)
    yamls = sorted(MAPS.glob("*/*.yaml")) if MAPS.is_dir() else []
    if not yamls:
        print(f"bench_maps: no maps found under {MAPS}; skipped")
        return 0
    print(f"| map | size (cells) | resolution | load ms | inflate+downsample ms "
          f"(r = {args.radius} m, lattice = 2x res) | lattice |")
    print("|---|---|---|---|---|---|")
    for path in yamls:
        load_ms, m = median_ms(lambda: load_map_yaml(path), args.runs)
        lat_ms, grid = median_ms(
            lambda: map_to_occupied(m, 2 * m.resolution_m, robot_radius_m=args.radius), args.runs)
        print(f"| {path.parent.name} | {m.width}x{m.height} | {m.resolution_m:g} m | "
              f"{load_ms:.1f} | {lat_ms:.1f} | {grid.width}x{grid.height} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
