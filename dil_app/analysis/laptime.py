"""A quasi-steady-state (QSS) lap-time simulation on the car's own g-g-v envelope.

Two parts, each a pure computation (no files, no printing, no clock):

* :func:`envelope`: the g-g-v envelope of a :class:`~dil_app.vehicle.pack.Car` measured on
  the full compiled model (load transfer, tires, engine maps, gearing, clutch, LSDs, the
  centre coupling at a fixed command), by three simulated test-track runs:

  (a) lateral: a constant-speed ramp steer at each speed of a grid, left and right. The
      speed is held by a PI on the pedals in the best gear, the road-wheel angle rises
      slowly (``RAMP_S`` to its end value) and the largest lateral acceleration the car
      holds steadily is the limit at that speed: the smaller of the accelerometer's ay and
      the path's ``v r`` (speed times yaw rate), both averaged over ``SMOOTH_S``, where the
      two agree within ``STEADY_TOL`` (a yaw transient makes them differ). A ramp that
      reaches the steering lock with the acceleration still rising (low speeds: the lock is
      a tighter limit than the grip) takes the grip of the next speed up (``lock_limited``
      says where); the QSS then has no minimum turning radius (the autocross's is 7.5 m);
  (b) traction: full throttle from a roll in the best gear (the gear table of
      :mod:`dil_app.driver.longitudinal`), the throttle eased when the driven wheels' slip
      exceeds the tire's peak-force slip (a driver's traction control), up to top speed or
      ``DRIVE_MAX_S``; ax(v) is the largest acceleration (dv/dt averaged over ``SMOOTH_S``)
      within half a grid step of each speed, samples within ``SHIFT_SETTLE_S`` of a shift
      left out (the shift's gap and the drive line's lurch after it: the QSS does not shift);
  (c) braking: threshold braking from above top speed, clutch down: the pedal rises
      slowly (``BRAKE_RATE``); when a wheel passes the tire's peak-force slip the foot comes
      off until the wheels roll again and goes back to ``BRAKE_BACKOFF`` of the pedal that
      locked. A sample counts while no wheel is past the peak and the pedal has been on
      ``BRAKE_SETTLE_S`` (the pitch transient of an application left out). The car has no
      ABS: this is the peak before lock with its own brake balance (the rears lock first on
      the shipped car with the coupling open; held by a locked coupling they cannot).

  Combined accelerations: a friction ellipse between the lateral limit and each
  longitudinal one (``exponent`` 2, an assumption, not measured):
  ``ax(v, ay) = ax_max(v) (1 - (|ay| / ay_max(v))^n)^(1/n)``. Drive is further capped by
  nothing else: (b) already includes the engine, the gearing and the traction limit.

* :func:`speed_profile`: the standard QSS passes along a path of curvature ``kappa(s)``:
  the apex speed where the lateral limit alone binds, a forward pass limited by the drive
  envelope, a backward pass limited by the braking one, the smallest of the three; the
  time of a step is ``ds`` over the mean of its two node speeds (exact for a constant
  acceleration over the step).

The Haldex coupling is held at one fixed command over all runs (a controller such as YTDC
acts on transients: a steady state cannot represent it); the passive and RWD cars run
with their own coupling. Aero is whatever the vehicle file has (the shipped car: off).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.driver.longitudinal import gear_table, peak_grip
from dil_app.errors import SimulationError
from dil_app.track.course import Course
from dil_app.track.racing_line import RacingLine
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car
from dil_app.vehicle.tire import peak_slip

CHUNK = 10  # [steps] model steps per driver update (10 ms at the 1 ms step: the ECU rate)
SMOOTH_S = 0.2  # [s] averaging window of the measured accelerations (suspension and slip ripple)
RAMP_S = 10.0  # [s] ramp steer: time to the end steering angle (slow against the ~0.2 s yaw response)
RAMP_GRIP = 1.5  # [-] ramp steer end: the kinematic angle for this multiple of the tire file's grip ...
RAMP_ALPHA = 0.20  # [rad] ... plus this much slip angle (the fronts peak at 0.1-0.2 rad)
STEADY_TOL = 0.02  # [-] steady cornering: measured ay and v r agree within this fraction
RAMP_DROP = 0.85  # [-] ramp ends when ay falls below this fraction of its peak ...
RAMP_DROP_S = 0.5  # [s] ... for this long (past the peak: the car ploughs or slides)
SPIN_BETA = 0.3  # [rad] body slip angle at which a ramp counts as a spin (ends)
SPEED_STEP = 3.0  # [m/s] speed grid step
SPEED_MIN = 5.0  # [m/s] lowest grid speed (below it the envelope is held)
DRIVE_START_SPEED = 3.0  # [m/s] the traction run starts rolling in 1st gear (no launch)
DRIVE_MAX_S = 40.0  # [s] simulated-time cap of the traction run
SHIFT_SETTLE_S = 0.5  # [s] traction samples count this long after a shift
DRIVE_END_AX = 0.3  # [m/s^2] traction run ends when the car accelerates less than this (top speed)
BRAKE_END_SPEED = 3.0  # [m/s] braking run ends here
BRAKE_SETTLE_S = 0.3  # [s] a braking sample counts once the pedal has been held this long
BRAKE_START = 1.25  # [-] the braking run starts at this multiple of top speed
BRAKE_RATE = 0.1  # [1/s] threshold braking: the pedal's rise while no wheel locks
BRAKE_BACKOFF = 0.9  # [-] ... and where it goes back to after a lock, of the pedal that locked
SLIP_GAIN = 10.0  # [1/slip] pedal eased per unit of slip beyond the tire's peak-force slip
EXPONENT = 2.0  # [-] friction-ellipse exponent of the combined limits (assumed)


@dataclass(frozen=True)
class GGV:
    """A g-g-v envelope: the car's acceleration limits on a speed grid [m/s, m/s^2].

    Between grid speeds the limits are interpolated linearly, below and above the grid held.
    ``ax_brake`` is a deceleration (positive). ``v_max`` caps every speed profile.
    """

    speeds: np.ndarray  # [m/s] grid, increasing
    ay_left: np.ndarray  # [m/s^2] largest steady lateral acceleration, turning left
    ay_right: np.ndarray  # [m/s^2] the same turning right (positive)
    ax_drive: np.ndarray  # [m/s^2] largest longitudinal acceleration at full throttle, best gear
    ax_brake: np.ndarray  # [m/s^2] largest deceleration (positive)
    v_max: float  # [m/s] top speed
    exponent: float = EXPONENT  # [-] combined limit: (|ax|/ax_max)^n + (|ay|/ay_max)^n <= 1
    lock_limited: tuple[float, ...] = ()  # [m/s] grid speeds where the steering lock bound the ramp
    source: str = ""  # how it was obtained (car, coupling, road friction)
    g: float = 9.81  # [m/s^2] for figures in g
    raw: dict = field(default_factory=dict, repr=False, compare=False)  # the runs' traces

    @classmethod
    def constant(cls, ay: float, ax: float, brake: float, v_max: float = 100.0,
                 exponent: float = EXPONENT) -> GGV:
        """An envelope with the same limits at every speed (hand calculations, tests)."""
        v = np.array([0.0, v_max])
        return cls(speeds=v, ay_left=np.full(2, ay), ay_right=np.full(2, ay), ax_drive=np.full(2, ax),
                   ax_brake=np.full(2, brake), v_max=v_max, exponent=exponent, source="constant")

    def ay_max(self, v, sign=1.0):
        """[m/s^2] the lateral limit at speed ``v`` [m/s], turning left (``sign`` >= 0) or right."""
        table = np.where(np.asarray(sign) >= 0.0, 1, 0)
        left = np.interp(v, self.speeds, self.ay_left)
        right = np.interp(v, self.speeds, self.ay_right)
        return np.where(table == 1, left, right)

    def _ellipse(self, v, ay, sign):
        r = np.minimum(np.abs(ay) / np.maximum(self.ay_max(v, sign), 1e-9), 1.0)
        n = self.exponent
        return np.maximum(1.0 - r ** n, 0.0) ** (1.0 / n)

    def drive(self, v, ay, sign=1.0):
        """[m/s^2] the largest acceleration at speed ``v`` beside lateral acceleration ``ay``."""
        return np.interp(v, self.speeds, self.ax_drive) * self._ellipse(v, ay, sign)

    def brake(self, v, ay, sign=1.0):
        """[m/s^2] the largest deceleration (positive) at speed ``v`` beside ``ay``."""
        return np.interp(v, self.speeds, self.ax_brake) * self._ellipse(v, ay, sign)

    def figures(self, speeds=(10.0, 15.0, 20.0, 25.0)) -> list[tuple[float, float, float, float, float]]:
        """(v [m/s], ay left, ay right, ax drive, ax brake [m/s^2]) at a few speeds."""
        out = []
        for v in speeds:
            if v <= self.v_max:
                out.append((float(v), float(np.interp(v, self.speeds, self.ay_left)),
                            float(np.interp(v, self.speeds, self.ay_right)),
                            float(np.interp(v, self.speeds, self.ax_drive)),
                            float(np.interp(v, self.speeds, self.ax_brake))))
        return out


# ----------------------------------------------------------------------------- the envelope runs

def _smooth(a: np.ndarray, n: int) -> np.ndarray:
    """Moving average over ``n`` samples (the ends averaged over what there is)."""
    if n <= 1 or len(a) == 0:
        return np.asarray(a, float)
    k = np.ones(n)
    return np.convolve(a, k, mode="same") / np.convolve(np.ones(len(a)), k, mode="same")


def _binned_max(v: np.ndarray, a: np.ndarray, grid: np.ndarray, half: float) -> np.ndarray:
    """For each grid speed, the largest ``a`` among samples within ``half`` of it (nan if none)."""
    out = np.full(len(grid), np.nan)
    for i, g in enumerate(grid):
        sel = np.abs(v - g) <= half
        if sel.any():
            out[i] = float(np.max(a[sel]))
    return out


def _fill(a: np.ndarray) -> np.ndarray:
    """Nan entries filled from their neighbours (held at the ends, linear between)."""
    ok = np.isfinite(a)
    if not ok.any():
        return np.zeros_like(a)
    idx = np.arange(len(a))
    return np.interp(idx, idx[ok], a[ok])


def _tire_peak_slip(car: Car, mu: float) -> float:
    """[-] longitudinal slip of the tire's peak force at the mean static corner load."""
    P = car.P
    fz = float(np.mean([P[L.P_F0 + i] + P[L.P_MU + i] * P[L.P_G] for i in range(4)]))
    return float(peak_slip(car.vehicle.tire, fz, mu_road=mu)[0])


