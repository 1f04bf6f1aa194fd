#!/usr/bin/env python3
"""Build the bundled interface packages into the project's virtual environment.

    python3 tools/build_interfaces.py [--venv .venv] [--force]

Nav2's planner actions ``nav2_msgs/action/ComputePathToPose`` and ``ComputePathThroughPoses``,
Autoware's ``autoware_perception_msgs/msg/PredictedObjects`` and
``autoware_planning_msgs/msg/Trajectory`` are not on PyPI. ``interfaces/nav2_msgs``,
``interfaces/autoware_perception_msgs`` and ``interfaces/autoware_planning_msgs`` hold their
unchanged definitions as ament_cmake packages; this script configures, builds and installs each with cmake
and the system C/C++ compiler into the virtual environment's prefix, where
the ros-jazzy wheels keep their own files (``lib/`` for the shared libraries, ``site-packages``
for the Python package, ``share/`` for the ament index and CMake configs). The wheels carry no
RPATH: their ``ros_wheels_bootstrapper.pth`` re-executes the interpreter once with
``<prefix>/lib`` on ``LD_LIBRARY_PATH``, and the libraries built here, installed the same way,
are found the same way, without sourcing anything.

Only what a Python client uses is built (the packages' CMakeLists.txt drop the C++ generators
and type supports; rclpy needs the Python bindings over the C type support;
:data:`PYTHON_RECIPE`), and the packages that need a build are built side by side: the same
type descriptions, hashes and Python modules as rosidl_default_generators' whole set, in less
than half the CPU time (``benchmarks/bench_interfaces.py`` measures both, per package
and per generator; each step prints its wall and CPU seconds).

A package's build is skipped when a real one is importable (a sourced ROS 2 Jazzy install with
Nav2 or Autoware) and when its stamp in the prefix matches the current sources.
``tools/dev.py setup`` calls :func:`ensure_interfaces` after its pip install. Only the standard
library is used, so any Python 3.10+ can run this file; it asks the environment's own
interpreter for its paths.
"""

from __future__ import annotations

import argparse
import enum
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIXUP = ROOT / "tools" / "cmake" / "wheel_python_includes.cmake"
CMAKE_MIN_VERSION = (3, 22)

#: Environment variables that would let a sourced ROS install or an outer process leak into the
#: build; the build sees the virtual environment's prefix only.
_ISOLATED_VARIABLES = ("PYTHONPATH", "PYTHONHOME", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH",
                       "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")


@dataclass(frozen=True)
class Bundle:
    """One bundled interface package: where it lives and how to tell it is importable."""

    name: str
    #: Folder of the definitions inside the package (``action`` or ``msg``).
    kind: str
    #: ``from <name>.<kind> import <types>``: what must import for the package to count.
    types: tuple[str, ...]
    #: Generated Python modules (relative to ``<name>/<kind>/``) that prove an installed build.
    modules: tuple[str, ...]
    #: What the build prints it is building.
    summary: str
    #: More ``(kind, types)`` that must import too (nav2_msgs' costmap messages and services).
    also: tuple[tuple[str, tuple[str, ...]], ...] = ()

    @property
    def source(self) -> Path:
        return ROOT / "interfaces" / self.name

    @property
    def build_dir(self) -> Path:
        return ROOT / "build" / "interfaces" / self.name

    @property
    def log(self) -> Path:
        return ROOT / "build" / "interfaces" / f"{self.name}.log"

    @property
    def stamp_name(self) -> str:
        return f".qlattice-{self.name}"

    @property
    def probe(self) -> str:
        """Run by the environment's interpreter: where the package imports from (or "")."""
        imports = "".join(f"    from {self.name}.{kind} import {', '.join(types)}\n"
                          for kind, types in ((self.kind, self.types), *self.also))
        return (f"try:\n    import {self.name}\n{imports}except Exception:\n    print('')\n"
                f"else:\n    print({self.name}.__file__)\n")

    @property
    def kinds(self) -> tuple[str, ...]:
        """The definition folders the build reads (``action``, ``msg``, ``srv``)."""
        return (self.kind, *(kind for kind, _ in self.also))


