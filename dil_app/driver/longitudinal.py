"""The virtual driver's feet and gear hand: speed control, best-gear shifting, clutch launch.

Pure functions of the car's parameters and a small controller state; the
autopilot and the scripted maneuvers ("accelerate using the driver", thesis
4.3) share them. Time is counted by the caller (one call per driver period).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.vehicle import layout as L
from dil_app.vehicle import model
from dil_app.vehicle.pack import Car


@dataclass(frozen=True)
class GearTable:
    """Best gear over road speed for the most tractive force (engine map x ratios)."""

    speeds: np.ndarray  # [m/s] grid
    best: np.ndarray  # best gear at each grid speed
    upshift: np.ndarray  # [m/s] speed to leave gear g (index g; 0 unused)
    force: np.ndarray  # [N] best full-throttle tractive force at each grid speed (no slip)
    rolling_radius: float  # [m]
    total_ratio: tuple[float, ...]  # engine / wheel speed per gear (index 0 = neutral: 0)
    # [kg] the car's mass plus its rotating drivetrain as mass at the wheels, per gear (index 0:
    # clutch open, the engine side not counted); () = the bare mass
    mass_eq: tuple[float, ...] = ()

    def gear_for(self, v: float, current: int, hysteresis: float = 1.0) -> int:
        """The best gear for speed ``v``, keeping ``current`` within ``hysteresis`` m/s."""
        i = min(int(max(v, 0.0) / (self.speeds[1] - self.speeds[0])), len(self.speeds) - 1)
        g = int(self.best[i])
        if current >= 1 and g < current and v > self.upshift[g] - hysteresis:
            return current  # don't drop a gear until clearly below its shift speed
        return g


_TABLES: dict[bytes, GearTable] = {}  # gear tables by the car's packed arrays (one table is ~3 ms)


def gear_table(car: Car, dv: float = 0.1) -> GearTable:
    """The car's :class:`GearTable`; made once per (parameters, tire, ``dv``) and shared (every
    run's longitudinal controller has one: ~3 ms a lap, measured with time.process_time)."""
    key = np.asarray(car.P, float).tobytes() + np.asarray(car.T, float).tobytes() + np.float64(dv).tobytes()
    table = _TABLES.get(key)
    if table is None:
        if len(_TABLES) > 64:  # a sweep's many cars: keep the cache small
            _TABLES.clear()
        table = _TABLES[key] = _gear_table(car, dv)
    return table


def _gear_table(car: Car, dv: float) -> GearTable:
    P = car.P
    ng = int(P[L.P_NGEARS])
    fz = (P[L.P_R0] - P[L.P_H0]) * P[L.P_CZ]
    re = float(model.rolling_radius(car.T, fz))
    i_fd = P[L.P_IR]
    w_lim = P[L.P_REV_LIMIT] * 0.985  # shift just before the limiter cuts
    ratios = [P[L.P_GEAR_RATIO + g] for g in range(1, ng + 1)]
    v_top = w_lim / (ratios[-1] * i_fd) * re
    speeds = np.arange(0.0, v_top + dv, dv)
    forces = np.full((ng, len(speeds)), -np.inf)
    for g, ratio in enumerate(ratios):
        w_e = speeds / re * ratio * i_fd
        ok = w_e <= w_lim
        t = np.array([model.engine_torque(P, max(w, P[L.P_IDLE]), 1.0) for w in w_e])
        forces[g, ok] = (t * ratio * i_fd / re)[ok]
    best = forces.argmax(axis=0) + 1
    force = forces.max(axis=0)
    best[~np.isfinite(force)] = ng
    force[~np.isfinite(force)] = 0.0  # past the limiter in top gear: no drive
    up = np.full(ng + 1, np.inf)
    for g in range(1, ng):
        idx = np.nonzero(best > g)[0]
        up[g] = speeds[idx[0]] if len(idx) else np.inf
    return GearTable(speeds=speeds, best=best, upshift=up, force=force, rolling_radius=re,
                     total_ratio=(0.0, *(r * i_fd for r in ratios)), mass_eq=equivalent_masses(P, re))


