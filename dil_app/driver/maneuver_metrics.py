"""The figures thesis chapter 5 reads off the maneuvers, as pure functions of recorded signals.

Every function takes plain arrays (time [s] and a signal, sampled at the driver
rate, 100 Hz) and returns numbers; nothing here knows about files or the model.
Signs: the maneuver's direction is folded in by the caller or by taking
magnitudes, so a left and a right run give the same figures when the car is
symmetric.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.vehicle import layout as L  # output column indices only

G = 9.81  # [m/s^2]

# lost-control thresholds
SPIN_BETA = 0.35  # [rad] body slip angle beyond which the car is sliding, not cornering (~20 deg)
SPIN_HOLD = 0.25  # [s] ... when held this long
HEADING_LIMIT = math.pi  # [rad] yaw this far from the expected heading: the car has spun round


def _window(t: np.ndarray, t0: float | None, t1: float | None) -> np.ndarray:
    m = np.ones(len(t), bool)
    if t0 is not None:
        m &= t >= t0
    if t1 is not None:
        m &= t <= t1
    return m


def peak_abs(t: np.ndarray, y: np.ndarray, t0: float | None = None, t1: float | None = None) -> tuple[float, float]:
    """Largest |y| in [t0, t1] and its time; (nan, nan) for an empty window."""
    m = _window(t, t0, t1)
    if not m.any():
        return math.nan, math.nan
    i = int(np.argmax(np.abs(y[m])))
    return float(abs(y[m][i])), float(t[m][i])


def crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time ``y`` reaches ``level`` from below (linear between samples); nan if never."""
    above = np.nonzero(y >= level)[0]
    if not len(above):
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


@dataclass(frozen=True)
class StepResponse:
    """A step response (:func:`step_response`): initial, settled, rise time [s], overshoot [%], peak."""

    initial: float  # signal just before the step
    settled: float  # mean over the settling window at the end
    rise_time: float  # [s] 10 % -> 90 % of (settled - initial); nan if never reached
    overshoot: float  # [%] of (settled - initial) by which the peak exceeds the settled value (>= 0)
    peak: float  # signal at its peak in the step's direction
    t_peak: float  # [s]


def step_response(t: np.ndarray, y: np.ndarray, t_step: float, t_end: float, settle: float = 1.0) -> StepResponse:
    """Rise time and overshoot of ``y`` after a step input at ``t_step``, settled by ``t_end``.

    The settled value is the mean of ``y`` over the last ``settle`` seconds before
    ``t_end``; the initial value the sample at (or just before) ``t_step``. Works for
    steps of either sign (the response is flipped to rise).
    """
    before = np.nonzero(t <= t_step)[0]
    i0 = int(before[-1]) if len(before) else 0
    y_init = float(y[i0])
    ms = _window(t, t_end - settle, t_end)
    if not ms.any():
        nan = math.nan
        return StepResponse(y_init, nan, nan, nan, nan, nan)
    y_set = float(np.mean(y[ms]))
    span = y_set - y_init
    m = _window(t, t[i0], t_end)
    tw, yw = t[m], y[m]
    if span == 0.0 or not math.isfinite(span):
        return StepResponse(y_init, y_set, math.nan, math.nan, y_init, float(t[i0]))
    z = (yw - y_init) / span  # normalised: 0 before, 1 settled
    rise = crossing(tw, z, 0.9) - crossing(tw, z, 0.1)
    k = int(np.argmax(z))
    overshoot = max(float(z[k]) - 1.0, 0.0) * 100.0
    return StepResponse(y_init, y_set, float(rise), overshoot, float(yw[k]), float(tw[k]))


def mean_abs(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """Return the mean of ``|y|`` over ``t0 <= t <= t1`` [s] (NaN when no sample falls inside)."""
    m = _window(t, t0, t1)
    return float(np.mean(np.abs(y[m]))) if m.any() else math.nan


def lateral_deviation(t: np.ndarray, x: np.ndarray, y: np.ndarray, heading: float, t0: float, t1: float) -> float:
    """Largest |displacement| perpendicular to ``heading`` [rad] from the position at ``t0``, in [t0, t1]."""
    m = _window(t, t0, t1)
    if not m.any():
        return math.nan
    i0 = int(np.nonzero(m)[0][0])
    dx, dy = x[m] - x[i0], y[m] - y[i0]
    lat = -math.sin(heading) * dx + math.cos(heading) * dy  # left of the heading = +
    return float(np.max(np.abs(lat)))


def expected_yaw(t: np.ndarray, speed: np.ndarray, delta: np.ndarray, wheelbase: float, grip: float,
                 yaw0: float = 0.0) -> np.ndarray:
    """Heading a neutral-steering car would have: yaw rate v delta / L, capped at grip / v.

    ``grip`` [m/s^2] is the most lateral acceleration the car's tires give on the road (not
    mu_road g: a slick on a 0.8 road gives ~1.5 g, and a cap at 0.8 g made a car that simply
    cornered at 1.3 g for 7 s look 180 deg off its expected heading, i.e. lost).
    """
    v = np.maximum(speed, 0.1)
    r = np.sign(delta) * np.minimum(np.abs(v * delta / wheelbase), grip / v)
    r = np.where(speed > 0.5, r, 0.0)
    out = np.empty_like(r)
    out[0] = yaw0
    out[1:] = yaw0 + np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))
    return out


@dataclass(frozen=True)
class LostControl:
    """Whether and when control was lost, and why (see :func:`lost_control`)."""

    lost: bool
    reason: str  # "" when in control
    time: float  # [s] when it happened (nan when in control)


