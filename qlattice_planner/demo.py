"""The main job: the reference scenario through the ROS 2 planning node.

    python -m qlattice_planner.demo [--out out/demo.png] [--backend NAME] [--timeout S]
                                    [--ready-timeout S]

Starts the node (``qlattice_planner_node``, next to the Python executable, or
``python -m qlattice_planner.ros.node``) as its own process with
``config/planner.yaml``, runs the demo client (``qlattice_planner_demo``) which
publishes the 4x8 reference lattice, the start and the goal, prints the Path
and the status and writes a picture; then stops the node (SIGINT) and returns
the client's exit status. The client waits for the node to be active and ready
(``--ready-timeout``: on a busy computer the planning processes take a while)
before its goal counts; ``--timeout`` is the plan's limit. Uses a random ROS_DOMAIN_ID when none is set, and
localhost-only discovery unless configured otherwise.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path

from .params import BackendName, default

NODE_EXE = "qlattice_planner_node"
DEMO_EXE = "qlattice_planner_demo"


def executable(name: str, module: str) -> list[str]:
    """Command of an installed console script next to sys.executable, else ``python -m``."""
    bindir = Path(sys.executable).parent
    for candidate in (bindir / name, bindir / f"{name}.exe"):
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return [str(candidate)]
    return [sys.executable, "-m", module]


def node_command(backend: str | None = None, params_files: list[Path] | None = None,
                 extra_ros_args: list[str] | None = None) -> list[str]:
    """The node with ``config/planner.yaml`` then ``config/reference.yaml`` (the paper's
    reference scenario) unless other parameter files are given."""
    from .scenario import config_dir
    cmd = executable(NODE_EXE, "qlattice_planner.ros.node") + ["--ros-args"]
    if params_files is None:
        try:
            params_files = [config_dir() / "planner.yaml", config_dir() / "reference.yaml"]
        except FileNotFoundError:
            params_files = []
    for params_file in params_files:
        cmd += ["--params-file", str(params_file)]
    if backend:
        cmd += ["-p", f"backend:={backend}"]
    cmd += list(extra_ros_args or [])
    return cmd


def stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT (the node's clean shutdown), then SIGTERM, then SIGKILL."""
    if proc.poll() is not None:
        return proc.returncode
    for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 5.0)):
        proc.send_signal(sig)
        try:
            return proc.wait(wait)
        except subprocess.TimeoutExpired:
            continue
    proc.kill()
    return proc.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m qlattice_planner.demo",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/demo.png", help="PNG to write (out/demo.png)")
    parser.add_argument("--backend", default=None, choices=BackendName.values(),
                        help=f"backend of the node (default: config/planner.yaml's, "
                             f"{default('backend')})")
    parser.add_argument("--timeout", default=None,
                        help="the plan's time limit in seconds (default: config/planner.yaml's "
                             f"planning_timeout, {default('planning_timeout'):g})")
    parser.add_argument("--ready-timeout", default=None,
                        help="seconds to wait for the node to be up, active and ready "
                             "(default: the demo client's)")
    args, client_args = parser.parse_known_args(argv)
    for flag, value in (("--timeout", args.timeout), ("--ready-timeout", args.ready_timeout)):
        client_args = ([flag, value] if value is not None else []) + client_args

    from .ros.client import ros_environment
    env = ros_environment()
    print(f"demo: ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, starting {NODE_EXE}", flush=True)
    node = subprocess.Popen(node_command(args.backend), env=env)
    try:
        client = subprocess.run(executable(DEMO_EXE, "qlattice_planner.ros.demo_client")
                                + ["--out", args.out, *client_args],
                                env=env)
        rc = client.returncode
    except KeyboardInterrupt:
        rc = 130
    finally:
        node_rc = stop(node)
    if node_rc not in (0, -signal.SIGINT):
        print(f"demo: the node exited with status {node_rc}", file=sys.stderr)
        rc = rc or 1
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
