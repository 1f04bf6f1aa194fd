"""``qlattice_planner_demo``: the reference scenario through a running planning node.

Publishes the 4x8 reference lattice as an OccupancyGrid (lattice resolution =
map resolution), the start (cell (0, 0)) and the goal (cell (1, 5)), waits for
the Path and the status, prints both and writes a picture of the map, the
lattice points, the obstacles and the trajectory (``--out``, default
``out/demo.png``; drawn by :mod:`qlattice_planner.plots.demo`). Exit status 0
when a path came back, 1 otherwise.

On a busy computer the node takes its time to come up (its planning processes 4-27 s at
load 6-19), so the client first waits, within ``--ready-timeout``, for the node's topics,
for its lifecycle state ``active``, for the node's ``ready: planning processes ... warm``
report on ``/rosout`` (when the client heard the node from its ``configured`` report on;
one that joined later has only ``active`` to go by) and for the map's acknowledgement; a
goal still answered TIMEOUT because no planning process was ready is asked again within the
same bound, saying so. ``--timeout`` is the plan's own limit (the node's
``planning_timeout``, set for the demo's goal when given).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path as FsPath

import numpy as np

from ..plots.demo import DemoScene, plot_demo

CELL = "cell as X,Y (lattice cells)"
#: What a TIMEOUT status says when no planning process of the node was ready for the goal.
NOT_READY_MARK = "no planning process was ready"
#: Default seconds for the node to be up, active and ready: its planning processes took up to
#: 85 s to start and warm at load 19 on 2 cores.
READY_TIMEOUT_S = 180.0
#: Seconds the client waits for a status beyond the plan's limit (transport, a busy machine).
ANSWER_MARGIN_S = 10.0
#: Seconds between two questions for the node's lifecycle state, and between two goals.
POLL_S = 0.5


def _cell(text: str) -> tuple[int, int]:
    try:
        x, y = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y, got {text!r}") from None
    return x, y


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="qlattice_planner_demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=FsPath, default=FsPath("out/demo.png"), help="PNG to write")
    p.add_argument("--resolution", type=float, default=0.5, help="map resolution, m (0.5)")
    p.add_argument("--width", type=int, default=4, help="map width in cells (4)")
    p.add_argument("--height", type=int, default=8, help="map height in cells (8)")
    p.add_argument("--start", type=_cell, default=(0, 0), help=f"start {CELL} (0,0)")
    p.add_argument("--goal", type=_cell, default=(1, 5), help=f"goal {CELL} (1,5)")
    p.add_argument("--obstacle", type=_cell, action="append", default=[],
                   help=f"occupied {CELL}; repeatable (the reference has none)")
    p.add_argument("--namespace", default="", help="namespace of the node")
    p.add_argument("--frame", default="map", help="map frame (map)")
    p.add_argument("--ready-timeout", type=_positive, default=READY_TIMEOUT_S,
                   help="seconds to wait for the node to be up, active and ready "
                        f"({READY_TIMEOUT_S:g})")
    p.add_argument("--timeout", type=_positive, default=None,
                   help="the plan's time limit in seconds (the node's planning_timeout; "
                        "default: the node's own)")
    return p


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text!r}")
    return value


def format_status(status: dict) -> str:
    keys = ["request_id", "error_code", "error_msg", "backend", "qubits", "search_space", "policy",
            "iterations_used", "oracle_calls", "shots", "attempts", "valid_shots",
            "planning_time_s", "primitives", "configurations", "cost"]
    lines = ["plan status:"]
    for k in keys + [k for k in status if k not in keys]:
        if k in status and status[k] not in (None, "", []):
            v = status[k]
            if isinstance(v, float):
                v = f"{v:.6g}"
            lines.append(f"  {k:16s} {v}")
    return "\n".join(lines)


def format_path(path, t0_ns: int | None = None) -> str:
    from .client import yaw_of
    from .conversions import time_to_ns
    t0 = time_to_ns(path.header.stamp) if t0_ns is None else t0_ns
    lines = [f"path in '{path.header.frame_id}': {len(path.poses)} poses",
             "   #      x (m)     y (m)   yaw (deg)   arrival (s)"]
    for i, ps in enumerate(path.poses):
        p = ps.pose.position
        t = (time_to_ns(ps.header.stamp) - t0) * 1e-9
        lines.append(f"  {i:2d}  {p.x:9.3f} {p.y:9.3f}  {math.degrees(yaw_of(ps.pose)):9.1f}"
                     f"   {t:10.3f}")
    return "\n".join(lines)


def _marker_points(markers) -> dict[str, np.ndarray | None]:
    """The points of each marker namespace (the last marker of a namespace wins; None
    for one without points)."""
    points: dict[str, np.ndarray | None] = {}
    for m in (markers.markers if markers is not None else []):
        points[m.ns] = np.array([[p.x, p.y] for p in m.points]) if m.points else None
    return points


def demo_scene(occupied: np.ndarray, resolution: float, origin: tuple[float, float], path,
               status: dict, markers=None, start_xy=None, goal_xy=None) -> DemoScene:
    """The demo picture from the messages received: the Path's poses and arrival times,
    the markers' cells."""
    from .conversions import time_to_ns

    points = _marker_points(markers)
    poses = path.poses if path is not None else []
    t0 = time_to_ns(path.header.stamp) if path is not None else 0
    return DemoScene(
        occupied=occupied, resolution_m=resolution, origin_xy_m=origin, status=status,
        path_xy=np.array([[p.pose.position.x, p.pose.position.y] for p in poses]).reshape(-1, 2),
        arrival_s=tuple((time_to_ns(p.header.stamp) - t0) * 1e-9 for p in poses),
        lattice_points=points.get("lattice_points"), obstacles=points.get("obstacles"),
        goals=points.get("goals"), start_xy=start_xy, goal_xy=goal_xy)


