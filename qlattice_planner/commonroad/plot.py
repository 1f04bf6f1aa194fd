"""A time-sliced figure of a CommonRoad plan: per panel the lanelets, the obstacles at that
time step, the planned trajectory and the vehicle's rectangle at that time (matplotlib,
Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .planner import CommonRoadResult, primitives_for
from .problem import RoadProblem

#: Panels of the figure (evenly spread over the trajectory's time steps).
PANELS = 4


def _rect(ax, x: float, y: float, heading: float, length: float, width: float, **style) -> None:
    from matplotlib.patches import Polygon
    c, s = math.cos(heading), math.sin(heading)
    corners = [(x + a * length / 2 * c - b * width / 2 * s, y + a * length / 2 * s + b * width / 2 * c)
               for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    ax.add_patch(Polygon(corners, closed=True, **style))


def _obstacles(ax, problem: RoadProblem, step: int) -> None:
    from matplotlib.patches import Polygon as MplPolygon
    for obstacle in list(problem.scenario.static_obstacles) + \
            list(problem.scenario.dynamic_obstacles):
        occ = obstacle.occupancy_at_time(step)
        if occ is None:
            continue
        geom = occ.shape.shapely_object
        for part in getattr(geom, "geoms", [geom]):
            if hasattr(part, "exterior"):
                ax.add_patch(MplPolygon(np.asarray(part.exterior.coords), closed=True,
                                        facecolor="tab:red", alpha=0.6))


def plot_result(problem: RoadProblem, result: CommonRoadResult, path: str | Path) -> Path:
    """Write the figure; without a trajectory the scenario at its initial time step."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MplPolygon
    plane = result.plane if result.plane is not None else np.empty((0, 5))
    total = max(1, len(plane))
    picks = sorted({int(round(k)) for k in np.linspace(0, total - 1, PANELS)})
    fig, axes = plt.subplots(len(picks), 1, figsize=(10, 2.6 * len(picks)), squeeze=False)
    xy = plane[:, :2] if len(plane) else np.array([problem.start_xy])
    lo, hi = xy.min(axis=0) - 30, xy.max(axis=0) + 30
    for ax, k in zip(axes[:, 0], picks):
        step = problem.initial_step + k
        for lanelet in problem.scenario.lanelet_network.lanelets:
            ax.add_patch(MplPolygon(lanelet.polygon.vertices, closed=True, facecolor="0.9",
                                    edgecolor="0.6", lw=0.5))
        for goal in problem.goals:
            if goal.position is not None:
                for part in getattr(goal.position, "geoms", [goal.position]):
                    ax.add_patch(MplPolygon(np.asarray(part.exterior.coords), closed=True,
                                            facecolor="tab:green", alpha=0.3))
        _obstacles(ax, problem, step)
        if len(plane):
            ax.plot(plane[:, 0], plane[:, 1], color="tab:blue", lw=1)
            x, y, _, _, heading = plane[k]
            vehicle = primitives_for(problem.dt_s).vehicle
            _rect(ax, x, y, heading, vehicle.length_m, vehicle.width_m, facecolor="tab:blue",
                  alpha=0.8)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(f"t = {step * problem.dt_s:.1f} s (time step {step})", fontsize=9)
    fig.suptitle(f"{result.scenario} / {result.planning_problem_id}: {result.planner.value}, "
                 f"{result.status.value}", fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


__all__ = ["PANELS", "plot_result"]
