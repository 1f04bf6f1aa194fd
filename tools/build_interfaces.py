#!/usr/bin/env python3
"""Build the bundled ``nav2_msgs`` interface package into the project's virtual environment.

    python3 tools/build_interfaces.py [--venv .venv] [--force]

Nav2's planner actions ``nav2_msgs/action/ComputePathToPose`` and ``ComputePathThroughPoses`` are
not on PyPI. ``interfaces/nav2_msgs`` holds their unchanged Nav2 Jazzy definitions as an
ament_cmake package; this script configures, builds and installs it with cmake and the system
C/C++ compiler into the virtual environment's prefix, where
the ros-jazzy wheels keep their own files (``lib/`` for the shared libraries, ``site-packages``
for the Python package, ``share/`` for the ament index and CMake configs). The wheels carry no
RPATH: their ``ros_wheels_bootstrapper.pth`` re-executes the interpreter once with
``<prefix>/lib`` on ``LD_LIBRARY_PATH``, and the libraries built here, installed the same way,
are found the same way, without sourcing anything.

The build is skipped when a real ``nav2_msgs`` with ComputePathToPose is importable (a sourced
ROS 2 Jazzy install with Nav2) and when the stamp in the prefix matches the current sources.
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
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "nav2_msgs"
SOURCE = ROOT / "interfaces" / PACKAGE
BUILD_DIR = ROOT / "build" / "interfaces" / PACKAGE
LOG = ROOT / "build" / "interfaces" / f"{PACKAGE}.log"
FIXUP = ROOT / "tools" / "cmake" / "wheel_python_includes.cmake"
STAMP_NAME = f".qlattice-{PACKAGE}"
CMAKE_MIN_VERSION = (3, 22)

#: Environment variables that would let a sourced ROS install or an outer process leak into the
#: build; the build sees the virtual environment's prefix only.
_ISOLATED_VARIABLES = ("PYTHONPATH", "PYTHONHOME", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH",
                       "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")

#: Run by the environment's interpreter: where a ``nav2_msgs`` with ComputePathToPose imports from.
_PROBE = """\
try:
    import nav2_msgs
    from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
except Exception:
    print("")
else:
    print(nav2_msgs.__file__)
"""

_PATHS = """\
import json, sys, sysconfig
import numpy
paths = sysconfig.get_paths()
print(json.dumps({"purelib": paths["purelib"], "include": paths["include"],
                  "numpy_include": numpy.get_include(), "version": list(sys.version_info[:2])}))
"""


class InterfaceBuildError(RuntimeError):
    """The bundled interface package could not be built; the message is one line."""


class Outcome(enum.Enum):
    """What :func:`ensure_interfaces` did."""

    BUILT = "built"
    UP_TO_DATE = "up to date"
    REAL_NAV2_MSGS = "real nav2_msgs found"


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


def source_digest() -> str:
    """sha256 over what the build reads: the package's build files and interface definitions,
    the CMake fix-up and this script (not the package's documentation)."""
    sha = hashlib.sha256()
    definitions = sorted(p for p in (SOURCE / "action").rglob("*") if p.is_file())
    files = [SOURCE / "package.xml", SOURCE / "CMakeLists.txt", *definitions, FIXUP,
             Path(__file__).resolve()]
    for path in files:
        sha.update(path.relative_to(ROOT).as_posix().encode() + b"\0")
        sha.update(hashlib.sha256(path.read_bytes()).digest())
    return sha.hexdigest()


def installed_module(venv: Path) -> Path | None:
    """The generated action module in the venv, None when it is not installed."""
    found = sorted(venv.glob(f"lib/python3*/site-packages/{PACKAGE}/action/_compute_path_to_pose.py"))
    through = sorted(venv.glob(f"lib/python3*/site-packages/{PACKAGE}/action/"
                               "_compute_path_through_poses.py"))
    return found[0] if found and through else None


def is_up_to_date(venv: Path) -> bool:
    stamp = venv / STAMP_NAME
    return (stamp.is_file() and stamp.read_text() == source_digest()
            and installed_module(venv) is not None)


def _build_environment(venv: Path, toolchain: Toolchain | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in _ISOLATED_VARIABLES}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), env.get("PATH", os.defpath)])
    env["AMENT_PREFIX_PATH"] = str(venv)
    env["CMAKE_PREFIX_PATH"] = str(venv)
    if toolchain is not None:
        env["CC"], env["CXX"] = str(toolchain.c_compiler), str(toolchain.cxx_compiler)
    return env


def real_nav2_msgs(venv: Path) -> Path | None:
    """Where a nav2_msgs with ComputePathToPose imports from outside the venv, else None.

    The venv's interpreter is run in the caller's environment, so a sourced ROS 2 install with
    Nav2 (its PYTHONPATH) counts; a copy installed into the venv by this script does not.
    """
    proc = subprocess.run([str(venv_python(venv)), "-c", _PROBE], capture_output=True, text=True,
                          timeout=120, cwd=venv)
    found = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not found or not found[-1]:
        return None
    where = Path(found[-1]).resolve()
    return None if where.is_relative_to(venv.resolve()) else where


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


