"""The learning autopilot's control, compiled: what :meth:`Autopilot.control` and
:meth:`Longitudinal.update` do each driver period, on flat arrays, for the compiled block loop
(:mod:`dil_app.runtime.fastloop`).

The Python classes stay the reference implementation: :func:`pack` reads an
:class:`~dil_app.driver.autopilot.Autopilot` into the arrays below, :func:`unpack` writes the
hands' and feet's state back (the observation arrays are the autopilot's own, changed in
place), so either implementation can drive any block of a lap. The arithmetic is the Python
code's, operation for operation and in the same order (numba does not reorder float
operations without ``fastmath``), and ``min``/``max`` keep Python's choice between equal
operands (:mod:`dil_app.pyfloat`), so the two agree bit for bit.

Arrays (float64 unless said; indices are the named constants of this module):

* ``AP`` the driver's constants (``A_*``): :class:`AutopilotParams` and what the autopilot
  derived from the car and the course;
* ``GP`` the longitudinal controller's constants (``G_*``), with the gear table's arrays
  ``best`` (int64), ``upshift``, ``total_ratio`` and ``mass_eq``;
* ``grid``: the tuple (offset, line_heading, kappa, profile, road_heading) over the 1 m grid;
* ``DS`` the state the Python objects keep between calls (``D_*``): the last projection,
  the steering-wheel angle, the controller's gear, launch flag and integral;
* ``obs``: the tuple (max_error, max_beta, off_road (bool), visited (bool), min_room) per
  learning bin.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.pyfloat import pymax, pymin
from dil_app.track import kernels as K
from dil_app.vehicle import layout as L
from dil_app.vehicle import model

TWO_PI = 2.0 * math.pi

# --- AP: the autopilot's constants
A_DS = 0  # [m] grid step of the line and the profile
A_BIN_LENGTH = 1  # [m] learning bin
A_FEEDFORWARD = 2  # [s] preview of the path curvature
A_LATERAL_GAIN = 3  # [m/s per m] Stanley gain
A_COUNTERSTEER = 4  # [-] road-wheel angle per rad of excess body slip
A_STEER_RATE = 5  # [rad/s] steering-wheel rate limit (math.radians of the params' deg/s)
A_SPEED_PREVIEW = 6  # [s] look-ahead on the speed profile
A_SLIDE_BETA = 7  # [rad]
A_WIDE_ERROR = 8  # [m]
A_FRONT = 9  # [m] front axle ahead of the CG
A_RATIO = 10  # [-] steering ratio
A_STEER_MAX = 11  # [rad] steering-wheel travel
A_FRONT_SHARE = 12  # [kg] mass on the front axle
A_FRONT_STIFFNESS = 13  # [N/rad] front axle cornering stiffness
A_REAR_SHARE = 14  # [kg]
A_REAR_STIFFNESS = 15  # [N/rad]
A_REAR_ARM = 16  # [m] rear axle behind the CG (-P_HPX of the rear left corner)
A_NBINS = 17  # [-] learning bins
A_CLOSED = 18  # 0/1: the course closes on itself
A_LENGTH = 19  # [m] course length
# 2.0, the exponent of the profile's squares, read from the array at run time: Autopilot.control
# squares numpy float64 scalars (``profile[j] ** 2``), which calls libm's pow; that differs from
# x * x in the last bit for ~0.1 % of speeds (measured: 180 of 200 000 uniform in 0..45 m/s),
# and numba folds a constant exponent into x * x, so only a run-time exponent matches
A_SQUARE = 20
A_REJOIN_SPEED = 21  # [m/s] the least speed a lift asks for (off the line, at rest: rejoin and launch)
A_REJOIN_ANGLE = 22  # [rad] the steepest approach to the line (the lateral-error term's cap)
A_HALF_ROAD = 23  # [m] half the road's width
A_REACH_LONG = 24  # [m] the lap timer's footprint: the longer of CG-to-front and CG-to-rear
A_REACH_HALF = 25  # [m] its half-width (half the track + half a tire)
A_FF_BAND = 26  # [m/s] below the target by more: no deceleration fed forward
A_FRONT_PEAK = 27  # [rad] the front tire's peak slip angle at its static load
A_US_LIFT = 28  # [-] Autopilot.understeer_lift (AutopilotParams.understeer_lift, or the line's default)
A_US_SLIP = 29  # [-] AutopilotParams.understeer_slip
A_SIZE = 30

# --- GP: the longitudinal controller's constants (driver/longitudinal.py)
G_DV = 0  # [m/s] gear-table speed step
G_NSPEEDS = 1  # [-] gear-table points
G_RE = 2  # [m] rolling radius
G_MASS = 3  # [kg]
G_BRAKE_DECEL = 4  # [m/s^2] the full pedal's deceleration
G_KP = 5  # [1/s]
G_KI = 6  # [1/s^2]
G_LAUNCH_LO = 7  # [rpm] clutch bite window
G_LAUNCH_HI = 8  # [rpm]
G_SLIP_TARGET = 9  # [-]
G_SLIP_GAIN = 10  # [1/slip]
G_INTEG_BAND = 11  # [m/s]
G_HAS_MASS_EQ = 12  # 0/1: the table has per-gear equivalent masses
G_HYSTERESIS = 13  # [m/s] downshift hysteresis of GearTable.gear_for
G_A_MAX = 14  # [m/s^2] cap of the acceleration asked for (the autopilot: inf)
G_SIZE = 15

# --- DS: state kept between calls
D_S = 0  # [m] distance along the centre line at the last control
D_D = 1  # [m] lateral offset there
D_STEER = 2  # [rad] steering-wheel angle
D_GEAR = 3  # [-] the controller's gear
D_LAUNCHED = 4  # 0/1
D_INTEG = 5  # [m] the speed error's integral
D_SIZE = 6

HYSTERESIS = 1.0  # [m/s] GearTable.gear_for's default (the autopilot calls it with it)


@njit(cache=True)
def _at(arr, ds, s):
    """Autopilot._at: linear interpolation of a grid array at ``s`` (held at the ends)."""
    f = pymin(pymax(s / ds, 0.0), arr.shape[0] - 1.000001)
    k = int(f)
    return arr[k] + (f - k) * (arr[k + 1] - arr[k])


@njit(cache=True)
def beta_kin(AP, v, kappa):
    """Autopilot.beta_kin [rad]: the line's own body slip at speed ``v`` [m/s], curvature [1/m]."""
    return AP[A_REAR_ARM] * kappa - AP[A_REAR_SHARE] * v * v * kappa / AP[A_REAR_STIFFNESS]


