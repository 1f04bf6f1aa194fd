"""Moving obstacles in metres, rasterised per time step onto a lattice grid (ROS-free, numpy).

An obstacle has a **footprint** (a box ``length`` x ``width`` turned by its yaw, a disc of
``radius``, or a polygon in its own frame) and a **motion**, in seconds from the plan start
(t = 0 is step boundary 0):

- **velocity**: at ``position`` at ``start_time_s`` and moving at the constant ``velocity``
  (m/s) from then on; absent before ``start_time_s``. Its yaw is ``yaw_rad`` or, when not
  given, the direction of the velocity (0 when it stands still);
- **predicted path**: poses ``[x, y]`` or ``[x, y, yaw]`` every ``time_step_s`` from
  ``start_time_s`` (Autoware's PredictedPath), linearly interpolated (yaw the short way
  round, a half turn counter-clockwise); absent before its first pose, holding its last pose
  afterwards (as the lattice schedule form holds its last entry). A path of poses without yaw
  takes the direction of travel.

**Rasterisation** (:func:`rasterise`). Step k lasts from ``(first_step + k) * dt`` to
``(first_step + k + 1) * dt``. Within a step the footprint is sampled at times spaced so that
no point of it moves more than ``spacing = resolution / 4`` between two samples (translation
plus the farthest vertex's arc for a turn), both ends included. A lattice cell is occupied
during step k when its centre lies within ``robot_radius_m + resolution * sqrt(2) / 2 +
spacing / 2`` of the footprint at one of the samples. The three terms make it conservative in
space and time: a vehicle disc of ``robot_radius_m`` centred anywhere in a free cell (up to
half a cell diagonal from its centre) never touches the footprint at any time of the step
(between two samples every point of the footprint is within ``spacing / 2`` of one of them).
The vehicle occupies during step k its cell at boundary k and the cells its primitive sweeps
(:mod:`qlattice_planner.lattice.spacetime`), so a trajectory valid in these tables keeps its
disc off every obstacle at every moment.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..results import ErrorCode, FixedCodeError
from .lattice_builder import LatticeGrid

#: Largest number of footprint samples one obstacle may take within one step.
MAX_SAMPLES_PER_STEP = 4096
#: Sample spacing (see :func:`sample_spacing_m`) in lattice cells.
SAMPLE_SPACING_CELLS = 0.25
#: Largest reach (m, farthest footprint point from its origin) of an obstacle that is
#: rasterised: road vehicles reach under 15 m (a 25 m articulated truck), so an object beyond
#: this is a perception fault; marking it would cover the grid at every sample.
MAX_FOOTPRINT_REACH_M = 50.0
#: Largest |x|, |y| (m) of an obstacle pose that is rasterised (the node's pose bound too).
MAX_COORDINATE_M = 1e6
#: Most (steps x cells) entries one rasterisation may produce (2^28 booleans, 256 MiB).
MAX_RASTER_ENTRIES = 1 << 28
#: The keys of an entry: the velocity form, the predicted-path form, the footprint.
_KEYS_VELOCITY = {"position", "velocity", "yaw_rad", "start_time_s"}
_KEYS_PATH = {"path", "time_step_s", "start_time_s"}
_KEYS_SHAPE = {"shape", "size", "radius", "footprint"}
_KEYS = _KEYS_VELOCITY | _KEYS_PATH | _KEYS_SHAPE | {"name"}


class MovingObstacleError(FixedCodeError, ValueError):
    """A malformed moving obstacle; the message is one line naming the key."""

    CODE = ErrorCode.INVALID_PARAMETER


@dataclass(frozen=True)
class Footprint:
    """An obstacle's shape in its own frame (x forward along its yaw), metres.

    ``polygon`` is ``(n, 2)`` vertices for boxes and polygons; ``radius_m`` > 0 for a disc
    (``polygon`` then empty).
    """

    polygon: np.ndarray = field(compare=False, repr=False)
    radius_m: float = 0.0
    kind: str = "box"

    @staticmethod
    def box(length_m: float, width_m: float) -> Footprint:
        hx, hy = length_m / 2.0, width_m / 2.0
        return Footprint(np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]], dtype=float),
                         0.0, "box")

    @staticmethod
    def disc(radius_m: float) -> Footprint:
        return Footprint(np.zeros((0, 2)), float(radius_m), "disc")

    @staticmethod
    def from_polygon(points: Sequence[Sequence[float]]) -> Footprint:
        return Footprint(np.asarray(points, dtype=float).reshape(-1, 2), 0.0, "polygon")

    @property
    def reach_m(self) -> float:
        """Farthest point of the footprint from its origin."""
        if self.kind == "disc":
            return self.radius_m
        return float(np.hypot(self.polygon[:, 0], self.polygon[:, 1]).max(initial=0.0))


@dataclass(frozen=True)
class MetricObstacle:
    """One moving obstacle in metres and seconds (see the module docstring).

    ``poses`` is ``(n, 3)`` [x, y, yaw]: the predicted path, or for the velocity form the one
    pose at ``start_time_s``; ``velocity_mps`` is None for a predicted path.
    """

    name: str
    footprint: Footprint
    poses: np.ndarray = field(compare=False, repr=False)
    start_time_s: float = 0.0
    time_step_s: float = 0.0
    velocity_mps: tuple[float, float] | None = None

    @property
    def end_time_s(self) -> float:
        """Time of the last predicted pose (inf for the velocity form, which never ends)."""
        if self.velocity_mps is not None:
            return math.inf
        return self.start_time_s + (len(self.poses) - 1) * self.time_step_s

    def poses_at(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(poses (n, 3), present (n,))`` at the given times."""
        t = np.asarray(times_s, dtype=float)
        present = t >= self.start_time_s - 1e-12
        if self.velocity_mps is not None:
            dt = np.maximum(t - self.start_time_s, 0.0)
            x0, y0, yaw = self.poses[0]
            vx, vy = self.velocity_mps
            out = np.stack([x0 + vx * dt, y0 + vy * dt, np.full_like(dt, yaw)], axis=1)
            return out, present
        if len(self.poses) == 1 or self.time_step_s <= 0:
            return np.repeat(self.poses[:1], len(t), axis=0), present
        u = np.clip((t - self.start_time_s) / self.time_step_s, 0.0, len(self.poses) - 1)
        i = np.minimum(np.floor(u).astype(int), len(self.poses) - 2)
        f = (u - i)[:, None]
        a, b = self.poses[i], self.poses[i + 1]
        xy = a[:, :2] * (1 - f) + b[:, :2] * f
        dyaw = _turn(b[:, 2] - a[:, 2])
        yaw = a[:, 2] + dyaw * f[:, 0]
        return np.column_stack([xy, yaw]), present

    def max_speed_mps(self) -> float:
        """Fastest translation of the origin (m/s)."""
        if self.velocity_mps is not None:
            return math.hypot(*self.velocity_mps)
        if len(self.poses) < 2 or self.time_step_s <= 0:
            return 0.0
        d = np.hypot(*np.diff(self.poses[:, :2], axis=0).T)
        return float(d.max() / self.time_step_s)

    def max_turn_rate(self) -> float:
        """Fastest turn (rad/s)."""
        if self.velocity_mps is not None or len(self.poses) < 2 or self.time_step_s <= 0:
            return 0.0
        d = np.abs(_turn(np.diff(self.poses[:, 2])))
        return float(d.max() / self.time_step_s)