def _straight_runs(car: Car, coupling: float, mu: float, slip_target: float) -> dict:
    """Runs (b) and (c): full throttle from a roll to top speed, then threshold braking."""
    dt = car.dt
    T = CHUNK * dt
    awd = int(car.P[L.P_CPL_TYPE]) != 0
    driven = slice(L.O_KAPPA, L.O_KAPPA + 4) if awd else slice(L.O_KAPPA + 2, L.O_KAPPA + 4)
    table = gear_table(car)
    ngears = int(car.P[L.P_NGEARS])
    gear = 1
    S = car.initial_state(speed=DRIVE_START_SPEED, gear=gear)
    U = car.inputs(CHUNK, mu)
    U[:, L.U_CC_CMD] = coupling
    throttle = 1.0
    v_rec, t_rec, shifted = [float(S[L.S_U])], [0.0], [0.0]
    t = 0.0
    n_avg = max(int(round(SMOOTH_S / T)), 1)
    v_max = float(S[L.S_U])
    last_shift = 0.0
    for _ in range(int(round(DRIVE_MAX_S / T))):
        U[:, L.U_THROTTLE] = throttle
        U[:, L.U_GEAR] = gear
        U[:, L.U_STEER] = 0.0
        out = car.run(S, U)
        o = out[-1]
        t += T
        v = float(o[L.O_SPEED])
        v_rec.append(v)
        t_rec.append(t)
        v_max = max(v_max, v)
        slip = float(np.max(o[driven]))
        throttle = min(max(1.0 - SLIP_GAIN * (slip - slip_target), 0.0), 1.0)
        new = table.gear_for(v, gear)
        if new != gear:
            gear, last_shift = new, t
        shifted.append(last_shift)
        # top speed: in the top gear (or past the limiter) and no longer gaining
        if len(v_rec) > 2 * n_avg and t > 2.0:
            gain = (v_rec[-1] - v_rec[-1 - n_avg]) / (n_avg * T)
            if gain < DRIVE_END_AX and (gear == ngears or v >= table.speeds[-1] - 0.5):
                break
    v_d = np.array(v_rec)
    a_d = _smooth(np.gradient(v_d, T), n_avg)
    # a sample counts once the gear has been in SHIFT_SETTLE_S (the shift's gap and the drive
    # line's lurch after it left out) and the roll-out start is past
    good = (np.array(t_rec) - np.array(shifted) >= SHIFT_SETTLE_S) & (np.array(t_rec) >= SHIFT_SETTLE_S)
    drive = (v_d[good], a_d[good])

    # (c) threshold braking from top speed: the pedal rises slowly (BRAKE_RATE); when a wheel
    # passes the tire's peak-force slip the foot comes off until the wheels roll again and
    # goes back to BRAKE_BACKOFF of the pedal that locked, rising again. A sample counts while
    # no wheel is past the peak and the pedal has been on BRAKE_SETTLE_S (the pitch transient
    # of each application left out): the peak before lock, with the car's own brake balance.
    n_settle = int(round(BRAKE_SETTLE_S / T))
    v_b0 = BRAKE_START * v_max  # above top speed: the first rise to the limit is over by then
    S = car.initial_state(speed=v_b0, gear=0)
    U[:, L.U_THROTTLE] = 0.0
    U[:, L.U_GEAR] = 0
    U[:, L.U_CLUTCH] = 1.0
    v_rec, ok_rec = [v_b0], [False]
    t_b, held, released = 0.0, 0, False
    pedal, base, locks = 0.0, 0.3, 0
    while t_b < 30.0 and v_rec[-1] > BRAKE_END_SPEED:
        if released:
            pedal = 0.0
        else:
            rate = BRAKE_RATE if locks else 5.0 * BRAKE_RATE  # to the first lock faster
            pedal = min(base + rate * held * T, 1.0) if held * T >= 0.2 else base * held * T / 0.2
        U[:, L.U_BRAKE] = pedal
        out = car.run(S, U)
        t_b += T
        v_rec.append(float(out[-1, L.O_SPEED]))
        slip = float(-np.min(out[:, L.O_KAPPA:L.O_KAPPA + 4]))
        if released:
            released = slip > 0.02
            held = 0
        elif slip > slip_target:
            released, held = True, 0
            base = BRAKE_BACKOFF * pedal
            locks += 1
        else:
            held += 1
        ok_rec.append(not released and held > n_settle)
    v_b = np.array(v_rec)
    a_b = _smooth(-np.gradient(v_b, T), n_avg)
    good = _smooth(np.array(ok_rec, float), n_avg) > 1.0 - 1e-9  # the whole window counts
    vb_all, ab_all = [v_b[good]], [a_b[good]]
    braking = (np.concatenate(vb_all), np.concatenate(ab_all))
    return {"drive": drive, "brake": braking, "v_max": v_max}


