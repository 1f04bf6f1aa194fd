"""The whole-map plan figure: the map, C_obs, the cost-to-go, segment windows and paths."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from .common import save_figure, subplots

if TYPE_CHECKING:
    from ..mapplan import MapPlanResult
    from ..maps import LatticeGrid, MapData


def _draw_map(ax: Axes, map_data: MapData) -> None:
    """The map in grey: white free, black occupied, mid-grey unknown."""
    occ = np.asarray(map_data.occupancy, dtype=float)
    shade = np.where(occ < 0, 0.6, 1.0 - np.clip(occ, 0, 100) / 100.0)
    mx0, my0 = map_data.origin_xy_m
    extent = (mx0, mx0 + map_data.width * map_data.resolution_m,
              my0, my0 + map_data.height * map_data.resolution_m)
    ax.imshow(shade, origin="lower", cmap="gray", vmin=0, vmax=1, extent=extent,
              interpolation="nearest")


def _draw_lattice(fig: Figure, ax: Axes, grid: LatticeGrid, result: MapPlanResult) -> None:
    """C_obs of the lattice as a red tint, the cost-to-go (metres) as a colour map."""
    res = grid.lattice_resolution_m
    gx0, gy0 = grid.origin_xy_m
    extent = (gx0, gx0 + grid.width * res, gy0, gy0 + grid.height * res)
    cobs = np.ma.masked_where(~grid.occupied, np.ones(grid.occupied.shape))
    ax.imshow(cobs, origin="lower", cmap="Reds", vmin=0, vmax=1.5, alpha=0.35, extent=extent,
              interpolation="nearest")
    if result.cost_to_go is not None:
        h = np.asarray(result.cost_to_go, dtype=float)
        hm = np.ma.masked_invalid(np.where(np.isfinite(h), h * res, np.nan))
        im = ax.imshow(hm, origin="lower", cmap="viridis", alpha=0.35, extent=extent,
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, fraction=0.04, pad=0.02, label="cost-to-go (m)")


def _draw_segments(ax: Axes, grid: LatticeGrid, result: MapPlanResult) -> None:
    """Each segment's window as an orange box, its poses in its own colour; the whole
    path as dots (at most about 60)."""
    res = grid.lattice_resolution_m
    gx0, gy0 = grid.origin_xy_m
    colors = matplotlib.colormaps["tab10"](np.linspace(0, 1, 10))
    for seg in result.segments:
        ox, oy, w, hh = seg.window
        ax.add_patch(Rectangle((gx0 + ox * res, gy0 + oy * res), w * res, hh * res, fill=False,
                               lw=0.5, ec="orange", alpha=0.6))
        if seg.poses_m:
            pts = np.asarray(seg.poses_m)
            ax.plot(pts[:, 0], pts[:, 1], "-", lw=1.6, color=colors[seg.index % 10])
    if result.path:
        pts = np.asarray(result.path)
        ax.plot(pts[::max(1, len(pts) // 60), 0], pts[::max(1, len(pts) // 60), 1], ".",
                ms=2, color="k")


def plot_map_plan(map_data: MapData, grid: LatticeGrid, result: MapPlanResult,
                  path: str | Path, title: str = "", start: Sequence[float] | None = None,
                  goal: Sequence[float] | None = None) -> Path:
    """PNG of a :class:`~qlattice_planner.mapplan.MapPlanResult` on its map.

    Grey: the map (white free, black occupied, mid-grey unknown); red tint: C_obs
    of the lattice (inflated, downsampled); colour map: the cost-to-go in metres;
    orange boxes: each segment's window; one colour per segment: its poses.
    """
    fig, ax = subplots(figsize=(9, 9 * map_data.height / max(map_data.width, 1) + 0.6))
    _draw_map(ax, map_data)
    _draw_lattice(fig, ax, grid, result)
    _draw_segments(ax, grid, result)
    if start is not None:
        ax.plot(start[0], start[1], "o", color="lime", mec="k", ms=8, label="start")
    if goal is not None:
        ax.plot(goal[0], goal[1], "*", color="red", mec="k", ms=12, label="goal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{result.status_name}: {len(result.segments)} segments, "
                 f"{result.length_m:.2f} m")
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, path)
