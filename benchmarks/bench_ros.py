#!/usr/bin/env python3
"""ROS overhead of the planning node: goal message -> Path received, per backend.

Starts ``qlattice_planner_node`` (the installed console script, else
``python -m qlattice_planner.ros.node``) as its own process in a random
ROS_DOMAIN_ID, publishes the 4x8 reference map and start from this process,
then for each backend sends ``--goals`` goals (cell (1, 5)) one at a time and
measures the time from publishing the goal to receiving the Path here, with the
node's in-process ``planning_time_s`` (from the status) beside it. Prints a
markdown table: medians, the overhead (latency - planning time, median of the
per-goal differences) and the ratio of the medians.

    python benchmarks/bench_ros.py [--goals 20] [--backends ideal aer-compiled aer-statevector]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from qlattice_planner.demo import node_command, stop  # noqa: E402
from qlattice_planner.ros.client import PlannerClient, cell_center, ros_environment  # noqa: E402
from qlattice_planner.ros.conversions import map_to_occupancy_grid, occupied_to_map  # noqa: E402

RES = 0.5
WARMUP = 2


def measure(client: PlannerClient, goals: int) -> list[tuple[float, float, float]]:
    """(latency_s, planning_time_s, search_time_s) per goal, after WARMUP unmeasured goals."""
    out = []
    gx, gy = cell_center(1, 5, RES)
    for i in range(WARMUP + goals):
        n_paths, n_status = len(client.paths), len(client.statuses)
        t0 = client.send_goal(gx, gy)
        ok = client.spin_until(lambda: len(client.paths) > n_paths and len(client.statuses) > n_status,
                               120.0)
        if not ok:
            raise RuntimeError("no Path/status within 120 s")
        status = json.loads(client.statuses[n_status].msg.data)
        if status["error_code"] != "NONE":
            raise RuntimeError(f"planning failed: {status}")
        if i >= WARMUP:
            out.append((client.paths[n_paths].t - t0, status["planning_time_s"],
                        status.get("search_time_s", status["planning_time_s"])))
        client.spin_for(0.02)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goals", type=int, default=20)
    ap.add_argument("--backends", nargs="+", default=["ideal", "aer-compiled", "aer-statevector"])
    ap.add_argument("--json", action="store_true", help="also print the rows as JSON")
    args = ap.parse_args(argv)

    env = ros_environment()
    os.environ.update(env)
    ns = f"/qlt_bench{os.getpid()}"
    with tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False) as log:
        proc = subprocess.Popen(node_command(args.backends[0], extra_ros_args=["-r", f"__ns:={ns}"]),
                                env=env, stdout=log, stderr=subprocess.STDOUT)
    client = None
    rows = []
    try:
        deadline = time.monotonic() + 120
        while "ready" not in Path(log.name).read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("node did not start:\n" + Path(log.name).read_text())
            time.sleep(0.1)
        client = PlannerClient(ns, client_name="qlattice_planner_bench")
        if not client.wait_for_node(60):
            raise RuntimeError("node topics not matched")
        if not client.send_map(map_to_occupancy_grid(occupied_to_map(np.zeros((8, 4), bool), RES))):
            raise RuntimeError("map not acknowledged")
        client.send_start(*cell_center(0, 0, RES))
        for backend in args.backends:
            res = client.set_parameters({"backend": backend})[0]
            if not res.successful:
                print(f"skipping {backend}: {res.reason}", file=sys.stderr)
                continue
            samples = measure(client, args.goals)
            lat = [s[0] for s in samples]
            pt = [s[1] for s in samples]
            st = [s[2] for s in samples]
            over = [a - b for a, b in zip(lat, pt)]
            status = json.loads(client.statuses[-1].msg.data)
            rows.append(dict(backend=backend, qubits=status["qubits"], goals=len(samples),
                             latency_ms=1e3 * statistics.median(lat),
                             planning_ms=1e3 * statistics.median(pt),
                             search_ms=1e3 * statistics.median(st),
                             overhead_ms=1e3 * statistics.median(over),
                             overhead_max_ms=1e3 * max(over),
                             ratio=statistics.median(lat) / statistics.median(pt)))
    finally:
        if client is not None:
            client.close()
        stop(proc)
        os.unlink(log.name)

    print(f"ROS overhead, reference scenario (4x8, depth 3), {args.goals} goals per backend "
          f"after {WARMUP} warm-up goals; medians\n")
    print("| backend | qubits | goal -> Path received (ms) | planning_time_s (ms) "
          "| of which plan() (ms) | overhead (ms) | max overhead (ms) | latency / planning |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['backend']} | {r['qubits']} | {r['latency_ms']:.1f} | {r['planning_ms']:.1f} "
              f"| {r['search_ms']:.1f} | {r['overhead_ms']:.2f} | {r['overhead_max_ms']:.2f} "
              f"| {r['ratio']:.3f} |")
    if args.json:
        print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