NAV2_MSGS = Bundle("nav2_msgs", "action", ("ComputePathThroughPoses", "ComputePathToPose"),
                   ("_compute_path_to_pose.py", "_compute_path_through_poses.py",
                    "../srv/_is_path_valid.py", "../msg/_costmap.py"),
                   "ComputePathToPose, ComputePathThroughPoses, the costmap services and messages",
                   (("msg", ("Costmap", "CostmapMetaData")),
                    ("srv", ("ClearCostmapAroundRobot", "ClearCostmapExceptRegion",
                             "ClearEntireCostmap", "GetCostmap", "IsPathValid"))))
AUTOWARE_PERCEPTION_MSGS = Bundle(
    "autoware_perception_msgs", "msg", ("PredictedObjects", "PredictedObject", "Shape"),
    ("_predicted_objects.py", "_predicted_object.py", "_predicted_path.py", "_shape.py"),
    "PredictedObjects and its messages")
AUTOWARE_PLANNING_MSGS = Bundle(
    "autoware_planning_msgs", "msg", ("Trajectory", "TrajectoryPoint"),
    ("_trajectory.py", "_trajectory_point.py"), "Trajectory and TrajectoryPoint")
#: Every bundled package, in build order.
BUNDLES = (NAV2_MSGS, AUTOWARE_PERCEPTION_MSGS, AUTOWARE_PLANNING_MSGS)

# nav2_msgs' names, as before there were several bundles.
PACKAGE = NAV2_MSGS.name
SOURCE = NAV2_MSGS.source
BUILD_DIR = NAV2_MSGS.build_dir
LOG = NAV2_MSGS.log
STAMP_NAME = NAV2_MSGS.stamp_name
_PROBE = NAV2_MSGS.probe

_PATHS = """\
import json, sys, sysconfig
import numpy
paths = sysconfig.get_paths()
print(json.dumps({"purelib": paths["purelib"], "include": paths["include"],
                  "numpy_include": numpy.get_include(), "version": list(sys.version_info[:2])}))
"""


@dataclass(frozen=True)
class Recipe:
    """Which generators are built: with ``cpp`` the C++ generators and type supports too
    (``QLATTICE_CPP_INTERFACES`` of the packages' CMakeLists.txt). Both at CMake's Release
    flags: -O1 instead of -O3 saved no measurable CPU time (docs/benchmarks.md)."""

    name: str
    cpp: bool

    def cmake_arguments(self) -> list[str]:
        return [f"-DQLATTICE_CPP_INTERFACES={'ON' if self.cpp else 'OFF'}"]


#: What setup builds: the generators a Python client needs.
PYTHON_RECIPE = Recipe("Python's generators", cpp=False)
#: rosidl_default_generators' whole set (the build before; compared in
#: benchmarks/bench_interfaces.py).
FULL_RECIPE = Recipe("all generators", cpp=True)


class InterfaceBuildError(RuntimeError):
    """The bundled interface package could not be built; the message is one line."""


@dataclass(frozen=True)
class StepTime:
    """One build step of one bundle: wall-clock and CPU seconds (user + system of the step's
    process and everything it waited for: cmake, make, the generators, the compilers; NaN
    where the platform has no ``os.wait4``)."""

    bundle: str
    step: str
    wall_s: float
    cpu_s: float

    def line(self) -> str:
        return f"build_interfaces: {self.bundle} {self.step} {self.wall_s:.1f} s (CPU {self.cpu_s:.1f} s)"


@dataclass(frozen=True)
class BuildTime:
    """The steps of one bundle's build, in order."""

    steps: tuple[StepTime, ...]

    @property
    def wall_s(self) -> float:
        return sum(s.wall_s for s in self.steps)

    @property
    def cpu_s(self) -> float:
        return sum(s.cpu_s for s in self.steps)


