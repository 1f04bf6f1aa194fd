"""Road-aligned motion primitives generated from the KS model.

A configuration of the road lattice is (station cell, lateral cell, speed class) on a
reference path: speed class i drives at ``v_i = speed_offset + i * speed_step``, and every
primitive takes one lattice step of ``T = steps_per_primitive * dt`` (a multiple of the
scenario's dt). The moves of a class (at most seven, so a step needs three qubits with the
null code):

======================  ==========  ===========  ==============================================
move                    class       lateral      how it is driven (inputs per dt)
======================  ==========  ===========  ==============================================
keep                    i           0            zero inputs (the null of the class it keeps)
speed_up                i + 1       0            a = +speed_step / T
slow_down / brake /     i - 1/2/3   0            a = -k speed_step / T
brake_hard
shift_left / _right     i           +1 / -1      steering-rate pattern +r,0,-r,-r,0,+r (dt-aligned,
                                                 antisymmetric: heading and steering end at 0),
                                                 r found by bisection for one lateral cell,
                                                 at most 0.7 x the steering-rate limit
======================  ==========  ===========  ==============================================

Every primitive starts and ends aligned with the road at zero steering, so any two chain;
its states at every dt come from :func:`~.ks.integrate_ks` with inputs inside the model's
limits (feasible by construction) and are stored with it. A move that the limits do not
allow at a class (a lateral shift at low speed, braking below zero, speeding up beyond the
power limit) is left out of that class.

With constant acceleration the station advance from class i to class j is exactly
``(v_i + v_j) / 2 * T``; with a station cell of ``speed_step * T / 2`` that is
``(i + j)`` cells plus ``speed_offset * T`` for every step, so in a frame moving at
``speed_offset`` the lattice is translation-invariant. A lateral shift covers slightly less
station than keeping (the car's path is longer than the road's); that deficit (centimetres)
is stored in its states and the road planner carries it, so positions are never snapped.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from .ks import KSParameters, integrate_ks

#: Version of the primitive file format.
FILE_FORMAT = 1
#: Share of the steering-rate limit a lateral shift may use: the rest is left for the road's
#: own curvature changes when the shift is driven along a curve.
SHIFT_RATE_SHARE = 0.7
#: Bisection iterations for the steering rate of a lateral shift (error < 1e-9 rad/s).
BISECTION_STEPS = 30


class MoveKind(str, Enum):
    """The moves of a speed class."""

    KEEP = "keep"
    SPEED_UP = "speed_up"
    SLOW_DOWN = "slow_down"
    BRAKE = "brake"
    BRAKE_HARD = "brake_hard"
    SHIFT_LEFT = "shift_left"
    SHIFT_RIGHT = "shift_right"

    @property
    def class_change(self) -> int:
        return {MoveKind.SPEED_UP: 1, MoveKind.SLOW_DOWN: -1, MoveKind.BRAKE: -2,
                MoveKind.BRAKE_HARD: -3}.get(self, 0)

    @property
    def lateral_cells(self) -> int:
        return {MoveKind.SHIFT_LEFT: 1, MoveKind.SHIFT_RIGHT: -1}.get(self, 0)


@dataclass(frozen=True)
class RoadLatticeSpec:
    """The discretisation of the road lattice.

    Attributes
    ----------
    dt_s : float
        The scenario's time step.
    steps_per_primitive : int
        Time steps per primitive (even, >= 4, for the dt-aligned steering pattern).
    speed_step_mps : float
        Speed between neighbouring classes.
    num_classes : int
        Speed classes 0..num_classes-1.
    lateral_cell_m : float
    speed_offset_mps : float
        Speed of class 0 (0: class 0 stands still, its null primitive is "wait").
    """

    dt_s: float = 0.1
    steps_per_primitive: int = 10
    speed_step_mps: float = 2.0
    num_classes: int = 26
    lateral_cell_m: float = 0.5
    speed_offset_mps: float = 0.0

    def __post_init__(self) -> None:
        if not (self.dt_s > 0 and math.isfinite(self.dt_s)):
            raise ValueError(f"dt_s must be a finite number > 0, got {self.dt_s!r}")
        n = self.steps_per_primitive
        if n < 4 or n % 2:
            raise ValueError(f"steps_per_primitive must be even and >= 4, got {n}")
        if not self.speed_step_mps > 0 or not self.lateral_cell_m > 0 or self.num_classes < 2:
            raise ValueError("speed_step_mps and lateral_cell_m must be > 0 and num_classes >= 2")
        if not 0 <= self.speed_offset_mps < self.speed_step_mps:
            raise ValueError(f"speed_offset_mps must be in [0, speed_step_mps), got "
                             f"{self.speed_offset_mps!r}")

    @property
    def duration_s(self) -> float:
        return self.dt_s * self.steps_per_primitive

    @property
    def station_cell_m(self) -> float:
        return self.speed_step_mps * self.duration_s / 2

    def speed_mps(self, speed_class: int) -> float:
        return self.speed_offset_mps + speed_class * self.speed_step_mps


@dataclass(frozen=True)
class RoadPrimitive:
    """One move from a speed class.

    ``states`` holds the KS state after every dt, relative to the start (station along the
    road, lateral offset, steering angle, speed, heading relative to the road):
    ``(ds_m, dl_m, delta_rad, v_mps, dpsi_rad)`` per row; ``inputs`` the (steering rate,
    acceleration) held over each dt.
    """

    kind: MoveKind
    start_class: int
    end_class: int
    states: tuple[tuple[float, ...], ...]
    inputs: tuple[tuple[float, ...], ...]

    @property
    def lateral_cells(self) -> int:
        return self.kind.lateral_cells

    def station_cells(self, frame_class: int = 0) -> int:
        """Nominal station advance in cells, in a frame moving at the speed of ``frame_class``."""
        return self.start_class + self.end_class - 2 * frame_class

    def array(self) -> np.ndarray:
        return np.asarray(self.states, dtype=np.float64)


@dataclass(frozen=True)
class RoadPrimitiveSet:
    """The primitives of every speed class, with what they were made from."""

    spec: RoadLatticeSpec
    vehicle: KSParameters
    by_class: tuple[tuple[RoadPrimitive, ...], ...]

    @property
    def max_moves(self) -> int:
        return max(len(p) for p in self.by_class)

    def move(self, speed_class: int, kind: MoveKind) -> RoadPrimitive | None:
        for prim in self.by_class[speed_class]:
            if prim.kind is kind:
                return prim
        return None


def _shift_pattern(n: int) -> np.ndarray:
    """Steering-rate signs +1 (a steps), 0 (b), -1 (2a), 0 (b), +1 (a) with 4a + 2b = n."""
    a = max(1, round(n / 5))
    b = (n - 4 * a) // 2
    return np.array([1] * a + [0] * b + [-1] * (2 * a) + [0] * b + [1] * a, dtype=np.float64)


def _start(speed: float) -> np.ndarray:
    return np.array([0.0, 0.0, 0.0, speed, 0.0])


def _longitudinal(spec: RoadLatticeSpec, vehicle: KSParameters, i: int, kind: MoveKind
                  ) -> RoadPrimitive | None:
    j = i + kind.class_change
    if not 0 <= j < spec.num_classes:
        return None
    accel = (spec.speed_mps(j) - spec.speed_mps(i)) / spec.duration_s
    inputs = np.zeros((spec.steps_per_primitive, 2))
    inputs[:, 1] = accel
    try:
        states = integrate_ks(vehicle, _start(spec.speed_mps(i)), inputs, spec.dt_s)
    except ValueError:
        return None
    return _primitive(kind, i, j, states, inputs)


def _shift(spec: RoadLatticeSpec, vehicle: KSParameters, i: int, kind: MoveKind
           ) -> RoadPrimitive | None:
    speed = spec.speed_mps(i)
    pattern = _shift_pattern(spec.steps_per_primitive)
    limit = SHIFT_RATE_SHARE * min(vehicle.steering_rate_max_rad_s,
                                   -vehicle.steering_rate_min_rad_s)
    target = spec.lateral_cell_m

    def run(rate: float) -> np.ndarray:
        inputs = np.stack([pattern * rate, np.zeros_like(pattern)], axis=1)
        return integrate_ks(vehicle, _start(speed), inputs, spec.dt_s)

    if speed <= 0 or run(limit)[-1, 1] < target:
        return None
    lo, hi = 0.0, limit
    for _ in range(BISECTION_STEPS):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if run(mid)[-1, 1] < target else (lo, mid)
    rate = hi * kind.lateral_cells
    inputs = np.stack([pattern * rate, np.zeros_like(pattern)], axis=1)
    return _primitive(kind, i, i, integrate_ks(vehicle, _start(speed), inputs, spec.dt_s), inputs)


def _primitive(kind: MoveKind, i: int, j: int, states: np.ndarray, inputs: np.ndarray
               ) -> RoadPrimitive:
    rel = states[:, [0, 1, 2, 3, 4]]
    return RoadPrimitive(kind, i, j, tuple(tuple(float(v) for v in row) for row in rel),
                         tuple((float(r), float(a)) for r, a in inputs))


def class_moves(spec: RoadLatticeSpec, vehicle: KSParameters, speed_class: int
                ) -> tuple[RoadPrimitive, ...]:
    """The moves of one speed class that the vehicle's limits allow."""
    moves = []
    for kind in MoveKind:
        make = _shift if kind.lateral_cells else _longitudinal
        prim = make(spec, vehicle, speed_class, kind)
        if prim is not None:
            moves.append(prim)
    return tuple(moves)