def equivalent_masses(P: np.ndarray, re: float) -> tuple[float, ...]:
    """[kg] mass plus rotating inertia seen at the wheels, per gear: m + sum J i^2 / re^2 over
    the drivetrain's shafts (``model.drivetrain_masses``). In 1st gear the engine side alone
    adds ~200 kg (vehicles/fs_racecar.yaml, clutch), so a driver asking for an acceleration
    with the bare mass gets little more than half of it."""
    M = np.empty(5)
    i_r, i_f = float(P[L.P_IR]), float(P[L.P_IF])
    out = []
    for g in range(int(P[L.P_NGEARS]) + 1):
        model.drivetrain_masses(P, g, M)
        rot = M[1] * i_r ** 2 + M[2] * i_f ** 2  # gearbox-out shaft (with the rear) and front shaft
        if g > 0:
            rot += M[0] * (P[L.P_GEAR_RATIO + g] * i_r) ** 2  # the engine side, clutch closed
        out.append(float(P[L.P_MH]) + rot / re ** 2)
    return tuple(out)


@dataclass
class Longitudinal:
    """Speed controller with launch clutch and best-gear shifts (one instance per run)."""

    table: GearTable
    mass: float  # [kg]
    P: np.ndarray = field(repr=False)  # packed vehicle parameters (engine maps)
    brake_decel: float = 14.0  # [m/s^2] deceleration the full pedal is worth on the road (estimated)
    kp: float = 1.5  # [1/s] speed error to acceleration demand
    ki: float = 0.8  # [1/s^2]
    launch_rpm: tuple[float, float] = (5500.0, 8500.0)  # clutch bite window [rpm]
    slip_target: float = 0.08  # [-] longitudinal slip near the tire's peak on the road (.tir)
    slip_gain: float = 8.0  # [1/slip] throttle reduction per unit of excess slip
    # [m/s^2] the combined grip the driver knows the car has (IPG Driver's "maximum traction,
    # braking, and lateral acceleration", thesis 4.3.0.1): "accelerate" asks at most the
    # longitudinal acceleration the friction circle leaves beside the lateral one
    # (:meth:`envelope`); inf = no limit (the shipped maneuver driver).
    grip: float = math.inf
    # [m/s^2] the most acceleration "accelerate" asks for (a driver's style, not the car's
    # limit); inf = full demand. The friction circle's longitudinal semi-axis is the smaller
    # of this and ``grip``: an ellipse of accel_max by grip, as IPG Driver's g-g limits.
    accel_max: float = math.inf
    # [m/s] the speed error within which the PI integrates (conditional integration against
    # wind-up: from a standing start the integral otherwise fills during the launch and carries
    # the car ~4 km/h past a held speed); inf = always (the autopilot's setting)
    integ_band: float = math.inf
    gear: int = 1
    launched: bool = False
    _integ: float = field(default=0.0, repr=False)

    def envelope(self, ay: float) -> float:
        """[m/s^2] the acceleration "accelerate" may ask for at lateral acceleration ``ay``: the
        ellipse of :attr:`accel_max` by :attr:`grip` (just ``accel_max`` without a grip)."""
        ax = min(self.accel_max, self.grip)
        if not math.isfinite(self.grip):
            return ax
        r = min(abs(ay) / self.grip, 1.0)
        return ax * math.sqrt(1.0 - r * r)

    def update(self, dt: float, v: float, v_target: float, a_ff: float, engine_rpm: float,
               gear_in: int, fixed_gear: int = 0, slip: float = 0.0,
               a_max: float = math.inf) -> tuple[float, float, float, int]:
        """Throttle, brake, clutch [0..1] and gear for speed ``v`` toward ``v_target`` [m/s].

        ``a_ff`` is the feed-forward acceleration of the speed profile [m/s^2];
        ``fixed_gear`` > 0 holds that gear (the lane change's "select 2nd gear"); ``slip`` is
        the largest longitudinal slip of the wheels: above ``slip_target`` the driver eases
        the throttle, as IPG Driver drives to the car's maximum traction (4.3.0.1); ``a_max``
        [m/s^2] caps the acceleration asked for (the friction circle, :meth:`envelope`).
        """
        err = v_target - v
        if abs(err) < self.integ_band:
            self._integ = min(max(self._integ + err * dt, -4.0), 4.0)
        a_fb = self.kp * err + self.ki * self._integ
        a = min(a_ff + a_fb, a_max)
        # gears: the best gear for the speed, or the fixed one
        if fixed_gear > 0:
            self.gear = fixed_gear
        else:
            self.gear = self.table.gear_for(v, self.gear)
        # throttle from the engine torque the demand needs, through the maps (4.2.1): the
        # closed-throttle torque is strongly negative at high speed, so pedal is not torque
        throttle = 0.0
        brake = 0.0
        ratio = self.table.total_ratio[gear_in] if gear_in > 0 else 0.0
        w_e = engine_rpm / model.RPM
        if a > 0.0 or ratio == 0.0:
            if ratio > 0.0:
                # the wheel force the demand needs. The planned acceleration (the profile's
                # feed-forward, or "accelerate"'s cap) moves the mass with its rotating drivetrain
                # (equivalent_masses), so that an acceleration asked for is the one the car makes;
                # the speed-error feedback keeps the bare mass its gains were tuned with (the
                # hold loop's gain unchanged), and the drag is fed forward.
                m_eq = self.table.mass_eq[gear_in] if self.table.mass_eq else self.mass
                if a_ff + a_fb > a_max:  # the cap binds: a = a_max is the acceleration planned
                    force = m_eq * a
                else:
                    force = m_eq * max(a_ff, 0.0) + self.mass * (a - max(a_ff, 0.0))
                drag = 0.5 * self.P[L.P_RHO] * self.P[L.P_CDA] * v * v
                t_need = (force + drag) * self.table.rolling_radius / ratio
                t0 = model.engine_torque(self.P, w_e, 0.0)
                t1 = model.engine_torque(self.P, w_e, 1.0)
                throttle = (t_need - t0) / max(t1 - t0, 1.0)
            else:
                throttle = 0.3 if a > 0.0 else 0.0
            throttle = min(max(throttle, 0.0), 1.0)
        else:
            # engine braking first, the pedal for the rest
            t0 = model.engine_torque(self.P, w_e, 0.0)
            a_engine = min(t0 * ratio / self.table.rolling_radius / self.mass, 0.0)
            if a < a_engine:
                brake = min((a_engine - a) / self.brake_decel, 1.0)
            else:
                throttle = 0.0
        if brake > 0.0:
            self._integ = min(self._integ, 0.0)
        if slip > self.slip_target and self.launched:
            throttle *= max(0.0, 1.0 - self.slip_gain * (slip - self.slip_target))
        # clutch: bite by engine speed when launching, release once the drive line is in sync;
        # press it when nearly stopped on the brakes so the engine does not stall
        clutch = 0.0
        if v < 1.0 and brake > 0.0:
            clutch = 1.0
            self.launched = False
        elif not self.launched:
            lo, hi = self.launch_rpm
            clutch = min(max(1.0 - (engine_rpm - lo) / (hi - lo), 0.0), 1.0)
            w_box = v / self.table.rolling_radius * self.table.total_ratio[self.gear]
            if gear_in == self.gear and abs(engine_rpm / model.RPM - w_box) < 0.05 * w_box + 10.0 and v > 2.0:
                self.launched = True
            if throttle > 0.0:
                throttle = max(throttle, 0.6)  # keep the engine on the cam while the clutch slips
        return throttle, brake, clutch, self.gear


