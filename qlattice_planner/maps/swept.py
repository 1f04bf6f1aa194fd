"""Swept cells of a polygon footprint: which lattice cells a robot covers along a primitive.

A footprint is a polygon in the robot frame (metres, x forward, y left; Nav2's
``footprint``). At a pose ``(x, y, yaw)`` in lattice cells (relative to a cell centre) it
covers every lattice cell whose closed square, grown by :data:`OUTLINE_MARGIN_CELLS` on
each side, overlaps the placed polygon (:func:`polygon_cells`: the square's centre lies
inside the polygon, or an edge of the polygon meets the grown square). The margin is
Nav2's: its footprint check (``FootprintCollisionChecker``, and this package's
``costmap.check_path``) reads the Bresenham cells between the cells of the polygon's
vertices, which lie up to half a map cell (per axis) beyond the polygon's edges; with a
map no coarser than the lattice every such cell lies in a covered lattice cell, as does
every map cell the polygon itself touches, and a lattice cell is occupied when any of its
map cells is (:mod:`.lattice_builder`, rule 3). So a pose the planners accept is one
Nav2's check accepts.

A primitive's swept cells (:func:`footprint_primitive`) are the union of the cells covered
at its start pose (the start class's heading), at each of its own poses and at poses
interpolated between them, so that no footprint point moves more than
:data:`SAMPLE_SPACING_CELLS` between two samples; plus the primitive's own centre cells.
The start cell is left out (as in every primitive: the start configuration's own cell is
checked by the planners). The disc case (``robot_radius``) is not handled here: it stays the
inflation of the grid, the primitives unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache

import numpy as np

from ..lattice import MotionPrimitive, PrimitiveSet
from .map_server import MapError

__all__ = ["OUTLINE_MARGIN_CELLS", "SAMPLE_SPACING_CELLS", "centre_blocked", "footprint_primitive",
           "footprint_primitives", "inscribed_radius_m", "placed_polygon", "polygon_cells",
           "polygons_cells"]

#: Largest motion (lattice cells) of any footprint point between two sampled poses.
SAMPLE_SPACING_CELLS = 0.25
#: Poses whose cells are found in one numpy pass (bounds the arrays: poses x cells x edges).
POSES_PER_BATCH = 16
#: Tolerance (cells) added to a square's half size: touching counts as overlapping.
OVERLAP_TOL = 1e-9
#: Cells (per axis) by which a cell's square is grown before the overlap test: Nav2's
#: outline cells reach half a map cell beyond the polygon (module docstring).
OUTLINE_MARGIN_CELLS = 0.5

Polygon = tuple[tuple[float, float], ...]


def check_polygon(points_m: Sequence[Sequence[float]]) -> Polygon:
    """The footprint as a tuple of (x, y) metres; MapError (one line) when it is no polygon."""
    try:
        pts = tuple((float(p[0]), float(p[1])) for p in points_m)
    except (TypeError, ValueError, IndexError):
        raise MapError(f"footprint {points_m!r} is not a list of (x, y) pairs") from None
    if len(pts) < 3:
        raise MapError(f"footprint has {len(pts)} points; a polygon needs at least 3")
    if not all(math.isfinite(v) for p in pts for v in p):
        raise MapError("footprint has a coordinate that is not finite")
    return pts


def placed_polygon(points_m: Polygon, pose: tuple[float, float, float],
                   resolution_m: float) -> np.ndarray:
    """The polygon at a pose (x, y in cells, yaw in radians), in cells: array (n, 2)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.asarray(points_m, dtype=np.float64) / resolution_m
    return np.column_stack((x + pts[:, 0] * c - pts[:, 1] * s, y + pts[:, 0] * s + pts[:, 1] * c))


