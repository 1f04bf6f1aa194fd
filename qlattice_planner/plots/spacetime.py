"""The space-time figure of a timed trajectory among moving obstacles (colour for time).

Top: the whole plan in one picture: static obstacles grey, the cells a moving obstacle
occupies during step k in the colour of k (later steps drawn over earlier ones, translucent),
the vehicle's configuration at each step boundary as a dot in the colour of its time with
the step written beside it, joined by its path. Below: one small panel per step k showing
what is occupied during that step (obstacles) and what the vehicle occupies (its cell at
boundary k and the cells its primitive sweeps; a wait is its own cell), so a meeting would be
visible as an overlap. Drawn from plain arrays, in lattice cells or metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .common import plt, save_figure

#: Panels per row of the per-step strip.
PANELS_PER_ROW = 6


@dataclass(frozen=True)
class SpaceTime:
    """What the figure draws.

    Attributes
    ----------
    static : (h, w) bool
        Static obstacles.
    moving : (steps, h, w) bool
        Cells occupied by moving obstacles during each step.
    vehicle : sequence of (x, y)
        The vehicle's position (cell units: cell centres at i + 0.5) at boundaries 0..steps.
    vehicle_cells : sequence of sequence of (ix, iy)
        Cells the vehicle occupies during each step.
    step_duration_s, resolution_m, origin_xy_m : float
        The time and space scales.
    """

    static: np.ndarray
    moving: np.ndarray
    vehicle: Sequence[tuple[float, float]]
    vehicle_cells: Sequence[Sequence[tuple[int, int]]]
    step_duration_s: float = 1.0
    resolution_m: float = 1.0
    origin_xy_m: tuple[float, float] = (0.0, 0.0)
    goal_cells: Sequence[tuple[int, int]] = ()

    @property
    def num_steps(self) -> int:
        return int(self.moving.shape[0])


def _extent(st: SpaceTime) -> list[float]:
    h, w = st.static.shape
    ox, oy = st.origin_xy_m
    return [ox, ox + w * st.resolution_m, oy, oy + h * st.resolution_m]


def _rgba(mask: np.ndarray, colour, alpha: float) -> np.ndarray:
    out = np.zeros(mask.shape + (4,))
    out[mask] = (*colour[:3], alpha)
    return out


def _to_world(st: SpaceTime, xy: Sequence[tuple[float, float]]) -> np.ndarray:
    a = np.asarray(xy, dtype=float).reshape(-1, 2)
    return a * st.resolution_m + np.asarray(st.origin_xy_m)


def plot_spacetime(st: SpaceTime, path: str | Path, title: str = "") -> Path:
    """Write the figure (see the module docstring); the path written."""
    import matplotlib as mpl

    steps = st.num_steps
    cmap = mpl.colormaps["viridis"]
    colour = [cmap(k / max(1, steps)) for k in range(steps + 1)]  # by the time k * dt
    rows = 1 + -(-steps // PANELS_PER_ROW)
    cols = min(PANELS_PER_ROW, max(1, steps))
    h, w = st.static.shape
    aspect = h / max(1, w)
    fig = plt.figure(figsize=(2.2 * cols, 2.2 * cols * aspect * 0.6 + 2.1 * (rows - 1) + 0.8))
    grid = fig.add_gridspec(rows, cols, height_ratios=[2.5] + [1] * (rows - 1))
    top = fig.add_subplot(grid[0, :])
    ext = _extent(st)
    kw: dict[str, Any] = {"origin": "lower", "extent": ext, "interpolation": "nearest"}
    top.imshow(_rgba(st.static, (0.35, 0.35, 0.35), 1.0), **kw)
    for k in range(steps):
        top.imshow(_rgba(st.moving[k], colour[k], 0.45), **kw)
    if st.goal_cells:
        goal = _to_world(st, [(x + 0.5, y + 0.5) for x, y in st.goal_cells])
        top.scatter(goal[:, 0], goal[:, 1], marker="s", s=30, facecolors="none",
                    edgecolors="red", linewidths=0.8, label="goal")
    pts = _to_world(st, st.vehicle)
    top.plot(pts[:, 0], pts[:, 1], "-", color="black", lw=1.0, zorder=3)
    k = 0
    while k < len(pts):  # a wait: one dot, its first and last time
        last = k
        while last + 1 < len(pts) and np.allclose(pts[last + 1], pts[k]):
            last += 1
        x, y = pts[k]
        top.scatter([x], [y], s=60, color=colour[min(last, steps)], edgecolors="black", zorder=4)
        when = (f"{k * st.step_duration_s:g} s" if last == k else
                f"{k * st.step_duration_s:g}-{last * st.step_duration_s:g} s")
        top.annotate(when, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        k = last + 1
    norm = mpl.colors.Normalize(0, max(1, steps) * st.step_duration_s)
    bar = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=top, fraction=0.03)
    bar.set_label("time (s): obstacles during the step, vehicle at its start")
    top.set_title(title or f"space-time: {steps} steps of {st.step_duration_s:g} s")
    top.set_xlim(ext[0], ext[1])
    top.set_ylim(ext[2], ext[3])
    top.set_aspect("equal")
    for k in range(rows - 1):
        for j in range(cols):
            step = k * cols + j
            if step >= steps:
                break
            ax = fig.add_subplot(grid[1 + k, j])
            ax.imshow(_rgba(st.static, (0.35, 0.35, 0.35), 1.0), **kw)
            ax.imshow(_rgba(st.moving[step], colour[step], 0.8), **kw)
            mine = np.zeros_like(st.static)
            for cx, cy in st.vehicle_cells[step] if step < len(st.vehicle_cells) else ():
                if 0 <= cx < w and 0 <= cy < h:
                    mine[cy, cx] = True
            ax.imshow(_rgba(mine, (0.9, 0.1, 0.1), 0.75), **kw)
            ax.set_title(f"step {step}: {step * st.step_duration_s:g}-"
                         f"{(step + 1) * st.step_duration_s:g} s", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
    return save_figure(fig, path)
