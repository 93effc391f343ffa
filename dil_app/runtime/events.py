"""FSAE sanity events driven by closed-loop virtual drivers: acceleration and skidpad.

Each event is a pure function of a :class:`~dil_app.vehicle.pack.Car`: no files, no
printing, no clock; the same car gives the same result. The driver works at the ECU
rate (10 ms): it reads the last output row of a 10-step block of the model, decides
its inputs and holds them over the next block.

Acceleration (FSAE 75 m): standing start in 1st gear. The driver holds the engine at
``LAUNCH_RPM`` with the clutch down, then lets the clutch out linearly over
``CLUTCH_RELEASE_S`` at full throttle; from then on it lifts the throttle in
proportion to how far the longitudinal slip of the driven wheels (all four on an AWD
car, the rears on an RWD car) exceeds ``SLIP_TARGET``, shifts up when the engine
reaches the rev limiter, and steers straight with a small correction on lateral
position and yaw. The time runs from the start of the clutch release until the CG
crosses a gate ``distance`` metres ahead of where it stood (linear interpolation
between 1 ms model steps).

Skidpad (FSAE figure of eight, one circle): the car starts on the driving line
(radius 9.125 m: 15.25 m inner diameter plus half the 3 m lane) in 2nd gear. A
path-following steering controller (kinematic feed-forward L/R, course-angle and
lateral-error feedback, integral of the lateral error for the understeer) and a
throttle/brake PI speed controller drive it while the target speed ramps up slowly.
The ramp stops when the car leaves the line by more than 0.5 m, its yaw rate
departs from v/R by more than 30 % (a spin), or its speed no longer rises. The result is the highest speed the car held for at least
``HOLD_S`` with the CG within ``HOLD_ERR`` of the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.errors import SimulationError
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car

CHUNK = 10  # model steps per driver update (10 ms at the 1 ms model step: the ECU rate)

# --- acceleration driver, tuned once on the AWD Haldex car (fs_racecar), used for every car
LAUNCH_RPM = 11000.0  # [rpm] engine speed held with the clutch down before the release
PRE_LAUNCH_S = 1.0  # [s] settling time on the line (brakes on, engine at launch rpm); not timed
CLUTCH_RELEASE_S = 0.3  # [s] linear clutch release, pedal down -> up
SLIP_TARGET = 0.10  # [-] longitudinal slip of the driven wheels the driver aims for
SLIP_GAIN = 10.0  # [1/slip] throttle lifted per unit of slip above the target
SHIFT_MARGIN_RPM = 100.0  # [rpm] shift when the engine is this close to the rev limiter
SHIFT_HOLDOFF_S = 0.25  # [s] no further shift request this soon after one
ACCEL_TIMEOUT_S = 20.0  # [s] give up (finished = False) after this long

# --- skidpad driver
SKIDPAD_GEAR = 2
SKIDPAD_START_SPEED = 8.0  # [m/s] ~0.7 g on the 9.125 m line: well inside the limit
SKIDPAD_SETTLE_S = 6.0  # [s] held at the start speed before the ramp
SKIDPAD_RAMP = 0.15  # [m/s per s] target-speed ramp
SKIDPAD_MAX_S = 120.0  # [s] simulated-time cap
HOLD_S = 2.0  # [s] a speed counts when held this long ...
HOLD_ERR = 0.3  # [m] ... with the CG this close to the line
LOST_ERR = 0.5  # [m] lateral error at which the car has lost the line
SPIN_FRAC = 0.3  # [-] yaw rate this far (relative) from v/R: the car spins or ploughs off
STALL_S = 4.0  # [s] the speed "no longer rises" when it gained less than STALL_DV in this time
STALL_DV = 0.05  # [m/s]


@dataclass(frozen=True)
class AccelResult:
    """Result of the FSAE 75 m acceleration event."""

    time_s: float  # [s] clutch release start -> CG through the finish gate (nan if not finished)
    trap_speed_kmh: float  # [km/h] speed at the finish gate
    shifts: list[float] = field(default_factory=list)  # [s] up-shift request times, same origin
    launch_rpm: float = 0.0  # [rpm] engine speed when the clutch release started
    peak_slip_rear: float = 0.0  # [-] largest rear longitudinal slip during the run
    finished: bool = False
    reason: str = ""


@dataclass(frozen=True)
class SkidpadResult:
    """Result of the FSAE skidpad event (one circle at the highest speed held)."""

    lap_time_s: float  # [s] one lap of the driving line at the held speed: 2 pi R / v
    lateral_g: float  # [g] v^2 / R at the held speed
    measured_ay_g: float  # [g] mean measured lateral acceleration (O_AY) over the hold window
    speed: float  # [m/s] highest speed held >= HOLD_S within HOLD_ERR of the line (window minimum)
    steer_wheel_deg: float  # [deg] mean steering-wheel angle over the window (+ = left)
    beta_deg: float  # [deg] mean body slip angle over the window
    radius: float  # [m] driving-line radius
    direction: str  # "left" or "right"
    sim_time_s: float  # [s] simulated time the event took
    finished: bool
    reason: str


def _gear_ratio(car: Car, gear: int) -> float:
    return float(car.P[L.P_GEAR_RATIO + gear])


def _hold_throttle(car: Car, rpm: float) -> float:
    """Throttle at which the engine makes no net torque at ``rpm`` (free-revving balance)."""
    e = car.vehicle.params.engine
    t1 = float(np.interp(rpm, [p[0] for p in e.full_throttle], [p[1] for p in e.full_throttle]))
    t0 = float(np.interp(rpm, [p[0] for p in e.zero_throttle], [p[1] for p in e.zero_throttle]))
    return min(max(-t0 / (t1 - t0), 0.0), 1.0) if t1 > t0 else 0.0


def acceleration(car: Car, distance: float = 75.0, coupling_command: float = 5000.0,
                 mu: float = 0.8, _trace: list | None = None) -> AccelResult:
    """FSAE acceleration event: time over ``distance`` [m] from a standing start."""
    rev_limit = float(car.vehicle.params.engine.rev_limit)
    awd = int(car.P[L.P_CPL_TYPE]) != 0
    driven = (0, 1, 2, 3) if awd else (2, 3)
    ngears = int(car.P[L.P_NGEARS])
    dt = car.dt
    S = car.initial_state(speed=0.0, gear=1)
    U = car.inputs(CHUNK, mu)
    U[:, L.U_GEAR] = 1
    U[:, L.U_CC_CMD] = coupling_command
    U[:, L.U_CLUTCH] = 1.0
    x0, y0, yaw0 = S[L.S_X], S[L.S_Y], S[L.S_PSI]
    cy, sy = math.cos(yaw0), math.sin(yaw0)

    def fail(reason: str, **kw) -> AccelResult:
        return AccelResult(time_s=math.nan, trap_speed_kmh=math.nan, finished=False,
                           reason=reason, **kw)

    # on the line: brakes on, clutch down, engine brought to the launch rpm
    rpm = float(S[L.S_WE]) * 60.0 / (2.0 * math.pi)
    thr_hold = _hold_throttle(car, LAUNCH_RPM)
    try:
        for _ in range(int(round(PRE_LAUNCH_S / (CHUNK * dt)))):
            U[:, L.U_BRAKE] = 1.0
            U[:, L.U_THROTTLE] = min(max(thr_hold + (LAUNCH_RPM - rpm) / 1500.0, 0.0), 1.0)
            out = car.run(S, U)
            rpm = out[-1, L.O_ENGINE_RPM]
    except SimulationError as e:
        return fail(f"model diverged on the line: {e}")
    launch_rpm = float(rpm)

    gear = 1
    shifts: list[float] = []
    last_shift = -1e9
    peak_slip_rear = 0.0
    t = 0.0  # timed from the clutch release start
    steer = 0.0
    throttle = 1.0
    s_prev, v_prev = 0.0, 0.0
    n_chunks = int(round(ACCEL_TIMEOUT_S / (CHUNK * dt)))
    try:
        for k in range(n_chunks):
            U[:, L.U_BRAKE] = 0.0
            U[:, L.U_STEER] = steer
            U[:, L.U_THROTTLE] = throttle
            U[:, L.U_GEAR] = gear
            # clutch pedal: linear from down (1) to up (0) over the release time, per step
            ts = t + dt * np.arange(1, CHUNK + 1)
            U[:, L.U_CLUTCH] = np.clip(1.0 - ts / CLUTCH_RELEASE_S, 0.0, 1.0)
            out = car.run(S, U)
            if _trace is not None:
                _trace.append(out[-1].copy())
            # finish gate along the start heading
            s = (out[:, L.O_X] - x0) * cy + (out[:, L.O_Y] - y0) * sy
            peak_slip_rear = max(peak_slip_rear, float(np.max(out[:, L.O_KAPPA + 2:L.O_KAPPA + 4])))
            if s[-1] >= distance:
                j = int(np.argmax(s >= distance))
                s_a = s[j - 1] if j > 0 else s_prev
                v_a = out[j - 1, L.O_SPEED] if j > 0 else v_prev
                f = (distance - s_a) / (s[j] - s_a)
                t_fin = t + dt * (j + f)
                v_fin = v_a + f * (out[j, L.O_SPEED] - v_a)
                return AccelResult(time_s=float(t_fin), trap_speed_kmh=float(v_fin * 3.6),
                                   shifts=shifts, launch_rpm=launch_rpm,
                                   peak_slip_rear=peak_slip_rear, finished=True,
                                   reason=f"{distance:g} m reached")
            s_prev = s[-1]
            v_prev = out[-1, L.O_SPEED]
            t += CHUNK * dt
            o = out[-1]
            # driver for the next 10 ms
            slip = max(o[L.O_KAPPA + i] for i in driven)
            throttle = min(max(1.0 - SLIP_GAIN * (slip - SLIP_TARGET), 0.0), 1.0)
            if (o[L.O_ENGINE_RPM] >= rev_limit - SHIFT_MARGIN_RPM and gear < ngears
                    and t - last_shift >= SHIFT_HOLDOFF_S and t > CLUTCH_RELEASE_S):
                gear += 1
                last_shift = t
                shifts.append(round(t, 6))
            # straight: lateral offset and yaw from the start line [m, rad] -> steering wheel [rad]
            dx, dy = o[L.O_X] - x0, o[L.O_Y] - y0
            lat = -dx * sy + dy * cy
            dyaw = math.remainder(o[L.O_YAW] - yaw0, 2.0 * math.pi)
            steer = min(max(-(0.3 * lat + 2.0 * dyaw), -0.5), 0.5)
    except SimulationError as e:
        return fail(f"model diverged: {e}", shifts=shifts, launch_rpm=launch_rpm,
                    peak_slip_rear=peak_slip_rear)
    return fail(f"did not reach {distance:g} m in {ACCEL_TIMEOUT_S:g} s", shifts=shifts,
                launch_rpm=launch_rpm, peak_slip_rear=peak_slip_rear)


def skidpad(car: Car, radius: float = 9.125, coupling_command: float = 5000.0, mu: float = 0.8,
            direction: str = "left", _trace: list | None = None) -> SkidpadResult:
    """FSAE skidpad: the highest speed held on a circle of ``radius`` [m], and what it takes."""
    if direction not in ("left", "right"):
        raise ValueError(f"direction must be 'left' or 'right', not {direction!r}")
    sgn = 1.0 if direction == "left" else -1.0
    dt = car.dt
    T = CHUNK * dt
    wheelbase = float(car.P[L.P_WHEELBASE])
    ratio = float(car.P[L.P_STEER_RATIO])
    sw_max = float(car.P[L.P_STEER_MAX])
    ff = math.atan(wheelbase / radius)  # kinematic road-wheel angle [rad]
    S = car.initial_state(speed=SKIDPAD_START_SPEED, gear=SKIDPAD_GEAR)
    cx, cy = float(S[L.S_X]), float(S[L.S_Y]) + sgn * radius  # centre of the circle
    U = car.inputs(CHUNK, mu)
    U[:, L.U_GEAR] = SKIDPAD_GEAR
    U[:, L.U_CC_CMD] = coupling_command
    U[:, L.U_STEER] = sgn * ff * ratio

    steer_i = 0.0  # integral of the lateral error [rad of road wheel]
    speed_i = 0.0  # integral part of the pedal command [-]
    rec_t, rec_v, rec_e, rec_ay, rec_sw, rec_beta = [], [], [], [], [], []
    reason = ""
    limit_found = False
    n_chunks = int(round(SKIDPAD_MAX_S / T))
    stall_n = int(round(STALL_S / T))
    t = 0.0
    for k in range(n_chunks):
        try:
            out = car.run(S, U)
        except SimulationError as e:
            reason = f"model diverged: {e}"
            break
        o = out[-1]
        t += T
        if _trace is not None:
            _trace.append(o.copy())
        dx, dy = o[L.O_X] - cx, o[L.O_Y] - cy
        err = math.hypot(dx, dy) - radius  # + = outside the line
        theta = math.atan2(dy, dx)
        course = o[L.O_YAW] + o[L.O_BETA]
        # course relative to the tangent, + = pointing into the circle
        eps = sgn * math.remainder(course - (theta + sgn * 0.5 * math.pi), 2.0 * math.pi)
        v = float(o[L.O_SPEED])
        rec_t.append(t)
        rec_v.append(v)
        rec_e.append(err)
        rec_ay.append(sgn * o[L.O_AY])
        rec_sw.append(sgn * o[L.O_STEER_WHEEL])
        rec_beta.append(sgn * o[L.O_BETA])
        if abs(err) > LOST_ERR:
            reason = f"left the line (lateral error {err:+.2f} m) at {v:.2f} m/s"
            limit_found = True
            break
        r_path = v / radius
        if t > SKIDPAD_SETTLE_S and abs(sgn * o[L.O_YAW_RATE] - r_path) > SPIN_FRAC * r_path:
            reason = (f"lost yaw balance (yaw rate {sgn * o[L.O_YAW_RATE]:.2f} rad/s, "
                      f"line needs {r_path:.2f}; body slip {math.degrees(sgn * o[L.O_BETA]):+.1f} deg) "
                      f"at {v:.2f} m/s")
            limit_found = True
            break
        if t > SKIDPAD_SETTLE_S + STALL_S and v - rec_v[-1 - stall_n] < STALL_DV:
            reason = f"speed no longer rises ({v:.2f} m/s)"
            limit_found = True
            break
        # steering: kinematic feed-forward, course and lateral-error feedback, integral of the error
        steer_i = min(max(steer_i + 0.05 * err * T, -0.2), 0.2)
        delta = ff + 0.8 * (math.atan(0.5 * err) - eps) + steer_i
        U[:, L.U_STEER] = min(max(sgn * delta * ratio, -sw_max), sw_max)
        # speed: ramped target, pedal PI (positive = throttle, negative = brake)
        v_target = SKIDPAD_START_SPEED + SKIDPAD_RAMP * max(t - SKIDPAD_SETTLE_S, 0.0)
        dv = v_target - v
        speed_i = min(max(speed_i + 0.3 * dv * T, -0.2), 1.0)
        pedal = 0.5 * dv + speed_i
        U[:, L.U_THROTTLE] = min(max(pedal, 0.0), 1.0)
        U[:, L.U_BRAKE] = min(max(-0.3 * pedal, 0.0), 1.0)
    else:
        reason = f"time limit {SKIDPAD_MAX_S:g} s reached before the limit"

    nan = math.nan
    n_hold = int(round(HOLD_S / T))
    v_arr, e_arr = np.array(rec_v), np.abs(np.array(rec_e))
    best = -1
    if len(v_arr) >= n_hold:
        wv = np.lib.stride_tricks.sliding_window_view(v_arr, n_hold).min(axis=1)
        we = np.lib.stride_tricks.sliding_window_view(e_arr, n_hold).max(axis=1)
        ok = np.flatnonzero(we <= HOLD_ERR)
        if ok.size:
            best = int(ok[np.argmax(wv[ok])])
    if best < 0:
        return SkidpadResult(lap_time_s=nan, lateral_g=nan, measured_ay_g=nan, speed=nan,
                             steer_wheel_deg=nan, beta_deg=nan, radius=radius, direction=direction,
                             sim_time_s=t, finished=False,
                             reason=(reason + "; " if reason else "") + "no speed held on the line")
    g = float(car.P[L.P_G])
    sl = slice(best, best + n_hold)
    v_held = float(wv[best])
    return SkidpadResult(
        lap_time_s=2.0 * math.pi * radius / v_held,
        lateral_g=v_held * v_held / radius / g,
        measured_ay_g=float(np.mean(rec_ay[sl])) / g,
        speed=v_held,
        steer_wheel_deg=math.degrees(float(np.mean(rec_sw[sl]))),
        beta_deg=math.degrees(float(np.mean(rec_beta[sl]))),
        radius=radius, direction=direction, sim_time_s=t, finished=limit_found, reason=reason)
