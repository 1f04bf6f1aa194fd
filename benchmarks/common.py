"""What every benchmark shares: paths, timing, tables, the record in docs/benchmarks.md,
another checkout run side by side, and a loaded machine.

Each benchmark runs as a module of the ``benchmarks`` package from the repository root
(``python -m benchmarks.bench_x``), so it imports this tree's ``qlattice_planner`` and this
module without touching ``sys.path``. A benchmark that compares this tree with another one
(a checkout such as ``main``, or a commit) runs the other one's code in a subprocess whose
``PYTHONPATH`` names that tree first (:func:`run_in_checkout`, :func:`popen_in_checkout`):
the two packages never share one interpreter.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from io import BytesIO
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar

#: The repository root (the folder holding ``qlattice_planner/`` and ``benchmarks/``).
ROOT = Path(__file__).resolve().parents[1]
#: The record of the current figures, one section per benchmark between markers.
BENCHMARKS_MD = ROOT / "docs" / "benchmarks.md"

T = TypeVar("T")


#: The developers' data set (maps, Nav2 benchmark files): ``QLATTICE_SHARED_DATA`` names it
#: (e.g. for a worktree), else ``../shared/data`` beside the checkout. It is for developers and
#: CI, not users: a benchmark on its maps skips cleanly where it is absent.
SHARED_DATA = Path(os.environ.get("QLATTICE_SHARED_DATA", ROOT.parent / "shared" / "data"))


def shared_data(needs: Path | str = "maps") -> Path | None:
    """The data set holding ``needs`` (a file or folder in it): :data:`SHARED_DATA`, else
    ``../../shared/data`` (a checkout one level deeper); None where neither has it."""
    for candidate in (SHARED_DATA, ROOT.parent.parent / "shared" / "data"):
        if (candidate / needs).exists():
            return candidate
    return None


def median_time(fn: Callable[[], T], repeats: int) -> tuple[float, T]:
    """The median wall time (s) of ``repeats`` calls of ``fn``, and the last call's result."""
    times: list[float] = []
    out: Any = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def median_s(fn: Callable[[], object], repeats: int) -> float:
    """The median wall time (s) of ``repeats`` calls of ``fn``."""
    return median_time(fn, repeats)[0]


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]],
                   align: str = "") -> str:
    """A markdown table; ``align`` has one letter per column (``l``, ``r``; default left)."""
    marks = [("---:" if a == "r" else "---") for a in align.ljust(len(header), "l")]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(marks) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_section(text: str, marker: str, doc: Path = BENCHMARKS_MD) -> Path:
    """Replace the section between ``<!-- marker:begin -->`` and ``<!-- marker:end -->`` of
    ``doc`` with ``text``; where the markers are absent, append them at the end under a
    ``## marker`` section of their own (one section per benchmark script)."""
    begin, end = f"<!-- {marker}:begin -->", f"<!-- {marker}:end -->"
    content = doc.read_text() if doc.exists() else "# Benchmarks\n"
    block = f"{begin}\n{text}{end}"
    if begin in content and end in content:
        head, rest = content.split(begin, 1)
        content = head + block + rest.split(end, 1)[1]
    else:
        content = content.rstrip() + f"\n\n## {marker}\n\n" + block + "\n"
    doc.write_text(content)
    return doc


def suite_helper(name: str) -> ModuleType:
    """The suite's independent checker ``test/<name>.py`` (e.g. ``helpers_metric``), loaded
    from its file: a benchmark checks its results with the same reference as the tests."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "test" / f"{name}.py")
    if spec is None or spec.loader is None:
        raise ImportError(f"test/{name}.py not found")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------ another checkout


def compared_trees(baseline: Path | None) -> dict[str, Path]:
    """The trees a side-by-side benchmark runs, by table label: this one, and ``baseline``
    (another checkout, given by ``--baseline``) where one is named."""
    trees = {"this tree": ROOT}
    if baseline is not None:
        trees[f"baseline ({baseline.name})"] = baseline.resolve()
    return trees


def checkout_python(tree: Path) -> str:
    """The interpreter of ``tree``'s own virtual environment, else this one."""
    python = tree / ".venv" / "bin" / "python"
    return str(python) if python.is_file() else sys.executable


def checkout_env(tree: Path, *also: Path) -> dict[str, str]:
    """This environment with ``PYTHONPATH`` = ``tree`` first, then ``also``: a subprocess
    imports ``tree``'s ``qlattice_planner`` (and, where ``tree`` has no ``benchmarks``
    folder, the package of a later entry)."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(str(p) for p in (tree, *also)))


def run_in_checkout(tree: Path, args: Sequence[str], *also: Path,
                    timeout_s: float | None = None, check: bool = False
                    ) -> subprocess.CompletedProcess[str]:
    """Run ``python args...`` (text output captured) in ``tree`` with its package first.

    ``python`` is ``tree``'s own interpreter where it has a ``.venv``. Raises
    :class:`subprocess.TimeoutExpired` past ``timeout_s`` and, with ``check``,
    :class:`subprocess.CalledProcessError` on a non-zero exit.
    """
    return subprocess.run([checkout_python(tree), *args], env=checkout_env(tree, *also),
                          cwd=tree, capture_output=True, text=True, timeout=timeout_s,
                          check=check)


def popen_in_checkout(tree: Path, args: Sequence[str], *also: Path,
                      **popen: Any) -> subprocess.Popen[str]:
    """:func:`run_in_checkout` as a running process (pipes as ``popen`` asks)."""
    return subprocess.Popen([checkout_python(tree), *args], env=checkout_env(tree, *also),
                            cwd=tree, text=True, **popen)


@contextlib.contextmanager
def archived_tree(commit: str) -> Iterator[Path | None]:
    """``commit``'s ``qlattice_planner`` and ``config``, extracted with ``git archive`` into
    a temporary folder removed afterwards; None where git or the commit is unavailable.

    Run a benchmark's worker against it with ``run_in_checkout(tree, ["-m", ...], ROOT)``:
    the tree has no ``benchmarks`` folder, so the worker's module is this tree's.
    """
    with tempfile.TemporaryDirectory() as tmp:
        try:
            blob = subprocess.run(["git", "-C", str(ROOT), "archive", commit,
                                   "qlattice_planner", "config"],
                                  capture_output=True, check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            yield None
            return
        with tarfile.open(fileobj=BytesIO(blob)) as tar:
            tar.extractall(tmp, filter="data")
        yield Path(tmp)


# ------------------------------------------------------------------ a loaded machine


@contextlib.contextmanager
def busy_cores(n: int, settle_s: float = 1.0) -> Iterator[list[int]]:
    """``n`` busy-loop processes for the duration of the block (a loaded machine); yields
    their PIDs, and kills and reaps exactly those processes afterwards."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        time.sleep(settle_s if n else 0.0)
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            p.kill()
            p.wait()


__all__ = ["BENCHMARKS_MD", "ROOT", "SHARED_DATA", "archived_tree", "busy_cores", "checkout_env",
           "checkout_python", "markdown_table", "median_s", "median_time", "popen_in_checkout",
           "run_in_checkout", "shared_data", "suite_helper", "write_section"]