class Outcome(enum.Enum):
    """What :func:`ensure_interfaces` did."""

    BUILT = "built"
    UP_TO_DATE = "up to date"
    REAL_PACKAGE = "real package found"


@dataclass(frozen=True)
class Toolchain:
    """The programs the CMake build needs (absolute paths)."""

    cmake: Path
    c_compiler: Path
    cxx_compiler: Path
    make: Path


@dataclass(frozen=True)
class Prefix:
    """A virtual environment used as the install prefix, as its interpreter reports it."""

    root: Path
    python: Path
    purelib: Path
    python_include: Path
    numpy_include: Path

    @property
    def stamp(self) -> Path:
        return self.root / STAMP_NAME

    @property
    def python_install_dir(self) -> str:
        """``site-packages`` relative to the prefix (ament's PYTHON_INSTALL_DIR)."""
        return self.purelib.relative_to(self.root).as_posix()


def venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def cmake_version(cmake: Path | str) -> tuple[int, ...] | None:
    """``cmake --version`` as a tuple of integers, None when it does not run."""
    try:
        out = subprocess.run([str(cmake), "--version"], capture_output=True, text=True,
                             timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    found = re.search(r"cmake version (\d+)\.(\d+)(?:\.(\d+))?", out)
    return tuple(int(g) for g in found.groups() if g is not None) if found else None


def system_cmake() -> Path | None:
    """The cmake on PATH when it is at least CMAKE_MIN_VERSION, else None."""
    found = shutil.which("cmake")
    if found is None:
        return None
    version = cmake_version(found)
    return Path(found) if version is not None and version >= CMAKE_MIN_VERSION else None


def _program(names: tuple[str, ...], variable: str | None = None) -> Path | None:
    """The first of ``names`` on PATH; only ``$variable`` when that is set (CC, CXX)."""
    chosen = os.environ.get(variable, "") if variable else ""
    for name in (chosen,) if chosen else names:
        found = shutil.which(name)
        if found:
            return Path(found)
    return None


def _wanted(variable: str, names: str) -> str:
    chosen = os.environ.get(variable)
    if chosen:
        return f"{variable}={chosen} is not a program"
    return f"none of {names} on PATH; install one or set {variable}"


def find_toolchain(venv: Path) -> Toolchain:
    """cmake (system when >= 3.22, else the PyPI wheel's in the venv), cc, c++ and make."""
    cmake = system_cmake()
    if cmake is None:
        wheel = venv / "bin" / "cmake"
        version = cmake_version(wheel) if wheel.is_file() else None
        if version is None or version < CMAKE_MIN_VERSION:
            raise InterfaceBuildError(
                "cmake >= 3.22 not found (neither on PATH nor in the venv: pip install 'cmake>=3.22')")
        cmake = wheel
    c_compiler = _program(("cc", "gcc", "clang"), "CC")
    if c_compiler is None:
        raise InterfaceBuildError(f"no C compiler found ({_wanted('CC', 'cc, gcc or clang')})")
    cxx_compiler = _program(("c++", "g++", "clang++"), "CXX")
    if cxx_compiler is None:
        raise InterfaceBuildError(f"no C++ compiler found ({_wanted('CXX', 'c++, g++ or clang++')})")
    make = _program(("make", "gmake"))
    if make is None:
        raise InterfaceBuildError("make not found (install make)")
    return Toolchain(cmake, c_compiler, cxx_compiler, make)


def source_digest(bundle: Bundle = NAV2_MSGS) -> str:
    """sha256 over what the build reads: the package's build files and interface definitions,
    the CMake fix-up and this script (not the package's documentation)."""
    sha = hashlib.sha256()
    definitions = sorted(p for kind in bundle.kinds for p in (bundle.source / kind).rglob("*")
                         if p.is_file())
    files = [bundle.source / "package.xml", bundle.source / "CMakeLists.txt", *definitions, FIXUP,
             Path(__file__).resolve()]
    for path in files:
        sha.update(path.relative_to(ROOT).as_posix().encode() + b"\0")
        sha.update(hashlib.sha256(path.read_bytes()).digest())
    return sha.hexdigest()


def installed_module(venv: Path, bundle: Bundle = NAV2_MSGS) -> Path | None:
    """The first generated module of ``bundle`` in the venv, None unless all are installed."""
    found = [sorted(p.resolve() for p in venv.glob(f"lib/python3*/site-packages/{bundle.name}/"
                                                  f"{bundle.kind}/{module}") if p.is_file())
             for module in bundle.modules]
    return found[0][0] if all(found) else None


def is_up_to_date(venv: Path, bundle: Bundle = NAV2_MSGS) -> bool:
    stamp = venv / bundle.stamp_name
    return (stamp.is_file() and stamp.read_text() == source_digest(bundle)
            and installed_module(venv, bundle) is not None)


def _build_environment(venv: Path, toolchain: Toolchain | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in _ISOLATED_VARIABLES}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), env.get("PATH", os.defpath)])
    env["AMENT_PREFIX_PATH"] = str(venv)
    env["CMAKE_PREFIX_PATH"] = str(venv)
    if toolchain is not None:
        env["CC"], env["CXX"] = str(toolchain.c_compiler), str(toolchain.cxx_compiler)
    return env


