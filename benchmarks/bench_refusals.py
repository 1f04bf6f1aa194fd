#!/usr/bin/env python3
"""How fast bad requests are refused: the timings the unit tests no longer assert.

The unit tests check *that* these requests are refused (exit status, one-line message, no
MemoryError, no run); a wall-clock bound there failed on a busy machine (12.4 s against a
3.5 s bound at load 11-20), so the times live here, printed as a table:

- ``plan`` of the reference at depth 8 on the emulator (refused: more than max_qubits), with
  and without ``--policy fixed --iterations 100000`` - a fresh CLI process each, so the time
  is mostly imports;
- ``plan --backend emulated-oracle --policy fixed --iterations 100000`` (runs: no per-iteration
  state copies) and the same on aer-statevector (refused before running: hours estimated);
- the lattice and primitive size guards of ``solutions``/``astar``/``plan``/``resources``/
  ``sweep`` on a 30000x30000 lattice and a primitive of dy = 1e8 (in process: the refusal
  itself).

    python -m benchmarks.bench_refusals [--repeats 3]

Quote the load (``uptime``) beside the figures: they are a single machine's wall times.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from benchmarks.common import ROOT

CONFIG = ROOT / "config"


def _cli_s(*args: str) -> tuple[float, int]:
    """Wall seconds and exit status of one fresh ``python -m qlattice_planner`` process."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "qlattice_planner", *args], capture_output=True,
                          text=True, timeout=600)
    return time.perf_counter() - t0, proc.returncode


def _deep_scenario(folder: Path) -> Path:
    from qlattice_planner.scenario import default_scenario_path
    text = default_scenario_path().read_text().replace("depth: 3", "depth: 8")
    text = text.replace("primitives: ../primitives/",
                        f"primitives: {default_scenario_path().parents[1]}/primitives/")
    path = folder / "deep.yaml"
    path.write_text(text)
    return path


def paper_lattice_file(folder: Path, name: str, width: int, height: int, depth: int) -> Path:
    """A scenario file ``<name>.yaml`` on the paper's velocity primitives over a lattice of
    the given size and depth (start (0, 0, low), goal (1, 5)): the oversized inputs that
    this benchmark times and test_cli's guard tests check."""
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({
        "lattice": {"width": width, "height": height, "classes": ["low", "high"]},
        "primitives": str(CONFIG / "primitives" / "paper_velocity.yaml"),
        "start": [0, 0, "low"], "goals": [[1, 5]], "depth": depth}))
    return path


def huge_lattice(folder: Path) -> Path:
    """A 30000x30000 lattice, refused while reading."""
    return paper_lattice_file(folder, "huge", 30000, 30000, 3)


def long_primitive(folder: Path) -> Path:
    """A scenario file with a primitive 1e8 cells long, refused while reading (shared with
    test_cli's size-guard test)."""
    path = folder / "long.yaml"
    path.write_text(yaml.safe_dump({
        "lattice": {"width": 4, "height": 8},
        "primitives": [{"dx": 0, "dy": 10 ** 8}, {"dx": 0, "dy": 1}],
        "start": [0, 0], "goals": [[0, 5]], "depth": 3}))
    return path


def _in_process_s(command: str, path: Path) -> tuple[float, int]:
    from qlattice_planner.cli import main
    sink = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        rc = main([command, str(path)])
    return time.perf_counter() - t0, rc


def rows(repeats: int, folder: Path) -> list[tuple[str, str, float, float, int]]:
    """(case, how, median s, max s, exit status) of every case."""
    deep = _deep_scenario(folder)
    cases: list[tuple[str, str, object]] = [
        ("depth 8, emulated-oracle (refused: max_qubits)", "CLI process",
         lambda: _cli_s("plan", str(deep), "--backend", "emulated-oracle")),
        ("depth 8, fixed 100000 iterations (refused)", "CLI process",
         lambda: _cli_s("plan", str(deep), "--backend", "emulated-oracle", "--policy", "fixed",
                        "--iterations", "100000")),
        ("reference, 100000 iterations on the emulator (runs)", "CLI process",
         lambda: _cli_s("plan", "--backend", "emulated-oracle", "--policy", "fixed",
                        "--iterations", "100000", "--seed", "1", "--json")),
        ("reference, 100000 iterations on aer-statevector (refused)", "CLI process",
         lambda: _cli_s("plan", "--backend", "aer-statevector", "--policy", "fixed",
                        "--iterations", "100000")),
    ]
    for name, make in (("30000x30000 lattice", huge_lattice), ("primitive dy 1e8", long_primitive)):
        path = make(folder)
        for command in ("solutions", "astar", "plan", "resources", "sweep"):
            cases.append((f"{name}: {command} (refused)", "in process",
                          lambda c=command, p=path: _in_process_s(c, p)))
    out = []
    for case, how, run in cases:
        times, codes = [], set()
        for _ in range(repeats):
            seconds, rc = run()  # type: ignore[operator]
            times.append(seconds)
            codes.add(rc)
        out.append((case, how, statistics.median(times), max(times), min(codes)))
    return out


def table(found: list[tuple[str, str, float, float, int]]) -> str:
    lines = ["| case | how | median (s) | max (s) | exit |", "|---|---|---:|---:|---:|"]
    lines += [f"| {c} | {h} | {m:.3f} | {x:.3f} | {rc} |" for c, h, m, x, rc in found]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory() as tmp:
        found = rows(args.repeats, Path(tmp))
    print(f"load average (1 min) at the start: {load:.1f}; {args.repeats} repeats\n")
    print(table(found), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
