"""bench_ros's measurements of the planner server in a real stack (issue 14), each run on the
node of this tree and, side by side, on the node of another source tree (``--baseline-src``,
e.g. a checkout of ``main``) started the same way:

1. **200-goal action burst**: ComputePathToPose goals sent back to back from one client
   with deep queues; goals answered (accepted + rejected) / sent, results / accepted,
   whether the newest goal was the one planned, and the drain time (first goal sent ->
   last result, or the wait limit).
2. **Transitions with a plan in flight** (the 4 x 200 corridor, seconds of gate-level
   segments): deactivate, cleanup and shutdown: the transition's latency, whether the goal
   got its action result, and (shutdown) whether the process and its planning processes
   ended.
3. **Requests after a timeout**: planning_timeout 1 s, one corridor request times out, then
   10 requests one after the other (the 4 x 8 map, ``ideal``): how many are answered NONE
   within their own limit + 0.25 s, and the largest answer time.
4. **Map ingestion** of 1, 4 and 25 million cells (0.05 m, random blocks, default
   parameters): map published -> lattice markers received, per million cells; node RSS
   growth per million cells; the planning process's RSS after a 2 m plan; node RSS after
   a 4 x 8 map replaced it (against before the big map).
5. **A busy computer** (issue 23): moved to ``ros_busy.py`` (bursts against their deadline,
   ten timeouts in a row, the lifecycle storm), idle and busy.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import ROOT

BURST_GOALS = 200
#: Seconds a node may take to log "ready" (a configure waits for a warm planning process:
#: minutes on a loaded machine).
NODE_START_TIMEOUT_S = 400
RES = 0.5


def node_cmd(src: Path, params: list[str], extra: list[str]) -> list[str]:
    cmd = [sys.executable, "-m", "qlattice_planner.ros.node", "--ros-args"]
    for name in params:
        cmd += ["--params-file", str(src / "config" / name)]
    return cmd + extra


class Node:
    """A node process of a source tree, and a client connected to it."""

    def __init__(self, src: Path, env: dict, params=("planner.yaml", "reference.yaml"),
                 extra=()) -> None:
        from qlattice_planner.ros.client import PlannerClient
        self.ns = f"/qlt_stack{os.getpid()}_{int(time.monotonic() * 1000) % 100000}"
        self.log = tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False)  # noqa: SIM115
        env = dict(env, PYTHONPATH=str(src))
        self.proc = subprocess.Popen(node_cmd(src, list(params), ["-r", f"__ns:={self.ns}",
                                                                  *extra]),
                                     env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     cwd=src)  # python -m puts the cwd first on sys.path
        deadline = time.monotonic() + NODE_START_TIMEOUT_S
        self.src = src
        while "ready" not in Path(self.log.name).read_text():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("node did not start:\n" + Path(self.log.name).read_text())
            time.sleep(0.1)
        self.client = PlannerClient(self.ns, client_name="qlattice_planner_bench_stack")
        if not self.client.wait_for_node(60) or not self.client.wait_for_action(60):
            raise RuntimeError("node not matched")

    def close(self) -> None:
        from qlattice_planner.demo import stop
        self.client.close()
        stop(self.proc)
        os.unlink(self.log.name)


def grid_msg(width: int, height: int, blocks: int = 0, seed: int = 1):
    from qlattice_planner.maps.model import MapData
    from qlattice_planner.ros.conversions import map_to_occupancy_grid
    occ = np.zeros((height, width), np.int8)
    rng = np.random.default_rng(seed)
    for x, y in rng.integers(0, max(1, min(width, height) - 10), (blocks, 2)):
        occ[y:y + 10, x:x + 10] = 100
    occ[height // 2 - 60:height // 2 + 60, width // 2 - 60:width // 2 + 60] = 0
    res = RES if blocks == 0 else 0.05
    return map_to_occupancy_grid(MapData(occupancy=occ, resolution_m=res, origin_xy_m=(0.0, 0.0)))


def cell(ix: int, iy: int) -> tuple[float, float]:
    return (ix + 0.5) * RES, (iy + 0.5) * RES


def rss_mb(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as fh:
            return next(int(line.split()[1]) / 1024 for line in fh if line.startswith("VmRSS:"))
    except (OSError, StopIteration):
        return 0.0


def descendants(pid: int) -> set[int]:
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def setup(c, corridor: bool = False) -> None:
    assert c.send_map(grid_msg(4, 200 if corridor else 8), timeout_s=30.0), "map not acknowledged"
    c.send_start(*cell(0, 0))


# --------------------------------------------------------------------------- 1. burst


def burst(src: Path, env: dict, backend: str, wait_s: float) -> dict:
    node = Node(src, env, extra=["-p", f"backend:={backend}", "-p", "planning_timeout:=120.0"])
    try:
        from qlattice_planner.ros.burst import send_burst
        setup(node.client)
        b = send_burst(node.client, *cell(1, 5), BURST_GOALS, 30.0, wait_s)
        return dict(sent=b.sent, answered=b.answered, accepted=b.accepted, results=b.finished,
                    newest_planned=b.newest_succeeded, drain_s=b.drain_s, complete=b.complete)
    finally:
        node.close()


# --------------------------------------------------------------------------- 2. transitions


def transition(src: Path, env: dict, which: str) -> dict:
    node = Node(src, env, extra=["-p", "backend:=aer-statevector", "-p", "planning_timeout:=60.0"])
    c = node.client
    try:
        setup(c, corridor=True)
        workers = descendants(node.proc.pid)
        handle = c.send_action_goal(*cell(1, 195))
        result = handle.get_result_async()
        c.spin_for(0.8)
        row = {}
        for step in (["deactivate", "cleanup"] if which == "cleanup" else [which]):
            t0 = time.perf_counter()
            ok = c.change_state(step, timeout_s=30.0)
            row[step] = (ok, 1e3 * (time.perf_counter() - t0))
        got = c.spin_until(result.done, 10.0)
        row["answered"] = got
        if which == "shutdown":
            try:
                node.proc.wait(10.0)
                row["exited"] = node.proc.returncode
            except subprocess.TimeoutExpired:
                row["exited"] = None
            time.sleep(0.5)
            row["left"] = len([p for p in workers if rss_mb(p) > 0])
        return row
    finally:
        node.close()


# --------------------------------------------------------------------------- 3. after a timeout


def after_timeout(src: Path, env: dict, requests: int = 10) -> dict:
    node = Node(src, env)
    c = node.client
    try:
        setup(c, corridor=True)
        c.set_parameters({"backend": "aer-statevector", "planning_timeout": 1.0})
        first, _ = c.request(*cell(1, 195), timeout_s=30.0)
        setup(c)
        c.set_parameters({"backend": "ideal"})
        times, codes = [], []
        for _ in range(requests):
            status, _ = c.request(*cell(1, 5), timeout_s=30.0)
            codes.append(status["error_code"])
            times.append(status["planning_time_s"])
        within = sum(code == "NONE" and t <= 1.25 for code, t in zip(codes, times))
        return dict(first=first["error_code"], first_s=first["planning_time_s"],
                    first_msg=first["error_msg"][:90], within=within, requests=requests,
                    max_s=max(times), codes=sorted(set(codes)))
    finally:
        node.close()


def timeout_answers(src: Path, env: dict, requests: int = 8, limit_s: float = 1.0) -> dict:
    """Corridor requests on aer-statevector at planning_timeout ``limit_s``, one after the
    other: the distribution of their answer times (node side and round trip here)."""
    node = Node(src, env)
    c = node.client
    try:
        setup(c, corridor=True)
        c.set_parameters({"backend": "aer-statevector", "planning_timeout": limit_s})
        node_s, trip_s, codes = [], [], []
        for _ in range(requests):
            t0 = time.perf_counter()
            status, _ = c.request(*cell(1, 195), timeout_s=30.0)
            trip_s.append(time.perf_counter() - t0)
            node_s.append(status["planning_time_s"])
            codes.append(status["error_code"])
        return dict(limit_s=limit_s, requests=requests, codes=sorted(set(codes)),
                    node_s=sorted(node_s), trip_s=sorted(trip_s),
                    within=sum(t <= limit_s + 0.25 for t in node_s))
    finally:
        node.close()


# --------------------------------------------------------------------------- 4. ingestion


def ingestion(src: Path, env: dict, sides=(1000, 2000, 5000)) -> list[dict]:
    rows = []
    for side in sides:
        node = Node(src, env, params=("planner.yaml",))
        c = node.client
        try:
            setup(c)
            c.spin_for(1.0)
            before = rss_mb(node.proc.pid)
            msg = grid_msg(side, side, blocks=side * side // 6250, seed=side)
            t0 = time.perf_counter()
            ok = c.send_map(msg, timeout_s=180.0)
            ingest = time.perf_counter() - t0
            del msg
            loaded = rss_mb(node.proc.pid)
            centre = side * 0.05 / 2
            c.send_start(centre - 1.0, centre - 0.5, 0.0)
            status, _ = c.request(centre + 0.4, centre + 0.9, timeout_s=120.0)
            workers = max((rss_mb(p) for p in descendants(node.proc.pid)), default=0.0)
            setup(c)
            c.spin_for(2.0)
            after = rss_mb(node.proc.pid)
            mcells = side * side / 1e6
            rows.append(dict(side=side, mcells=mcells, acked=ok, ingest_ms=1e3 * ingest,
                             ms_per_mcell=1e3 * ingest / mcells,
                             mb_per_mcell=(loaded - before) / mcells, node_before=before,
                             node_loaded=loaded, node_after=after, worker_mb=workers,
                             plan=status["error_code"], plan_s=status["planning_time_s"]))
        finally:
            node.close()
    return rows


def run(env: dict, baseline: Path | None, quick: bool = False) -> dict:
    trees = [("branch", ROOT)] + ([("main", baseline)] if baseline else [])
    out: dict = {"burst": [], "transitions": [], "after_timeout": [], "timeouts": [],
                 "ingestion": []}
    for name, src in trees:
        for backend in (("aer-statevector",) if name == "main" or quick else
                        ("aer-statevector", "aer-mps")):
            out["burst"].append(dict(tree=name, backend=backend,
                                     **burst(src, env, backend, 60.0 if name == "main" else 300.0)))
        for which in ("deactivate", "cleanup", "shutdown"):
            out["transitions"].append(dict(tree=name, which=which, **transition(src, env, which)))
        out["after_timeout"].append(dict(tree=name, **after_timeout(src, env)))
        out["timeouts"].append(dict(tree=name, **timeout_answers(src, env)))
        out["ingestion"] += [dict(tree=name, **r) for r in
                             ingestion(src, env, (1000, 2000) if quick else (1000, 2000, 5000))]
    return out


def print_tables(out: dict) -> None:
    print(f"\n### {BURST_GOALS}-goal action burst (ComputePathToPose, 4x8 reference, sent back to "
          "back)\n")
    print("| tree | backend | goals answered / sent | results / accepted | newest planned "
          "| drain (s) |")
    print("|---|---|---:|---:|---|---:|")
    for r in out["burst"]:
        print(f"| {r['tree']} | {r['backend']} | {r['answered']} / {r['sent']} | {r['results']} / "
              f"{r['accepted']} | {'yes' if r['newest_planned'] else 'no'} | {r['drain_s']:.1f}"
              f"{'' if r['complete'] else ' (wait limit)'} |")
    print("\n### Transitions with a plan in flight (corridor, aer-statevector)\n")
    print("| tree | transition | success, latency (ms) | goal answered | process exit | "
          "planning processes left |")
    print("|---|---|---|---|---|---:|")
    for r in out["transitions"]:
        steps = ", ".join(f"{k}: {'ok' if v[0] else 'FAILED'} {v[1]:.0f}" for k, v in r.items()
                          if isinstance(v, tuple))
        print(f"| {r['tree']} | {r['which']} | {steps} | {'yes' if r['answered'] else 'no'} | "
              f"{r.get('exited', '-')} | {r.get('left', '-')} |")
    print("\n### Requests after a timeout (planning_timeout 1 s)\n")
    print("| tree | first request | then NONE within 1.25 s | largest answer (s) | codes |")
    print("|---|---|---:|---:|---|")
    for r in out["after_timeout"]:
        print(f"| {r['tree']} | {r['first']} in {r['first_s']:.2f} s | {r['within']} / "
              f"{r['requests']} | {r['max_s']:.2f} | {', '.join(r['codes'])} |")
    print_timeouts(out["timeouts"])
    print("\n### Map ingestion (0.05 m maps, default parameters: 0.1 m lattice)\n")
    print("| tree | cells | published -> markers (ms) | ms per M cells | node MB per M cells "
          "| node RSS before / loaded / after a 4x8 map (MB) | planning process RSS (MB) "
          "| 2 m plan |")
    print("|---|---:|---:|---:|---:|---|---:|---|")
    for r in out["ingestion"]:
        print(f"| {r['tree']} | {r['side']}x{r['side']} ({r['mcells']:g} M) | {r['ingest_ms']:.0f}"
              f"{'' if r['acked'] else ' (no ack)'} | {r['ms_per_mcell']:.0f} | "
              f"{r['mb_per_mcell']:.1f} | {r['node_before']:.0f} / {r['node_loaded']:.0f} / "
              f"{r['node_after']:.0f} | {r['worker_mb']:.0f} | {r['plan']} in {r['plan_s']:.2f} s |")


def print_timeouts(rows: list[dict]) -> None:
    print("\n### TIMEOUT answer times (corridor on aer-statevector, planning_timeout 1 s, "
          "requests one after the other)\n")
    print("| tree | requests | codes | node: min / median / max (s) | within limit + 0.25 s "
          "| round trip here: median / max (s) |")
    print("|---|---:|---|---|---:|---|")
    for r in rows:
        n, t = r["node_s"], r["trip_s"]
        print(f"| {r['tree']} | {r['requests']} | {', '.join(r['codes'])} | {n[0]:.3f} / "
              f"{n[len(n) // 2]:.3f} / {n[-1]:.3f} | {r['within']} / {r['requests']} | "
              f"{t[len(t) // 2]:.3f} / {t[-1]:.3f} |")


def main_json(out: dict) -> str:
    return json.dumps(out)


# --------------------------------------------------------------------------- stop CPU (ROS-free)

def _cpu_s(pid: int) -> float:
    """utime + stime of a process (s), from /proc."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class _StopAfter:
    """An ``abort()`` that turns true after ``run_s`` and notes the process's CPU then."""

    def __init__(self, run_s: float, times) -> None:
        self.t0, self.run_s, self.times = time.monotonic(), run_s, times
        self.cpu_at_stop_s: float | None = None

    def __call__(self) -> bool:
        if time.monotonic() - self.t0 < self.run_s:
            return False
        if self.cpu_at_stop_s is None and self.times.pid is not None:
            self.cpu_at_stop_s = _cpu_s(self.times.pid)
        return True


