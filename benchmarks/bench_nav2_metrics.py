#!/usr/bin/env python3
"""Nav2 Jazzy's own planner benchmark client code against the node serving its own costmap.

    python -m benchmarks.bench_nav2_metrics --navigation2 PATH [--pairs 100]
        [--max-planning-time 5] [--timeout 3600] [--keep DIR] [--busy N]

``PATH`` (or the environment variable ``QLATTICE_NAVIGATION2``) is a local git repository of
ros-navigation/navigation2 (a checkout or a bare clone) that holds the pinned commit
:data:`PINNED` (tag 1.3.13, Jazzy); without one the benchmark prints one line and exits 0.
Nothing of navigation2 is committed here: the files are taken at run time with
``git archive PINNED`` into a temporary folder:

- ``tools/planner_benchmarking/metrics.py``, changed in the copy in exactly two lines: the
  planner list becomes ``['GridBased', 'LatticeAStar']`` (the node's two planner ids, as in
  ``config/nav2_params.yaml``) and ``random_pairs`` becomes ``--pairs``;
- ``tools/planner_benchmarking/process_data.py``, changed in the copy in one line: its
  "Average cost" sums the path's uint8 costs in Python, which wraps at 256 under NumPy 2, so
  the copy sums them as int64;
- ``nav2_simple_commander`` (``BasicNavigator``, which metrics.py drives) unchanged, and
  ``tools/planner_benchmarking/100by100_20.{yaml,pgm}``.

BasicNavigator imports 19 nav2_msgs actions and 9 services; this tree bundles the ones the
benchmark uses (ComputePathToPose, GetCostmap, the clearing services: Nav2's definitions and
type hashes). So that the unchanged BasicNavigator imports, the metrics.py process gets a
``nav2_msgs`` overlay package (written into the temporary folder, first on its PYTHONPATH)
that re-exports the bundled package and names every other type BasicNavigator only makes an
idle client for after one of the bundled ones (no server of those names exists here, so
nothing is ever sent on them); ``LoadMap`` is ``nav_msgs/srv/LoadMap`` (the same fields and
result codes), which the map-server stand-in below serves. A real Nav2 install needs none of
this: there metrics.py imports the real nav2_msgs.

Served here: the node (``qlattice_planner_node`` as ``planner_server`` with
``config/nav2_params.yaml`` and both planner ids), which hosts the global costmap that
``getGlobalCostmap`` reads and metrics.py draws its pairs on; and, in this process, a
map-server stand-in for ``map_server/load_map`` only: it loads the map yaml with the
project's map_server reader, publishes it on ``map`` (latched) and answers once the node's
``global_costmap/costmap`` has the map's size (Nav2's map_server answers at once; metrics.py
then sleeps 2 s before reading the costmap, which a 4-million-cell costmap on a busy machine
might not have finished). Printed: process_data.py's table as it prints it, then success per
planner, how many pairs metrics.py drew (it draws a pair again whenever a planner fails), and
per planner the plans within 5 s; the node's TIMEOUT answers and "no planning process was
ready" answers (counted in its log); the 1-minute load average (min / median / max, sampled
every 5 s while metrics.py ran) and ``--busy``'s busy-looping processes beside it.
"""

from __future__ import annotations

import argparse
import os
import pickle
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from benchmarks.common import ROOT, LoadSampler, busy_cores

#: navigation2 tag 1.3.13 (Jazzy), the commit of the bundled interfaces (interfaces/nav2_msgs).
PINNED = "f4108e5b1c2bce804a1aa0c7be6673a8eb4a1501"
PLANNERS = ("GridBased", "LatticeAStar")
TARGET_S = 5.0
FILES = ("tools/planner_benchmarking", "nav2_simple_commander/nav2_simple_commander")
#: (original line, replacement) of each change to the copies, each found exactly once.
METRICS_PLANNERS = ("    planners = ['Navfn', 'ThetaStar', 'SmacHybrid', 'Smac2d', 'SmacLattice']",
                    f"    planners = {list(PLANNERS)!r}")
METRICS_PAIRS = "    random_pairs = 100"
PROCESS_SUM = ("        average_path_costs[k % num_of_planners].append(sum(costs) / len(costs))",
               "        average_path_costs[k % num_of_planners].append("
               "int(np.sum(np.asarray(costs, dtype=np.int64))) / len(costs))")

