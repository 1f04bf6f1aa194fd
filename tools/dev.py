#!/usr/bin/env python3
"""Set up the project's virtual environment and run its jobs; needs only Python 3.10+.

    python3 tools/dev.py demo     # set up, then run the main job on the embedded scenario
                                  # (--timeout S: the plan's limit; --ready-timeout S: how
                                  # long to wait for the node to be active and ready)
    python3 tools/dev.py test     # set up, then run the whole test suite
    python3 tools/dev.py bench    # set up, then run the benchmarks

The environment lives in ``.venv`` and is reused while ``setup.py`` is unchanged.
``QLATTICE_AER=gpu`` installs qiskit-aer-gpu (CUDA 12) instead of the CPU qiskit-aer. Setup also
builds the bundled ``nav2_msgs``, ``autoware_perception_msgs`` and ``autoware_planning_msgs``
interface packages into it (``tools/build_interfaces.py``: once, side by side, the generators a
Python client needs; about a minute in all on 2 idle cores) unless real ones are importable.
Both print their progress as they go.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
import venv
from pathlib import Path

import build_interfaces

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
STAMP = VENV / ".qlattice-setup"


def venv_python() -> Path:
    return VENV / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


#: ``QLATTICE_AER=gpu`` installs qiskit-aer-gpu instead of the CPU qiskit-aer.
AER_BUILDS = {"cpu": ("aer", "qiskit-aer-gpu"), "gpu": ("gpu", "qiskit-aer")}


def aer_build() -> str:
    build = os.environ.get("QLATTICE_AER", "cpu").lower()
    if build not in AER_BUILDS:
        raise SystemExit(f"dev.py: error: QLATTICE_AER must be cpu or gpu, got {build!r}")
    return build


def extras() -> str:
    """The setup.py extras to install: the Aer build, ros, noise, distributed, commonroad,
    nav2bench and test, plus
    cmake when the system has no cmake >= 3.22 (``ft`` is tried on its own: :func:`setup_env`)."""
    chosen = f"{AER_BUILDS[aer_build()][0]},ros,noise,distributed,commonroad,nav2bench,test"
    return chosen if build_interfaces.system_cmake() is not None else chosen + ",cmake"


#: pip output lines worth showing while it installs (one line per package, then the summary).
_PIP_PROGRESS = ("Collecting ", "Building ", "Installing collected packages", "Successfully installed")


def pip_install(py: Path, args: list[str], log_name: str = "pip.log") -> None:
    """pip install, printing one line per package it collects and the elapsed time, so a
    first setup is never minutes of silence; the full output goes to .venv/``log_name``."""
    started = time.monotonic()
    log_path = VENV / log_name
    cmd = [str(py), "-m", "pip", "install", "--disable-pip-version-check", "--progress-bar",
           "off", *args]
    count = 0
    with open(log_path, "w") as log, subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                                      stderr=subprocess.STDOUT, text=True) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            log.write(line)
            if line.startswith(_PIP_PROGRESS):
                count += line.startswith("Collecting ")
                text = line.strip()
                if text.startswith("Successfully installed"):
                    text = f"installed {len(text.split()) - 2} packages"
                print(f"dev.py: [{time.monotonic() - started:5.0f} s] {text[:100]}", flush=True)
        rc = proc.wait()
    if rc != 0:
        raise subprocess.CalledProcessError(rc, cmd, output=f"see {log_path}")
    print(f"dev.py: pip done in {time.monotonic() - started:.0f} s ({count} packages collected)",
          flush=True)


def setup_env() -> Path:
    """Create .venv, install the package with its extras, build the bundled interfaces (idempotent).

    Raises build_interfaces.InterfaceBuildError (one line) when the interface build fails; the
    pip stamp is then not written either, so the next run repeats both steps.
    """
    chosen = extras()
    digest = hashlib.sha256((ROOT / "setup.py").read_bytes() + chosen.encode()).hexdigest()
    py = venv_python()
    fresh = py.exists() and STAMP.exists() and STAMP.read_text() == digest
    if not fresh:
        STAMP.unlink(missing_ok=True)
        if not py.exists():
            print(f"dev.py: creating {VENV}", flush=True)
            venv.EnvBuilder(with_pip=True).create(VENV)
        other = AER_BUILDS[aer_build()][1]  # the other Aer build must go: same module
        subprocess.run([str(py), "-m", "pip", "uninstall", "-q", "-y", other],
                       check=False, capture_output=True)
        print("dev.py: installing qlattice_planner with its dependencies (about 2 minutes the "
              "first time)", flush=True)
        pip_install(py, ["-e", f"{ROOT}[{chosen}]"])
        # The fault-tolerant estimator (qdk) has wheels for common platforms only: without
        # it resources and advantage say so and its tests skip, so a failure is a note.
        print("dev.py: installing the fault-tolerant resource estimator (extra [ft], qdk)",
              flush=True)
        try:
            pip_install(py, ["-e", f"{ROOT}[ft]"], "pip-ft.log")
        except subprocess.CalledProcessError:
            print("dev.py: note: the fault-tolerant resource estimator (qdk) could not be "
                  "installed here; resources and advantage run without it", flush=True)
    build_interfaces.ensure_interfaces(VENV)
    if not fresh:
        STAMP.write_text(digest)
    return py


def run(cmd: list[str]) -> int:
    env = dict(os.environ)
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("PYTHONUNBUFFERED", "1")
    return subprocess.run(cmd, cwd=ROOT, env=env).returncode


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"demo", "test", "bench", "setup"}:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    job, rest = argv[0], argv[1:]
    try:
        py = str(setup_env())
    except build_interfaces.InterfaceBuildError as exc:
        print(f"dev.py: error: {exc}", file=sys.stderr)
        return 1
    if job == "setup":
        return 0
    if job == "demo":
        return run([py, "-m", "qlattice_planner.demo", *rest])
    if job == "bench":
        return run([py, "-m", "benchmarks.run_all", *rest])
    return run([py, "-m", "pytest", "-q", *rest])


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
