"""A path smoother like Nav2's (the Smac planners' and nav2_smoother's SimpleSmoother).

The path is cut into pieces at cusps (the direction of travel reverses) and at
turns in place (poses at one position), as Nav2's
``findDirectionalPathSegments`` does (and here on both poses of a turn), so a
turn in place stays a turn in place and the first and last pose of every piece
stay where the planner put them.
Each piece of more than :data:`MIN_POSES` poses is smoothed by Nav2's
iteration: every inner point moves by ``w_data * (original - point) +
w_smooth * (previous + next - 2 * point)`` until the total change is below
``tolerance`` or ``max_iterations``; then twice more from the result
(Nav2's refinement). The yaw of every pose becomes the direction to the next
one (the last pose of a piece keeps its yaw), as Nav2's
``updateApproximatePathOrientations``.

**Never into an obstacle.** After every iteration each moved point, and every
:data:`CHECK_EVERY` iterations (and at the end) the straight segments between
the points, sampled every quarter of a lattice cell, must lie in free lattice
cells (the inflated grid the planner searched); at the first that does not, the
piece returns to the last iterate whose whole polyline passed (Nav2 returns the
last path before the infeasibility too). The grid is
conservative (a lattice cell is occupied when any map cell in it is within
the robot radius of an obstacle), and the tests check the smoothed paths with
an independent collision checker on the map itself.

**A footprint polygon** (``clearance_m`` > 0: its circumscribed radius; the grid is
then not inflated, the planners' primitives sweep the polygon's cells): the checked
points must keep more than ``clearance_m`` from every occupied cell (the grid
dilated by that radius plus one and a half cell diagonals: the cell a point lies in, and
the half cell beyond the polygon that Nav2's outline check reads), so a smoothed pose's
footprint is free at any yaw. A piece in a passage only the polygon fits through does not pass
itself and keeps the planner's poses, which the planner checked with the footprint.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..maps.lattice_builder import LatticeGrid, inflate_mask
from ..maps.swept import OUTLINE_MARGIN_CELLS

#: Nav2's SmootherParams defaults (nav2_smac_planner): w_smooth, w_data, tolerance,
#: max_iterations, refinement passes.
W_SMOOTH = 0.3
W_DATA = 0.2
TOLERANCE = 1e-10
MAX_ITERATIONS = 1000
REFINEMENTS = 2
#: Pieces with at most this many poses are left as they are (Nav2: 10).
MIN_POSES = 10
#: Samples per lattice cell along a checked segment.
SAMPLES_PER_CELL = 4
#: Iterations between two checks of the whole polyline (every iteration checks the points).
CHECK_EVERY = 8


@dataclass(frozen=True)
class SmoothingReport:
    """What the smoother did: pieces smoothed, iterations, lengths before and after,
    and whether a piece stopped early at an obstacle."""

    pieces: int
    smoothed_pieces: int
    iterations: int
    stopped_at_obstacle: int
    length_before_m: float
    length_after_m: float
    #: the request's stop token ended the smoothing early (a cancel or the deadline): the
    #: pieces not smoothed yet keep the planner's poses, the one under way its last checked
    #: iterate
    interrupted: bool = False


def _length(xy: np.ndarray) -> float:
    return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0


def pieces(poses: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) pose indices of the pieces between cusps and turns in place; a turn
    in place (poses i and i + 1 at one position) ends a piece at i and starts the next
    at i + 1, so both of its poses stay where they are."""
    cuts = {0, len(poses) - 1}
    for i in range(len(poses) - 1):
        ab = poses[i + 1, :2] - poses[i, :2]
        turn = abs(math.remainder(poses[i + 1, 2] - poses[i, 2], 2 * math.pi))
        if np.all(np.abs(ab) < 1e-4) and turn > 1e-4:
            cuts.update((i, i + 1))
        elif i >= 1 and float((poses[i, :2] - poses[i - 1, :2]) @ ab) < 0.0:
            cuts.add(i)   # a cusp: the direction of travel reverses at i
    order = sorted(cuts)
    return [(a, b) for a, b in zip(order, order[1:]) if b > a]


class _FreeCheck:
    """Whether points and segments lie in free cells of the lattice grid."""

    def __init__(self, grid: LatticeGrid, clearance_m: float = 0.0) -> None:
        occupied = grid.occupied
        if clearance_m > 0:
            # a point anywhere in a free cell is more than clearance_m from every point of
            # an occupied cell (centres more than clearance + one cell diagonal apart), and
            # from the cells Nav2's outline check reads half a cell beyond the polygon
            occupied = inflate_mask(occupied, clearance_m / grid.lattice_resolution_m
                                    + math.sqrt(2.0) * (1.0 + OUTLINE_MARGIN_CELLS))
        self.free = ~occupied
        self.ox, self.oy = grid.origin_xy_m
        self.res = grid.lattice_resolution_m

    def points_free(self, xy: np.ndarray) -> bool:
        ix = np.floor((xy[:, 0] - self.ox) / self.res).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.oy) / self.res).astype(np.int64)
        h, w = self.free.shape
        inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        return bool(inside.all() and self.free[iy, ix].all())

    def path_free(self, xy: np.ndarray) -> bool:
        seg = np.diff(xy, axis=0)
        n = max(1, int(math.ceil(float(np.hypot(*seg.T).max(initial=0.0)) / self.res
                                 * SAMPLES_PER_CELL)))
        t = np.arange(n + 1)[None, :, None] / n
        samples = xy[:-1, None, :] + t * seg[:, None, :]
        return self.points_free(samples.reshape(-1, 2))