@njit(cache=True)
def gear_for(GP, best, upshift, v, current):
    """GearTable.gear_for(v, current) with the default hysteresis."""
    i = min(int(pymax(v, 0.0) / GP[G_DV]), int(GP[G_NSPEEDS]) - 1)
    g = best[i]
    if current >= 1 and g < current and v > upshift[g] - GP[G_HYSTERESIS]:
        return current
    return g


@njit(cache=True)
def longitudinal(GP, best, upshift, total_ratio, mass_eq, P, DS, dt, v, v_target, a_ff, engine_rpm,
                 gear_in, slip):
    """Longitudinal.update(dt, v, v_target, a_ff, engine_rpm, gear_in, slip=slip) with no fixed
    gear and ``a_max`` = GP[G_A_MAX]; its state is DS[D_GEAR, D_LAUNCHED, D_INTEG].
    Returns (throttle, brake, clutch, gear)."""
    a_max = GP[G_A_MAX]
    mass = GP[G_MASS]
    re = GP[G_RE]
    err = v_target - v
    integ = DS[D_INTEG]
    if abs(err) < GP[G_INTEG_BAND]:
        integ = pymin(pymax(integ + err * dt, -4.0), 4.0)
    a_fb = GP[G_KP] * err + GP[G_KI] * integ
    a = pymin(a_ff + a_fb, a_max)
    gear = gear_for(GP, best, upshift, v, int(DS[D_GEAR]))
    throttle = 0.0
    brake = 0.0
    ratio = total_ratio[gear_in] if gear_in > 0 else 0.0
    w_e = engine_rpm / model.RPM
    if a > 0.0 or ratio == 0.0:
        if ratio > 0.0:
            m_eq = mass_eq[gear_in] if GP[G_HAS_MASS_EQ] > 0.5 else mass
            if a_ff + a_fb > a_max:
                force = m_eq * a
            else:
                force = m_eq * pymax(a_ff, 0.0) + mass * (a - pymax(a_ff, 0.0))
            drag = 0.5 * P[L.P_RHO] * P[L.P_CDA] * v * v
            t_need = (force + drag) * re / ratio
            t0 = model.engine_torque(P, w_e, 0.0)
            t1 = model.engine_torque(P, w_e, 1.0)
            throttle = (t_need - t0) / pymax(t1 - t0, 1.0)
        else:
            throttle = 0.3 if a > 0.0 else 0.0
        throttle = pymin(pymax(throttle, 0.0), 1.0)
    else:
        t0 = model.engine_torque(P, w_e, 0.0)
        a_engine = pymin(t0 * ratio / re / mass, 0.0)
        if a < a_engine:
            brake = pymin((a_engine - a) / GP[G_BRAKE_DECEL], 1.0)
        else:
            throttle = 0.0
    if brake > 0.0:
        integ = pymin(integ, 0.0)
    launched = DS[D_LAUNCHED] > 0.5
    if slip > GP[G_SLIP_TARGET] and launched:
        throttle *= pymax(0.0, 1.0 - GP[G_SLIP_GAIN] * (slip - GP[G_SLIP_TARGET]))
    clutch = 0.0
    if v < 1.0 and brake > 0.0:
        clutch = 1.0
        launched = False
    elif not launched:
        lo = GP[G_LAUNCH_LO]
        hi = GP[G_LAUNCH_HI]
        clutch = pymin(pymax(1.0 - (engine_rpm - lo) / (hi - lo), 0.0), 1.0)
        w_box = v / re * total_ratio[gear]
        if gear_in == gear and abs(engine_rpm / model.RPM - w_box) < 0.05 * w_box + 10.0 and v > 2.0:
            launched = True
        if throttle > 0.0:
            throttle = pymax(throttle, 0.6)
    DS[D_INTEG] = integ
    DS[D_GEAR] = gear
    DS[D_LAUNCHED] = 1.0 if launched else 0.0
    return throttle, brake, clutch, gear


