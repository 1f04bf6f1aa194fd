#!/usr/bin/env python3
"""The task layer: engine overhead per task and 1 against 2 workers on real studies.

Rows, each variant run side by side in the same process and session (alternating,
medians of ``--repeats``):

1. **Overhead.** ``--noop`` empty tasks: in this process (1 worker, no engine) and on
   a local Dask cluster of 2 workers; the cluster's start-up and shut-down apart, and
   the time per task beyond the work (what a task costs the engine).
2. **CPU-bound synthetic.** ``--spin`` tasks of a fixed pure-Python loop of about
   ``--spin-s`` seconds each: the scaling the engine allows on this machine.
3. **Noise sweep** of the reference scenario (``noise-sweep --p2 ... --trajectories K``):
   1 and 2 workers, the outputs compared byte for byte.
4. **Nav2 protocol** pairs (``bench_nav2_protocol`` on ``100by100_10``, both planners):
   1 and 2 workers, the rows compared.

    python -m benchmarks.bench_tasks [--repeats 3] [--noop 200] [--spin 16] [--spin-s 0.5]
        [--no-noise] [--no-protocol] [--protocol-pairs 8]
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import time
from contextlib import redirect_stdout

from benchmarks.common import ROOT, SHARED_DATA
from qlattice_planner.tasks import Codec, EngineOptions, Task, run_tasks

IDENTITY: Codec = Codec(encode=lambda v: v, decode=lambda v: v)


def noop(i: int) -> int:
    return i


def spin(i: int, loops: int) -> int:
    """A fixed amount of pure-Python work (no numpy: no hidden threads)."""
    acc = i
    for j in range(loops):
        acc = (acc * 1103515245 + j) % 2147483648
    return acc


def loops_for(seconds: float) -> int:
    """The loop count of ``spin`` that takes about ``seconds`` here."""
    n = 200_000
    t0 = time.perf_counter()
    spin(0, n)
    return max(1, int(n * seconds / max(time.perf_counter() - t0, 1e-6)))


def cpu_s() -> float:
    """CPU seconds of this process and its reaped children (the workers, once closed)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(fn) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def engine_rows(n_noop: int, n_spin: int, spin_s: float, repeats: int) -> list[dict]:
    loops = loops_for(spin_s)
    noop_tasks = [Task(f"noop-{i}", noop, (i,)) for i in range(n_noop)]
    spin_tasks = [Task(f"spin-{i}", spin, (i, loops)) for i in range(n_spin)]
    times: dict[tuple[str, int], list[float]] = {}
    outputs: dict[tuple[str, int], object] = {}
    for _ in range(repeats):
        for name, tasks in (("noop", noop_tasks), ("spin", spin_tasks)):
            for workers in (1, 2):
                opts = EngineOptions(workers=workers, progress=False)
                seconds, out = timed(lambda t=tasks, o=opts: run_tasks(t, IDENTITY, o))
                times.setdefault((name, workers), []).append(seconds)
                outputs[(name, workers)] = out
    start = []
    for _ in range(repeats):    # the cluster alone: start, one empty task, close
        start.append(timed(lambda: run_tasks([Task("one", noop, (0,))], IDENTITY,
                                             EngineOptions(workers=2, progress=False)))[0])
    start_s = statistics.median(start)
    rows = []
    for name, tasks in (("noop", noop_tasks), ("spin", spin_tasks)):
        one, two = (statistics.median(times[(name, w)]) for w in (1, 2))
        rows.append({"workload": f"{len(tasks)} {name} tasks"
                                 + (f" of ~{spin_s:g} s" if name == "spin" else ""),
                     "one_s": one, "two_s": two, "speedup": one / two,
                     "identical": outputs[(name, 1)] == outputs[(name, 2)],
                     "per_task_ms_1": 1e3 * one / len(tasks),
                     "per_task_ms_2": 1e3 * max(two - start_s, 0.0) / len(tasks)})
    rows.append({"workload": "local cluster of 2: start + 1 task + close", "one_s": None,
                 "two_s": start_s, "speedup": None, "identical": True,
                 "per_task_ms_1": None, "per_task_ms_2": None})
    return rows


