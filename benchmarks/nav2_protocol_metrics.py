"""Nav2's global costmap and the metrics of Nav2's planner benchmark (``metrics.py``,
``process_data.py``), and the two planners it compares, for ``bench_nav2_protocol`` and its
tasks (``nav2_protocol_tasks``): numpy and scipy only besides ``qlattice_planner``.
"""

from __future__ import annotations

import math

import numpy as np

#: nav2_bringup/params/nav2_params.yaml, global_costmap
ROBOT_RADIUS, INFLATION_RADIUS, COST_SCALING = 0.22, 0.7, 3.0
LETHAL, INSCRIBED = 254, 253
#: metrics.py
MAX_COST, SIDE_BUFFER, MIN_DISTANCE, SEED = 210, 100, 3.0, 33
LOOP_RADIUS_M, LOOP_GAP_M = 0.15, 1.0


# ------------------------------------------------------------------ Nav2's costmap

def nav2_costmap(map_data) -> np.ndarray:
    """Raw costs 0..255 of Nav2's global costmap (static + inflation layer) of a map."""
    from scipy.ndimage import distance_transform_edt
    occ = np.asarray(map_data.occupancy)
    lethal = occ >= 65           # map_server's occupied_thresh 0.65 (trinary: 100)
    unknown = occ < 0
    dist_cells = distance_transform_edt(~lethal)
    d = dist_cells * map_data.resolution_m
    cost = np.zeros(occ.shape, dtype=np.int32)
    cells = math.ceil(INFLATION_RADIUS / map_data.resolution_m - 1e-9)
    near = (dist_cells <= cells) & ~lethal
    inflated = np.floor((INSCRIBED - 1) * np.exp(-COST_SCALING * (d - ROBOT_RADIUS)))
    cost[near] = inflated[near].astype(np.int32)
    cost[near & (d <= ROBOT_RADIUS)] = INSCRIBED
    cost[lethal] = LETHAL
    cost[unknown & ~lethal] = 255
    return cost


def occupancy_grid_values(cost: np.ndarray) -> np.ndarray:
    """The OccupancyGrid values Nav2 publishes for raw costs (Costmap2DPublisher)."""
    table = np.zeros(256, dtype=np.int16)
    table[1:253] = 1 + (97 * (np.arange(1, 253) - 1)) // 251
    table[253], table[254], table[255] = 99, 100, -1
    return table[cost].astype(np.int8)


def costmap_map(map_data, cost: np.ndarray):
    """The costmap as the map a planner receives (global_costmap/costmap)."""
    from dataclasses import replace
    return replace(map_data, occupancy=occupancy_grid_values(cost))


# ------------------------------------------------------------------ metrics of a path

def path_costs(path, cost: np.ndarray, map_data) -> tuple[float, float]:
    """process_data.py: the raw cost under every pose, averaged and the maximum."""
    res = map_data.resolution_m
    ox, oy = map_data.origin_xy_m
    vals = []
    for x, y, *_ in path:
        r, c = math.floor((y - oy) / res), math.floor((x - ox) / res)
        if 0 <= r < cost.shape[0] and 0 <= c < cost.shape[1]:
            vals.append(int(cost[r, c]))
    return (sum(vals) / len(vals), float(max(vals))) if vals else (math.nan, math.nan)


def loops(path) -> int:
    """Revisits: a pose within LOOP_RADIUS_M of an earlier one the path left more than
    LOOP_GAP_M (of travel) before."""
    pts = np.asarray([p[:2] for p in path], dtype=float)
    if len(pts) < 3:
        return 0
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    count = 0
    for j in range(len(pts)):
        earlier = s < s[j] - LOOP_GAP_M
        if earlier.any() and np.min(np.hypot(*(pts[earlier] - pts[j]).T)) < LOOP_RADIUS_M:
            count += 1
    return count


def record(result, cost, map_data) -> dict:
    avg, mx = path_costs(result.path, cost, map_data) if result.reached else (math.nan, math.nan)
    acc = result.accounting
    gate = sum(r.accounting.oracle_calls for s in result.segments for r in s.runs
               if r.accounting.fidelity == "gate-level")
    return {"reached": bool(result.reached), "status": result.status_name,
            "length_m": result.length_m, "time_s": result.planning_time_s,
            "cost_to_go_s": result.times.cost_to_go_s, "avg_cost": avg, "max_cost": mx,
            "loops": loops(result.path) if result.reached else 0,
            "segments": len(result.segments), "oracle_calls": acc.oracle_calls,
            "gate_level_oracle_calls": gate,
            "raw_length_m": (result.smoothing.length_before_m if result.smoothing
                             else result.length_m),
            "expansions": result.expansions, "message": result.message[:200],
            "path": tuple(tuple(round(v, 3) for v in p) for p in result.path)}


def planners():
    from qlattice_planner.mapplan import plan_on_map
    from qlattice_planner.mapplan.astar import plan_astar_on_map
    return {"grover": plan_on_map, "astar": plan_astar_on_map}


def setup(map_data, is_costmap: bool):
    """The lattice grid and plan options of the defaults (config/planner.yaml)."""
    from qlattice_planner.cli.map_plan import default_grid, default_options
    grid, notes = default_grid(map_data, map_type="costmap" if is_costmap else "auto")
    return grid, default_options(), notes