def lost_control(t: np.ndarray, beta: np.ndarray, yaw: np.ndarray, yaw_expected: np.ndarray,
                 x: np.ndarray, y: np.ndarray, origin: tuple[float, float], half_size: float,
                 spin_beta: float = SPIN_BETA, spin_hold: float = SPIN_HOLD,
                 heading_limit: float = HEADING_LIMIT) -> LostControl:
    """The first of: |beta| > spin_beta for spin_hold, yaw off the expected by > heading_limit,
    or the CG outside the square test area of ``half_size`` around ``origin``."""
    found: list[tuple[float, str]] = []
    over = np.abs(beta) > spin_beta
    if over.any():
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
        need = max(int(round(spin_hold / dt)), 1)
        run = 0
        for i, o in enumerate(over):
            run = run + 1 if o else 0
            if run >= need:
                j = i - need + 1
                found.append((float(t[j]), f"spin: |body slip| > {spin_beta:.2f} rad for {spin_hold:.2f} s from "
                                           f"t = {t[j]:.2f} s (peak {np.max(np.abs(beta)):.2f} rad)"))
                break
    dpsi = np.abs(np.unwrap(yaw) - yaw_expected)
    bad = np.nonzero(dpsi > heading_limit)[0]
    if len(bad):
        i = int(bad[0])
        found.append((float(t[i]), f"heading {math.degrees(dpsi[i]):.0f} deg off the expected at t = {t[i]:.2f} s"))
    out = np.nonzero((np.abs(x - origin[0]) > half_size) | (np.abs(y - origin[1]) > half_size))[0]
    if len(out):
        i = int(out[0])
        found.append((float(t[i]), f"left the {2 * half_size:.0f} m test area at t = {t[i]:.2f} s"))
    if not found:
        return LostControl(False, "", math.nan)
    tf, why = min(found)
    return LostControl(True, why, tf)


# --- all the figures of one run ----------------------------------------------------------------

@dataclass(frozen=True)
class ManeuverFigures:
    """The chapter-5 figures of one run; nan where the maneuver does not define them."""

    peak_beta: float  # [rad] peak |body slip angle|
    t_peak_beta: float  # [s]
    peak_beta_rate: float  # [rad/s] peak |slip-angle velocity|
    yaw_rate_settled: float  # [rad/s] |settled yaw rate| of the response window
    yaw_rate_rise_time: float  # [s] 10-90 % of the settled yaw rate
    yaw_rate_overshoot: float  # [%]
    peak_ay: float  # [m/s^2] peak |lateral acceleration|
    t_peak_ay: float  # [s]
    settled_ay: float  # [m/s^2] mean |ay| over the end of the response window
    lateral_deviation: float  # [m] over the deviation window
    final_speed: float  # [m/s]
    lost: LostControl


def maneuver_figures(rows: np.ndarray, response: tuple[float, float] | None,
                     deviation: tuple[float, float] | None, wheelbase: float, grip: float,
                     origin: tuple[float, float], half_size: float, settle: float = 1.0) -> ManeuverFigures:
    """Figures from the output rows (``dil_app.vehicle.layout`` O_* columns) of one run.

    ``grip`` [m/s^2]: the car's peak lateral grip on the road, which caps the expected yaw rate
    of the heading test of :func:`lost_control` (see :func:`expected_yaw`).

    ``response`` = (step time, end time) for the yaw-rate step response and the settled
    lateral acceleration, ``deviation`` = (start, end) for the lateral deviation; either
    may be None, and a window in which the car lost control gives nan figures too (the
    peaks are always over the whole run).
    """
    nan = math.nan
    t = rows[:, L.O_TIME]
    beta = rows[:, L.O_BETA]
    delta = 0.5 * (rows[:, L.O_DELTA] + rows[:, L.O_DELTA + 1])
    yaw_exp = expected_yaw(t, rows[:, L.O_SPEED], delta, wheelbase, grip, float(rows[0, L.O_YAW]))
    lost = lost_control(t, beta, rows[:, L.O_YAW], yaw_exp, rows[:, L.O_X], rows[:, L.O_Y], origin, half_size)
    pb, tpb = peak_abs(t, beta)
    pbr, _ = peak_abs(t, rows[:, L.O_BETA_RATE])
    pay, tpay = peak_abs(t, rows[:, L.O_AY])

    def valid(w: tuple[float, float] | None) -> bool:
        # a window the car did not get through in control has no response to measure
        return w is not None and w[1] > w[0] and not (lost.lost and lost.time < w[1])

    rt = ov = rset = say = nan
    if valid(response):
        sr = step_response(t, rows[:, L.O_YAW_RATE], response[0], response[1], settle)
        rt, ov, rset = sr.rise_time, sr.overshoot, abs(sr.settled)
        say = mean_abs(t, rows[:, L.O_AY], response[1] - settle, response[1])
    dev = nan
    if valid(deviation):
        i0 = np.nonzero(t >= deviation[0])[0]
        if len(i0):
            k = int(i0[0])
            heading = float(rows[k, L.O_YAW] + rows[k, L.O_BETA])  # course angle at the start
            dev = lateral_deviation(t, rows[:, L.O_X], rows[:, L.O_Y], heading, deviation[0], deviation[1])
    return ManeuverFigures(peak_beta=pb, t_peak_beta=tpb, peak_beta_rate=pbr, yaw_rate_settled=rset,
                           yaw_rate_rise_time=rt, yaw_rate_overshoot=ov, peak_ay=pay, t_peak_ay=tpay,
                           settled_ay=say, lateral_deviation=dev, final_speed=float(rows[-1, L.O_SPEED]),
                           lost=lost)
