#!/usr/bin/env python3
"""The planning node under load: latency per interface, executor responsiveness, bursts.

Three measurements, each printed as a markdown table:

1. **Latency.** The node runs as its own process (the installed console script,
   else ``python -m qlattice_planner.ros.node``, with ``config/planner.yaml`` and
   ``config/reference.yaml``) in a random ROS_DOMAIN_ID. For each backend this
   process sends ``--goals`` goals to cell (1, 5) of the 4x8 reference map, one at
   a time, over the topic interface (``goal_pose`` -> ``plan``) and over the
   ``compute_path_to_pose`` action, and measures goal sent -> Path received here.
   Beside it: the planning process's own time for the plan (``search_time_s`` of
   the status). Overhead = latency - that time: DDS, the node and the hand-over to
   the planning process.
2. **Responsiveness.** The node runs in this process (its executor in a thread)
   with a 5 ms timer of its own; while a long gate-level plan runs (aer-statevector,
   reference primitives at depth 4, ``optimal`` policy), the timer's lateness and
   the round trip of ``get_parameters`` calls from a client process are recorded.
3. **Burst.** 50 goals published back to back on ``goal_pose`` to the separate
   node on aer-statevector: statuses answered / goals sent, and their codes.
4. **The server in a real stack** (``ros_stack.py``, beside this tree's node the node of
   ``--baseline-src``, e.g. a checkout of main): a 200-goal action burst, transitions with
   a plan in flight, requests after a timeout, map ingestion of 1, 4 and 25 M cells;
   ``--busy-only``: deadline bursts, timeouts in a row and a lifecycle storm, idle and busy
   (``ros_busy.py``, which runs each of them alone too).

    python -m benchmarks.bench_ros [--goals 20] [--backends ideal emulated-oracle aer-statevector]
        [--baseline-src ../main] [--no-stack] [--quick-stack]
    python benchmarks/bench_ros.py --busy-only [--baseline-src ../main] [--storm-sequences 100]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from qlattice_planner.demo import node_command, stop
from qlattice_planner.ros.client import PlannerClient, cell_center, ros_environment
from qlattice_planner.ros.conversions import map_to_occupancy_grid, occupied_to_map
from qlattice_planner.scenario import config_dir

RES = 0.5
WARMUP = 2
BURST = 50
TIMER_PERIOD_S = 0.005


def reference_grid():
    return map_to_occupancy_grid(occupied_to_map(np.zeros((8, 4), bool), RES))


def start_node(backend: str, ns: str, env: dict, extra: list[str] = ()) -> tuple:
    log = tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False)  # noqa: SIM115 - the node's log
    proc = subprocess.Popen(node_command(backend, extra_ros_args=["-r", f"__ns:={ns}", *extra]),
                            env=env, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 120
    while "ready" not in Path(log.name).read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError("node did not start:\n" + Path(log.name).read_text())
        time.sleep(0.1)
    return proc, log.name


def connect(ns: str, name: str) -> PlannerClient:
    client = PlannerClient(ns, client_name=name)
    if not client.wait_for_node(60) or not client.wait_for_action(60):
        raise RuntimeError("node topics / action server not matched")
    if not client.send_map(reference_grid()):
        raise RuntimeError("map not acknowledged")
    client.send_start(*cell_center(0, 0, RES))
    return client


def topic_sample(client: PlannerClient) -> tuple[float, float]:
    n_paths, n_status = len(client.paths), len(client.statuses)
    t0 = client.send_goal(*cell_center(1, 5, RES))
    if not client.spin_until(lambda: len(client.paths) > n_paths and len(client.statuses) > n_status,
                             120.0):
        raise RuntimeError("no Path/status within 120 s")
    status = json.loads(client.statuses[n_status].msg.data)
    if status["error_code"] != "NONE":
        raise RuntimeError(f"planning failed: {status}")
    return client.paths[n_paths].t - t0, status.get("search_time_s", status["planning_time_s"])


def action_sample(client: PlannerClient) -> tuple[float, float]:
    n_status = len(client.statuses)
    t0 = time.perf_counter()
    handle = client.send_action_goal(*cell_center(1, 5, RES), timeout_s=120.0)
    _, result = client.action_result(handle, timeout_s=120.0)
    latency = time.perf_counter() - t0
    if result.error_code != 0:
        raise RuntimeError(f"planning failed: {result.error_code} {result.error_msg}")
    client.spin_until(lambda: len(client.statuses) > n_status, 5.0)
    status = json.loads(client.statuses[n_status].msg.data)
    return latency, status.get("search_time_s", status["planning_time_s"])


def latency_rows(client: PlannerClient, backends: list[str], goals: int) -> list[dict]:
    rows = []
    for backend in backends:
        res = client.set_parameters({"backend": backend})[0]
        if not res.successful:
            print(f"skipping {backend}: {res.reason}", file=sys.stderr)
            continue
        for interface, sample in (("topic", topic_sample), ("action", action_sample)):
            samples = []
            for i in range(WARMUP + goals):
                s = sample(client)
                if i >= WARMUP:
                    samples.append(s)
                client.spin_for(0.02)
            lat = [s[0] for s in samples]
            over = [a - b for a, b in samples]
            status = json.loads(client.statuses[-1].msg.data)
            rows.append(dict(backend=backend, interface=interface,
                             circuit_qubits=status["circuit_qubits"], goals=len(samples),
                             latency_ms=1e3 * statistics.median(lat),
                             plan_ms=1e3 * statistics.median(s[1] for s in samples),
                             overhead_ms=1e3 * statistics.median(over),
                             overhead_max_ms=1e3 * max(over)))
    return rows


def burst_row(ns: str, env: dict, backend: str) -> dict:
    """BURST goals back to back from a publisher with room for all of them."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    client = connect(ns, "qlattice_planner_bench_burst")
    try:
        client.set_parameters({"backend": backend, "planning_timeout": 60.0})
        pub = client.node.create_publisher(
            PoseStamped, "goal_pose", QoSProfile(depth=BURST * 2,
                                                 reliability=ReliabilityPolicy.RELIABLE))
        client.spin_until(lambda: pub.get_subscription_count() >= 1, 30.0)
        n_status = len(client.statuses)
        t0 = time.perf_counter()
        for _ in range(BURST):
            msg = PoseStamped()
            msg.header.frame_id = "map"
            msg.header.stamp = client.node.get_clock().now().to_msg()
            msg.pose.position.x, msg.pose.position.y = cell_center(1, 5, RES)
            msg.pose.orientation.w = 1.0
            pub.publish(msg)
        client.spin_until(lambda: len(client.statuses) >= n_status + BURST, 120.0)
        elapsed = time.perf_counter() - t0
        client.spin_for(1.0)
        got = [json.loads(r.msg.data) for r in client.statuses[n_status:]]
        codes = collections.Counter(s["error_code"] for s in got)
        return dict(backend=backend, sent=BURST, answered=len(got),
                    codes=dict(sorted(codes.items())), seconds=elapsed)
    finally:
        client.close()