@njit(cache=True)
def control(arrs, AP, GP, best, upshift, total_ratio, mass_eq, P, grid, DS, obs, out, dt):
    """Autopilot.control(out, dt): (steering-wheel angle [rad], throttle, brake, clutch, gear);
    updates DS and the observation arrays as the Python method updates its attributes."""
    offset, line_heading, kappa, profile, road_heading = grid
    max_error, max_beta, _off_road, visited, min_room = obs
    ds = AP[A_DS]
    x = out[L.O_X]
    y = out[L.O_Y]
    yaw = out[L.O_YAW]
    v = out[L.O_SPEED]
    beta = out[L.O_BETA]
    s, d = K.project_kernel(arrs, x, y, DS[D_S])
    if AP[A_CLOSED] > 0.5:
        s %= AP[A_LENGTH]
    DS[D_S] = s
    DS[D_D] = d
    front = AP[A_FRONT]
    xf = x + front * math.cos(yaw)
    yf = y + front * math.sin(yaw)
    sf, df = K.project_kernel(arrs, xf, yf, s + front)
    err = df - _at(offset, ds, sf)
    e_psi = (_at(line_heading, ds, sf) - yaw + math.pi) % TWO_PI - math.pi
    kap = _at(kappa, ds, sf + AP[A_FEEDFORWARD] * v)
    alpha_ff = AP[A_FRONT_SHARE] * v * v * kap / AP[A_FRONT_STIFFNESS]
    cap = AP[A_REJOIN_ANGLE]
    approach = pymin(pymax(math.atan(AP[A_LATERAL_GAIN] * err / (v + 1.0)), -cap), cap)
    delta = (e_psi + alpha_ff - approach
             + AP[A_COUNTERSTEER] * (beta - beta_kin(AP, v, kap)))
    smax = AP[A_STEER_MAX]
    want = pymin(pymax(delta * AP[A_RATIO], -smax), smax)
    rate = AP[A_STEER_RATE] * dt
    steer = DS[D_STEER] + pymin(pymax(want - DS[D_STEER], -rate), rate)
    DS[D_STEER] = steer
    n = profile.shape[0]
    i = min(int((s + AP[A_SPEED_PREVIEW] * v) / ds), n - 1)
    v_target = profile[i]
    j = min(i + 1, n - 1)
    sq = AP[A_SQUARE]
    a_ff = (math.pow(profile[j], sq) - math.pow(profile[i], sq)) / (2 * ds) if j > i else 0.0
    if v < v_target - AP[A_FF_BAND]:
        a_ff = pymax(a_ff, 0.0)
    excess = abs(beta - beta_kin(AP, v, kap))
    if excess > AP[A_SLIDE_BETA] or abs(err) > AP[A_WIDE_ERROR]:
        v_target = pymin(v_target, pymax(v * 0.9, AP[A_REJOIN_SPEED]))
        a_ff = pymin(a_ff, 0.0) if v * 0.9 >= AP[A_REJOIN_SPEED] else 0.0
    slip = out[L.O_KAPPA]  # the largest longitudinal slip (ndarray.max of the four)
    for c in range(1, 4):
        slip = pymax(slip, out[L.O_KAPPA + c])
    throttle, brake, clutch, gear = longitudinal(GP, best, upshift, total_ratio, mass_eq, P, DS, dt, v,
                                                 v_target, a_ff, out[L.O_ENGINE_RPM], int(out[L.O_GEAR]), slip)
    if AP[A_US_LIFT] > 0.0:
        a_f = 0.5 * (abs(out[L.O_ALPHA]) + abs(out[L.O_ALPHA + 1])) / AP[A_FRONT_PEAK]
        if a_f > AP[A_US_SLIP]:
            throttle *= pymax(0.0, 1.0 - AP[A_US_LIFT] * (a_f - AP[A_US_SLIP]))
    nb = int(AP[A_NBINS])
    b = min(int(s / AP[A_BIN_LENGTH]), nb - 1)
    i_line = min(int(s / ds), offset.shape[0] - 1)
    e = abs(d - offset[i_line])
    visited[b] = True
    max_error[b] = pymax(max_error[b], e)
    max_beta[b] = pymax(max_beta[b], excess)
    rel = (yaw - road_heading[i_line] + math.pi) % TWO_PI - math.pi
    room = AP[A_HALF_ROAD] - (abs(d) + AP[A_REACH_LONG] * abs(math.sin(rel)) + AP[A_REACH_HALF] * abs(math.cos(rel)))
    min_room[b] = pymin(min_room[b], room)
    return steer, throttle, brake, clutch, gear