def stop_cpu(stops: int = 10, run_s: float = 0.5) -> dict:
    """CPU a planning process spends between its stop token being set and its answer: the
    corridor (4 x 1000 cells, aer-statevector, no plan-side timeout) is stopped after
    ``run_s`` of planning, ``stops`` times; the process is the same every time."""
    from qlattice_planner.mapplan import MapPlanOptions, PlannerKind, Pose2D
    from qlattice_planner.maps.lattice_builder import LatticeGrid
    from qlattice_planner.planning import PlannerConfig
    from qlattice_planner.scenario import config_dir, load_primitive_file
    from qlattice_planner.server.job import PlanJob
    from qlattice_planner.server.request import Interface, PlanRequest, RequestHead
    from qlattice_planner.server.worker import PlannerWorker, RunInfo, WorkerError
    prims = load_primitive_file(config_dir() / "primitives" / "paper_velocity.yaml")
    options = MapPlanOptions(prims, depth=3, config=PlannerConfig(backend="aer-statevector",
                                                                  seed=1), goal_tolerance_m=0.0)
    w = PlannerWorker()
    w.start()
    w.wait_ready(600.0)
    w.set_map(1, LatticeGrid(np.zeros((1000, 4), dtype=bool), RES))
    cpu_ms, pids = [], set()
    try:
        for i in range(stops):
            head = RequestHead(i, Interface.ACTION, "GridBased", PlannerKind.GROVER,
                               time.monotonic())
            job = PlanJob(PlanRequest(head, Pose2D(0.25, 0.25), Pose2D(0.75, 497.75)), 1, 1,
                          options, None)
            times = RunInfo()
            abort = _StopAfter(run_s, times)
            with contextlib.suppress(WorkerError):
                w.run(job, None, abort=abort, times=times)
            while w.stopped_in_place < i + 1 and w.killed_after_grace == 0:
                time.sleep(0.005)
            if abort.cpu_at_stop_s is not None and times.pid is not None:
                cpu_ms.append(1e3 * (_cpu_s(times.pid) - abort.cpu_at_stop_s))
                pids.add(times.pid)
    finally:
        w.close()
    cpu_ms.sort()
    return dict(stops=stops, stopped_in_place=w.stopped_in_place, killed=w.killed_after_grace,
                processes=len(pids), cpu_median_ms=cpu_ms[len(cpu_ms) // 2], cpu_max_ms=cpu_ms[-1])


if __name__ == "__main__":
    print(json.dumps(stop_cpu()))