_OVERLAY_INIT = '''"""nav2_msgs for BasicNavigator's imports (bench_nav2_metrics): the bundled package."""
__path__.append({real!r})
'''
_OVERLAY_ACTION = '''__path__.append({real!r})
from nav2_msgs.action._compute_path_to_pose import ComputePathToPose
from nav2_msgs.action._compute_path_through_poses import ComputePathThroughPoses
# BasicNavigator only makes idle clients of these here: named after a bundled type
AssistedTeleop = BackUp = DriveOnHeading = Spin = DockRobot = FollowGPSWaypoints = \\
    FollowPath = FollowWaypoints = NavigateThroughPoses = NavigateToPose = UndockRobot = \\
    SmoothPath = ComputePathToPose
'''
_OVERLAY_SRV = '''__path__.append({real!r})
from nav2_msgs.srv._clear_costmap_around_robot import ClearCostmapAroundRobot
from nav2_msgs.srv._clear_costmap_except_region import ClearCostmapExceptRegion
from nav2_msgs.srv._clear_entire_costmap import ClearEntireCostmap
from nav2_msgs.srv._get_costmap import GetCostmap
from nav2_msgs.srv._is_path_valid import IsPathValid
from nav_msgs.srv import LoadMap  # nav2_msgs' LoadMap has the same fields and result codes
# BasicNavigator only makes idle clients of these here: named after a bundled type
ClearCostmapAroundPose = ClearCostmapAroundRobot
ManageLifecycleNodes = GetCostmap
'''
_OVERLAY_MSG = '''__path__.append({real!r})
from nav2_msgs.msg._costmap import Costmap
from nav2_msgs.msg._costmap_meta_data import CostmapMetaData
'''

_NODE_PARAMS = """\
/**/planner_server:
  ros__parameters:
    autostart: true
    planner_plugins: ["GridBased", "LatticeAStar"]
    LatticeAStar:
      plugin: "qlattice_planner::LatticeAStarPlanner"
      lattice_filepath: primitives/nav2/5cm_resolution_0.5m_turning_radius_diff.json
      tolerance: 0.25
      max_planning_time: {limit}
    GridBased:
      max_planning_time: {limit}
"""


def navigation2_repo(arg: str | None) -> tuple[list[str] | None, str]:
    """(git command prefix for the repository, "") or (None, why it cannot be used)."""
    path = arg or os.environ.get("QLATTICE_NAVIGATION2", "")
    if not path:
        return None, "no navigation2 repository given (--navigation2 or QLATTICE_NAVIGATION2)"
    p = Path(path)
    if (p / ".git").exists():
        git = ["git", "-C", str(p)]
    elif (p / "HEAD").is_file() and (p / "objects").is_dir():
        git = ["git", f"--git-dir={p}"]
    else:
        return None, f"{path} is not a git repository of navigation2"
    probe = subprocess.run(git + ["cat-file", "-e", f"{PINNED}^{{commit}}"], capture_output=True)
    if probe.returncode != 0:
        return None, f"{path} does not hold the pinned commit {PINNED} (navigation2 1.3.13)"
    return git, ""


def patched(text: str, old: str, new: str, what: str) -> str:
    if text.count(old) != 1:
        raise SystemExit(f"bench_nav2_metrics: {what}: the line {old.strip()!r} is not there "
                         "exactly once; not the pinned file?")
    return text.replace(old, new)


def prepare(git: list[str], work: Path, pairs: int) -> Path:
    """Extract the pinned files, change the copies, write the overlay; the overlay folder."""
    archive = subprocess.run(git + ["archive", PINNED, *FILES], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(work)], input=archive.stdout, check=True)
    bench = work / "tools" / "planner_benchmarking"
    metrics = (bench / "metrics.py").read_text()
    metrics = patched(metrics, *METRICS_PLANNERS, "metrics.py")
    metrics = patched(metrics, METRICS_PAIRS, f"    random_pairs = {pairs}", "metrics.py")
    (bench / "metrics.py").write_text(metrics)
    process = patched((bench / "process_data.py").read_text(), *PROCESS_SUM, "process_data.py")
    (bench / "process_data.py").write_text(process)
    import nav2_msgs
    real = Path(nav2_msgs.__file__).parent
    overlay = work / "overlay" / "nav2_msgs"
    for sub, text in (("", _OVERLAY_INIT), ("action", _OVERLAY_ACTION), ("srv", _OVERLAY_SRV),
                      ("msg", _OVERLAY_MSG)):
        (overlay / sub).mkdir(parents=True, exist_ok=True)
        (overlay / sub / "__init__.py").write_text(text.format(real=str(real / sub)))
    return overlay.parent