def not_ready(status: dict) -> bool:
    """True for the TIMEOUT of a goal that found no planning process ready (ask again)."""
    return status.get("error_code") == "TIMEOUT" and NOT_READY_MARK in str(status.get("error_msg"))


def plan_when_ready(request: Callable[[float], tuple[dict, object]], ready_by: float,
                    answer_timeout_s: float, say: Callable[[str], None] = print,
                    pause: Callable[[float], None] = time.sleep,
                    clock: Callable[[], float] = time.monotonic) -> tuple[dict, object]:
    """The answer to the demo's goal: ``request(timeout_s)`` asked again while the node
    answers that no planning process was ready and ``clock()`` is before ``ready_by``;
    any other answer (success or failure) is the answer."""
    attempt = 1
    while True:
        status, path = request(answer_timeout_s)
        if not not_ready(status) or clock() + POLL_S >= ready_by:
            return status, path
        say(f"demo: goal {attempt} answered '{status.get('error_msg')}': the node's planning "
            f"processes are still starting; asking again (for {ready_by - clock():.0f} s more)")
        attempt += 1
        pause(POLL_S)


class NodeReports:
    """The planning node's ``/rosout`` reports that say how far it came up (transient local,
    as rcl publishes them, so those of the last seconds arrive too)."""

    def __init__(self, client) -> None:
        from rcl_interfaces.msg import Log
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.node_name = client.node_name
        self.configured = self.ready = False
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        client.node.create_subscription(Log, "/rosout", self.on_log, qos)

    def on_log(self, msg) -> None:
        if msg.name.split(".")[-1] != self.node_name:
            return
        self.configured |= msg.msg.startswith("configured:")
        self.ready |= msg.msg.startswith("ready:")


def wait_until_ready(client, reports: NodeReports, ready_by: float) -> None:
    """Wait (until ``ready_by``) for the node's ``ready`` report when its ``configured``
    report was heard; a client that joined later goes by ``active`` alone."""
    if reports.configured and not reports.ready:
        print("demo: the node is active; waiting for its planning processes to be warm ...",
              flush=True)
        client.spin_until(lambda: reports.ready, max(0.0, ready_by - time.monotonic()))