def real_package(venv: Path, bundle: Bundle) -> Path | None:
    """Where ``bundle``'s package imports from outside the venv, else None.

    The venv's interpreter is run in the caller's environment, so a sourced ROS 2 install with
    Nav2 or Autoware (its PYTHONPATH) counts; a copy installed into the venv by this script does
    not.
    """
    proc = subprocess.run([str(venv_python(venv)), "-c", bundle.probe], capture_output=True,
                          text=True, timeout=120, cwd=venv)
    found = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not found or not found[-1]:
        return None
    where = Path(found[-1]).resolve()
    return None if where.is_relative_to(venv.resolve()) else where


def real_nav2_msgs(venv: Path) -> Path | None:
    """Where a nav2_msgs with ComputePathToPose imports from outside the venv, else None."""
    return real_package(venv, NAV2_MSGS)


def query_prefix(venv: Path) -> Prefix:
    python = venv_python(venv)
    env = {k: v for k, v in os.environ.items() if k not in _ISOLATED_VARIABLES}
    proc = subprocess.run([str(python), "-c", _PATHS], capture_output=True, text=True, env=env,
                          timeout=120, cwd=venv)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise InterfaceBuildError(f"{python} cannot report its paths (numpy missing?): {last}")
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    root = venv.resolve()
    purelib = Path(info["purelib"]).resolve()
    if not purelib.is_relative_to(root):
        raise InterfaceBuildError(f"{python}: site-packages {purelib} is not inside {root}")
    return Prefix(root=root, python=python, purelib=purelib,
                  python_include=Path(info["include"]), numpy_include=Path(info["numpy_include"]))


def _first_error(log_text: str) -> str:
    for line in log_text.splitlines():
        if re.search(r"\berror\b", line, re.IGNORECASE):
            return line.strip()[:200]
    return ""


def _run_timed(cmd: list[str], env: dict, log, cwd: Path) -> tuple[int, float]:
    """Run ``cmd``; its exit status and CPU seconds (user + system, its waited-for
    descendants included: ``os.wait4`` reports them per child, so builds running side by side
    in threads are each counted apart). NaN CPU where there is no ``os.wait4``."""
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=cwd)
    if not hasattr(os, "wait4"):
        return proc.wait(), float("nan")
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_utime + usage.ru_stime


def _step(bundle: Bundle, name: str, cmd: list[str], env: dict, build_dir: Path) -> StepTime:
    log_path = build_dir.with_name(f"{build_dir.name}.log")
    with log_path.open("a") as log:
        log.write(f"\n$ {' '.join(cmd)}\n")
        log.flush()
        start = log_path.stat().st_size
        began = time.perf_counter()
        rc, cpu_s = _run_timed(cmd, env, log, build_dir)
    took = StepTime(bundle.name, name, time.perf_counter() - began, cpu_s)
    print(took.line(), flush=True)
    if rc != 0:
        with log_path.open() as fh:
            fh.seek(start)
            detail = _first_error(fh.read())
        raise InterfaceBuildError(f"{name} of the bundled {bundle.name} failed (exit {rc}); see "
                                  f"{log_path}" + (f": {detail}" if detail else ""))
    return took