def _ramp_steer(car: Car, v0: float, sign: float, coupling: float, mu: float, a_guess: float):
    """Run (a) at speed ``v0``: (peak steady ay [m/s^2], True if the steering lock ended the ramp).

    A sample counts as steady when the lateral acceleration the accelerometer measures and
    the path's ``v r`` agree within ``STEADY_TOL`` (both averaged over ``SMOOTH_S``): a yaw
    transient (the body slip angle changing) makes them differ.
    """
    dt = car.dt
    T = CHUNK * dt
    P = car.P
    table = gear_table(car)
    gear = table.gear_for(v0, 0)
    S = car.initial_state(speed=v0, gear=gear)
    U = car.inputs(CHUNK, mu)
    U[:, L.U_CC_CMD] = coupling
    U[:, L.U_GEAR] = gear
    ratio = float(P[L.P_STEER_RATIO])
    lock = float(P[L.P_STEER_MAX]) / ratio  # [rad] road-wheel angle at the steering lock
    end = min(math.atan(float(P[L.P_WHEELBASE]) * RAMP_GRIP * a_guess / v0 ** 2) + RAMP_ALPHA, lock)
    n_avg = max(int(round(SMOOTH_S / T)), 1)
    n_drop = int(round(RAMP_DROP_S / T))
    mass = float(P[L.P_MH])
    integ = 0.0
    ay_m, ay_p, deltas = [], [], []
    peak, below = 0.0, 0
    t = 0.0
    pedal = 0.0
    for _ in range(int(round((RAMP_S + 2.0) / T))):
        t += T
        delta = end * min(t / RAMP_S, 1.0)
        U[:, L.U_STEER] = sign * delta * ratio
        U[:, L.U_THROTTLE] = min(max(pedal, 0.0), 1.0)
        U[:, L.U_BRAKE] = min(max(-pedal, 0.0), 1.0)
        try:
            out = car.run(S, U)
        except SimulationError:
            break
        o = out[-1]
        v = float(o[L.O_SPEED])
        ay_m.append(sign * float(o[L.O_AY]))
        ay_p.append(sign * v * float(o[L.O_YAW_RATE]))
        deltas.append(delta)
        if len(ay_m) >= n_avg:
            a_s = float(np.mean(ay_m[-n_avg:]))
            if a_s > peak:
                peak, below = a_s, 0
            elif a_s < RAMP_DROP * peak:
                below += 1
        if below > n_drop or abs(float(o[L.O_BETA])) > SPIN_BETA:
            break
        # speed: PI on the error, the pedal as a fraction of the engine's pull in this gear
        err = v0 - v
        integ = min(max(integ + err * T, -2.0), 2.0)
        f_max = float(np.interp(v, table.speeds, table.force))
        pedal = (mass * (2.0 * err + 1.0 * integ)) / max(f_max, 1.0) + 0.15
        if err < -0.5:
            pedal = min(pedal, -0.05 * (-err))
    a_m = _smooth(np.array(ay_m), n_avg)
    a_p = _smooth(np.array(ay_p), n_avg)
    steady = np.abs(a_m - a_p) <= STEADY_TOL * np.abs(a_m) + 0.05
    if not steady.any():
        return 0.0, False
    a = np.minimum(a_m, a_p)
    a[~steady] = -np.inf
    k = int(np.argmax(a))
    at_lock = deltas[k] >= lock - 1e-9 or (deltas[-1] >= lock - 1e-9 and a[k] >= 0.98 * np.max(a_m))
    return float(a[k]), bool(at_lock)