class MapServerStandIn:
    """``map_server/load_map`` (nav_msgs/srv/LoadMap) and the latched ``map`` topic."""

    def __init__(self, costmap_timeout_s: float = 120.0) -> None:
        import rclpy
        from nav_msgs.msg import OccupancyGrid
        from nav_msgs.srv import LoadMap
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.executors import MultiThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node("map_server", context=self.context)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.map_pub = self.node.create_publisher(OccupancyGrid, "map", latched)
        self.sizes: list[tuple[int, int]] = []
        group = ReentrantCallbackGroup()
        self.node.create_subscription(OccupancyGrid, "global_costmap/costmap",
                                      lambda m: self.sizes.append((m.info.width, m.info.height)),
                                      latched, callback_group=group)
        self.node.create_service(LoadMap, "map_server/load_map", self._load,
                                 callback_group=group)
        self.timeout_s = costmap_timeout_s
        self.loads: list[str] = []
        self.executor = MultiThreadedExecutor(num_threads=2, context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _load(self, request, response):
        from qlattice_planner.maps import MapError, load_map_yaml
        from qlattice_planner.ros.conversions import map_to_occupancy_grid
        self.loads.append(request.map_url)
        try:
            map_data = load_map_yaml(request.map_url)
        except MapError as exc:
            print(f"map_server stand-in: {exc}", flush=True)
            response.result = response.RESULT_MAP_DOES_NOT_EXIST
            return response
        grid = map_to_occupancy_grid(map_data)
        self.sizes.clear()
        self.map_pub.publish(grid)
        end = time.monotonic() + self.timeout_s
        while (map_data.width, map_data.height) not in self.sizes and time.monotonic() < end:
            time.sleep(0.1)
        response.map = grid
        response.result = response.RESULT_SUCCESS if self.sizes else \
            response.RESULT_UNDEFINED_FAILURE
        return response

    def close(self) -> None:
        import rclpy
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def start_node(work: Path, env: dict, limit_s: float) -> subprocess.Popen:
    params = work / "node_params.yaml"
    params.write_text(_NODE_PARAMS.format(limit=float(limit_s)))
    cmd = [sys.executable, "-m", "qlattice_planner.ros.node", "--ros-args", "-r",
           "__node:=planner_server", "--params-file", str(ROOT / "config" / "nav2_params.yaml"),
           "--params-file", str(params)]
    log = open(work / "node.log", "w")  # noqa: SIM115 - kept open for the process's life
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
    end = time.monotonic() + 180
    while "ready" not in (work / "node.log").read_text(errors="replace"):
        if proc.poll() is not None or time.monotonic() > end:
            raise SystemExit("bench_nav2_metrics: the node did not start:\n"
                             + (work / "node.log").read_text(errors="replace")[-3000:])
        time.sleep(0.2)
    return proc


def summarise(work: Path) -> None:
    """Run inside the overlay's environment: success and times per planner (results.pickle)."""
    log = (work / "metrics.log").read_text(errors="replace")
    drawn = log.count("Cycle: ")
    failed = {p: log.count(f"{p} planner failed to produce the path") for p in PLANNERS}
    with open(work / "results.pickle", "rb") as fh:
        results = pickle.load(fh)
    print(f"\npairs kept: {len(results)}; pairs metrics.py drew: {drawn} (a pair is drawn "
          "again when a planner fails; the planners are asked in order and it stops at the "
          "first failure)")
    print("| planner | asked | succeeded | success | within 5 s (kept pairs) | median time s "
          "| max time s |")
    print("|---|---|---|---|---|---|---|")
    for i, planner in enumerate(PLANNERS):
        times = [r[i].planning_time.sec + r[i].planning_time.nanosec * 1e-9 for r in results]
        asked = drawn - sum(failed[p] for p in PLANNERS[:i])
        ok = asked - failed[planner]
        within = sum(t <= TARGET_S for t in times)
        median = statistics.median(times) if times else float("nan")
        print(f"| {planner} | {asked} | {ok} | {100.0 * ok / max(asked, 1):.0f} % | {within} "
              f"of {len(times)} | {median:.3f} | {max(times, default=float('nan')):.3f} |")


def node_answers(work: Path) -> str:
    """The node's TIMEOUT and "no planning process was ready" answers, from its log."""
    log = (work / "node.log").read_text(errors="replace")
    timeouts = sum(": TIMEOUT:" in line for line in log.splitlines())
    not_ready = log.count("no planning process was ready")
    return (f"node answers: {timeouts} TIMEOUT, {not_ready} 'no planning process was ready' "
            "(counted in its log)")


def run(git: list[str], args: argparse.Namespace) -> int:
    from qlattice_planner.demo import stop
    from qlattice_planner.ros.client import ros_environment
    work = Path(args.keep or tempfile.mkdtemp(prefix="nav2_metrics_"))
    work.mkdir(parents=True, exist_ok=True)
    overlay = prepare(git, work, args.pairs)
    env = ros_environment()
    os.environ.update(env)
    node = start_node(work, env, args.max_planning_time)
    standin = MapServerStandIn()
    bench = work / "tools" / "planner_benchmarking"
    client_env = dict(env, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join(
        [str(overlay), str(work / "nav2_simple_commander"), str(ROOT),
         env.get("PYTHONPATH", "")]))
    try:
        t0 = time.monotonic()
        with open(work / "metrics.log", "w") as fh, busy_cores(args.busy), \
                LoadSampler() as load:
            proc = subprocess.run([sys.executable, str(bench / "metrics.py")], cwd=work,
                                  env=client_env, stdout=fh, stderr=subprocess.STDOUT,
                                  timeout=args.timeout)
        took = time.monotonic() - t0
        loads = load.summary()
        if proc.returncode != 0:
            print((work / "metrics.log").read_text(errors="replace")[-3000:])
            print(f"bench_nav2_metrics: metrics.py exited {proc.returncode}")
            return 1
        print(f"metrics.py (navigation2 {PINNED[:10]}, planners {list(PLANNERS)}, "
              f"random_pairs {args.pairs}) ran {took:.0f} s; map loads served: "
              f"{len(standin.loads)}; both planners' max_planning_time {args.max_planning_time:g} s; "
              f"{args.busy} busy processes beside it; 1-minute load average min / median / "
              f"max {loads['min']:.1f} / {loads['median']:.1f} / {loads['max']:.1f}; "
              f"{node_answers(work)}")
        print("process_data.py (its Average cost summed in int64 in the copy):")
        sys.stdout.flush()
        subprocess.run([sys.executable, str(bench / "process_data.py")], cwd=work,
                       env=client_env, check=True, timeout=600)
        subprocess.run([sys.executable, "-m", "benchmarks.bench_nav2_metrics", "--summarise",
                        str(work)], env=client_env, cwd=ROOT, check=True, timeout=600)
    finally:
        standin.close()
        stop(node)
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--navigation2", help="git repository of navigation2 holding "
                        f"{PINNED[:10]} (default: $QLATTICE_NAVIGATION2)")
    parser.add_argument("--pairs", type=int, default=100, help="metrics.py's random_pairs")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds for metrics.py")
    parser.add_argument("--max-planning-time", type=float, default=5.0,
                        help="both planners' max_planning_time (s; Nav2's default 5); metrics.py "
                        "draws a pair again whenever a planner fails, so on a loaded machine a "
                        "higher limit lets it finish")
    parser.add_argument("--keep", help="work folder to keep (logs, pickles)")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="N busy-looping processes beside the node while metrics.py runs")
    parser.add_argument("--summarise", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.summarise:
        summarise(Path(args.summarise))
        return 0
    git, why = navigation2_repo(args.navigation2)
    if git is None:
        print(f"bench_nav2_metrics: skipped: {why}")
        return 0
    return run(git, args)


if __name__ == "__main__":
    raise SystemExit(main())
