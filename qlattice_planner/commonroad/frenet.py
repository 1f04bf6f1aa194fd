"""A reference path and its road-aligned (Frenet) coordinates, in numpy.

The path is a polyline resampled at :data:`SAMPLE_SPACING_M` and smoothed; station s is the arc length
from its first point, the lateral offset l is positive to the left. Headings and
curvatures are those of the resampled polyline (central differences), interpolated
linearly in s. The road lattice maps its (s, l, relative heading) states to the plane with
:meth:`ReferencePath.to_cartesian`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

#: Spacing of the resampled reference path (m).
SAMPLE_SPACING_M = 0.5
#: Gaussian smoothing of the resampled points (samples, i.e. 2 m): lanelet centre lines are
#: polylines, and a car cannot follow their kinks within its steering-rate limit.
SMOOTHING_SAMPLES = 4


@dataclass(frozen=True)
class ReferencePath:
    """Points (n, 2) at equal spacing with their station, heading and curvature."""

    points: np.ndarray
    station_m: np.ndarray
    heading_rad: np.ndarray
    curvature_per_m: np.ndarray

    @staticmethod
    def from_polyline(polyline: np.ndarray, extend_m: float = 0.0) -> ReferencePath:
        """Resample ``polyline`` (n >= 2 distinct points), extended straight by ``extend_m``
        at both ends (a route may begin just ahead of the start)."""
        pts = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6])
        pts = pts[keep]
        if len(pts) < 2:
            raise ValueError("a reference path needs at least two distinct points")
        if extend_m > 0:
            head = pts[0] - (pts[1] - pts[0]) / np.linalg.norm(pts[1] - pts[0]) * extend_m
            tail = pts[-1] + (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2]) * extend_m
            pts = np.vstack([head, pts, tail])
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        stations = np.arange(0.0, arc[-1] + 1e-9, SAMPLE_SPACING_M)
        xy = np.stack([np.interp(stations, arc, pts[:, 0]), np.interp(stations, arc, pts[:, 1])],
                      axis=1)
        if len(xy) > 2 * SMOOTHING_SAMPLES:   # the kinks of a polyline would be steering jumps
            xy = gaussian_filter1d(xy, SMOOTHING_SAMPLES, axis=0, mode="nearest")
        d = np.gradient(xy, stations, axis=0)
        heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        curvature = np.gradient(heading, stations)
        return ReferencePath(xy, stations, heading, curvature)

    @property
    def length_m(self) -> float:
        return float(self.station_m[-1])

    def heading_at(self, s: np.ndarray | float) -> np.ndarray:
        return np.interp(s, self.station_m, self.heading_rad)

    def to_cartesian(self, s: np.ndarray, lateral: np.ndarray,
                     rel_heading: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray,
                                                                     np.ndarray]:
        """(x, y, heading) of road-aligned states (beyond the ends: straight on)."""
        s = np.asarray(s, dtype=np.float64)
        lateral = np.asarray(lateral, dtype=np.float64)
        base_x = np.interp(s, self.station_m, self.points[:, 0])
        base_y = np.interp(s, self.station_m, self.points[:, 1])
        theta = self.heading_at(s)
        for end, sign in ((0, -1), (-1, 1)):   # straight extrapolation past the ends
            out = (s < self.station_m[0]) if sign < 0 else (s > self.station_m[-1])
            if np.any(out):
                extra = s[out] - self.station_m[end]
                base_x[out] = self.points[end, 0] + extra * np.cos(self.heading_rad[end])
                base_y[out] = self.points[end, 1] + extra * np.sin(self.heading_rad[end])
        x = base_x - lateral * np.sin(theta)
        y = base_y + lateral * np.cos(theta)
        return x, y, theta + rel_heading

    def project(self, x: float, y: float) -> tuple[float, float, float]:
        """(s, l, road heading) of the point nearest to (x, y) on the path."""
        p = np.array([x, y])
        a, b = self.points[:-1], self.points[1:]
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        foot = a + ab * t[:, None]
        i = int(np.argmin(np.linalg.norm(foot - p, axis=1)))
        s = float(self.station_m[i] + t[i] * (self.station_m[i + 1] - self.station_m[i]))
        theta = float(self.heading_at(s))
        normal = np.array([-np.sin(theta), np.cos(theta)])
        return s, float(np.dot(p - foot[i], normal)), theta


__all__ = ["ReferencePath", "SAMPLE_SPACING_M"]