def alternate(label: str, cmd_of, repeats: int) -> dict:
    """A study's command with 1 and 2 workers, alternating; stdout compared byte for byte.
    ``cmd_of(workers, tmp)`` gives the command (``tmp``: a fresh folder per run)."""
    import tempfile
    times: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[float]] = {1: [], 2: []}
    out: dict[int, bytes] = {}
    for _ in range(repeats):
        for workers in (1, 2):
            with tempfile.TemporaryDirectory() as tmp:
                cmd = cmd_of(workers, tmp)
                t0, c0 = time.perf_counter(), cpu_s()
                proc = subprocess.run(cmd, capture_output=True, check=False, cwd=ROOT)
                times[workers].append(time.perf_counter() - t0)
                cpu[workers].append((cpu_s() - c0) / times[workers][-1])
            if proc.returncode != 0:
                raise SystemExit(f"{label}: {' '.join(cmd)} failed:\n{proc.stderr.decode()}")
            out[workers] = proc.stdout
    one, two = statistics.median(times[1]), statistics.median(times[2])
    return {"workload": label, "one_s": one, "two_s": two, "speedup": one / two,
            "identical": out[1] == out[2], "per_task_ms_1": None, "per_task_ms_2": None,
            "cores_1": statistics.median(cpu[1]), "cores_2": statistics.median(cpu[2])}


def noise_row(repeats: int, trajectories: int) -> dict:
    def cmd(workers: int, tmp: str) -> list[str]:
        return [sys.executable, "-m", "qlattice_planner", "noise-sweep", "--trajectories",
                str(trajectories), "--devices", "none",
                "--p2", "1e-4,3.2e-4,1e-3,3.2e-3,1e-2,3.2e-2", "--no-threshold",
                "--seed", "7", "--json", "--workers", str(workers)]
    return alternate(f"noise sweep, reference, 6 P2 x K = {trajectories}", cmd, repeats)


def protocol_row(repeats: int, pairs: int) -> dict | None:
    """Nav2's protocol on 100by100_10 (both planners, no timeout so no result depends on
    the load), each run from a fresh checkpoint."""
    script = ROOT / "benchmarks" / "bench_nav2_protocol.py"
    shared = SHARED_DATA / "nav2" / "planner_benchmarking" / "100by100_10.yaml"
    if not script.exists() or not shared.is_file():
        return None

    def cmd(workers: int, tmp: str) -> list[str]:
        return [sys.executable, "-m", "benchmarks.bench_nav2_protocol", "--maps", "100by100_10",
                "--pairs", str(pairs),
                "--real-maps", "", "--timeout", "0", "--workers", str(workers),
                "--checkpoint", f"{tmp}/run.jsonl", "--json"]
    return alternate(f"Nav2 protocol, 100by100_10, {pairs} pairs x 2 planners", cmd, repeats)


def fmt(v: float | None, spec: str) -> str:
    return "" if v is None else format(v, spec)


def print_table(rows: list[dict]) -> None:
    print("| workload | 1 worker s | 2 workers s | 1 / 2 | identical | cores busy, 1 / 2 "
          "(CPU s / wall s) | ms per task, 1 | ms per task beyond the cluster, 2 |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        busy = (f"{r['cores_1']:.2f} / {r['cores_2']:.2f}" if r.get("cores_1") is not None
                else "")
        print(f"| {r['workload']} | {fmt(r['one_s'], '.2f')} | {fmt(r['two_s'], '.2f')} | "
              f"{fmt(r['speedup'], '.2f')} | {'yes' if r['identical'] else 'NO'} | {busy} | "
              f"{fmt(r['per_task_ms_1'], '.3f')} | {fmt(r['per_task_ms_2'], '.2f')} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--noop", type=int, default=200)
    ap.add_argument("--spin", type=int, default=16)
    ap.add_argument("--spin-s", type=float, default=0.5)
    ap.add_argument("--trajectories", type=int, default=32)
    ap.add_argument("--protocol-pairs", type=int, default=20)
    ap.add_argument("--no-noise", action="store_true")
    ap.add_argument("--no-protocol", action="store_true")
    args = ap.parse_args(argv)
    load = os.getloadavg()
    with redirect_stdout(io.StringIO()):
        rows = engine_rows(args.noop, args.spin, args.spin_s, args.repeats)
    if not args.no_noise:
        rows.append(noise_row(args.repeats, args.trajectories))
    if not args.no_protocol:
        row = protocol_row(args.repeats, args.protocol_pairs)
        if row is None:
            print("Nav2 protocol row skipped: ../shared/data or bench_nav2_protocol.py absent",
                  file=sys.stderr)
        else:
            rows.append(row)
    print(f"Machine: {os.cpu_count()} cores; load average before {load[0]:.1f}, after "
          f"{os.getloadavg()[0]:.1f}; medians of {args.repeats}, variants alternating.")
    print_table(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
