"""The demo picture: the reference map, its lattice points, C_obs, the goal and the Path.

The picture is drawn from plain arrays (:class:`DemoScene`), not from ROS messages, so
that it needs no ROS installation; ``ros.demo_client`` converts the messages it received.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from .common import DPI, save_figure, subplots

#: Two poses closer than this (metres) are one place of the path (a turn in place).
SAME_PLACE_M = 1e-6


@dataclass(frozen=True, eq=False)
class DemoScene:
    """What the demo picture shows.

    Attributes
    ----------
    occupied : ndarray of bool, shape (height, width)
        The map's cells, row 0 at the bottom.
    resolution_m : float
        Cell side (the map's and the lattice's).
    origin_xy_m : (float, float)
        Lower-left corner of cell (0, 0).
    status : mapping
        The node's plan status (``error_code``, ``backend``, ``configurations``, ...).
    path_xy : ndarray of float, shape (n, 2)
        The Path's poses; empty when no path came back.
    arrival_s : tuple of float
        Arrival time of each pose, seconds after the Path's stamp.
    lattice_points, obstacles, goals : ndarray of float, shape (k, 2), or None
        Cell centres from the node's markers; None when the node sent none (the lattice
        points then come from the map, the goal cell from ``goal_xy``).
    start_xy, goal_xy : (float, float) or None
        The start and goal that the demo sent.
    """

    occupied: np.ndarray
    resolution_m: float
    origin_xy_m: tuple[float, float]
    status: Mapping[str, Any] = field(default_factory=dict)
    path_xy: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    arrival_s: tuple[float, ...] = ()
    lattice_points: np.ndarray | None = None
    obstacles: np.ndarray | None = None
    goals: np.ndarray | None = None
    start_xy: tuple[float, float] | None = None
    goal_xy: tuple[float, float] | None = None

    def cell_centre(self, x: float, y: float) -> tuple[float, float]:
        """Centre of lattice cell (x, y) in metres."""
        ox, oy = self.origin_xy_m
        return ox + (x + 0.5) * self.resolution_m, oy + (y + 0.5) * self.resolution_m

    def all_cell_centres(self) -> np.ndarray:
        """Centre of every cell of the map, shape (height * width, 2)."""
        h, w = self.occupied.shape
        ys, xs = np.mgrid[0:h, 0:w]
        ox, oy = self.origin_xy_m
        return np.c_[ox + (xs.ravel() + 0.5) * self.resolution_m,
                     oy + (ys.ravel() + 0.5) * self.resolution_m]


def demo_title(status: Mapping[str, Any]) -> str:
    """The picture's title: the backend and the outcome ("path found" and the run's
    figures, else the error code)."""
    backend = status.get("backend", "?")
    code = status.get("error_code", "?")
    if code != "NONE":
        return f"{backend}: no path ({code})"
    return (f"{backend}: path found\n"
            f"{status.get('circuit_qubits')} circuit qubits ({status.get('fidelity')}), "
            f"{status.get('segments')} segment(s), "
            f"{status.get('planning_time_s', 0) * 1e3:.1f} ms")


def arrival_labels(path_xy: np.ndarray,
                   arrival_s: Sequence[float]) -> list[tuple[float, float, str]]:
    """One time label per place of the path: (x, y, text).

    Consecutive poses at the same place (a turn in place) share one label, ``"t s"``, or
    ``"t0-t1 s"`` when the turn takes time, so that no label is drawn over another.
    """
    labels: list[tuple[float, float, str]] = []
    first = 0
    for i in range(1, len(path_xy) + 1):
        if i < len(path_xy) and math.dist(path_xy[i], path_xy[first]) <= SAME_PLACE_M:
            continue
        t0, t1 = f"{arrival_s[first]:.2f}", f"{arrival_s[i - 1]:.2f}"
        text = f"{t0} s" if t0 == t1 else f"{t0}-{t1} s"
        labels.append((float(path_xy[first][0]), float(path_xy[first][1]), text))
        first = i
    return labels


def _draw_map(ax: Axes, scene: DemoScene) -> None:
    """The cells (dark: occupied), the cell grid and the lattice points."""
    h, w = scene.occupied.shape
    ox, oy = scene.origin_xy_m
    res = scene.resolution_m
    ax.imshow(np.where(scene.occupied, 0.15, 0.97), cmap="gray", vmin=0, vmax=1, origin="lower",
              extent=(ox, ox + w * res, oy, oy + h * res), interpolation="nearest")
    for i in range(w + 1):
        ax.axvline(ox + i * res, color="0.8", lw=0.6, zorder=1)
    for j in range(h + 1):
        ax.axhline(oy + j * res, color="0.8", lw=0.6, zorder=1)
    pts = scene.lattice_points if scene.lattice_points is not None else scene.all_cell_centres()
    ax.scatter(pts[:, 0], pts[:, 1], s=10, c="0.45", zorder=2, label="lattice points")


def _draw_cells(ax: Axes, scene: DemoScene) -> None:
    """C_obs as dark squares and the goal cells as red ones (one legend entry each)."""
    res = scene.resolution_m
    half = 0.5 * res
    for i, (x, y) in enumerate(scene.obstacles if scene.obstacles is not None else []):
        ax.add_patch(Rectangle((x - half, y - half), res, res, facecolor="0.1",
                               edgecolor="none", zorder=2.5, label="C_obs" if i == 0 else None))
    goals = scene.goals
    if goals is None and scene.goal_xy is not None:
        goals = np.array([scene.goal_xy])
    for i, (x, y) in enumerate(goals if goals is not None else []):
        ax.add_patch(Rectangle((x - half, y - half), res, res, facecolor="tab:red",
                               alpha=0.25, edgecolor="tab:red", lw=2, zorder=2.6,
                               label="goal cell" if i == 0 else None))


def _draw_plan(ax: Axes, scene: DemoScene) -> None:
    """The start, the primitives' configurations (dashed) and the Path with its times."""
    if scene.start_xy is not None:
        ax.scatter([scene.start_xy[0]], [scene.start_xy[1]], s=120, c="tab:green", zorder=5,
                   label="start")
    confs = scene.status.get("configurations") or []
    if len(confs) > 1:
        cxy = np.array([scene.cell_centre(c[0], c[1]) for c in confs])
        ax.plot(cxy[:, 0], cxy[:, 1], "--", color="tab:orange", lw=1.5, zorder=4,
                label="primitives")
    xy = scene.path_xy
    if not len(xy):
        return
    line = np.vstack([[scene.start_xy], xy]) if scene.start_xy is not None else xy
    ax.plot(line[:, 0], line[:, 1], "-", color="tab:blue", lw=2.5, zorder=4, label="Path")
    ax.scatter(xy[:, 0], xy[:, 1], s=36, c="tab:blue", zorder=5)
    for x, y, text in arrival_labels(xy, scene.arrival_s):
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(7, 4), fontsize=7,
                    color="tab:blue", zorder=6)


def plot_demo(scene: DemoScene, path: str | Path) -> Path:
    """PNG of the demo: map, lattice points, obstacles, goal, start and trajectory."""
    h, w = scene.occupied.shape
    res = scene.resolution_m
    fig, ax = subplots(figsize=(2.2 + 0.9 * w * res * 2, 1.4 + 0.9 * h * res * 2), dpi=DPI)
    _draw_map(ax, scene)
    _draw_cells(ax, scene)
    _draw_plan(ax, scene)
    ax.set_title(demo_title(scene.status), fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)
    return save_figure(fig, path)