def responsiveness_row() -> dict:
    """The node in this process with a 5 ms timer; a gate-level plan runs meanwhile."""
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.executors import MultiThreadedExecutor

    from qlattice_planner.ros.node import PlannerNode
    ns = f"/qlt_resp{os.getpid()}"
    args = ["--ros-args", "--params-file", str(config_dir() / "planner.yaml"),
            "--params-file", str(config_dir() / "reference.yaml"),
            "-p", "backend:=aer-statevector", "-p", "iteration_policy:=optimal",
            "-p", "depth:=4", "-p", "planning_timeout:=120.0", "-r", f"__ns:={ns}"]
    context = rclpy.Context()
    rclpy.init(args=args, context=context)
    node = PlannerNode(context=context)
    executor = MultiThreadedExecutor(num_threads=8, context=context)
    executor.add_node(node)
    lateness: list[float] = []
    recording = threading.Event()
    expected = [0.0]

    def tick() -> None:
        now = time.perf_counter()
        if recording.is_set():
            lateness.append(max(0.0, now - expected[0]))
        expected[0] = now + TIMER_PERIOD_S

    node.create_timer(TIMER_PERIOD_S, tick, callback_group=MutuallyExclusiveCallbackGroup())
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    client = None
    try:
        client = connect(ns, "qlattice_planner_bench_resp")
        round_trips = []
        n_status = len(client.statuses)
        client.send_goal(*cell_center(1, 5, RES))
        time.sleep(0.2)
        recording.set()
        t0 = time.perf_counter()
        while len(client.statuses) == n_status and time.perf_counter() - t0 < 120.0:
            t = time.perf_counter()
            client.get_parameters(["backend"], timeout_s=10.0)
            round_trips.append(time.perf_counter() - t)
            client.spin_for(0.05)
        recording.clear()
        status = json.loads(client.statuses[n_status].msg.data)
        return dict(backend=status["backend"], circuit_qubits=status["circuit_qubits"],
                    fidelity=status["fidelity"], code=status["error_code"],
                    plan_s=status.get("search_time_s", status["planning_time_s"]),
                    ticks=len(lateness), late_median_ms=1e3 * statistics.median(lateness),
                    late_max_ms=1e3 * max(lateness), calls=len(round_trips),
                    call_median_ms=1e3 * statistics.median(round_trips),
                    call_max_ms=1e3 * max(round_trips))
    finally:
        if client is not None:
            client.close()
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goals", type=int, default=20)
    ap.add_argument("--backends", nargs="+", default=["ideal", "emulated-oracle", "aer-statevector"])
    ap.add_argument("--json", action="store_true", help="also print the rows as JSON")
    ap.add_argument("--baseline-src", type=Path, default=None,
                    help="source tree of the baseline node for the stack tables (e.g. ../main)")
    ap.add_argument("--no-stack", action="store_true", help="skip the stack tables")
    ap.add_argument("--stack-only", action="store_true", help="only the stack tables")
    ap.add_argument("--quick-stack", action="store_true",
                    help="stack tables without aer-mps and the 25 M-cell map")
    ap.add_argument("--busy-only", action="store_true",
                    help="only the busy-computer tables (deadline bursts, timeouts in a row, "
                         "lifecycle storm), idle and with 4 busy processes")
    ap.add_argument("--storm-sequences", type=int, default=100)
    args = ap.parse_args(argv)
    if args.busy_only:
        from benchmarks import ros_busy
        for what in ("bursts", "timeouts", "storm"):
            extra = ["--baseline-src", str(args.baseline_src)] if args.baseline_src else []
            ros_busy.main([what, *extra, "--sequences", str(args.storm_sequences)])
        return 0
    if args.stack_only:
        from benchmarks import ros_stack
        env = ros_environment()
        os.environ.update(env)
        stack = ros_stack.run(env, args.baseline_src, args.quick_stack)
        ros_stack.print_tables(stack)
        if args.json:
            print(ros_stack.main_json(stack))
        return 0

    env = ros_environment()
    os.environ.update(env)
    ns = f"/qlt_bench{os.getpid()}"
    proc, log = start_node(args.backends[0], ns, env)
    client = None
    try:
        client = connect(ns, "qlattice_planner_bench")
        rows = latency_rows(client, args.backends, args.goals)
        client.close()
        client = None
        burst = burst_row(ns, env, "aer-statevector")
    finally:
        if client is not None:
            client.close()
        stop(proc)
        os.unlink(log)
    resp = responsiveness_row()

    print(f"### Goal -> result latency, reference scenario (4x8, depth 3)\n\n{args.goals} goals per "
          f"backend and interface after {WARMUP} warm-up goals, one at a time; medians. "
          f"'plan' is the planning process's own time; overhead = latency - plan "
          f"(DDS, node, hand-over to the planning process).\n")
    print("| backend | interface | circuit qubits | goal -> result (ms) | plan (ms) "
          "| overhead (ms) | max overhead (ms) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['backend']} | {r['interface']} | {r['circuit_qubits']} | {r['latency_ms']:.1f} "
              f"| {r['plan_ms']:.1f} | {r['overhead_ms']:.2f} | {r['overhead_max_ms']:.2f} |")
    print("\n### Executor responsiveness during a gate-level plan\n")
    print(f"A {TIMER_PERIOD_S * 1e3:.0f} ms timer on the node's executor and get_parameters calls "
          "from a client while one plan runs in the planning process.\n")
    print("| plan | circuit qubits | plan (s) | timer ticks | lateness median (ms) "
          "| lateness max (ms) | parameter calls | call median (ms) | call max (ms) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    print(f"| {resp['backend']} ({resp['fidelity']}), {resp['code']} | {resp['circuit_qubits']} "
          f"| {resp['plan_s']:.2f} | {resp['ticks']} | {resp['late_median_ms']:.2f} "
          f"| {resp['late_max_ms']:.1f} | {resp['calls']} | {resp['call_median_ms']:.1f} "
          f"| {resp['call_max_ms']:.1f} |")
    print(f"\n### Burst of {BURST} goals\n")
    print("| backend | sent | answered | codes | seconds |")
    print("|---|---:|---:|---|---:|")
    print(f"| {burst['backend']} | {burst['sent']} | {burst['answered']} "
          f"| {', '.join(f'{k}: {v}' for k, v in burst['codes'].items())} | {burst['seconds']:.2f} |")
    stack = None
    if not args.no_stack:
        from benchmarks import ros_stack
        stack = ros_stack.run(env, args.baseline_src, args.quick_stack)
        ros_stack.print_tables(stack)
    if args.json:
        print(json.dumps({"latency": rows, "responsiveness": resp, "burst": burst,
                          "stack": stack}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