_CACHE: dict[bytes, GGV] = {}


def envelope_key(car: Car, coupling: float, mu: float) -> bytes:
    """The cache key of :func:`envelope`: a hash of the car's packed parameters and tire arrays
    (what the vehicle file makes of the car), the coupling command and the road friction."""
    h = hashlib.sha256()
    for a in (car.P, car.T, np.array([coupling, mu], float)):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.digest()


def envelope(car: Car, coupling: float = 0.0, mu: float = 0.8) -> GGV:
    """The car's g-g-v envelope from its own model (see the module docstring), cached in memory.

    Args:
        car: the packed vehicle.
        coupling: the Haldex command held through every run [MBengt] (0 = open; ignored by
            the passive and RWD cars, whose coupling has no command).
        mu: road friction under all four tires [-] (the course's ``mu_road``).

    Returns:
        The :class:`GGV`, with the runs' traces in ``raw``.
    """
    key = envelope_key(car, coupling, mu)
    if key in _CACHE:
        return _CACHE[key]
    g = float(car.P[L.P_G])
    slip = _tire_peak_slip(car, mu)
    runs = _straight_runs(car, coupling, mu, slip)
    v_top = float(runs["v_max"])
    speeds = np.arange(SPEED_MIN, v_top - 0.5 * SPEED_STEP + 1e-9, SPEED_STEP)
    speeds = np.append(speeds, v_top)
    half = 0.5 * SPEED_STEP
    vd, ad = runs["drive"]
    vb, ab = runs["brake"]
    ax_drive = _fill(_binned_max(vd, ad, speeds, half))
    ax_drive[-1] = 0.0  # top speed: nothing more
    ax_brake = _fill(_binned_max(vb, ab, speeds, half))
    a_guess = peak_grip(car, mu)
    lat = {}
    locked = set()
    for sign, name in ((1.0, "left"), (-1.0, "right")):
        vals = np.full(len(speeds), np.nan)
        for i, v in enumerate(speeds):
            peak, at_lock = _ramp_steer(car, float(v), sign, coupling, mu, a_guess)
            vals[i] = peak if peak > 0.0 else np.nan  # no steady sample: from the neighbours
            if at_lock:
                vals[i] = np.nan  # the lock, not the grip: take the next speed's grip
                locked.add(float(v))
        lat[name] = _fill(vals)
    ggv = GGV(speeds=speeds, ay_left=lat["left"], ay_right=lat["right"], ax_drive=ax_drive,
              ax_brake=ax_brake, v_max=v_top, lock_limited=tuple(sorted(locked)),
              source=(f"{car.vehicle.params.name}: ramp steer, full-throttle and threshold-braking runs "
                      f"of the model, coupling command {coupling:g} MBengt, road mu {mu:g}"),
              g=g, raw={"drive": runs["drive"], "brake": runs["brake"], "slip_target": slip})
    if len(_CACHE) > 16:
        _CACHE.clear()
    _CACHE[key] = ggv
    return ggv


