"""The kinematic single-track model (KS) of CommonRoad's vehicle models.

State ``[x, y, steering angle, speed, heading]``, input ``[steering rate, acceleration]``::

    x' = v cos(psi),  y' = v sin(psi),  delta' = v_delta,  v' = a,  psi' = v tan(delta) / l_wb

Inputs are held constant over each time step dt, which is what the drivability checker's
feasibility test reconstructs between consecutive states, and integrated with classical RK4
on sub-steps. The published parameters (``vehiclemodels.parameters_vehicle1..3``) are read
once by :meth:`KSParameters.published` (the ``commonroad`` extra); the primitive files store
the values they were generated with, so loading a file needs no CommonRoad package.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import IntEnum

import numpy as np

#: RK4 sub-steps per time step (the end state of a 1 s primitive agrees with 100 sub-steps
#: to < 1e-6 m).
RK4_SUBSTEPS = 10


class VehicleType(IntEnum):
    """CommonRoad's vehicle types (the ``vehicle_type`` of a solution)."""

    FORD_ESCORT = 1
    BMW_320i = 2
    VW_VANAGON = 3


@dataclass(frozen=True)
class KSParameters:
    """What the KS model and its constraints need of one vehicle type.

    Lengths in metres, angles in radians, speeds in m/s, accelerations in m/s^2.
    """

    vehicle_type: int
    length_m: float
    width_m: float
    wheelbase_m: float
    #: From the centre of gravity (CommonRoad's position, the rectangle's centre) back to the
    #: rear axle, the KS model's reference point (``b``).
    rear_axle_m: float
    steering_min_rad: float
    steering_max_rad: float
    steering_rate_min_rad_s: float
    steering_rate_max_rad_s: float
    acceleration_max_mps2: float
    switching_speed_mps: float
    speed_min_mps: float
    speed_max_mps: float

    @staticmethod
    def published(vehicle_type: VehicleType = VehicleType.BMW_320i) -> KSParameters:
        """The parameters CommonRoad publishes for ``vehicle_type`` (``vehiclemodels``)."""
        import importlib
        name = f"parameters_vehicle{int(vehicle_type)}"
        module = importlib.import_module(f"vehiclemodels.{name}")
        p = getattr(module, name)()
        return KSParameters(int(vehicle_type), float(p.l), float(p.w), float(p.a + p.b),
                            float(p.b),
                            float(p.steering.min), float(p.steering.max),
                            float(p.steering.v_min), float(p.steering.v_max),
                            float(p.longitudinal.a_max), float(p.longitudinal.v_switch),
                            float(p.longitudinal.v_min), float(p.longitudinal.v_max))

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}

    def max_acceleration_mps2(self, speed_mps: float) -> float:
        """The largest forward acceleration at ``speed_mps`` (above the switching speed the
        engine's power limits it to a_max * v_switch / v)."""
        if speed_mps > self.switching_speed_mps:
            return self.acceleration_max_mps2 * self.switching_speed_mps / speed_mps
        return self.acceleration_max_mps2

    def input_violation(self, state: np.ndarray, steering_rate: float, accel: float) -> str:
        """Why an input breaks the model's constraints at ``state`` ('' when it does not)."""
        speed = float(state[3])
        if not self.steering_rate_min_rad_s - 1e-12 <= steering_rate <= \
                self.steering_rate_max_rad_s + 1e-12:
            return f"steering rate {steering_rate:.3f} rad/s outside the limits"
        if accel > self.max_acceleration_mps2(speed) + 1e-9 or \
                accel < -self.acceleration_max_mps2 - 1e-9:
            return f"acceleration {accel:.3f} m/s^2 at {speed:.2f} m/s outside the limits"
        return ""


def _ks_rate(state: np.ndarray, steering_rate: float, accel: float, wheelbase_m: float
             ) -> np.ndarray:
    _, _, delta, v, psi = state
    return np.array([v * math.cos(psi), v * math.sin(psi), steering_rate, accel,
                     v / wheelbase_m * math.tan(delta)])


def integrate_ks(params: KSParameters, start: np.ndarray, inputs: np.ndarray, dt_s: float
                 ) -> np.ndarray:
    """States after each time step of piecewise constant ``inputs`` (n, 2).

    Returns an (n, 5) array ``[x, y, delta, v, psi]``. Raises ValueError when an input
    breaks the steering-rate or acceleration limits, or a state leaves the steering or
    speed limits: every state returned is reachable within the model's constraints.
    """
    state = np.asarray(start, dtype=np.float64).copy()
    out = np.empty((len(inputs), 5))
    h = dt_s / RK4_SUBSTEPS
    for i, (rate, accel) in enumerate(np.asarray(inputs, dtype=np.float64)):
        why = params.input_violation(state, float(rate), float(accel))
        if why:
            raise ValueError(f"step {i}: {why}")
        for _ in range(RK4_SUBSTEPS):
            k1 = _ks_rate(state, rate, accel, params.wheelbase_m)
            k2 = _ks_rate(state + h / 2 * k1, rate, accel, params.wheelbase_m)
            k3 = _ks_rate(state + h / 2 * k2, rate, accel, params.wheelbase_m)
            k4 = _ks_rate(state + h * k3, rate, accel, params.wheelbase_m)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not params.steering_min_rad - 1e-12 <= state[2] <= params.steering_max_rad + 1e-12:
            raise ValueError(f"step {i}: steering angle {state[2]:.3f} rad outside the limits")
        if not params.speed_min_mps - 1e-9 <= state[3] <= params.speed_max_mps + 1e-9:
            raise ValueError(f"step {i}: speed {state[3]:.3f} m/s outside the limits")
        out[i] = state
    return out


__all__ = ["KSParameters", "RK4_SUBSTEPS", "VehicleType", "integrate_ks"]