def _inside(polys: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Even-odd rule: bool (polygons, points), which points lie inside each polygon
    (``polys``: array (polygons, n, 2))."""
    inside = np.zeros((len(polys), px.size), dtype=bool)
    n = polys.shape[1]
    for i in range(n):
        a, b = polys[:, i, :], polys[:, (i + 1) % n, :]
        ax, ay, bx, by = (v[:, None] for v in (a[:, 0], a[:, 1], b[:, 0], b[:, 1]))
        crosses = (ay > py[None, :]) != (by > py[None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = ax + (py[None, :] - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (px[None, :] < x_at)
    return inside


def _edges_meet(polys: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    """bool (polygons, squares): an edge of the polygon meets the closed square of half side
    0.5 + :data:`OUTLINE_MARGIN_CELLS` centred at (cx, cy) (Liang-Barsky clipping of every
    edge to every square)."""
    half = 0.5 + OUTLINE_MARGIN_CELLS + OVERLAP_TOL
    d = np.roll(polys, -1, axis=1) - polys            # (polygons, n, 2)
    shape = (len(polys), cx.size, polys.shape[1])      # polygons x squares x edges
    lo, hi = np.zeros(shape), np.ones(shape)
    ok = np.ones(shape, dtype=bool)
    for axis, centre in ((0, cx), (1, cy)):
        start = polys[:, None, :, axis] - centre[None, :, None]   # edge start, square frame
        step = np.broadcast_to(d[:, None, :, axis], shape)
        flat = np.abs(step) < 1e-15
        ok &= ~flat | (np.abs(start) <= half)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1 = (-half - start) / step
            t2 = (half - start) / step
        lo = np.where(flat, lo, np.maximum(lo, np.minimum(t1, t2)))
        hi = np.where(flat, hi, np.minimum(hi, np.maximum(t1, t2)))
    return np.asarray((ok & (lo <= hi)).any(axis=2))


def polygons_cells(polys: np.ndarray) -> set[tuple[int, int]]:
    """The cells (i, j) whose closed square [i - g, i + g] x [j - g, j + g], g = 0.5 +
    :data:`OUTLINE_MARGIN_CELLS`, overlaps any of the polygons (in cells, array (polygons,
    n, 2)): its centre inside one, or an edge of one meeting it."""
    polys = np.asarray(polys, dtype=np.float64)
    grow = 0.5 + OUTLINE_MARGIN_CELLS
    x0, y0 = np.floor(polys.reshape(-1, 2).min(axis=0) - grow).astype(int)
    x1, y1 = np.ceil(polys.reshape(-1, 2).max(axis=0) + grow).astype(int)
    gx, gy = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
    cx, cy = gx.ravel().astype(np.float64), gy.ravel().astype(np.float64)
    hit = (_inside(polys, cx, cy) | _edges_meet(polys, cx, cy)).any(axis=0)
    return set(zip(gx.ravel()[hit].tolist(), gy.ravel()[hit].tolist()))


def polygon_cells(polygon_cells_xy: np.ndarray) -> set[tuple[int, int]]:
    """:func:`polygons_cells` of one polygon (in cells, array (n, 2))."""
    return polygons_cells(np.asarray(polygon_cells_xy, dtype=np.float64)[None])


def _sampled_poses(start: tuple[float, float, float], poses: Sequence[tuple[float, float, float]],
                   reach_cells: float) -> list[tuple[float, float, float]]:
    """The start pose, the poses, and poses between them spaced by :data:`SAMPLE_SPACING_CELLS`
    of footprint motion (translation plus the farthest point's arc)."""
    out = [start]
    prev = start
    for pose in poses:
        turn = math.remainder(pose[2] - prev[2], 2 * math.pi)
        motion = math.hypot(pose[0] - prev[0], pose[1] - prev[1]) + abs(turn) * reach_cells
        n = max(1, math.ceil(motion / SAMPLE_SPACING_CELLS))
        for k in range(1, n + 1):
            f = k / n
            out.append((prev[0] + f * (pose[0] - prev[0]), prev[1] + f * (pose[1] - prev[1]),
                        prev[2] + f * turn))
        prev = pose
    return out


def _primitive_poses(prim: MotionPrimitive, primitives: PrimitiveSet
                     ) -> tuple[tuple[float, float, float], list[tuple[float, float, float]]]:
    """(start pose, poses) of a primitive with the yaws the path gets (as ``mapplan.geometry``:
    the class heading on heading lattices, else the direction of travel)."""
    chord = math.atan2(prim.dy, prim.dx) if (prim.dx or prim.dy) else 0.0
    poses = list(prim.poses) or [(float(prim.dx), float(prim.dy), chord)]
    if not primitives.has_headings:
        return (0.0, 0.0, chord), [(p[0], p[1], chord) for p in poses]
    start_yaw = primitives.class_headings_rad[prim.start_class]
    return (0.0, 0.0, start_yaw), [(float(p[0]), float(p[1]), float(p[2])) for p in poses]


def footprint_primitive(prim: MotionPrimitive, primitives: PrimitiveSet, points_m: Polygon,
                        resolution_m: float) -> MotionPrimitive:
    """The primitive with its swept cells widened to the footprint's (module docstring)."""
    if prim.is_null:
        return prim
    pts = np.asarray(points_m, dtype=np.float64)
    reach_cells = float(np.hypot(pts[:, 0], pts[:, 1]).max()) / resolution_m
    start, poses = _primitive_poses(prim, primitives)
    cells: set[tuple[int, int]] = set(prim.cells)
    cells.add((prim.dx, prim.dy))
    samples = _sampled_poses(start, poses, reach_cells)
    for k in range(0, len(samples), POSES_PER_BATCH):
        cells |= polygons_cells(np.stack([placed_polygon(points_m, pose, resolution_m)
                                          for pose in samples[k:k + POSES_PER_BATCH]]))
    cells.discard((0, 0))
    return replace(prim, cells=tuple(sorted(cells)))


@lru_cache(maxsize=16)
def footprint_primitives(primitives: PrimitiveSet, points_m: Polygon,
                         resolution_m: float) -> PrimitiveSet:
    """Every primitive's swept cells widened to the footprint's on a lattice of
    ``resolution_m`` cells (cached: the planners ask once per request)."""
    pts = check_polygon(points_m)
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise MapError(f"resolution_m must be positive, got {resolution_m!r}")
    by_class = tuple(tuple(footprint_primitive(p, primitives, pts, resolution_m) for p in prims)
                     for prims in primitives.by_class)
    return replace(primitives, by_class=by_class)


def inscribed_radius_m(points_m: Polygon) -> float:
    """Radius of the largest disc about the robot's centre inside the polygon (0 when the
    centre lies outside it): the distance from the centre to the nearest edge."""
    poly = np.asarray(points_m, dtype=np.float64)
    if not _inside(poly[None], np.zeros(1), np.zeros(1))[0, 0]:
        return 0.0
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    length_sq = (d * d).sum(axis=1)
    t = np.clip(np.where(length_sq > 0, -(a * d).sum(axis=1) / np.where(length_sq > 0,
                                                                        length_sq, 1.0), 0.0),
                0.0, 1.0)
    return float(np.hypot(*(a + t[:, None] * d).T).min())


def centre_blocked(occupied: np.ndarray, radius_cells: float) -> np.ndarray:
    """Cells whose centre lies closer than ``radius_cells`` to an occupied cell's square: a
    footprint holding that disc about its centre overlaps the square at every heading, so
    no configuration there is valid (:func:`polygon_cells`' rule). A grid cost-to-go over
    the other cells is still a lower bound of every valid path's."""
    occ = np.asarray(occupied, dtype=bool)
    reach = math.ceil(radius_cells + 0.5)
    if radius_cells <= OVERLAP_TOL or reach < 1:
        return occ.copy()
    off = np.arange(-reach, reach + 1)
    gap = np.maximum(np.abs(off) - 0.5, 0.0)
    structure = np.hypot(gap[None, :], gap[:, None]) < radius_cells - OVERLAP_TOL
    from scipy.ndimage import binary_dilation
    return np.asarray(binary_dilation(occ, structure=structure))