@njit(cache=True)
def note_off_road(AP, DS, obs):
    """Autopilot.note_off_road: the bin of the last control was off the road (or hit a cone)."""
    off_road = obs[2]
    b = min(int(DS[D_S] / AP[A_BIN_LENGTH]), int(AP[A_NBINS]) - 1)
    off_road[b] = True


# ---------------------------------------------------------------------------- Python side
def constants(pilot) -> tuple:
    """(AP, GP, best, upshift, total_ratio, mass_eq): what does not change during a run."""
    p = pilot.params
    c = pilot.course
    AP = np.zeros(A_SIZE)
    AP[A_DS] = p.ds
    AP[A_BIN_LENGTH] = p.bin_length
    AP[A_FEEDFORWARD] = p.feedforward_time
    AP[A_LATERAL_GAIN] = p.lateral_gain
    AP[A_COUNTERSTEER] = p.countersteer
    AP[A_STEER_RATE] = math.radians(p.steer_rate)  # times dt in the kernel, as Autopilot.control
    AP[A_SPEED_PREVIEW] = p.speed_preview
    AP[A_SLIDE_BETA] = p.slide_beta
    AP[A_WIDE_ERROR] = p.wide_error
    AP[A_FRONT] = pilot.front
    AP[A_RATIO] = pilot.ratio
    AP[A_STEER_MAX] = pilot.steer_max
    AP[A_FRONT_SHARE] = pilot.front_share
    AP[A_FRONT_STIFFNESS] = pilot.front_stiffness
    AP[A_REAR_SHARE] = pilot.rear_share
    AP[A_REAR_STIFFNESS] = pilot.rear_stiffness
    AP[A_REAR_ARM] = -float(pilot.car.P[L.P_HPX + 2])
    AP[A_NBINS] = pilot.nbins
    AP[A_CLOSED] = 1.0 if c.closed else 0.0
    AP[A_LENGTH] = c.length
    AP[A_SQUARE] = 2.0
    AP[A_REJOIN_SPEED] = p.rejoin_speed
    AP[A_REJOIN_ANGLE] = p.rejoin_angle
    AP[A_HALF_ROAD] = pilot.half_road
    AP[A_FF_BAND] = p.ff_band
    AP[A_REACH_LONG] = pilot.reach_long
    AP[A_REACH_HALF] = pilot.reach_half
    AP[A_FRONT_PEAK] = pilot.front_peak_slip
    AP[A_US_LIFT] = pilot.understeer_lift  # the line's default resolved (Autopilot.understeer_lift)
    AP[A_US_SLIP] = p.understeer_slip
    lg = pilot.long
    tb = lg.table
    GP = np.zeros(G_SIZE)
    GP[G_DV] = tb.speeds[1] - tb.speeds[0]
    GP[G_NSPEEDS] = len(tb.speeds)
    GP[G_RE] = tb.rolling_radius
    GP[G_MASS] = lg.mass
    GP[G_BRAKE_DECEL] = lg.brake_decel
    GP[G_KP] = lg.kp
    GP[G_KI] = lg.ki
    GP[G_LAUNCH_LO], GP[G_LAUNCH_HI] = lg.launch_rpm
    GP[G_SLIP_TARGET] = lg.slip_target
    GP[G_SLIP_GAIN] = lg.slip_gain
    GP[G_INTEG_BAND] = lg.integ_band
    GP[G_HAS_MASS_EQ] = 1.0 if tb.mass_eq else 0.0
    GP[G_HYSTERESIS] = HYSTERESIS
    GP[G_A_MAX] = math.inf  # Autopilot.control asks Longitudinal.update with its default a_max
    mass_eq = np.array(tb.mass_eq if tb.mass_eq else (0.0,), dtype=float)
    return (AP, GP, np.ascontiguousarray(tb.best, dtype=np.int64), np.ascontiguousarray(tb.upshift, dtype=float),
            np.array(tb.total_ratio, dtype=float), mass_eq)


