"""``qlattice_planner_demo``: the reference scenario through a running planning node.

Publishes the 4x8 reference lattice as an OccupancyGrid (lattice resolution =
map resolution), the start (cell (0, 0)) and the goal (cell (1, 5)), waits for
the Path and the status, prints both and writes a picture of the map, the
lattice points, the obstacles and the trajectory (``--out``, default
``out/demo.png``; drawn by :mod:`qlattice_planner.plots.demo`). Exit status 0
when a path came back, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path as FsPath

import numpy as np

from ..plots.demo import DemoScene, plot_demo

CELL = "cell as X,Y (lattice cells)"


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
    p.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for the node (60)")
    return p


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
    try:
        print(f"demo: waiting for the planning node (up to {args.timeout:g} s) ...", flush=True)
        if not client.wait_for_node(args.timeout):
            print("qlattice_planner_demo: the planning node did not appear", file=sys.stderr)
            return 1
        print(f"demo: map {args.width}x{args.height} cells at {args.resolution:g} m, "
              f"{len(args.obstacle)} obstacles; start cell {args.start}, goal cell {args.goal}",
              flush=True)
        if not client.send_map(map_to_occupancy_grid(map_data), timeout_s=args.timeout):
            print("qlattice_planner_demo: the node did not acknowledge the map", file=sys.stderr)
            return 1
        client.send_start(start_xy[0], start_xy[1], frame_id=args.frame)
        status, path = client.request(goal_xy[0], goal_xy[1], frame_id=args.frame,
                                      timeout_s=args.timeout)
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
    except TimeoutError as exc:
        print(f"qlattice_planner_demo: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