def peak_grip(car: Car, mu_road: float) -> float:
    """[m/s^2] the tire file's peak friction (the smaller of x and y) at the mean static corner
    load on the road, times g: what the tires give at most, before load transfer."""
    from dil_app.vehicle.tire import peak_friction

    P = car.P
    fz = float(np.mean([P[L.P_F0 + i] + P[L.P_MU + i] * P[L.P_G] for i in range(4)]))
    mu_x, mu_y = peak_friction(car.vehicle.tire, fz, mu_road=mu_road)
    return min(mu_x, mu_y) * float(P[L.P_G])


def grip_estimate(car: Car, mu_road: float) -> float:
    """[m/s^2] the car's combined grip as a driver who knows it would take it: :func:`peak_grip`
    less 10 % for load sensitivity and load transfer (the autopilot learns its grip per bin as a
    fraction of this)."""
    return 0.9 * peak_grip(car, mu_road)


def longitudinal_for(car: Car, mu_road: float | None = None, grip_fraction: float = 0.0,
                     accel_max: float = math.inf, integ_band: float = math.inf) -> Longitudinal:
    """The car's longitudinal driver. ``grip_fraction`` > 0 (with ``mu_road``): "accelerate" keeps
    to a friction circle of that fraction of :func:`grip_estimate`; 0: no circle. ``accel_max``
    [m/s^2]: the most it asks for (inf: full demand); ``integ_band`` [m/s]: see the field."""
    mass = float(car.P[L.P_MH])
    grip = math.inf
    if grip_fraction > 0.0 and mu_road is not None:
        grip = grip_fraction * grip_estimate(car, mu_road)
    return Longitudinal(table=gear_table(car), mass=mass, P=car.P, grip=grip, accel_max=accel_max,
                        integ_band=integ_band)
