"""The road lattice of one planning problem: configurations (station cell j, lateral cell m,
speed class i) on the route's reference path, and which moves are valid in which lattice
step.

Configurations and primitives place the rear axle (the KS model's reference point); the
vehicle's rectangle is centred ``b`` metres ahead of it (CommonRoad's position, what the
road, traffic and goal tests use). The start is configuration (0, 0, i0): station and
lateral offset of the initial rear axle,
i0 the speed class nearest the initial speed (CommonRoad accepts a solution whose first
state's speed is within 2 m/s of the initial one, and class 0 stands still, so classes are
at most 1 m/s off). Lattice step k runs from CommonRoad time step ``initial + k n`` to
``initial + (k + 1) n`` (n dt per primitive).

A move (a primitive of :mod:`qlattice_planner.vehicle.primitives`) from configuration
(j, m, i) is valid in step k when

- road: the vehicle's rectangle (grown by :data:`ROAD_MARGIN_LENGTH_M` and
  :data:`ROAD_MARGIN_WIDTH_M`) lies inside the drivable area at every station cell the move
  passes, on the lateral cells it starts and ends on;
- friction: the KS model's friction circle holds along the road (curves included);
- traffic: at each of its n time steps, the disc cover of the vehicle's rectangle at the
  primitive's state does not meet the disc cover of any obstacle at that time step (the
  real footprint against the obstacles' real shapes at CommonRoad's own time steps; discs
  cover rectangles, so the test only errs on the safe side).

The goal (per goal state: time-step, speed and orientation intervals, position shape) is
tested at step boundaries on the configuration's own state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..vehicle import MoveKind, RoadPrimitiveSet
from .options import default
from .problem import CommonRoadInputError, RoadProblem, rectangle_discs

#: The road test's rectangle is longer by this (half a station cell each side, so the
#: states between two cell centres are covered) and wider by this (heading during shifts).
ROAD_MARGIN_LENGTH_M = 1.0
ROAD_MARGIN_WIDTH_M = 0.3
#: Extra clearance of the collision test (m): positions carry the centimetre deficits of
#: lateral shifts (:mod:`qlattice_planner.vehicle.primitives`).
CLEARANCE_M = 0.1
#: The lattice's goal test keeps this far inside the goal's position, speed and orientation
#: intervals: the trajectory's states carry centimetre deficits of lateral shifts and the
#: (1 - kappa l) speed factor of curved roads, and CommonRoad tests them exactly.
GOAL_MARGIN_M = 0.15
GOAL_MARGIN_MPS = 0.1
GOAL_MARGIN_RAD = 0.01
#: Share of a_max the friction circle (longitudinal and lateral acceleration) may use: the
#: KS feasibility test rejects any state beyond a_max.
FRICTION_SHARE = 0.9
#: Share of the KS model's steering-rate limit a move may use as driven along the road (the
#: road's curvature changes add to the primitive's own steering): the drivability checker
#: rebuilds each transition's inputs from states mapped off the reference path, and on
#: junction turns driven near the full rate (0.35 of 0.4 rad/s) it found no admissible input.
STEERING_RATE_SHARE = 0.75
#: Lateral cells each side of the reference path.
LATERAL_HALF_CELLS = 24
#: The moves in the order of their index in the validity arrays.
MOVES = tuple(MoveKind)
#: The relative cost of each move on top of its duration (comfort: a tie-break only; the
#: cost of a trajectory is its duration, CommonRoad's JB1, plus these).
MOVE_COMFORT = {MoveKind.KEEP: 0.0, MoveKind.SPEED_UP: 0.05, MoveKind.SLOW_DOWN: 0.05,
                MoveKind.BRAKE: 0.15, MoveKind.BRAKE_HARD: 0.3, MoveKind.SHIFT_LEFT: 0.05,
                MoveKind.SHIFT_RIGHT: 0.05}


@dataclass(frozen=True)
class RoadLattice:
    """The lattice of one :class:`RoadProblem` with one primitive set."""

    problem: RoadProblem
    primitives: RoadPrimitiveSet
    start_station_m: float
    start_lateral_m: float
    start_class: int
    num_station_cells: int
    max_steps: int
    rel: np.ndarray = field(repr=False)        # (classes, moves, n, 5), NaN where missing
    exists: np.ndarray = field(repr=False)     # (classes, moves) bool

    @staticmethod
    def build(problem: RoadProblem, primitives: RoadPrimitiveSet,
              max_time_s: float | None = None) -> RoadLattice:
        """The lattice of ``problem``; its horizon the goal's last time step, or without a
        time limit ``max_time_s`` (None: ``config/commonroad.yaml``'s horizon_steps)."""
        if max_time_s is None:
            max_time_s = int(default("horizon_steps")) * problem.dt_s
        spec = primitives.spec
        if abs(spec.dt_s - problem.dt_s) > 1e-9:
            raise CommonRoadInputError(f"the primitives are for dt = {spec.dt_s:g} s, the "
                                       f"scenario has dt = {problem.dt_s:g} s")
        # CommonRoad's position is the rectangle's centre; the KS model moves the rear axle
        rear_m = primitives.vehicle.rear_axle_m
        heading0 = problem.start_heading_rad
        s0, l0, road_heading = problem.reference.project(
            problem.start_xy[0] - rear_m * math.cos(heading0),
            problem.start_xy[1] - rear_m * math.sin(heading0))
        gap = abs(math.remainder(problem.start_heading_rad - road_heading, 2 * math.pi))
        if gap > 0.1:
            raise CommonRoadInputError(f"the initial heading is {gap:.2f} rad off the route's "
                                       "(more than CommonRoad's 0.1 rad start tolerance)")
        i0 = int(round((problem.start_speed_mps - spec.speed_offset_mps) / spec.speed_step_mps))
        if not 0 <= i0 < spec.num_classes:
            raise CommonRoadInputError(f"initial speed {problem.start_speed_mps:.1f} m/s is "
                                       "outside the primitives' speed classes")
        last = problem.last_goal_step
        horizon_s = max_time_s if last is None else (last - problem.initial_step) * spec.dt_s
        max_steps = max(1, math.ceil(horizon_s / spec.duration_s + 1e-9))
        reach_m = spec.speed_mps(spec.num_classes - 1) * max_steps * spec.duration_s
        cells = int(min(reach_m, problem.reference.length_m - s0) / spec.station_cell_m) + 1
        n = spec.steps_per_primitive
        rel = np.full((spec.num_classes, len(MOVES), n, 5), np.nan)
        exists = np.zeros((spec.num_classes, len(MOVES)), dtype=bool)
        for i, moves in enumerate(primitives.by_class):
            for prim in moves:
                rel[i, MOVES.index(prim.kind)] = prim.array()
                exists[i, MOVES.index(prim.kind)] = True
        return RoadLattice(problem, primitives, s0, l0, i0, max(cells, 1), max_steps, rel,
                           exists)

    # ------------------------------------------------------------------ geometry
    @property
    def spec(self):
        return self.primitives.spec

    def station_m(self, j) -> np.ndarray:
        return self.start_station_m + np.asarray(j) * self.spec.station_cell_m

    def lateral_m(self, m) -> np.ndarray:
        return self.start_lateral_m + np.asarray(m) * self.spec.lateral_cell_m

    def time_step(self, k: int) -> int:
        """CommonRoad time step of lattice step boundary k."""
        return self.problem.initial_step + k * self.spec.steps_per_primitive

    def centers(self, s: np.ndarray, lateral: np.ndarray, rel_heading: np.ndarray | float = 0.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, heading) of the vehicle's centre (CommonRoad's position) whose rear axle,
        the KS model's reference point, is at road-aligned (s, l, relative heading)."""
        x, y, theta = self.problem.reference.to_cartesian(s, lateral, rel_heading)
        rear_m = self.primitives.vehicle.rear_axle_m
        return x + rear_m * np.cos(theta), y + rear_m * np.sin(theta), theta

    @cached_property
    def road_ok(self) -> np.ndarray:
        """``road_ok[m + LATERAL_HALF_CELLS, j]``: the grown rectangle at (j, m) is on the road."""
        import shapely
        js = np.arange(self.num_station_cells)
        ms = np.arange(-LATERAL_HALF_CELLS, LATERAL_HALF_CELLS + 1)
        jj, mm = np.meshgrid(js, ms)
        x, y, theta = self.centers(self.station_m(jj.ravel()), self.lateral_m(mm.ravel()))
        vehicle = self.primitives.vehicle
        half_l = (vehicle.length_m + ROAD_MARGIN_LENGTH_M) / 2
        half_w = (vehicle.width_m + ROAD_MARGIN_WIDTH_M) / 2
        c, s = np.cos(theta), np.sin(theta)
        corners = np.stack([np.stack([x + sl * half_l * c - sw * half_w * s,
                                      y + sl * half_l * s + sw * half_w * c], axis=-1)
                            for sl, sw in ((1, 1), (-1, 1), (-1, -1), (1, -1))], axis=1)
        boxes = shapely.polygons(corners)
        shapely.prepare(self.problem.drivable)
        return shapely.contains(self.problem.drivable, boxes).reshape(jj.shape)

    @cached_property
    def _road_prefix(self) -> np.ndarray:
        bad = (~self.road_ok).astype(np.int64)
        return np.concatenate([np.zeros((bad.shape[0], 1), np.int64), np.cumsum(bad, axis=1)],
                              axis=1)

    def _road_clear(self, m: np.ndarray, j0: np.ndarray, j1: np.ndarray) -> np.ndarray:
        """All station cells j0..j1 on lateral row m are on the road (False off the lattice)."""
        inside = (np.abs(m) <= LATERAL_HALF_CELLS) & (j0 >= 0) & (j1 < self.num_station_cells)
        row = np.clip(m + LATERAL_HALF_CELLS, 0, 2 * LATERAL_HALF_CELLS)
        a = np.clip(j0, 0, self.num_station_cells - 1)
        b = np.clip(j1, 0, self.num_station_cells - 1)
        bad = self._road_prefix[row, b + 1] - self._road_prefix[row, a]
        return inside & (bad == 0)

    # ------------------------------------------------------------------ validity
    def move_states(self, configs: np.ndarray) -> np.ndarray:
        """Road-aligned states (B, moves, n, 5) ``(s, l, delta, v, rel heading)`` of every
        move from each configuration (NaN where the class has no such move)."""
        configs = np.asarray(configs, dtype=np.int64).reshape(-1, 3)
        rel = self.rel[configs[:, 2]].copy()
        rel[..., 0] += self.station_m(configs[:, 0])[:, None, None]
        rel[..., 1] += self.lateral_m(configs[:, 1])[:, None, None]
        return rel

    def move_targets(self, configs: np.ndarray) -> np.ndarray:
        """End configurations (B, moves, 3) of every move (nominal cells)."""
        configs = np.asarray(configs, dtype=np.int64).reshape(-1, 3)
        out = np.repeat(configs[:, None, :], len(MOVES), axis=1)
        dclass = np.array([k.class_change for k in MOVES])
        dlat = np.array([k.lateral_cells for k in MOVES])
        out[..., 2] += dclass
        out[..., 0] += configs[:, 2:3] + out[..., 2]
        out[..., 1] += dlat
        return out

    def valid_moves(self, configs: np.ndarray, step: int) -> np.ndarray:
        """(B, moves) bool: which moves from each configuration are valid in lattice step
        ``step`` (road and traffic, see the module doc)."""
        configs = np.asarray(configs, dtype=np.int64).reshape(-1, 3)
        ok = self.exists[configs[:, 2]] & (step < self.max_steps)
        targets = self.move_targets(configs)
        for mv, kind in enumerate(MOVES):
            j0, j1 = configs[:, 0], targets[:, mv, 0]
            ok[:, mv] &= self._road_clear(configs[:, 1], j0, j1)
            if kind.lateral_cells:
                ok[:, mv] &= self._road_clear(targets[:, mv, 1], j0, j1)
        if ok.any():
            ok &= self._within_friction(configs) & self._within_steering(configs)
        if ok.any():
            ok &= ~self._collides(configs, ok, step)
        return ok

    def _within_friction(self, configs: np.ndarray) -> np.ndarray:
        """(B, moves): the KS model's friction circle holds at every state of the move as
        driven along the road (:func:`~.solution.plane_states`: a curve adds its curvature
        to the primitive's), with :data:`FRICTION_SHARE` of the vehicle's a_max."""
        states = self.move_states(configs)
        ref = self.problem.reference
        kappa = np.interp(states[..., 0], ref.station_m, ref.curvature_per_m)
        scale = 1.0 - kappa * states[..., 1]
        wheelbase = self.primitives.vehicle.wheelbase_m
        tan_delta = np.tan(states[..., 2]) + wheelbase * kappa / scale
        lateral = (states[..., 3] * scale) ** 2 * tan_delta / wheelbase
        accel = np.array([k.class_change for k in MOVES]) * self.spec.speed_step_mps \
            / self.spec.duration_s
        limit = FRICTION_SHARE * self.primitives.vehicle.acceleration_max_mps2
        total = lateral ** 2 + (accel[None, :, None]) ** 2
        return np.nan_to_num(total, nan=np.inf).max(axis=2) <= limit ** 2

    def _within_steering(self, configs: np.ndarray) -> np.ndarray:
        """(B, moves): the steering angle as driven along the road (:func:`~.solution.plane_states`)
        stays within the KS limits and changes between consecutive states (the move's start
        included: a primitive starts with zero steering of its own) by at most
        :data:`STEERING_RATE_SHARE` of the steering-rate limit."""
        states = self.move_states(configs)
        ref = self.problem.reference
        wheelbase = self.primitives.vehicle.wheelbase_m
        vehicle = self.primitives.vehicle
        s0, l0 = self.station_m(configs[:, 0]), self.lateral_m(configs[:, 1])
        k0 = np.interp(s0, ref.station_m, ref.curvature_per_m)
        start = np.arctan(wheelbase * k0 / (1.0 - k0 * l0))
        kappa = np.interp(states[..., 0], ref.station_m, ref.curvature_per_m)
        steer = np.arctan(np.tan(states[..., 2]) + wheelbase * kappa / (1.0 - kappa * states[..., 1]))
        first = np.broadcast_to(start[:, None, None], steer.shape[:2] + (1,))
        rate = np.abs(np.diff(np.concatenate([first, steer], axis=2), axis=2)) / self.spec.dt_s
        rate_limit = STEERING_RATE_SHARE * min(-vehicle.steering_rate_min_rad_s,
                                               vehicle.steering_rate_max_rad_s)
        angle_ok = (steer >= vehicle.steering_min_rad) & (steer <= vehicle.steering_max_rad)
        within = np.nan_to_num(rate, nan=np.inf) <= rate_limit
        return (within & angle_ok).all(axis=2)

    def _collides(self, configs: np.ndarray, ok: np.ndarray, step: int) -> np.ndarray:
        states = self.move_states(configs)
        hit = np.zeros(ok.shape, dtype=bool)
        vehicle = self.primitives.vehicle
        n = self.spec.steps_per_primitive
        b_idx, m_idx = np.nonzero(ok)
        sel = states[b_idx, m_idx]                       # (P, n, 5)
        x, y, theta = self.centers(sel[..., 0], sel[..., 1], sel[..., 4])
        offsets, radius = _ego_discs(vehicle.length_m, vehicle.width_m)
        for q in range(n):
            obs = self.problem.obstacles_at(self.time_step(step) + q + 1)
            if not len(obs.radii):
                continue
            cx = x[:, q, None] + offsets[None, :] * np.cos(theta[:, q, None])
            cy = y[:, q, None] + offsets[None, :] * np.sin(theta[:, q, None])
            d2 = ((cx[:, :, None] - obs.centers[None, None, :, 0]) ** 2
                  + (cy[:, :, None] - obs.centers[None, None, :, 1]) ** 2)
            reach = (radius + obs.radii + CLEARANCE_M) ** 2
            hit_q = (d2 < reach[None, None, :]).any(axis=(1, 2))
            hit[b_idx[hit_q], m_idx[hit_q]] = True
        return hit

    def start_collides(self) -> bool:
        """The vehicle at the initial state meets an obstacle at the initial time step."""
        vehicle = self.primitives.vehicle
        centers, radii = rectangle_discs(np.array(self.problem.start_xy),
                                         self.problem.start_heading_rad, vehicle.length_m,
                                         vehicle.width_m)
        obs = self.problem.obstacles_at(self.problem.initial_step)
        if not len(obs.radii):
            return False
        d = np.linalg.norm(centers[:, None, :] - obs.centers[None], axis=2)
        return bool((d < radii[:, None] + obs.radii[None]).any())

    # ------------------------------------------------------------------ goal
    @cached_property
    def goal_cells(self) -> list[np.ndarray | None]:
        """Per goal state: (2 LATERAL_HALF_CELLS + 1, station cells) bool of configurations
        whose position is in its shape (None: the goal has no position)."""
        import shapely
        out: list[np.ndarray | None] = []
        js = np.arange(self.num_station_cells)
        ms = np.arange(-LATERAL_HALF_CELLS, LATERAL_HALF_CELLS + 1)
        jj, mm = np.meshgrid(js, ms)
        x, y, _ = self.centers(self.station_m(jj.ravel()), self.lateral_m(mm.ravel()))
        for goal in self.problem.goals:
            if goal.position is None:
                out.append(None)
                continue
            inner = goal.position.buffer(-GOAL_MARGIN_M)
            out.append(shapely.contains_xy(inner, x, y).reshape(jj.shape))
        return out

    def at_goal(self, configs: np.ndarray, step: int) -> np.ndarray:
        """(B,) bool: the configurations' states at boundary ``step`` meet some goal state."""
        configs = np.asarray(configs, dtype=np.int64).reshape(-1, 3)
        t = self.time_step(step)
        speed = self.spec.speed_mps(configs[:, 2])
        heading = self.problem.reference.heading_at(self.station_m(configs[:, 0]))
        inside = (np.abs(configs[:, 1]) <= LATERAL_HALF_CELLS) & \
            (configs[:, 0] >= 0) & (configs[:, 0] < self.num_station_cells)
        out = np.zeros(len(configs), dtype=bool)
        for goal, cells in zip(self.problem.goals, self.goal_cells):
            ok = inside.copy()
            if goal.time_steps is not None:
                ok &= goal.time_steps[0] <= t <= goal.time_steps[1]
            if goal.velocity_mps is not None:
                lo, hi = goal.velocity_mps
                ok &= (speed >= lo + GOAL_MARGIN_MPS) & (speed <= hi - GOAL_MARGIN_MPS)
            if goal.orientation_rad is not None:
                lo, hi = goal.orientation_rad
                ok &= angle_in(heading, (lo + GOAL_MARGIN_RAD, hi - GOAL_MARGIN_RAD))
            if cells is not None:
                row = np.clip(configs[:, 1] + LATERAL_HALF_CELLS, 0, 2 * LATERAL_HALF_CELLS)
                col = np.clip(configs[:, 0], 0, self.num_station_cells - 1)
                ok &= cells[row, col]
            out |= ok
        return out

    def moves_reach_goal(self, configs: np.ndarray, step: int) -> np.ndarray:
        """(B, moves) bool: some state of the move (at a CommonRoad time step inside lattice
        step ``step``) meets a goal state: goal time windows narrower than a primitive, and
        goal regions a move passes through, end the trajectory there (it is cut at that
        state)."""
        import shapely
        configs = np.asarray(configs, dtype=np.int64).reshape(-1, 3)
        states = self.move_states(configs)                      # (B, moves, n, 5)
        n = self.spec.steps_per_primitive
        times = self.time_step(step) + 1 + np.arange(n)
        x, y, heading = self.centers(states[..., 0], states[..., 1], states[..., 4])
        out = np.zeros(states.shape[:2], dtype=bool)
        present = self.exists[configs[:, 2]]
        for goal in self.problem.goals:
            ok = np.broadcast_to(present[..., None], states.shape[:3]).copy()
            if goal.time_steps is not None:
                ok &= (times >= goal.time_steps[0]) & (times <= goal.time_steps[1])
            if not ok.any():
                continue
            if goal.velocity_mps is not None:
                lo, hi = goal.velocity_mps
                ok &= (states[..., 3] >= lo + GOAL_MARGIN_MPS) & \
                    (states[..., 3] <= hi - GOAL_MARGIN_MPS)
            if goal.orientation_rad is not None:
                lo, hi = goal.orientation_rad
                ok &= angle_in(heading, (lo + GOAL_MARGIN_RAD, hi - GOAL_MARGIN_RAD))
            if goal.position is not None and ok.any():
                inner = goal.position.buffer(-GOAL_MARGIN_M)
                ok &= np.nan_to_num(shapely.contains_xy(inner, np.nan_to_num(x),
                                                        np.nan_to_num(y))).astype(bool)
            out |= ok.any(axis=2)
        return out

    @cached_property
    def goal_station_cells(self) -> list[tuple[float, float]]:
        """Per goal state: the station cells its position covers along the route (the whole
        lattice without a position): the bound the A* heuristic counts on."""
        out = []
        for cells in self.goal_cells:
            if cells is None or not cells.any():
                out.append((0.0, float(self.num_station_cells)))
                continue
            cols = np.nonzero(cells.any(axis=0))[0]
            out.append((float(cols.min()), float(cols.max())))
        return out

    def steps_to_goal(self, config: tuple[int, int, int], step: int) -> int:
        """A lower bound on the lattice steps from ``config`` at ``step`` to a goal state:
        the station still to cover when speeding up every step (n steps from class i cover at
        most n^2 + 2 i n cells) and the earliest time step the goal accepts."""
        j, _, i = config
        best = math.inf
        n = self.spec.steps_per_primitive
        for goal, (lo, _hi) in zip(self.problem.goals, self.goal_station_cells):
            dist = lo - j
            need = 0 if dist <= 0 else math.ceil(-i + math.sqrt(i * i + dist) - 1e-9)
            if goal.time_steps is not None:
                wait = math.ceil((goal.time_steps[0] - self.time_step(step)) / n - 1e-9)
                need = max(need, wait)
            best = min(best, need)
        return int(best) if math.isfinite(best) else 0

    def move_cost(self, kind: MoveKind) -> float:
        return self.spec.duration_s * (1.0 + MOVE_COMFORT[kind])


def angle_in(angle: np.ndarray, interval: tuple[float, float]) -> np.ndarray:
    """Angles inside [lo, hi] up to a multiple of 2 pi."""
    lo, hi = interval
    return np.mod(np.asarray(angle) - lo, 2 * math.pi) <= (hi - lo) + 1e-12


def _ego_discs(length: float, width: float) -> tuple[np.ndarray, float]:
    centers, radii = rectangle_discs(np.zeros(2), 0.0, length, width)
    return centers[:, 0], float(radii[0])


__all__ = ["CLEARANCE_M", "LATERAL_HALF_CELLS", "MOVES", "MOVE_COMFORT", "RoadLattice",
           "angle_in"]