# ----------------------------------------------------------------------------- the speed profile

@dataclass(frozen=True)
class Profile:
    """A QSS speed profile along a path: one value per node."""

    s: np.ndarray  # [m] distance along the path
    v: np.ndarray  # [m/s] speed
    t: np.ndarray  # [s] time at the node from the first node
    ax: np.ndarray  # [m/s^2] longitudinal acceleration (from the step after the node; the last: before)
    ay: np.ndarray  # [m/s^2] lateral acceleration v^2 kappa (+ left)
    v_apex: np.ndarray  # [m/s] the speed the lateral limit alone allows
    time: float  # [s] first node to last node (closed: one lap)

    def time_between(self, s0: float, s1: float) -> float:
        """[s] time from distance ``s0`` to ``s1`` [m] (interpolated between nodes)."""
        return float(np.interp(s1, self.s, self.t) - np.interp(s0, self.s, self.t))


def apex_speed(kappa: np.ndarray, ggv: GGV) -> np.ndarray:
    """[m/s] the largest speed at which ``v^2 |kappa| <= ay_max(v)``, capped at ``ggv.v_max``.

    ay_max is linear between grid speeds, so on each grid interval the condition is a
    quadratic in v, solved exactly; the largest root that lies in its interval counts.
    """
    k = np.abs(np.asarray(kappa, float))
    sign = np.where(np.asarray(kappa) >= 0.0, 1.0, -1.0)
    vg = np.asarray(ggv.speeds, float)
    out = np.full(k.shape, float(ggv.v_max))
    curved = k > 1e-12
    if not curved.any():
        return out
    kk, sg = k[curved], sign[curved]
    # the grid extended to 0 and v_max (values held)
    knots = np.unique(np.concatenate([[0.0], vg[vg < ggv.v_max], [ggv.v_max]]))
    best = np.zeros(kk.shape)
    found = np.zeros(kk.shape, bool)
    a_top = ggv.ay_max(np.full(kk.shape, ggv.v_max), sg)
    top_ok = ggv.v_max ** 2 * kk <= a_top
    best[top_ok] = ggv.v_max
    found |= top_ok
    for j in range(len(knots) - 2, -1, -1):  # from the top interval down: the largest root first
        va, vb = knots[j], knots[j + 1]
        aa = ggv.ay_max(np.full(kk.shape, va), sg)
        ab = ggv.ay_max(np.full(kk.shape, vb), sg)
        c1 = (ab - aa) / (vb - va)  # ay_max = c0 + c1 v on [va, vb]
        c0 = aa - c1 * va
        # kk v^2 - c1 v - c0 = 0, the positive root
        disc = c1 * c1 + 4.0 * kk * c0
        root = (c1 + np.sqrt(np.maximum(disc, 0.0))) / (2.0 * kk)
        ok = ~found & (disc >= 0.0) & (root >= va - 1e-12) & (root <= vb + 1e-12)
        best[ok] = np.clip(root[ok], va, vb)
        found |= ok
    out[curved] = best
    return out