def generate_primitives(spec: RoadLatticeSpec, vehicle: KSParameters) -> RoadPrimitiveSet:
    """Every move of every class that the vehicle's limits allow (see the module doc)."""
    return RoadPrimitiveSet(spec, vehicle, tuple(class_moves(spec, vehicle, i)
                                                 for i in range(spec.num_classes)))


def save_primitives(primitives: RoadPrimitiveSet, path: str | Path) -> None:
    """Write the set as JSON (states rounded to 1e-9, far below the checker's 2 cm)."""
    data = {
        "format": FILE_FORMAT,
        "spec": {k: getattr(primitives.spec, k) for k in RoadLatticeSpec.__dataclass_fields__},
        "vehicle": primitives.vehicle.as_dict(),
        "primitives": [
            {"kind": p.kind.value, "start_class": p.start_class, "end_class": p.end_class,
             "states": [[round(v, 9) for v in row] for row in p.states],
             "inputs": [[round(v, 12) for v in row] for row in p.inputs]}
            for moves in primitives.by_class for p in moves],
    }
    Path(path).write_text(json.dumps(data, separators=(",", ":")) + "\n")


def load_primitives(path: str | Path) -> RoadPrimitiveSet:
    """Read a file written by :func:`save_primitives`; ValueError names what is wrong."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a primitive file: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FILE_FORMAT:
        raise ValueError(f"{path}: not a road primitive file of format {FILE_FORMAT}")
    try:
        spec = RoadLatticeSpec(**data["spec"])
        vehicle_data = dict(data["vehicle"])
        vehicle_data["vehicle_type"] = int(vehicle_data["vehicle_type"])
        vehicle = KSParameters(**vehicle_data)
        by_class: list[list[RoadPrimitive]] = [[] for _ in range(spec.num_classes)]
        for entry in data["primitives"]:
            prim = RoadPrimitive(MoveKind(entry["kind"]), int(entry["start_class"]),
                                 int(entry["end_class"]),
                                 tuple(tuple(map(float, r)) for r in entry["states"]),
                                 tuple(tuple(map(float, r)) for r in entry["inputs"]))
            by_class[prim.start_class].append(prim)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise ValueError(f"{path}: bad primitive file: {exc}") from None
    return RoadPrimitiveSet(spec, vehicle, tuple(tuple(m) for m in by_class))


__all__ = ["FILE_FORMAT", "MoveKind", "class_moves", "RoadLatticeSpec", "RoadPrimitive", "RoadPrimitiveSet",
           "generate_primitives", "load_primitives", "save_primitives"]