def pack(pilot) -> tuple[tuple, np.ndarray, tuple]:
    """(grid, DS, obs) of the autopilot now: the line and its current speed profile, the hands'
    and feet's state, the lap's observation arrays (its own arrays: changed in place)."""
    lg = pilot.long
    DS = np.zeros(D_SIZE)
    DS[D_S] = pilot.s
    DS[D_D] = pilot.d
    DS[D_STEER] = pilot.steer
    DS[D_GEAR] = lg.gear
    DS[D_LAUNCHED] = 1.0 if lg.launched else 0.0
    DS[D_INTEG] = lg._integ
    o = pilot.obs
    grid = (_f64(pilot.offset), _f64(pilot.line_heading), _f64(pilot.kappa), _f64(pilot.profile),
            _f64(pilot.road_heading))
    return grid, DS, (o.max_error, o.max_beta, o.off_road, o.visited, o.min_room)


def unpack(pilot, DS: np.ndarray) -> None:
    """Write the state the kernel advanced back into the Python objects."""
    pilot.s = float(DS[D_S])
    pilot.d = float(DS[D_D])
    pilot.steer = float(DS[D_STEER])
    lg = pilot.long
    lg.gear = int(DS[D_GEAR])
    lg.launched = bool(DS[D_LAUNCHED] > 0.5)
    lg._integ = float(DS[D_INTEG])


def obs_compatible(pilot) -> bool:
    """The observation arrays are the dtypes the kernel writes in place."""
    o = pilot.obs
    return (all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
                for a in (o.max_error, o.max_beta, o.min_room))
            and all(isinstance(a, np.ndarray) and a.dtype == np.bool_ and a.flags.c_contiguous
                    for a in (o.off_road, o.visited)))


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float)