def wait_until_active(client, ready_by: float) -> str:
    """"" once the node's lifecycle state is ``active``, else why not (by ``ready_by``)."""
    state = "unknown"
    while time.monotonic() < ready_by:
        try:
            state = client.lifecycle_state(timeout_s=max(0.1, min(10.0, ready_by - time.monotonic())))
        except TimeoutError:
            state = "no answer from get_state"
        if state == "active":
            return ""
        client.spin_for(POLL_S)
    return f"the planning node is not active (its state: {state})"


def plan_limit(client, wanted_s: float | None) -> float:
    """The plan's limit in seconds: ``wanted_s`` set as the node's planning_timeout (when
    given), else the node's own (0: none)."""
    if wanted_s is not None:
        (result,) = client.set_parameters({"planning_timeout": float(wanted_s)})
        if not result.successful:
            raise ValueError(f"planning_timeout {wanted_s:g} refused by the node: {result.reason}")
        return float(wanted_s)
    return float(client.get_parameters(["planning_timeout"])["planning_timeout"])


def _fail(message: str) -> int:
    print(f"qlattice_planner_demo: {message}", file=sys.stderr)
    return 1


def run(args) -> int:
    from .client import PlannerClient, cell_center
    from .conversions import map_to_occupancy_grid, occupied_to_map

    occupied = np.zeros((args.height, args.width), dtype=bool)
    for x, y in args.obstacle:
        if not (0 <= x < args.width and 0 <= y < args.height):
            print(f"qlattice_planner_demo: obstacle ({x}, {y}) is outside the map", file=sys.stderr)
            return 2
        occupied[y, x] = True
    origin = (0.0, 0.0)
    map_data = occupied_to_map(occupied, args.resolution, origin, args.frame)
    (sx, sy), (gx, gy) = args.start, args.goal
    start_xy = cell_center(sx, sy, args.resolution, origin)
    goal_xy = cell_center(gx, gy, args.resolution, origin)

    client = PlannerClient(args.namespace, client_name="qlattice_planner_demo")
    reports = NodeReports(client)
    ready_by = time.monotonic() + args.ready_timeout
    try:
        print(f"demo: waiting for the planning node to be up and active (up to "
              f"{args.ready_timeout:g} s) ...", flush=True)
        if not client.wait_for_node(args.ready_timeout):
            return _fail(f"the planning node did not appear within {args.ready_timeout:g} s")
        why = wait_until_active(client, ready_by)
        if why:
            return _fail(f"{why} after {args.ready_timeout:g} s")
        wait_until_ready(client, reports, ready_by)
        limit_s = plan_limit(client, args.timeout)
        print(f"demo: map {args.width}x{args.height} cells at {args.resolution:g} m, "
              f"{len(args.obstacle)} obstacles; start cell {args.start}, goal cell {args.goal}; "
              f"plan limit {limit_s:g} s", flush=True)
        if not client.send_map(map_to_occupancy_grid(map_data),
                               timeout_s=max(1.0, ready_by - time.monotonic())):
            return _fail("the node did not acknowledge the map")
        client.send_start(start_xy[0], start_xy[1], frame_id=args.frame)
        status, path = plan_when_ready(
            lambda timeout_s: client.request(goal_xy[0], goal_xy[1], frame_id=args.frame,
                                             timeout_s=timeout_s),
            ready_by, (limit_s or args.ready_timeout) + ANSWER_MARGIN_S,
            say=lambda line: print(line, flush=True), pause=client.spin_for)
        client.spin_for(0.2)  # the markers of the plan
        markers = client.markers[-1].msg if client.markers else None
    finally:
        client.close()
    print(format_status(status))
    if path is not None:
        print(format_path(path))
    plot_demo(demo_scene(occupied, args.resolution, origin, path, status, markers, start_xy,
                         goal_xy), args.out)
    print(f"demo: picture written to {args.out}")
    return 0 if status.get("error_code") == "NONE" and path is not None else 1


def main(argv: list[str] | None = None) -> int:
    import rclpy
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(rclpy.utilities.remove_ros_args(["prog", *argv])[1:])
    try:
        return run(args)
    except KeyboardInterrupt:
        return 130
    except (TimeoutError, ValueError) as exc:
        return _fail(str(exc))


if __name__ == "__main__":
    raise SystemExit(main())
