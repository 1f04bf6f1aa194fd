#!/usr/bin/env python3
"""Setup time of the bundled interfaces (``tools/build_interfaces.py``): per package, per step
and per generator, the build before (rosidl_default_generators' whole set) and after (the
generators a Python client needs), and the packages one after the other against side by side.

Prints markdown tables and, with ``--write``, records them in docs/benchmarks.md between the
``bench_interfaces`` markers.

    python -m benchmarks.bench_interfaces [--packages nav2_msgs,...] [--no-parallel] [--write]

Every build goes to a scratch folder (build tree and a DESTDIR install): the project's virtual
environment is the prefix built against and is not changed. Per generator: CMake's rule
launchers (``RULE_LAUNCH_COMPILE``/``LINK``/``CUSTOM``, set by a file given as
``CMAKE_PROJECT_INCLUDE_BEFORE``) run every compile, link and generator command through
``benchmarks/rule_timer.py``, which records its CPU seconds; what the rules do not cover
(make, cmake's dependency scanning and copies) is the rest of the step's CPU. The two recipes'
staged installs are compared file by file: the type descriptions (``share/<pkg>/**/*.json``,
with their RIHS01 hashes) and the generated Python modules must be identical; the after build
lacks the C++ headers and libraries only. CPU seconds are user + system of each step's
process tree (``os.wait4``); wall seconds depend on the machine's load, which is printed.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import importlib.util
import json
import os
import re
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.common import ROOT, markdown_table, write_section

TIMER = ROOT / "benchmarks" / "rule_timer.py"


def _tools():
    spec = importlib.util.spec_from_file_location("build_interfaces", ROOT / "tools" / "build_interfaces.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


bi = _tools()


@dataclass(frozen=True)
class Run:
    """One package built with one recipe: its steps, its rules' CPU by generator, its install."""

    package: str
    recipe: str
    time: Any  # build_interfaces.BuildTime (the tool is loaded from its file)
    rules_cpu_s: dict[str, float]
    staged: Path


def generator_of(cmd: list[str]) -> str:
    """Which rosidl generator (or type support) a rule belongs to, from its output or script."""
    text = " ".join(cmd)
    out = re.search(r" -o (\S+)", text)
    if out and (" -c " in text or ".so" in out.group(1)):
        target = out.group(1)
        if re.search(r"_s__rosidl_typesupport_\w+", target):
            return "rosidl_generator_py (extension modules)"
        found = re.search(r"__(rosidl_(?:generator|typesupport)_\w+?)(?:\.dir/|\.so)", target)
        return found.group(1) if found else "other"
    script = Path(cmd[1]).name if len(cmd) > 1 else ""
    return script if script.startswith("rosidl_") else "other (copies, egg_info)"


def _launcher(folder: Path, log: Path) -> Path:
    rule = f"{sys.executable} -S {TIMER} {log}"
    path = folder / "rule_launch.cmake"
    path.write_text("".join(f'set_property(GLOBAL PROPERTY RULE_LAUNCH_{kind} "{rule}")\n'
                            for kind in ("COMPILE", "LINK", "CUSTOM")))
    return path


def build_one(venv: Path, bundle, recipe, scratch: Path, jobs: int | None) -> Run:
    """``bundle`` built with ``recipe`` into a folder of ``scratch``, every rule timed."""
    folder = scratch / f"{bundle.name}-{recipe.cpp}-{jobs}"
    folder.mkdir(parents=True)
    log = folder / "rules.jsonl"
    extra = (f"-DCMAKE_PROJECT_INCLUDE_BEFORE={_launcher(folder, log)}",)
    took = bi.compile_bundle(venv, bundle, folder / "build", jobs, recipe, folder / "dest", extra)
    rules: dict[str, float] = collections.defaultdict(float)
    for line in log.read_text().splitlines():
        record = json.loads(line)
        rules[generator_of(record["cmd"])] += record["cpu_s"]
    return Run(bundle.name, recipe.name, took, dict(rules), folder / "dest")


def _digests(root: Path, pattern: str) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in root.rglob(pattern) if p.is_file()}


def compare(before: Run, after: Run) -> str:
    """One line: the after install's descriptions and Python modules equal the before's."""
    lines = []
    for pattern in ("*.json", "*.py"):
        a, b = _digests(before.staged, pattern), _digests(after.staged, pattern)
        a = {k: v for k, v in a.items() if "/share/" in k or "site-packages" in k}
        b = {k: v for k, v in b.items() if "/share/" in k or "site-packages" in k}
        same = sum(1 for k in a if b.get(k) == a[k])
        odd = sorted(set(a) ^ set(b) | {k for k in a if b.get(k) != a[k]})
        lines.append(f"{same} of {len(a)} `{pattern}` identical"
                     + (f" (differ or missing: {odd[:4]})" if odd else ""))
    libs_a = {p.name for p in before.staged.rglob("*.so")}
    libs_b = {p.name for p in after.staged.rglob("*.so")}
    lines.append(f"libraries {len(libs_a)} → {len(libs_b)} (not built: "
                 + ", ".join(sorted(n.split("__", 1)[-1].removesuffix(".so") for n in libs_a - libs_b))
                 + ")")
    return f"{before.package}: " + "; ".join(lines)