def speed_profile(kappa, ds, ggv: GGV, closed: bool = False, v_start: float | None = None,
                  v_end: float | None = None) -> Profile:
    """The QSS speed profile along a path of curvature ``kappa`` [1/m] (+ left) on envelope ``ggv``.

    Args:
        kappa: curvature at each node.
        ds: [m] node spacing: a number, or the length of each step (n - 1 of them on an open
            path, n on a closed one, the last closing the loop).
        ggv: the envelope.
        closed: the path is a loop (the passes run round it from its slowest apex).
        v_start: [m/s] speed at the first node of an open path (0: a standing start; None: free).
        v_end: [m/s] speed at the last node of an open path (0: a stop; None: free).

    Returns:
        The :class:`Profile`; ``time`` is the sum of each step's length over the mean of its
        two node speeds (exact for a constant acceleration over the step).
    """
    kappa = np.asarray(kappa, dtype=float)
    n = len(kappa)
    if n < 2:
        raise ValueError("a speed profile needs at least two nodes")
    steps = n if closed else n - 1
    h = np.broadcast_to(np.asarray(ds, dtype=float), (steps,)).copy() if np.ndim(ds) == 0 else \
        np.asarray(ds, dtype=float)
    if h.shape != (steps,) or not np.all(h > 0.0):
        raise ValueError(f"ds must be > 0 and have {steps} steps, got shape {h.shape}")
    sign = np.where(kappa >= 0.0, 1.0, -1.0)
    apex = apex_speed(kappa, ggv)
    v = apex.copy()
    if closed:
        # start both passes at the slowest apex: there the lateral limit binds whatever comes
        # before, so one pass round the loop from it is exact
        i0 = int(np.argmin(apex))
        order = (np.arange(n + 1) + i0) % n
    else:
        order = np.arange(n)
        if v_start is not None:
            v[0] = min(v[0], max(v_start, 0.0))
        if v_end is not None:
            v[-1] = min(v[-1], max(v_end, 0.0))
    # step lengths in the order of the pass: step k joins order[k] -> order[k+1]
    hk = h[order[:-1]] if closed else h

    def a_fwd(i: int, vi: float) -> float:
        return float(ggv.drive(vi, vi * vi * kappa[i], sign[i]))

    def a_bwd(i: int, vi: float) -> float:
        return float(ggv.brake(vi, vi * vi * kappa[i], sign[i]))

    for k in range(len(order) - 1):  # forward: drive-limited
        i, j = order[k], order[k + 1]
        v[j] = min(v[j], math.sqrt(v[i] ** 2 + 2.0 * a_fwd(i, v[i]) * hk[k]))
    for k in range(len(order) - 1, 0, -1):  # backward: brake-limited
        j, i = order[k], order[k - 1]
        v[i] = min(v[i], math.sqrt(v[j] ** 2 + 2.0 * a_bwd(j, v[j]) * hk[k - 1]))
    if closed:  # one more forward pass round the loop (the backward pass may have lowered its start)
        for k in range(len(order) - 1):
            i, j = order[k], order[k + 1]
            v[j] = min(v[j], math.sqrt(v[i] ** 2 + 2.0 * a_fwd(i, v[i]) * hk[k]))
    nxt = np.roll(v, -1)[:steps]
    vm = 0.5 * (v[:steps] + nxt)
    if np.any(vm <= 0.0):
        raise ValueError("the profile stands still inside the path (a zero speed between two nodes)")
    dt = h / vm
    t = np.concatenate([[0.0], np.cumsum(dt)])[:n]
    s = np.concatenate([[0.0], np.cumsum(h)])[:n]
    ax_step = (nxt ** 2 - v[:steps] ** 2) / (2.0 * h)
    ax = np.empty(n)
    ax[:steps] = ax_step
    if not closed:
        ax[-1] = ax_step[-1]
    return Profile(s=s, v=v, t=t, ax=ax, ay=v * v * kappa, v_apex=apex, time=float(np.sum(dt)))