def _turn(delta: np.ndarray) -> np.ndarray:
    """The short way round, in (-pi, pi]: a half turn counts as counter-clockwise."""
    return np.pi - np.remainder(np.pi - np.asarray(delta, dtype=float), 2 * np.pi)


# ------------------------------------------------------------------ parsing (YAML mappings)

def _number(value, where: str, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MovingObstacleError(f"{where}: must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise MovingObstacleError(f"{where}: must be finite, got {value!r}")
    if positive and out <= 0:
        raise MovingObstacleError(f"{where}: must be > 0, got {value!r}")
    if nonnegative and out < 0:
        raise MovingObstacleError(f"{where}: must be >= 0, got {value!r}")
    return out


def _pair(value, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise MovingObstacleError(f"{where}: must be a pair [x, y], got {value!r}")
    return _number(value[0], f"{where}[0]"), _number(value[1], f"{where}[1]")


def _footprint(entry: dict, where: str) -> Footprint:
    shape = entry.get("shape", "disc" if "radius" in entry else "polygon" if "footprint" in entry
                      else "box")
    if shape == "box":
        if "size" not in entry:
            raise MovingObstacleError(f"{where}.size: a box needs size: [length_m, width_m]")
        length, width = _pair(entry["size"], f"{where}.size")
        if length <= 0 or width <= 0:
            raise MovingObstacleError(f"{where}.size: length and width must be > 0, got "
                                      f"{entry['size']!r}")
        extra = {"radius", "footprint"} & set(entry)
        if extra:
            raise MovingObstacleError(f"{where}.{sorted(extra)[0]}: not a key of a box")
        return Footprint.box(length, width)
    if shape == "disc":
        if "radius" not in entry:
            raise MovingObstacleError(f"{where}.radius: a disc needs radius (metres)")
        if "size" in entry or "footprint" in entry:
            raise MovingObstacleError(f"{where}.{'size' if 'size' in entry else 'footprint'}: "
                                      "not a key of a disc")
        return Footprint.disc(_number(entry["radius"], f"{where}.radius", positive=True))
    if shape == "polygon":
        points = entry.get("footprint")
        if not isinstance(points, list) or len(points) < 3:
            raise MovingObstacleError(f"{where}.footprint: a polygon needs at least 3 points "
                                      "[x, y] in the obstacle's frame")
        return Footprint.from_polygon([_pair(p, f"{where}.footprint[{i}]")
                                       for i, p in enumerate(points)])
    raise MovingObstacleError(f"{where}.shape: must be box, disc or polygon, got {shape!r}")


def _path(entry: dict, where: str) -> np.ndarray:
    raw = entry["path"]
    if not isinstance(raw, list) or not raw:
        raise MovingObstacleError(f"{where}.path: must be a non-empty list of [x, y] or "
                                  "[x, y, yaw_rad] poses")
    poses = []
    for i, p in enumerate(raw):
        if not isinstance(p, (list, tuple)) or len(p) not in (2, 3):
            raise MovingObstacleError(f"{where}.path[{i}]: must be [x, y] or [x, y, yaw_rad], "
                                      f"got {p!r}")
        poses.append([_number(v, f"{where}.path[{i}][{j}]") for j, v in enumerate(p)])
    if len({len(p) for p in poses}) != 1:
        raise MovingObstacleError(f"{where}.path: give yaw for every pose or for none")
    if len(poses[0]) == 3:
        return np.asarray(poses, dtype=float)
    xy = np.asarray(poses, dtype=float)
    d = np.diff(xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0]) if len(d) else np.zeros(0)
    yaw = np.concatenate([yaw, yaw[-1:]]) if len(yaw) else np.zeros(1)
    return np.column_stack([xy, yaw])


def parse_obstacle(entry, index: int, key: str = "moving_obstacles") -> MetricObstacle:
    """One entry of a ``moving_obstacles`` list (see the module docstring)."""
    where = f"{key}[{index}]"
    if not isinstance(entry, dict):
        raise MovingObstacleError(f"{where}: must be a mapping, got {entry!r}")
    unknown = sorted(set(entry) - _KEYS)
    if unknown:
        raise MovingObstacleError(f"{where}.{unknown[0]}: unknown key (known: "
                                  f"{', '.join(sorted(_KEYS))})")
    name = entry.get("name", f"obstacle {index}")
    if not isinstance(name, str):
        raise MovingObstacleError(f"{where}.name: must be a string, got {name!r}")
    footprint = _footprint(entry, where)
    start = _number(entry.get("start_time_s", 0.0), f"{where}.start_time_s")
    if "path" in entry:
        extra = sorted((_KEYS_VELOCITY - {"start_time_s"}) & set(entry))
        if extra:
            raise MovingObstacleError(f"{where}.{extra[0]}: a predicted path takes path, "
                                      "time_step_s and start_time_s, not " + extra[0])
        poses = _path(entry, where)
        if len(poses) > 1 and "time_step_s" not in entry:
            raise MovingObstacleError(f"{where}.time_step_s: a path of several poses needs "
                                      "time_step_s (seconds between poses)")
        step = _number(entry.get("time_step_s", 1.0), f"{where}.time_step_s", positive=True)
        return MetricObstacle(name, footprint, poses, start, step, None)
    if "time_step_s" in entry:
        raise MovingObstacleError(f"{where}.time_step_s: only a predicted path (path) takes it")
    if "position" not in entry:
        raise MovingObstacleError(f"{where}.position: give position and velocity, or a path")
    x, y = _pair(entry["position"], f"{where}.position")
    vx, vy = _pair(entry.get("velocity", [0.0, 0.0]), f"{where}.velocity")
    if "yaw_rad" in entry:
        yaw = _number(entry["yaw_rad"], f"{where}.yaw_rad")
    else:
        yaw = math.atan2(vy, vx) if (vx or vy) else 0.0
    return MetricObstacle(name, footprint, np.array([[x, y, yaw]]), start, 0.0, (vx, vy))


def parse_moving_obstacles(data, source: str = "moving obstacles") -> tuple[MetricObstacle, ...]:
    """A ``--moving-obstacles`` file's content: a mapping with ``moving_obstacles: [...]`` (or
    the bare list). Raises :class:`MovingObstacleError` with one line naming the bad key."""
    if isinstance(data, dict):
        unknown = sorted(set(data) - {"moving_obstacles"})
        if unknown:
            raise MovingObstacleError(f"{source}: {unknown[0]}: unknown key (the file holds "
                                      "moving_obstacles: [...])")
        if "moving_obstacles" not in data:
            raise MovingObstacleError(f"{source}: moving_obstacles: missing")
        data = data["moving_obstacles"]
    if not isinstance(data, list):
        raise MovingObstacleError(f"{source}: moving_obstacles: must be a list, got "
                                  f"{type(data).__name__}")
    return tuple(parse_obstacle(entry, i) for i, entry in enumerate(data))


# ------------------------------------------------------------------ geometry and rasterisation

def _world_polygon(footprint: Footprint, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    p = footprint.polygon
    return np.column_stack([pose[0] + c * p[:, 0] - s * p[:, 1],
                            pose[1] + s * p[:, 0] + c * p[:, 1]])


def polygon_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) to a closed polygon (m, 2): 0 inside, else to its edges."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    px, py = points[:, 0:1], points[:, 1:2]
    ex, ey = (b - a)[:, 0], (b - a)[:, 1]
    length2 = np.maximum(ex * ex + ey * ey, 1e-300)
    u = np.clip(((px - a[:, 0]) * ex + (py - a[:, 1]) * ey) / length2, 0.0, 1.0)
    dx, dy = px - (a[:, 0] + u * ex), py - (a[:, 1] + u * ey)
    dist = np.sqrt(dx * dx + dy * dy).min(axis=1)
    # even-odd crossing test for the inside
    crosses = ((a[:, 1] > py) != (b[:, 1] > py)) & (
        px < (b[:, 0] - a[:, 0]) * (py - a[:, 1]) / np.where(ey == 0, 1e-300, ey) + a[:, 0])
    inside = (crosses.sum(axis=1) % 2) == 1
    return np.where(inside, 0.0, dist)


def inflation_m(grid: LatticeGrid, robot_radius_m: float) -> float:
    """The distance from a cell centre within which the footprint occupies the cell."""
    res = grid.lattice_resolution_m
    return robot_radius_m + res * math.sqrt(2.0) / 2.0 + sample_spacing_m(grid) / 2.0


def sample_spacing_m(grid: LatticeGrid) -> float:
    """Largest distance a footprint point moves between two samples (a quarter cell)."""
    return grid.lattice_resolution_m * SAMPLE_SPACING_CELLS


def _sweep_rate_mps(obstacle: MetricObstacle) -> float:
    """Fastest motion of any point of the footprint: translation plus the farthest vertex's arc."""
    return obstacle.max_speed_mps() + obstacle.footprint.reach_m * obstacle.max_turn_rate()


def samples_per_step(obstacle: MetricObstacle, duration_s: float, spacing_m: float) -> int:
    """Footprint samples :func:`step_sample_times` takes over ``duration_s`` (at least 1;
    very large, not an overflow, for an absurd speed)."""
    n = _sweep_rate_mps(obstacle) * duration_s / spacing_m - 1e-12
    return max(1, math.ceil(n)) if math.isfinite(n) else MAX_SAMPLES_PER_STEP + 1


def unrasterisable(obstacle: MetricObstacle, lattice_resolution_m: float | None,
                   step_duration_s: float | None) -> str:
    """Why :func:`rasterise` cannot take ``obstacle`` on a lattice of this resolution and
    step ("" when it can): a pose beyond :data:`MAX_COORDINATE_M` or not finite, a footprint
    reaching beyond :data:`MAX_FOOTPRINT_REACH_M`, or a motion needing more than
    :data:`MAX_SAMPLES_PER_STEP` samples per step (not checked when the resolution or the
    step is None: not known yet). A receiver of untrusted predictions drops such an
    obstacle with this reason instead of failing the whole request."""
    if not np.isfinite(obstacle.poses).all():
        return "a pose is not finite"
    far = float(np.abs(obstacle.poses[:, :2]).max(initial=0.0))
    if far > MAX_COORDINATE_M:
        return f"a pose {far:.3g} m from the origin, beyond {MAX_COORDINATE_M:g} m"
    reach = obstacle.footprint.reach_m
    if not reach <= MAX_FOOTPRINT_REACH_M:
        return f"footprint reaching {reach:.3g} m, more than {MAX_FOOTPRINT_REACH_M:g} m"
    if lattice_resolution_m is None or step_duration_s is None:
        return ""
    spacing = lattice_resolution_m * SAMPLE_SPACING_CELLS
    n = samples_per_step(obstacle, step_duration_s, spacing)
    if n > MAX_SAMPLES_PER_STEP:
        return (f"moves {_sweep_rate_mps(obstacle):.3g} m/s: {n:.3g} samples per "
                f"{step_duration_s:g} s step of the {lattice_resolution_m:g} m lattice, more "
                f"than {MAX_SAMPLES_PER_STEP}")
    return ""


def step_sample_times(obstacle: MetricObstacle, t0_s: float, t1_s: float,
                      spacing_m: float) -> np.ndarray:
    """Times in [t0, t1] (both included) spaced so that no footprint point moves more than
    ``spacing_m`` between two of them."""
    rate = _sweep_rate_mps(obstacle)
    n = samples_per_step(obstacle, t1_s - t0_s, spacing_m)
    if n > MAX_SAMPLES_PER_STEP:
        raise MovingObstacleError(f"moving obstacle {obstacle.name!r} moves {rate:.3g} m/s: "
                                  f"{n} samples per step of the lattice, more than "
                                  f"{MAX_SAMPLES_PER_STEP}")
    times = np.linspace(t0_s, t1_s, n + 1)
    if obstacle.velocity_mps is None and obstacle.time_step_s > 0:
        knots = obstacle.start_time_s + obstacle.time_step_s * np.arange(len(obstacle.poses))
        inside = knots[(knots > t0_s) & (knots < t1_s)]
        times = np.union1d(times, inside)  # the path's own poses are samples too
    if t0_s < obstacle.start_time_s < t1_s:
        times = np.union1d(times, [obstacle.start_time_s])
    return times


def _mark(out: np.ndarray, grid: LatticeGrid, footprint: Footprint, pose: np.ndarray,
          reach_m: float) -> None:
    """Mark the cells whose centre is within ``reach_m`` of the footprint at ``pose``."""
    res, (ox, oy) = grid.lattice_resolution_m, grid.origin_xy_m
    r = footprint.reach_m + reach_m
    x0 = max(0, math.floor((pose[0] - r - ox) / res - 0.5))
    x1 = min(grid.width - 1, math.ceil((pose[0] + r - ox) / res - 0.5))
    y0 = max(0, math.floor((pose[1] - r - oy) / res - 0.5))
    y1 = min(grid.height - 1, math.ceil((pose[1] + r - oy) / res - 0.5))
    if x0 > x1 or y0 > y1:
        return
    xs = ox + (np.arange(x0, x1 + 1) + 0.5) * res
    ys = oy + (np.arange(y0, y1 + 1) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys)
    if footprint.kind == "disc":
        hit = np.hypot(gx - pose[0], gy - pose[1]) <= footprint.radius_m + reach_m + 1e-12
    else:
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        d = polygon_distance(pts, _world_polygon(footprint, pose))
        hit = (d <= reach_m + 1e-12).reshape(gx.shape)
    out[y0:y1 + 1, x0:x1 + 1] |= hit


class RasterStoppedError(FixedCodeError):
    """:func:`rasterise` was stopped by its ``should_stop`` (a cancel or deadline): there is
    no partial raster, since one without every obstacle would not be safe to plan on. The
    caller, which knows which of the two stopped it, answers CANCELED or TIMEOUT."""

    CODE = ErrorCode.CANCELED


def rasterise(grid: LatticeGrid, obstacles: Iterable[MetricObstacle], robot_radius_m: float,
              step_duration_s: float, num_steps: int, first_step: int = 0,
              should_stop: Callable[[], bool] | None = None) -> np.ndarray:
    """``occupied[k, y, x]``: the cell is occupied during absolute step ``first_step + k``.

    See the module docstring for the rule. Raises MovingObstacleError when the result
    would hold more than :data:`MAX_RASTER_ENTRIES` entries, and RasterStoppedError when
    ``should_stop`` (polled before every obstacle and step) answers true.
    """
    if not (step_duration_s > 0 and math.isfinite(step_duration_s)):
        raise MovingObstacleError(f"step_duration_s must be > 0, got {step_duration_s!r}")
    if robot_radius_m < 0:
        raise MovingObstacleError(f"robot_radius_m must be >= 0, got {robot_radius_m!r}")
    entries = num_steps * grid.width * grid.height
    if entries > MAX_RASTER_ENTRIES:
        raise MovingObstacleError(f"moving-obstacle occupancy of {num_steps} steps x "
                                  f"{grid.width}x{grid.height} cells has {entries:,} entries, "
                                  f"more than {MAX_RASTER_ENTRIES:,}")
    out = np.zeros((num_steps, grid.height, grid.width), dtype=bool)
    reach = inflation_m(grid, robot_radius_m)
    spacing = sample_spacing_m(grid)
    for obstacle in obstacles:
        for k in range(num_steps):
            if should_stop is not None and should_stop():
                raise RasterStoppedError("moving-obstacle rasterising stopped (cancel or "
                                         "deadline)")
            t0 = (first_step + k) * step_duration_s
            t1 = t0 + step_duration_s
            if t1 < obstacle.start_time_s:
                continue
            times = step_sample_times(obstacle, t0, t1, spacing)
            poses, present = obstacle.poses_at(times)
            for pose in poses[present]:
                _mark(out[k], grid, obstacle.footprint, pose, reach)
    return out


def horizon_s(obstacles: Sequence[MetricObstacle]) -> float:
    """How far ahead the predictions reach: the latest end of a predicted path (inf when an
    obstacle has a constant velocity, 0 without obstacles)."""
    return max((o.end_time_s for o in obstacles), default=0.0)