def _load() -> str:
    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


def _step_rows(runs: list[Run]) -> list[list[str]]:
    rows = []
    for r in runs:
        steps = {s.step: s for s in r.time.steps}
        rows.append([r.package, r.recipe] + [f"{steps[n].wall_s:.1f} / {steps[n].cpu_s:.1f}"
                                             for n in ("configure", "build", "install")]
                    + [f"{r.time.wall_s:.1f}", f"{r.time.cpu_s:.1f}"])
    return rows


def _generator_rows(pairs: list[tuple[Run, Run]]) -> list[list[str]]:
    rows = []
    for before, after in pairs:
        names = sorted(set(before.rules_cpu_s) | set(after.rules_cpu_s),
                       key=lambda n: -before.rules_cpu_s.get(n, 0.0))
        for name in names:
            b, a = before.rules_cpu_s.get(name, 0.0), after.rules_cpu_s.get(name, 0.0)
            rows.append([before.package, f"`{name}`", f"{b:.1f}", f"{a:.1f}" if a else "not built"])
        rest_b = before.time.cpu_s - sum(before.rules_cpu_s.values())
        rest_a = after.time.cpu_s - sum(after.rules_cpu_s.values())
        rows.append([before.package, "configure, make, cmake (the rest)", f"{rest_b:.1f}", f"{rest_a:.1f}"])
    return rows


def side_by_side(venv: Path, bundles, scratch: Path, one: list[Run], seq_wall: float,
                 seq_load: str) -> list[list[str]]:
    """The after recipe for all packages: one after the other (``one``, make -j CPUs, taking
    ``seq_wall``) and side by side (one thread each, make -j CPUs / packages, as
    ensure_interfaces does), rules timed in both."""
    cpus = os.cpu_count() or 1
    jobs = max(1, cpus // len(bundles))
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=len(bundles)) as pool:
        futures = [pool.submit(build_one, venv, b, bi.PYTHON_RECIPE, scratch / "par", jobs)
                   for b in bundles]
    together = [f.result() for f in futures]
    par_wall = time.perf_counter() - t0
    return [["one after the other", f"make -j {cpus}", f"{seq_wall:.1f}",
             f"{sum(r.time.cpu_s for r in one):.1f}", seq_load],
            ["side by side", f"{len(bundles)} threads, make -j {jobs}", f"{par_wall:.1f}",
             f"{sum(r.time.cpu_s for r in together):.1f}", _load()]]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packages", default=",".join(b.name for b in bi.BUNDLES),
                        help="comma-separated bundled packages (default: all)")
    parser.add_argument("--venv", type=Path, default=Path(sys.prefix), help="prefix to build against")
    parser.add_argument("--no-parallel", action="store_true", help="skip the side-by-side table")
    parser.add_argument("--write", action="store_true", help="record in docs/benchmarks.md")
    args = parser.parse_args(argv)
    known = {b.name: b for b in bi.BUNDLES}
    wanted = [p for p in args.packages.split(",") if p]
    unknown = [p for p in wanted if p not in known]
    if unknown:
        parser.error(f"--packages: not bundled: {', '.join(unknown)} (known: {', '.join(known)})")
    bundles = [known[p] for p in wanted]
    start_load = _load()
    with tempfile.TemporaryDirectory(prefix="bench_interfaces_") as tmp:
        scratch = Path(tmp)
        befores = [build_one(args.venv, b, bi.FULL_RECIPE, scratch, None) for b in bundles]
        t0 = time.perf_counter()
        afters = [build_one(args.venv, b, bi.PYTHON_RECIPE, scratch, None) for b in bundles]
        seq_wall, seq_load = time.perf_counter() - t0, _load()
        pairs = list(zip(befores, afters))
        checks = [compare(before, after) for before, after in pairs]
        parallel = [] if args.no_parallel else side_by_side(args.venv, bundles, scratch, afters,
                                                            seq_wall, seq_load)
    cpus = os.cpu_count() or 1
    text = (f"{cpus} CPUs; load average (1 / 5 / 15 min) {start_load} at the start, {_load()} at the "
            "end; each package built alone with `make -j` = CPUs, every rule timed (wall / CPU s).\n\n"
            + markdown_table(["package", "recipe", "configure", "build", "install", "wall s", "CPU s"],
                             _step_rows([r for pair in pairs for r in pair]), "llrrrrr")
            + "\nCPU seconds per generator (its generator command, compiles and links):\n\n"
            + markdown_table(["package", "generator", "before: all generators", "after: Python's"],
                             _generator_rows(pairs), "llrr")
            + "\nThe same interfaces (staged installs compared):\n\n"
            + "".join(f"- {c}\n" for c in checks))
    if parallel:
        text += ("\nThe after recipe for all packages (rules timed in both):\n\n"
                 + markdown_table(["packages", "jobs", "wall s", "CPU s", "load at the end"],
                                  parallel, "llrrl"))
    print(text, end="")
    if args.write:
        write_section(text, "bench_interfaces")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
