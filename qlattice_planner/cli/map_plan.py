"""``qlattice-plan plan --map`` and ``astar --map``: whole-map plans from the command line.

``plan --map`` plans with the Grover segments, ``astar --map`` with the classical
lattice A* on the same lattice; both print the same JSON shape (``planner``
names which ran).

Start and goal are ``X,Y[,YAW]``: metres and radians in the map
frame for map_server yaml maps (a negative value may follow the flag directly:
``--start -3.5,2.1``), and Moving AI cells (column, row with row 0 at
the top, as in ``.scen`` files; a yaw in radians, 0 = +x, counter-clockwise
with the map's y axis pointing up) for ``.map`` files. Progress goes to stderr
when it is a terminal (tqdm), never into ``--json`` output.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..mapplan import (
    MapPlanError,
    MapPlanOptions,
    MapPlanResult,
    Pose2D,
    options_from_parameters,
    plan_on_map,
)
from ..maps import (
    MapError,
    MovingObstacleError,
    lattice_grid,
    load_map_yaml,
    load_movingai_map,
    parse_moving_obstacles,
)
from ..maps.lattice_builder import LatticeGrid
from ..maps.model import MapData
from ..params import config_dir, default
from ..planning import PlannerConfig
from ..results import ErrorCode
from ..scenario import load_primitive_file
from .args import check_written, footprint_polygon, param_option, plot_file, pose_values, positive_float
from .config import parameter_values
from .output import UsageError, print_json, simulated_text

if TYPE_CHECKING:
    from tqdm import tqdm


def add_map_plan_args(p: argparse.ArgumentParser) -> None:
    """Options of ``plan --map`` (defaults from config/planner.yaml)."""
    g = p.add_argument_group("whole-map planning (--map)")
    g.add_argument("--map", type=Path, default=None,
                   help="map_server yaml or Moving AI .map file: plan across the whole map")
    g.add_argument("--start", type=pose_values, help="X,Y[,YAW] (metres / Moving AI cells)")
    g.add_argument("--goal", type=pose_values, help="X,Y[,YAW] (metres / Moving AI cells)")
    g.add_argument("--primitives", type=Path, default=None,
                   help=f"primitive file (default {default('primitives_file')})")
    g.add_argument("--lattice-resolution", type=positive_float, default=None,
                   help="lattice cell size in metres (default lattice_resolution, at least "
                        "the map resolution)")
    param_option(g, "--robot-radius", "robot_radius")
    g.add_argument("--footprint", type=footprint_polygon, default=(),
                   help='robot polygon "[[x, y], ...]" (m, robot frame; Nav2\'s footprint): '
                        'checked instead of the robot_radius disc (the grid is not inflated)')
    param_option(g, "--map-type", "map_type")
    param_option(g, "--occupied-threshold", "occupied_threshold")
    param_option(g, "--allow-unknown", "allow_unknown")
    param_option(g, "--goal-tolerance", "goal_tolerance")
    param_option(g, "--goal-yaw-tolerance", "goal_yaw_tolerance")
    param_option(g, "--depth", "depth", help="primitive steps of each Grover segment")
    param_option(g, "--max-segments", "max_segments")
    param_option(g, "--cost-weight", "cost_weight")
    g.add_argument("--no-smooth", action="store_true",
                   help="keep the primitives' own poses (smooth_path: false)")
    param_option(g, "--resolution-policy", "resolution_policy")
    g.add_argument("--no-lattice-fallback", action="store_true",
                   help="fail instead of switching to the exact lattice cost-to-go")
    g.add_argument("--moving-obstacles", type=Path, default=None, metavar="FILE.yaml",
                   help="moving obstacles in metres (boxes or discs with position, velocity, "
                        "size and start time, or a predicted path each): the search is "
                        "spatiotemporal")
    param_option(g, "--step-duration", "step_duration",
                 help="seconds of every primitive step, waits included")
    g.add_argument("--plot", type=plot_file, default=None,
                   help="write a picture of the plan (.png, .svg, .pdf); with moving "
                        "obstacles the space-time figure")


def _load(path: Path):
    if path.suffix.lower() == ".map":
        return load_movingai_map(path), True
    return load_map_yaml(path), False


def _to_pose(values: tuple[float, ...], movingai: bool, height: int) -> Pose2D:
    yaw = values[2] if len(values) == 3 else None
    if movingai:
        x, y = values[0], values[1]
        if x != int(x) or y != int(y):
            raise MapPlanError(ErrorCode.INVALID_PARAMETER, f"Moving AI cells must be integers, got "
                               f"{values[0]:g},{values[1]:g}")
        return Pose2D(int(x) + 0.5, (height - 1 - int(y)) + 0.5, yaw)
    return Pose2D(values[0], values[1], yaw)


class _Progress:
    """tqdm bar of the distance left (cost-to-go), on stderr, only on a terminal."""

    def __init__(self, enabled: bool) -> None:
        self.bar: tqdm | None = None
        self.enabled = enabled

    def __call__(self, info) -> None:
        if not self.enabled:
            return
        bar = self.bar
        if bar is None:
            from tqdm import tqdm
            bar = self.bar = tqdm(total=round(info.cost_to_go_start_m, 2), unit="m",
                                  file=sys.stderr, desc="plan", leave=False, dynamic_ncols=True)
        done = round(max(0.0, info.cost_to_go_start_m - info.distance_left_m), 2)
        bar.n = min(done, bar.total)
        bar.set_postfix_str(f"segments {info.segments_done}, "
                            f"{info.distance_left_m:.2f} m left")
        bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def default_grid(map_data: MapData, **overrides) -> tuple[LatticeGrid, list[str]]:
    """The lattice grid of a map with the defaults of config/planner.yaml (``overrides``:
    lattice_resolution, occupied_threshold, allow_unknown, robot_radius, map_type) and
    the note on how the map was read."""
    v = {k: default(k) for k in ("lattice_resolution", "occupied_threshold", "allow_unknown",
                                 "robot_radius", "map_type")}
    v.update({k: val for k, val in overrides.items() if val is not None})
    res = float(v["lattice_resolution"])   # a given resolution finer than the map's is refused
    if overrides.get("lattice_resolution") is None:
        res = max(res, map_data.resolution_m)
    grid, note = lattice_grid(map_data, res, v["occupied_threshold"], v["allow_unknown"],
                              v["robot_radius"], v["map_type"])
    return grid, [note] if note else []


def default_options(**overrides) -> MapPlanOptions:
    """MapPlanOptions of the defaults of config/planner.yaml (primitives, planner config,
    planning_timeout included); ``overrides`` replace fields."""
    prims = load_primitive_file(config_dir() / default("primitives_file"))
    timeout = float(default("planning_timeout")) or None
    options = MapPlanOptions(prims, config=PlannerConfig(), timeout_s=timeout)
    return replace(options, **overrides) if overrides else options


def _request(args: argparse.Namespace):
    """The map, its lattice grid, start, goal and plan options of ``plan --map`` /
    ``astar --map``, and the notes on how the map was read."""
    if args.start is None or args.goal is None:
        raise UsageError(f"{args.command} --map needs --start and --goal")
    if args.scenario is not None:
        raise UsageError(f"{args.command} --map takes no scenario file")
    try:
        map_data, movingai = _load(args.map)
        prim_path = args.primitives or (config_dir() / default("primitives_file"))
        prims = load_primitive_file(prim_path)
        grid, notes = default_grid(map_data, lattice_resolution=args.lattice_resolution,
                                   occupied_threshold=args.occupied_threshold,
                                   allow_unknown=args.allow_unknown,
                                   robot_radius=0.0 if args.footprint else args.robot_radius,
                                   map_type=args.map_type)
        start = _to_pose(args.start, movingai, map_data.height)
        goal = _to_pose(args.goal, movingai, map_data.height)
        timeout = args.planning_timeout or None   # --timeout (planning_timeout), 0: none
        options = options_from_parameters(parameter_values(args), prims, timeout_s=timeout,
                                          moving_obstacles=_moving(args.moving_obstacles))
        if args.footprint:
            options = replace(options, footprint_m=args.footprint, robot_radius_m=0.0)
    except MovingObstacleError as exc:
        raise UsageError(str(exc)) from None
    except MapError as exc:
        raise UsageError(str(exc)) from None
    except MapPlanError as exc:
        raise UsageError(f"{exc.code}: {exc.message}") from None
    return map_data, grid, start, goal, options, notes


def _moving(path: Path | None) -> tuple:
    """The obstacles of a ``--moving-obstacles`` file (one-line errors naming the key)."""
    if path is None:
        return ()
    import yaml
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise MovingObstacleError(f"--moving-obstacles {path}: cannot be read: "
                                  f"{str(exc).splitlines()[0]}") from None
    return parse_moving_obstacles(data, str(path))


def cmd_plan_map(args: argparse.Namespace) -> int:
    """Run ``plan --map`` (Grover segments) or ``astar --map`` (lattice A*)."""
    map_data, grid, start, goal, options, notes = _request(args)
    bar = _Progress(sys.stderr.isatty() and not args.json and args.command == "plan")
    try:
        if args.command == "astar":
            from ..mapplan.astar import plan_astar_on_map
            result = plan_astar_on_map(grid, start, goal, options)
        else:
            result = plan_on_map(grid, start, goal, options, progress=bar)
    except MapPlanError as exc:
        raise UsageError(f"{exc.code}: {exc.message}") from None
    finally:
        bar.close()
    if notes:
        result = replace(result, warnings=tuple(notes) + result.warnings)
    if args.plot is not None and options.moving_obstacles:
        from .map_spacetime import plot_map_spacetime
        plot_map_spacetime(grid, result, options, args.plot,
                           f"{args.map.name}: {result.planner.value} {result.status_name} among "
                           f"{len(options.moving_obstacles)} moving obstacles")
        check_written(args.plot)
    elif args.plot is not None:
        from ..plots.map_plan import plot_map_plan
        plot_map_plan(map_data, grid, result, args.plot, start=(start.x_m, start.y_m),
                      goal=(goal.x_m, goal.y_m),
                      title=f"{args.map.name}: {result.planner.value} {result.status_name}, "
                            f"{len(result.segments)} segments, {result.length_m:.2f} m")
        check_written(args.plot)
    if args.json:
        print_json(result.to_dict())
    else:
        _print_plan(result)
        if args.plot is not None:
            print(f"plot written to {args.plot}")
    return 0 if result.reached else 1


def _print_plan(result: MapPlanResult) -> None:
    acc, t = result.accounting, result.times
    widths = [s.accounting.circuit_qubits for s in result.segments]
    print(f"{result.status_name}: {result.message}")
    if result.expansions is not None:
        print(f"  lattice A* (classical): path {result.length_m:.2f} m ({len(result.path)} "
              f"poses), cost {result.cost:.2f} cells, {result.expansions} expansions, "
              f"lattice {result.lattice_resolution_m:g} m")
        print(f"  time {t.total_s:.3f} s (cost-to-go heuristic {t.cost_to_go_s:.3f} s)")
        _print_timing(result)
        for w in result.warnings:
            print(f"  warning: {w}")
        return
    print(f"  {len(result.segments)} segments, path {result.length_m:.2f} m "
          f"({len(result.path)} poses), backend {result.backend}, policy {result.policy}, "
          f"depth {result.depth}, lattice {result.lattice_resolution_m:g} m")
    print(f"  circuit qubits per segment: max {max(widths, default=0)}, median "
          f"{statistics.median(widths) if widths else 0}; {simulated_text(acc)}; "
          f"ran {acc.backend or '-'}, fidelity {acc.fidelity or '-'}")
    print(f"  {acc.attempts} Grover runs, {acc.oracle_calls} oracle calls, {acc.shots} shots")
    print(f"  time {t.total_s:.3f} s: classical {t.classical_s:.3f} s (cost-to-go "
          f"{t.cost_to_go_s:.3f} s), simulation {t.simulation_s:.3f} s")
    if result.final_position_error_m is not None:
        yaw = ("" if result.final_yaw_error_rad is None else
               f", heading {math.degrees(result.final_yaw_error_rad):.1f} deg off")
        print(f"  final pose {result.final_position_error_m:.3f} m from the goal{yaw}")
    _print_timing(result)
    for w in result.warnings:
        print(f"  warning: {w}")


def _print_timing(result: MapPlanResult) -> None:
    if result.moving_obstacles:
        waits = result.path_steps - sum(len([c for c in seg.codes if c]) for seg in result.segments) \
            if result.segments else None
        print(f"  among {result.moving_obstacles} moving obstacles: {result.path_steps} steps of "
              f"{result.step_duration_s:g} s, arrives at {result.path_steps * result.step_duration_s:g} s"
              + (f" ({waits} waits)" if waits is not None else ""))