# ----------------------------------------------------------------------------- a lap of a course

@dataclass(frozen=True)
class LapResult:
    """The QSS lap of a course on one line: the profile and the times the lap timer would give."""

    line: RacingLine  # the path driven (its stations are centreline distances)
    profile: Profile  # along the line's nodes
    lap_time: float  # [s] start line to finish line (closed: once round from the start line)
    sectors: tuple[float, ...]  # [s] sector durations between the course's splits, summing to lap_time
    closed: bool

    def time_at(self, s_centre):
        """[s] time since the first node at centreline distance ``s_centre`` [m] (closed: unwrapped)."""
        s = np.asarray(s_centre, float)
        if not self.closed:
            return np.interp(s, self.line.s, self.profile.t)
        length = self.line.s[-1] + (self.line.s[1] - self.line.s[0])  # closed stations leave out the end
        turns, rest = np.divmod(s, length)
        st = np.append(self.line.s, length)
        tt = np.append(self.profile.t, self.profile.time)
        return turns * self.profile.time + np.interp(rest, st, tt)


def lap(course: Course, ggv: GGV, line: RacingLine) -> LapResult:
    """The QSS lap of ``course`` along ``line`` on envelope ``ggv``.

    An open course starts from rest at its first station (the car stands on the start pose,
    ``course.start_s`` behind the timing line) and runs free through the finish; a closed one is
    a flying lap. Sector times follow the course's splits (``timing.sectors``).
    """
    prof = speed_profile(line.curvature, line.step, ggv, closed=course.closed,
                         v_start=None if course.closed else 0.0)
    res = LapResult(line=line, profile=prof, lap_time=0.0, sectors=(), closed=course.closed)
    start = course.start_s
    finish = course.finish_s if not course.closed else course.start_s + course.length
    splits = [start]
    for v in course.sectors:
        splits.append(v if v > splits[-1] else v + course.length)
    splits.append(finish)
    times = [float(res.time_at(v)) for v in splits]
    sectors = tuple(b - a for a, b in zip(times[:-1], times[1:]))
    return LapResult(line=line, profile=prof, lap_time=times[-1] - times[0], sectors=sectors,
                     closed=course.closed)