def _check_import(prefix: Prefix, bundle: Bundle) -> None:
    """Import the package in an empty environment (like ``env -i``) and check where it came from."""
    proc = subprocess.run([str(prefix.python), "-c", bundle.probe], capture_output=True, text=True,
                          env={}, timeout=120, cwd=prefix.root)
    found = proc.stdout.strip().splitlines()
    where = Path(found[-1]).resolve() if proc.returncode == 0 and found and found[-1] else None
    if where is None or not where.is_relative_to(prefix.purelib):
        last = (proc.stderr.strip().splitlines() or [f"imported from {where}"])[-1]
        raise InterfaceBuildError(
            f"the installed {bundle.name} does not import in a clean environment: {last}")


def compile_bundle(venv: Path, bundle: Bundle, build_dir: Path, jobs: int | None = None,
                   recipe: Recipe = PYTHON_RECIPE, destdir: Path | None = None,
                   extra: tuple[str, ...] = ()) -> BuildTime:
    """Configure, build (``make -j jobs``, default: the CPU count) and install ``bundle``
    against ``venv`` from a fresh ``build_dir`` (its log beside it, ``<build_dir>.log``);
    each step's wall and CPU seconds.

    ``destdir`` installs under that folder instead (CMake's DESTDIR: the venv's paths below
    it), leaving the venv as it is; ``extra`` are more CMake arguments. Nothing is checked or
    stamped here (:func:`build` does).
    """
    venv = venv.resolve()
    toolchain = find_toolchain(venv)
    prefix = query_prefix(venv)
    shutil.rmtree(build_dir, ignore_errors=True)
    build_dir.mkdir(parents=True)
    build_dir.with_name(f"{build_dir.name}.log").write_text("")
    env = _build_environment(prefix.root, toolchain)
    if destdir is not None:
        env["DESTDIR"] = str(destdir)
    configure = [
        str(toolchain.cmake), "-S", str(bundle.source), "-B", str(build_dir),
        "-G", "Unix Makefiles", f"-DCMAKE_MAKE_PROGRAM={toolchain.make}",
        f"-DCMAKE_C_COMPILER={toolchain.c_compiler}", f"-DCMAKE_CXX_COMPILER={toolchain.cxx_compiler}",
        "-DCMAKE_BUILD_TYPE=Release", "-DBUILD_TESTING=OFF", *recipe.cmake_arguments(),
        f"-DCMAKE_INSTALL_PREFIX={prefix.root}", f"-DCMAKE_PREFIX_PATH={prefix.root}",
        f"-DPython3_EXECUTABLE={prefix.python}", f"-DPYTHON_INSTALL_DIR={prefix.python_install_dir}",
        f"-DCMAKE_PROJECT_INCLUDE={FIXUP}",
        f"-DQLATTICE_PYTHON_INCLUDE_DIR={prefix.python_include}",
        f"-DQLATTICE_NUMPY_INCLUDE_DIR={prefix.numpy_include}", *extra,
    ]
    parallel = str(jobs or max(1, os.cpu_count() or 1))
    return BuildTime((
        _step(bundle, "configure", configure, env, build_dir),
        _step(bundle, "build", [str(toolchain.cmake), "--build", str(build_dir), "-j", parallel],
              env, build_dir),
        _step(bundle, "install", [str(toolchain.cmake), "--install", str(build_dir)], env,
              build_dir)))


