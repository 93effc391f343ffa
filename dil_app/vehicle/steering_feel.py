"""What the driver feels at the steering wheel: pure physics of one output row and the steering params.

The front tires' forces and aligning moments act at the contact patches; the road wheel turns
about the steering (kingpin) axis, so the torque the rack has to hold is their moment about that
axis. The axis meets the ground ``mechanical_trail`` t ahead of the contact patch and
``scrub_radius`` s inboard of it; it is tilted back by ``caster_angle`` (side view, top rearward)
and in by ``kingpin_inclination`` (front view, top inboard). With the wheel-frame forces Fx, Fy
(ISO 8855: x forward, y left, z up) at a patch that lies at r = (-t, +s, 0) from the axis's
ground point on the left wheel and (-t, -s, 0) on the right, the vertical moment about that point
is Mz - t Fy - s Fx on the left and Mz - t Fy + s Fx on the right, and its part along the axis's
unit vector (-tan caster, -/+ tan KPI, 1) / n, n = sqrt(1 + tan^2 caster + tan^2 KPI), is that
divided by n (5 deg caster and 6 deg KPI: n = 1.0093). Summed over FL and FR and taken through
the steering ratio (virtual work, T_sw d(theta_sw) = M_k d(delta), ``overall_ratio`` =
rack_ratio / rack_to_wheel, the model's P_STEER_RATIO) it is the torque at the steering wheel,
+ = towards the left:

* aligning: (Mz_FL + Mz_FR) / (n i): the MF 5.2 pneumatic trail, which collapses as the tires
  pass their peak side force (the lightening drivers feel at the limit: Mz rises with slip angle,
  then falls, by itself);
* trail: -t (Fy_FL + Fy_FR) / (n i): the caster trail, self-centring, saturating with Fy;
* kickback: s (Fx_FR - Fx_FL) / (n i): unequal drive or brake forces through the scrub radius
  (more braking on the left pulls the wheel left with positive scrub); equal ones cancel;
* friction: -T_c tanh(omega / OMEGA_FRICTION): Coulomb friction of rack, column and joints,
  against the steering-wheel speed omega [rad/s] (smoothed near 0 so a held wheel does not chatter);
* damping: -c omega: viscous damping of the steering system.

Left out, and why: the moments of the vertical loads about the inclined axis (the "jacking"
that lifts the front as the wheel steers, a centring that grows with the steering angle and
the load, and the load-transfer difference of the static moments): at FSAE's +-25 deg of road
wheel and 5-6 deg of caster and KPI they are a few tenths of a N m at the steering wheel next to
several N m of trail and aligning moment (estimated), and they need the steering angle's
rotation of the patch about the axis, which this straight-ahead geometry does not carry. The
Ackermann difference of the two wheels' ratios is left out with it (the shipped car has none).
The steering params with none of these fields (an old vehicle file) give 0 trail, scrub,
friction and damping: only the aligning moment is felt (n = 1), as before.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from dil_app.vehicle import layout as L
from dil_app.vehicle.params import Steering

# [rad/s] below this steering-wheel speed the Coulomb friction fades to 0 (tanh): estimated,
# 0.1 rad/s = 6 deg/s is slower than a driver's smallest correction (~20-50 deg/s) and well
# above the jitter of a 100 Hz difference of a wheel's 0.05 deg encoder steps; plausible 0.05-0.3
OMEGA_FRICTION = 0.1

NO_GEOMETRY = ("the vehicle file's steering has no mechanical trail, scrub radius, friction or damping: "
               "force feedback uses the tires' aligning moments only")


class SteeringFeel(NamedTuple):
    """The steering-wheel torque [N m] (+ = towards the left) by source, and their sum."""

    aligning: float
    trail: float
    kickback: float
    friction: float
    damping: float

    @property
    def total(self) -> float:
        """[N m] all of it."""
        return self.aligning + self.trail + self.kickback + self.friction + self.damping


def axis_factor(steering: Steering) -> float:
    """The axis factor n = |(tan caster, tan KPI, 1)|: a vertical moment M is M / n along the steering axis."""
    tc = math.tan(math.radians(steering.caster_angle))
    tk = math.tan(math.radians(steering.kingpin_inclination))
    return math.sqrt(1.0 + tc * tc + tk * tk)


def has_geometry(steering: Steering) -> bool:
    """Whether the steering params carry anything beyond the tires' aligning moments."""
    return any((steering.mechanical_trail, steering.scrub_radius, steering.friction_torque, steering.damping))


def steering_feel(out_row: np.ndarray, steering: Steering, sw_rate: float = 0.0, *,
                  ratio: float | None = None) -> SteeringFeel:
    """The torque at the steering wheel from one model output row, by source.

    ``sw_rate`` [rad/s]: the steering-wheel speed (+ = turning left) the friction and damping
    oppose; ``ratio`` [-]: steering-wheel per road-wheel angle (default the params' own).
    """
    i = steering.overall_ratio if ratio is None else float(ratio)
    k = 1.0 / (axis_factor(steering) * i)
    mz = float(out_row[L.O_MZ + 0]) + float(out_row[L.O_MZ + 1])
    fy = float(out_row[L.O_FY + 0]) + float(out_row[L.O_FY + 1])
    dfx = float(out_row[L.O_FX + 1]) - float(out_row[L.O_FX + 0])  # FR - FL
    w = float(sw_rate)
    return SteeringFeel(
        aligning=k * mz,
        trail=-k * steering.mechanical_trail * fy,
        kickback=k * steering.scrub_radius * dfx,
        friction=-steering.friction_torque * math.tanh(w / OMEGA_FRICTION),
        damping=-steering.damping * w,
    )


class SteeringRate:
    """The steering-wheel speed [rad/s] from successive output rows (their O_STEER_WHEEL and O_TIME).

    The first row, a row not later than the one before (a new run, a replay's jump back) and a
    gap over ``max_gap`` [s] (a pause) give 0: there is no speed to tell.
    """

    def __init__(self, max_gap: float = 0.1) -> None:
        self.max_gap = float(max_gap)
        self._t: float | None = None
        self._angle = 0.0
        self.rate = 0.0

    def update(self, out_row: np.ndarray) -> float:
        """The speed between the last row and this one [rad/s]."""
        t, a = float(out_row[L.O_TIME]), float(out_row[L.O_STEER_WHEEL])
        dt = None if self._t is None else t - self._t
        self.rate = (a - self._angle) / dt if dt is not None and 0.0 < dt <= self.max_gap else 0.0
        self._t, self._angle = t, a
        return self.rate