# ---------------------------------------------------------------------------- planning, compiled
# What Autopilot.speed_profile and racing_line loop over in Python (~11 ms and ~19 ms a call on
# the autocross, measured with time.process_time: a session's fixed cost beside its laps), as
# kernels doing the same float operations in the same order. The vectorised numpy parts around
# them stay numpy (numpy's sin, cos and sqrt of arrays are its own SIMD code, not libm's).
@njit(cache=True)
def np_interp(x, xp, fp):
    """numpy.interp(x, xp, fp) of one float (numpy's C algorithm: held ends, the slope of the
    bracketing interval, a point on a knot returns its value)."""
    n = xp.shape[0]
    if math.isnan(x):
        return x
    if x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n  # largest j with xp[j] <= x
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    j = lo
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    r = slope * (x - xp[j]) + fp[j]
    if math.isnan(r):
        r = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(r) and fp[j] == fp[j + 1]:
            r = fp[j]
    return r


@njit(cache=True)
def profile_passes(v, kappa, a_lat, ds, speeds, force, mass, brake_fraction, closed, sq):
    """The forward (traction, engine) and backward (brakes) passes of Autopilot.speed_profile
    over ``v`` [m/s] in place. ``sq`` is 2.0 (the squares are libm's pow, as numpy's and Python's
    ``** 2``; see A_SQUARE)."""
    n = v.shape[0]
    nf = 2 * n if closed else n - 1
    for k in range(nf):  # forward: traction and engine
        i = k % n
        j = (k + 1) % n
        lat = math.pow(v[i], sq) * abs(kappa[i]) / a_lat[i]
        a_x = a_lat[i] * math.sqrt(pymax(0.0, 1.0 - math.pow(pymin(lat, 1.0), sq)))
        f_eng = np_interp(v[i], speeds, force) / mass
        v[j] = pymin(v[j], math.sqrt(math.pow(v[i], sq) + 2.0 * pymin(a_x, f_eng) * ds[i]))
    k = 2 * n if closed else n - 1
    while k > 0:  # backward: brakes
        j = k % n
        i = (k - 1) % n
        lat = math.pow(v[j], sq) * abs(kappa[j]) / a_lat[j]
        a_b = brake_fraction * a_lat[j] * math.sqrt(pymax(0.0, 1.0 - math.pow(pymin(lat, 1.0), sq)))
        v[i] = pymin(v[i], math.sqrt(math.pow(v[j], sq) + 2.0 * a_b * ds[i]))
        k -= 1


@njit(cache=True)
def racing_band(x, y, nx, ny, half_width, closed, iterations):
    """The elastic band of :func:`dil_app.driver.autopilot.racing_line`: offsets [m] along the
    normals (nx, ny), element by element as its numpy expressions (np.clip as numpy clips)."""
    m = x.shape[0]
    n = np.zeros(m)
    px = np.empty(m)
    py = np.empty(m)
    for _ in range(iterations):
        for i in range(m):
            px[i] = x[i] + n[i] * nx[i]
            py[i] = y[i] + n[i] * ny[i]
        for i in range(m):
            if closed:
                mx = 0.5 * (px[i - 1 if i > 0 else m - 1] + px[i + 1 if i < m - 1 else 0])
                my = 0.5 * (py[i - 1 if i > 0 else m - 1] + py[i + 1 if i < m - 1 else 0])
            elif 0 < i < m - 1:
                mx = 0.5 * (px[i - 1] + px[i + 1])
                my = 0.5 * (py[i - 1] + py[i + 1])
            else:
                mx = px[i]
                my = py[i]
            a = n[i] + 0.5 * ((mx - px[i]) * nx[i] + (my - py[i]) * ny[i])
            if not (a > -half_width or math.isnan(a)):  # numpy's clip: max(a, lo), then min(., hi)
                a = -half_width
            if not (a < half_width or math.isnan(a)):
                a = half_width
            n[i] = a
        if not closed:
            n[0] = 0.0
            n[m - 1] = 0.0
    return n