def _smooth_piece(xy: np.ndarray, check: _FreeCheck,
                  should_stop: Callable[[], bool] | None = None
                  ) -> tuple[np.ndarray, int, bool, bool]:
    """Nav2's iteration on one piece (first and last point fixed), with refinement;
    returns the points, the iterations run, whether an obstacle stopped it and whether
    ``should_stop`` did (polled every :data:`CHECK_EVERY` iterations)."""
    iterations = 0
    for _ in range(1 + REFINEMENTS):
        original = xy.copy()
        new = xy.copy()
        last = xy.copy()       # the last iterate whose whole polyline passed
        change = TOLERANCE
        its = 0
        while change >= TOLERANCE and its < MAX_ITERATIONS:
            its += 1
            inner = new[1:-1]
            step = (W_DATA * (original[1:-1] - inner)
                    + W_SMOOTH * (new[2:] + new[:-2] - 2.0 * inner))
            new[1:-1] = inner + step
            change = float(np.abs(step).sum())
            done = change < TOLERANCE or its == MAX_ITERATIONS
            if not check.points_free(new[1:-1]) or \
                    ((its % CHECK_EVERY == 0 or done) and not check.path_free(new)):
                return last, iterations + its, True, False
            if its % CHECK_EVERY == 0 or done:
                last = new.copy()
                if should_stop is not None and should_stop():
                    return last, iterations + its, False, True
        iterations += its
        xy = last
    return xy, iterations, False, False


def _orient(piece: np.ndarray) -> None:
    """Yaw of every pose but the last: the direction to the next pose (in place)."""
    d = np.diff(piece[:, :2], axis=0)
    moving = np.hypot(d[:, 0], d[:, 1]) >= 1e-4
    yaw = np.arctan2(d[:, 1], d[:, 0])
    reverse = abs(math.remainder(float(yaw[0]) - float(piece[0, 2]), 2 * math.pi)) > math.pi / 2
    if reverse:
        yaw = yaw + math.pi
    idx = np.flatnonzero(moving)
    piece[idx, 2] = np.remainder(yaw[idx] + math.pi, 2 * math.pi) - math.pi


def _tuples(arr: np.ndarray) -> list[tuple[float, float, float]]:
    return [(float(p[0]), float(p[1]), float(p[2])) for p in arr]


def smooth_path(poses: ArrayLike, grid: LatticeGrid, keep_yaws: bool = True,
                should_stop: Callable[[], bool] | None = None, clearance_m: float = 0.0
                ) -> tuple[list[tuple[float, float, float]], SmoothingReport]:
    """The smoothed path (module docstring) and what was done.

    ``keep_yaws``: the first pose of the path keeps its yaw (the start pose's)
    and the last keeps the goal configuration's, as on heading lattices.
    ``should_stop`` (a request's cancel or deadline) is polled before every piece and
    every :data:`CHECK_EVERY` iterations; when it answers true the smoothing ends there
    (``SmoothingReport.interrupted``), every pose still checked free.
    """
    arr = np.asarray(poses, dtype=np.float64).reshape(-1, 3).copy()
    before = _length(arr[:, :2])
    if len(arr) < 3:
        return _tuples(arr), SmoothingReport(1, 0, 0, 0, before, before)
    check = _FreeCheck(grid, clearance_m)
    first_yaw, last_yaw = float(arr[0, 2]), float(arr[-1, 2])
    parts = pieces(arr)
    smoothed = stopped = iterations = 0
    interrupted = False
    for a, b in parts:
        if b - a <= MIN_POSES:
            continue
        if should_stop is not None and should_stop():
            interrupted = True
            break
        piece = arr[a:b + 1]
        if not check.path_free(piece[:, :2]):  # never move a piece that does not pass itself
            continue
        xy, its, hit, interrupted = _smooth_piece(piece[:, :2].copy(), check, should_stop)
        piece[:, :2] = xy
        _orient(piece)
        smoothed += 1
        stopped += hit
        iterations += its
        if interrupted:
            break
    if keep_yaws:
        arr[0, 2], arr[-1, 2] = first_yaw, last_yaw
    return _tuples(arr), SmoothingReport(len(parts), smoothed, iterations, stopped, before,
                                         _length(arr[:, :2]), interrupted)