def _step(name: str, cmd: list[str], env: dict, log) -> None:
    log.write(f"\n$ {' '.join(cmd)}\n")
    log.flush()
    start = LOG.stat().st_size
    began = time.perf_counter()
    print(f"build_interfaces: {name} ...", end="", flush=True)
    rc = subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=BUILD_DIR).returncode
    print(f" {time.perf_counter() - began:.1f} s", flush=True)
    if rc != 0:
        log.flush()
        with LOG.open() as fh:
            fh.seek(start)
            detail = _first_error(fh.read())
        raise InterfaceBuildError(f"{name} of the bundled {PACKAGE} failed (exit {rc}); see {LOG}"
                                  + (f": {detail}" if detail else ""))


def _check_import(prefix: Prefix) -> None:
    """Import the action in an empty environment (like ``env -i``) and check where it came from."""
    proc = subprocess.run([str(prefix.python), "-c", _PROBE], capture_output=True, text=True,
                          env={}, timeout=120, cwd=prefix.root)
    found = proc.stdout.strip().splitlines()
    where = Path(found[-1]).resolve() if proc.returncode == 0 and found and found[-1] else None
    if where is None or not where.is_relative_to(prefix.purelib):
        last = (proc.stderr.strip().splitlines() or [f"imported from {where}"])[-1]
        raise InterfaceBuildError(f"the installed {PACKAGE} does not import in a clean environment: {last}")


def build(venv: Path) -> float:
    """Configure, build and install the package into ``venv``; return the seconds taken.

    The stamp is removed first and written last, so a failure at any step leaves no stamp and the
    next call builds again from a clean build folder.
    """
    started = time.perf_counter()
    venv = venv.resolve()
    (venv / STAMP_NAME).unlink(missing_ok=True)
    toolchain = find_toolchain(venv)
    prefix = query_prefix(venv)
    shutil.rmtree(BUILD_DIR, ignore_errors=True)
    BUILD_DIR.mkdir(parents=True)
    env = _build_environment(prefix.root, toolchain)
    configure = [
        str(toolchain.cmake), "-S", str(SOURCE), "-B", str(BUILD_DIR), "-G", "Unix Makefiles",
        f"-DCMAKE_MAKE_PROGRAM={toolchain.make}",
        f"-DCMAKE_C_COMPILER={toolchain.c_compiler}", f"-DCMAKE_CXX_COMPILER={toolchain.cxx_compiler}",
        "-DCMAKE_BUILD_TYPE=Release", "-DBUILD_TESTING=OFF",
        f"-DCMAKE_INSTALL_PREFIX={prefix.root}", f"-DCMAKE_PREFIX_PATH={prefix.root}",
        f"-DPython3_EXECUTABLE={prefix.python}", f"-DPYTHON_INSTALL_DIR={prefix.python_install_dir}",
        f"-DCMAKE_PROJECT_INCLUDE={FIXUP}",
        f"-DQLATTICE_PYTHON_INCLUDE_DIR={prefix.python_include}",
        f"-DQLATTICE_NUMPY_INCLUDE_DIR={prefix.numpy_include}",
    ]
    jobs = str(max(1, os.cpu_count() or 1))
    with LOG.open("w") as log:
        _step("configure", configure, env, log)
        _step("build", [str(toolchain.cmake), "--build", str(BUILD_DIR), "-j", jobs], env, log)
        _step("install", [str(toolchain.cmake), "--install", str(BUILD_DIR)], env, log)
    _check_import(prefix)
    tmp = prefix.stamp.with_suffix(".tmp")
    tmp.write_text(source_digest())
    os.replace(tmp, prefix.stamp)
    return time.perf_counter() - started


def ensure_interfaces(venv: Path, force: bool = False) -> Outcome:
    """Make ``from nav2_msgs.action import ComputePathToPose`` work in ``venv`` (idempotent).

    Returns UP_TO_DATE when the stamp matches the sources, REAL_NAV2_MSGS when a nav2_msgs from
    outside the venv (a sourced Nav2 install) already provides the action, else builds.
    Raises InterfaceBuildError with a one-line message when the build is impossible or fails.
    """
    if not venv_python(venv).exists():
        raise InterfaceBuildError(f"{venv} is not a virtual environment (no {venv_python(venv)})")
    if not force and is_up_to_date(venv):
        return Outcome.UP_TO_DATE
    real = real_nav2_msgs(venv)
    if real is not None:
        print(f"build_interfaces: using the installed nav2_msgs at {real.parent}", flush=True)
        return Outcome.REAL_NAV2_MSGS
    print(f"build_interfaces: building the bundled {PACKAGE} (ComputePathToPose, "
          f"ComputePathThroughPoses) into {venv}: configure, build, install (about a minute "
          "on 2 cores)", flush=True)
    seconds = build(venv)
    print(f"build_interfaces: {PACKAGE} built and installed in {seconds:.1f} s", flush=True)
    return Outcome.BUILT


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