def plot(result: LapResult, ggv: GGV, course: Course, title: str = ""):
    """A figure of the lap: speed and apex speed over distance, the line on the course map
    coloured by speed, and the g-g points used over the envelope at a few speeds."""
    from dil_app.analysis.report import figure

    fig, axes = figure(14.0, 9.0, rows=2, cols=2, sharex=False)
    p, ln = result.profile, result.line
    ax = axes[0, 0]
    ax.plot(ln.s, np.minimum(p.v_apex, ggv.v_max) * 3.6, color="0.75", lw=0.8, label="apex speed (lateral limit)")
    ax.plot(ln.s, p.v * 3.6, color="C0", lw=1.2, label="QSS speed")
    for v in course.sectors:
        ax.axvline(v, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("distance along the centreline [m]")
    ax.set_ylabel("speed [km/h]")
    ax.set_ylim(0, max(float(np.max(p.v)) * 3.6 * 1.15, 10.0))
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"QSS lap {result.lap_time:.3f} s")
    ax = axes[0, 1]
    smp = course.sample(1.0)
    for key in ("left_edge", "right_edge"):
        ax.plot(smp[key][:, 0], smp[key][:, 1], color="0.6", lw=0.6)
    sc = ax.scatter(ln.x, ln.y, c=p.v * 3.6, s=2, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="speed [km/h]")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax = axes[1, 0]
    ax.plot(ln.s, p.ax / ggv.g, lw=0.8, label="ax")
    ax.plot(ln.s, p.ay / ggv.g, lw=0.8, label="ay (+ left)")
    ax.set_xlabel("distance along the centreline [m]")
    ax.set_ylabel("acceleration [g]")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[1, 1]
    th = np.linspace(0.0, 2.0 * math.pi, 181)
    cos, sin = np.cos(th), np.sin(th)
    e = 2.0 / ggv.exponent  # the superellipse (|ax|/ax_max)^n + (|ay|/ay_max)^n = 1
    for v in (10.0, 20.0, 30.0):
        if v > ggv.v_max:
            continue
        lat = np.where(cos >= 0.0, ggv.ay_max(v, 1.0), ggv.ay_max(v, -1.0))
        lon = np.where(sin >= 0.0, np.interp(v, ggv.speeds, ggv.ax_drive), np.interp(v, ggv.speeds, ggv.ax_brake))
        ax.plot(np.sign(cos) * np.abs(cos) ** e * lat / ggv.g, np.sign(sin) * np.abs(sin) ** e * lon / ggv.g,
                lw=0.8, label=f"envelope at {v:.0f} m/s")
    ax.scatter(p.ay / ggv.g, p.ax / ggv.g, s=1, color="k", alpha=0.3, label="lap")
    ax.set_xlabel("ay [g] (+ left)")
    ax.set_ylabel("ax [g]")
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    return fig


__all__ = ["GGV", "LapResult", "Profile", "apex_speed", "envelope", "envelope_key", "lap", "plot", "speed_profile"]