def build(venv: Path, bundle: Bundle = NAV2_MSGS, jobs: int | None = None) -> BuildTime:
    """Configure, build (``make -j jobs``, default: the CPU count) and install ``bundle``
    into ``venv``; return each step's wall and CPU seconds.

    :data:`PYTHON_RECIPE`: only the generators a Python client needs (the same type
    descriptions, hashes and Python modules as the full set, in less than half its CPU time;
    docs/benchmarks.md). The stamp is removed first and written last, so a failure at any step
    leaves no stamp and the next call builds again from a clean build folder.
    """
    venv = venv.resolve()
    (venv / bundle.stamp_name).unlink(missing_ok=True)
    took = compile_bundle(venv, bundle, bundle.build_dir, jobs)
    prefix = query_prefix(venv)
    _check_import(prefix, bundle)
    stamp = prefix.root / bundle.stamp_name
    tmp = stamp.with_suffix(".tmp")
    tmp.write_text(source_digest(bundle))
    os.replace(tmp, stamp)
    return took


def _needs_build(venv: Path, bundle: Bundle, force: bool) -> Outcome | None:
    """UP_TO_DATE or REAL_PACKAGE when ``bundle`` needs no build (said so), else None."""
    if not venv_python(venv).exists():
        raise InterfaceBuildError(f"{venv} is not a virtual environment (no {venv_python(venv)})")
    if not force and is_up_to_date(venv, bundle):
        return Outcome.UP_TO_DATE
    real = real_package(venv, bundle)
    if real is not None:
        print(f"build_interfaces: using the installed {bundle.name} at {real.parent}", flush=True)
        return Outcome.REAL_PACKAGE
    return None


def _build_announced(venv: Path, bundle: Bundle, jobs: int | None = None) -> Outcome:
    print(f"build_interfaces: building the bundled {bundle.name} ({bundle.summary}) into {venv}: "
          "configure, build, install", flush=True)
    took = build(venv, bundle, jobs)
    print(f"build_interfaces: {bundle.name} built and installed in {took.wall_s:.1f} s "
          f"(CPU {took.cpu_s:.1f} s)", flush=True)
    return Outcome.BUILT


def ensure_bundle(venv: Path, bundle: Bundle, force: bool = False) -> Outcome:
    """Make ``bundle`` importable in ``venv`` (idempotent).

    Returns UP_TO_DATE when its stamp matches the sources, REAL_PACKAGE when the package from
    outside the venv (a sourced Nav2 or Autoware install) already provides its types, else builds.
    Raises InterfaceBuildError with a one-line message when the build is impossible or fails.
    """
    return _needs_build(venv, bundle, force) or _build_announced(venv, bundle)


def ensure_interfaces(venv: Path, force: bool = False) -> dict[str, Outcome]:
    """:func:`ensure_bundle` for every bundled package; what each did by name.

    The packages that need a build are built side by side, one thread each (they do not
    depend on one another), sharing the CPUs: ``make -j`` of each is the CPU count over the
    number of builds, at least 1, so one package's serial steps (configure, the generators'
    chain, install) overlap another's compiling. A failure is raised (one line) after every
    build has ended; the packages that built stay installed and stamped.
    """
    done = {b.name: _needs_build(venv, b, force) for b in BUNDLES}
    todo = [b for b in BUNDLES if done[b.name] is None]
    if todo:
        jobs = max(1, (os.cpu_count() or 1) // len(todo))
        with ThreadPoolExecutor(max_workers=len(todo)) as pool:
            futures = {b.name: pool.submit(_build_announced, venv, b, jobs) for b in todo}
        for future in futures.values():
            future.result()  # the first failure (one line), after every build has ended
        done.update({name: f.result() for name, f in futures.items()})
    return {name: outcome for name, outcome in done.items() if outcome is not None}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("--venv", type=Path, default=ROOT / ".venv",
                        help="virtual environment to install into (default: .venv)")
    parser.add_argument("--force", action="store_true", help="rebuild even when up to date")
    args = parser.parse_args(argv)
    if not venv_python(args.venv).exists():
        parser.error(f"--venv: {args.venv} is not a virtual environment (no {venv_python(args.venv)})")
    try:
        ensure_interfaces(args.venv, force=args.force)
    except InterfaceBuildError as exc:
        print(f"build_interfaces: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
