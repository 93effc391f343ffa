"""The ECU's 10 ms tick as one compiled kernel, bit for bit the Python objects' tick (issue 14).

:class:`~dil_app.ecu.ecu.Ecu` ticks one of two ways and says which in ``ecu.path``:

* ``"compiled"``: :func:`ecu_tick` does all of :meth:`Ecu.tick` in one numba call: sensors
  (toothed-wheel edges, IMU, GPS, ADC channels, gear drum, filter and debounce) -> the two
  IMU frames and the coupling feedback over the fast in-process CAN link (the DBC's
  quantisation, counters, mailbox times) -> estimators (speed, torques, yaw reference
  through its delay line, yaw error and acceleration, the slip network or the oracle) ->
  fault monitor -> controller -> output shaping (rate limit, saturation, lag, the 25 ms
  transport delay) -> the 20 signals. :func:`command_profile` reads the delay line at the
  next period's 1 ms steps.
* ``"python"``: the Python objects (:mod:`~dil_app.ecu.sensors`, ``estimators``,
  ``can_link``, ``faults``, ``controllers``, ``shaping``): the reference implementation,
  and the only path for what the kernel does not run: a ``module:Class`` plug-in or the
  ``fuzzy`` controller (its centroid is a BLAS dot product whose summation order a kernel
  cannot reproduce), a python-can bus (``can:`` config), dropped or frozen frames, a severed
  sensor line, any part replaced or monkeypatched on its instance (tests do that to a
  sensor), or a calibration beyond the kernel's fixed capacities
  (:mod:`~dil_app.ecu.kernel_layout`).

The choice is made at every tick (:func:`dil_app.ecu.kernel_host.select`, the Python side:
packing the arrays, choosing, handing over), and the state travels with it: the kernel's
arrays are loaded from the Python objects when the compiled path takes over
(``EcuKernel.load``) and written back into them when the Python path does
(``EcuKernel.store``, also :meth:`Ecu.sync` for a look at the objects), so a
``link.drop(...)`` or ``sensors.cut(...)`` in the middle of a run carries on exactly.

Bit for bit: every expression is the Python one with its operations in the same order (no
fast-math, so no reassociation or fused multiply-add); Python's ``round()`` of a float is
round-half-even, as ``np.rint`` (plus 0.0, since an int has no negative zero); Python's
``min``/``max`` keep their first argument on ties (:func:`_pymin`, :func:`_pymax`); the
engine map, coupling torque and network are the same compiled functions the Python path
calls. Sensor noise is not numba's RNG: it is pre-drawn from the sensors' own
``numpy.random.Generator`` in the order the Python path draws it (the draws are
sequential, so a chunk of N is the next N single draws), :data:`~kernel_layout.NOISE_CAP`
at a time, and the Generator is kept at the first unused value so that the Python path
can carry on from it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.ecu import kernel_layout as K
from dil_app.ecu.slipnet import _forward
from dil_app.vehicle import coupling as CPL
from dil_app.vehicle import layout as L
from dil_app.vehicle import model

_EPS_T = 1e-9  # [s] the sensors' and shaping's schedule tolerance (sensors._EPS_T, shaping._EPS_T)
_NEW_FRAME = 1e-12  # [s] the estimator's "a newer IMU frame" margin (estimators.Estimator)

# ------------------------------------------------------------------------ Python's float semantics

@njit(cache=True, error_model="numpy")
def _pymax(a, b):
    """Python's ``max(a, b)``: ``b`` only if ``b > a`` (ties and NaN keep ``a``)."""
    return b if b > a else a  # noqa: FURB136 - Python's tie and NaN rule, not numba's


@njit(cache=True, error_model="numpy")
def _pymin(a, b):
    """Python's ``min(a, b)``: ``b`` only if ``b < a``."""
    return b if b < a else a  # noqa: FURB136 - Python's tie and NaN rule, not numba's


@njit(cache=True, error_model="numpy")
def _pyround(x):
    """Python's ``round(x)`` of a float as a float: half to even; + 0.0 as an int has no -0."""
    return np.rint(x) + 0.0


# ------------------------------------------------------------------------ pieces of the tick

@njit(cache=True, error_model="numpy")
def _noise(S):
    """The next pre-drawn standard normal (the Python path's next ``rng.standard_normal()``)."""
    i = int(S[K.F_NOISE_POS])
    S[K.F_NOISE_POS] = i + 1
    return S[K.F_NOISE + i]


@njit(cache=True, error_model="numpy")
def _adc(C, volts):
    """AdcParams.convert: the quantised voltage [V] of a 10-bit conversion."""
    lsb = C[K.K_ADC_LSB]
    code = _pymin(_pymax(_pyround(volts / lsb), 0.0), C[K.K_ADC_CODE_MAX])
    return code * lsb


@njit(cache=True, error_model="numpy")
def _gear_band(C, volts):
    """GearParams.band: gear (0 = N) whose band holds ``volts``; -1 outside the valid range."""
    if not C[K.K_GEAR_VALID_LO] <= volts <= C[K.K_GEAR_VALID_HI]:
        return -1
    n = int(C[K.K_GEAR_N])
    k = 0  # searchsorted(edges, volts, side="right"): edges <= volts
    for i in range(n + 1):
        if C[K.K_GEAR_EDGES + i] <= volts:
            k += 1
    return min(k - 1, n - 1)


@njit(cache=True, error_model="numpy")
def _feed_wheel(S, C, j, block, col):
    """ToothedWheel.feed over the block's rows (sensors._feed_edges, inlined over the block)."""
    n = block.shape[0]
    div = C[K.K_TW_DIV + j]
    i0 = 0
    if math.isnan(S[K.F_TW_T + j]):
        S[K.F_TW_T + j] = block[0, L.O_TIME]
        S[K.F_TW_W + j] = abs(block[0, col] / div)
        i0 = 1
    angle = S[K.F_TW_ANGLE + j]
    t0 = S[K.F_TW_T + j]
    w0 = S[K.F_TW_W + j]
    prev_edge = S[K.F_TW_PREV + j]
    last_edge = S[K.F_TW_LAST + j]
    pitch = C[K.K_TW_PITCH + j]
    res = C[K.K_TW_RES + j]
    for i in range(i0, n):
        t1 = block[i, L.O_TIME]
        w1 = abs(block[i, col] / div)
        dth = 0.5 * (w0 + w1) * (t1 - t0) / pitch  # [teeth]
        a1 = angle + dth
        k = math.floor(angle) + 1.0
        while k <= a1 and dth > 0.0:
            te = t0 + (k - angle) / dth * (t1 - t0)
            if res > 0.0:
                te = math.floor(te / res + 1e-9) * res
            prev_edge = last_edge
            last_edge = te
            k += 1.0
        angle = a1
        t0 = t1
        w0 = w1
    S[K.F_TW_ANGLE + j] = angle
    S[K.F_TW_T + j] = t0
    S[K.F_TW_W + j] = w0
    S[K.F_TW_PREV + j] = prev_edge
    S[K.F_TW_LAST + j] = last_edge


@njit(cache=True, error_model="numpy")
def _wheel_speed(S, C, j, now):
    """ToothedWheel.speed [rad/s] at ``now``."""
    last_edge = S[K.F_TW_LAST + j]
    timeout = C[K.K_TW_TIMEOUT + j]
    if math.isnan(S[K.F_TW_PREV + j]) or now - last_edge > timeout + _EPS_T:
        return 0.0
    period = last_edge - S[K.F_TW_PREV + j]
    if not 0.0 < period <= timeout + _EPS_T:
        return 0.0
    return C[K.K_TW_PITCH + j] / period


@njit(cache=True, error_model="numpy")
def _can_roundtrip(C, s, value):
    """A physical value through the DBC signal ``s``: encode (round, saturate), then decode."""
    x = (value - C[K.K_CAN_OFFSET + s]) / C[K.K_CAN_SCALE + s]
    lo = C[K.K_CAN_LO + s]
    hi = C[K.K_CAN_HI + s]
    raw = lo if not x >= lo else (hi if x > hi else _pyround(x))
    return raw * C[K.K_CAN_SCALE + s] + C[K.K_CAN_OFFSET + s]


@njit(cache=True, error_model="numpy")
def _latch(S, i, bad, recover):
    """faults._Latch.step: set at once when bad, clear after ``recover`` good ticks."""
    if bad:
        S[K.F_FLT_ACTIVE + i] = 1.0
        S[K.F_FLT_GOOD + i] = 0.0
    elif S[K.F_FLT_ACTIVE + i] != 0.0:
        S[K.F_FLT_GOOD + i] += 1.0
        if S[K.F_FLT_GOOD + i] >= recover:
            S[K.F_FLT_ACTIVE + i] = 0.0
            S[K.F_FLT_GOOD + i] = 0.0
    return S[K.F_FLT_ACTIVE + i] != 0.0


@njit(cache=True, error_model="numpy")
def _delay_at(S, C, t):
    """TransportDelay.command_at: the command [MBengt] valid at model time ``t`` [s]."""
    keep = int(C[K.K_SH_KEEP])
    start = int(S[K.F_TD_START])
    n = int(S[K.F_TD_N])
    for i in range(n - 1, -1, -1):
        j = start + i  # (start + i) % keep without a division: start < keep, i < n <= keep
        if j >= keep:
            j -= keep
        if S[K.F_TD_VALID + j] <= t + _EPS_T:
            return S[K.F_TD_VALUE + j]
    if S[K.F_SH_DROPPED] != 0.0:
        return S[K.F_TD_VALUE + start]
    return C[K.K_SH_INITIAL]


@njit(cache=True, error_model="numpy")
def command_profile(S, C, times, out):
    """The delayed command [MBengt] at each model time of ``times`` (Ecu.command_profile)."""
    for i in range(times.size):
        out[i] = _delay_at(S, C, times[i])
    return out


# ------------------------------------------------------------------------ the tick

@njit(cache=True, error_model="numpy")
def ecu_tick(t, block, P, C, CI, S, sig):
    """One whole ECU tick at ECU time ``t`` [s] over the model rows ``block`` (oldest first).

    ``P`` the vehicle parameters (the estimator's), ``C``/``CI`` the packed calibration,
    ``S`` the state (updated), ``sig`` the 20 signals (written). Returns ``OK`` or an error
    code (the Python side raises what the Python path would)."""
    n = block.shape[0]
    last = n - 1

    # ---- sensors (Sensors.read): toothed wheels, then the engine
    for j in range(K.TW_N):
        _feed_wheel(S, C, j, block, L.O_OMEGA + j if j < K.TW_ENGINE else L.O_ENGINE_RPM)

    # IMU: a frame every period from the first tick; 3 normals a frame
    if S[K.F_IMU_HAVE] == 0.0 or t >= S[K.F_IMU_NEXT] - _EPS_T:
        first = S[K.F_IMU_HAVE] == 0.0
        n0 = _noise(S)
        n1 = _noise(S)
        n2 = _noise(S)
        for k in range(3):
            col = L.O_AX if k == K.AX_X else (L.O_AY if k == K.AX_Y else L.O_YAW_RATE)
            nk = n0 if k == 0 else (n1 if k == 1 else n2)
            lim = C[K.K_IMU_RANGE + k]
            x = _pymin(_pymax(block[last, col] + C[K.K_IMU_BIAS + k] + C[K.K_IMU_NOISE + k] * nk, -lim), lim)
            S[K.F_IMU_VAL + k] = _pyround(x / C[K.K_IMU_RES + k]) * C[K.K_IMU_RES + k]
        S[K.F_IMU_T] = t
        period = C[K.K_IMU_PERIOD]
        S[K.F_IMU_NEXT] = t + period if first else S[K.F_IMU_NEXT] + period
        while S[K.F_IMU_NEXT] <= t + _EPS_T:  # a late tick: skip the frames missed
            S[K.F_IMU_NEXT] += period
        S[K.F_IMU_HAVE] = 1.0

    # GPS ground speed at its fixes
    gps_new = False
    if t >= S[K.F_GPS_NEXT] - _EPS_T:
        v = block[last, L.O_SPEED] + C[K.K_GPS_NOISE] * _noise(S)
        res = C[K.K_GPS_RES]
        if res > 0.0:
            v = _pyround(v / res) * res
        S[K.F_GPS_SPEED] = _pymax(v, 0.0)
        gps_new = True
        while S[K.F_GPS_NEXT] <= t + _EPS_T:
            S[K.F_GPS_NEXT] += C[K.K_GPS_PERIOD]

    # analog channels: value -> volts + noise -> ADC -> value, saturated; out of band -> adc_fault
    volts = S[K.F_TICK_VOLTS:K.F_TICK_VOLTS + K.N_CHANNELS]  # scratch slots: no array allocated a tick
    flag = S[K.F_TICK_FLAG:K.F_TICK_FLAG + K.N_CHANNELS]  # 1.0: outside the valid range
    vals = S[K.F_TICK_VALS:K.F_TICK_VALS + K.N_ANALOG]
    for j in range(K.N_ANALOG):
        if j == K.CH_STEERING:
            truth = block[last, L.O_STEER_WHEEL] * C[K.K_RAD_TO_DEG]  # math.degrees
        elif j == K.CH_BRAKE_FRONT:
            truth = block[last, L.O_P_BRAKE_F] * C[K.K_PSI_PER_MPA]
        elif j == K.CH_BRAKE_REAR:
            truth = block[last, L.O_P_BRAKE_R] * C[K.K_PSI_PER_MPA]
        else:
            truth = block[last, L.O_THROTTLE] * 100.0
        value_lo = C[K.K_CH_VALUE_LO + j]
        value_hi = C[K.K_CH_VALUE_HI + j]
        volts_lo = C[K.K_CH_VOLTS_LO + j]
        volts_hi = C[K.K_CH_VOLTS_HI + j]
        v = volts_lo + (truth - value_lo) * (volts_hi - volts_lo) / (value_hi - value_lo) \
            + C[K.K_CH_NOISE + j] * _noise(S)
        vq = _adc(C, v)
        x = value_lo + (vq - volts_lo) * (value_hi - value_lo) / (volts_hi - volts_lo)
        vals[j] = _pymin(_pymax(x, C[K.K_CH_SAT_LO + j]), C[K.K_CH_SAT_HI + j])
        volts[j] = vq
        flag[j] = 0.0 if C[K.K_CH_VALID_LO + j] <= vq <= C[K.K_CH_VALID_HI + j] else 1.0

    # gear: the drum follows the model's gear (neutral only after neutral_hold), ladder voltage + noise
    hold = C[K.K_GEAR_NEUTRAL_HOLD] - _EPS_T
    for i in range(n):
        g = _pyround(block[i, L.O_GEAR])
        if g != 0.0:
            S[K.F_DRUM] = g
            S[K.F_NEUTRAL_SINCE] = np.nan
        else:
            if math.isnan(S[K.F_NEUTRAL_SINCE]):
                S[K.F_NEUTRAL_SINCE] = block[i, L.O_TIME]
            if block[i, L.O_TIME] - S[K.F_NEUTRAL_SINCE] >= hold:
                S[K.F_DRUM] = 0.0
    ng = int(C[K.K_GEAR_N])
    gi = min(max(int(S[K.F_DRUM]), 0), ng - 1)
    vg = _adc(C, C[K.K_GEAR_VOLTS + gi] + C[K.K_GEAR_DRIFT] + C[K.K_GEAR_NOISE] * _noise(S))
    volts[K.CH_GEAR] = vg
    flag[K.CH_GEAR] = 1.0 if _gear_band(C, vg) < 0 else 0.0
    # GearSensor.update: low-pass, band, debounce
    if math.isnan(S[K.F_GS_FILTERED]):
        S[K.F_GS_FILTERED] = vg
        b = _gear_band(C, vg)
        S[K.F_GS_GEAR] = b if b >= 0 else 0  # noqa: FURB136 - as GearSensor.update
    else:
        dt = t - S[K.F_GS_LAST_T]
        tau = C[K.K_GEAR_TAU]
        a = dt / (tau + dt) if tau > 0.0 else 1.0
        S[K.F_GS_FILTERED] += a * (vg - S[K.F_GS_FILTERED])
        b = _gear_band(C, S[K.F_GS_FILTERED])
        if b < 0 or b == S[K.F_GS_GEAR]:
            S[K.F_GS_CANDIDATE] = -1.0
            S[K.F_GS_COUNT] = 0.0
        elif b == S[K.F_GS_CANDIDATE]:
            S[K.F_GS_COUNT] += 1.0
        else:
            S[K.F_GS_CANDIDATE] = b
            S[K.F_GS_COUNT] = 1.0
        if S[K.F_GS_CANDIDATE] >= 0.0 and S[K.F_GS_COUNT] >= C[K.K_GEAR_DEBOUNCE]:
            S[K.F_GS_GEAR] = S[K.F_GS_CANDIDATE]
            S[K.F_GS_CANDIDATE] = -1.0
            S[K.F_GS_COUNT] = 0.0
    S[K.F_GS_LAST_T] = t
    gear = int(S[K.F_GS_GEAR])

    steer_angle = vals[K.CH_STEERING] * C[K.K_DEG_TO_RAD]  # math.radians
    brake_front = vals[K.CH_BRAKE_FRONT] / C[K.K_PSI_PER_MPA]
    brake_rear = vals[K.CH_BRAKE_REAR] / C[K.K_PSI_PER_MPA]
    throttle = _pymin(_pymax(vals[K.CH_THROTTLE] / 100.0, 0.0), 1.0)
    w_fl = _wheel_speed(S, C, 0, t)
    w_fr = _wheel_speed(S, C, 1, t)
    w_rl = _wheel_speed(S, C, 2, t)
    w_rr = _wheel_speed(S, C, 3, t)
    engine_speed = _wheel_speed(S, C, K.TW_ENGINE, t)

    # ---- the fast CAN link (CanLink, plain): IMU frames and the coupling feedback, then the ECU reads
    c = int(S[K.F_CAN_C_IMU])
    S[K.F_CAN_C_IMU] = (c + 1) & 15
    yaw_q = _can_roundtrip(C, K.CAN_YAW_RATE, S[K.F_IMU_VAL + K.AX_YAW] * C[K.K_CAN_RAD2DEG])
    ay_q = _can_roundtrip(C, K.CAN_AY, S[K.F_IMU_VAL + K.AX_Y] / C[K.K_CAN_G])
    ax_q = _can_roundtrip(C, K.CAN_AX, S[K.F_IMU_VAL + K.AX_X] / C[K.K_CAN_G])
    c_fb = int(S[K.F_CAN_C_FB])
    S[K.F_CAN_C_FB] = (c_fb + 1) & 15
    stiff_q = _can_roundtrip(C, K.CAN_STIFFNESS, block[last, L.O_CPL_STIFFNESS])
    if c != S[K.F_CAN_LAST_CNT + K.MB_IMU_RATE]:  # receive_ecu: a frame counts when its counter moved
        S[K.F_CAN_LAST_CNT + K.MB_IMU_RATE] = c
        S[K.F_CAN_YAW] = yaw_q / C[K.K_CAN_RAD2DEG]
        S[K.F_CAN_AY] = ay_q * C[K.K_CAN_G]
        S[K.F_CAN_ST_RATE] = 0.0  # the IMU sends status 0
        S[K.F_CAN_T_RATE] = t
    if c != S[K.F_CAN_LAST_CNT + K.MB_IMU_AX]:
        S[K.F_CAN_LAST_CNT + K.MB_IMU_AX] = c
        S[K.F_CAN_AX] = ax_q * C[K.K_CAN_G]
        S[K.F_CAN_ST_AX] = 0.0
        S[K.F_CAN_T_AX] = t
    if c_fb != S[K.F_CAN_LAST_CNT + K.MB_FEEDBACK]:
        S[K.F_CAN_LAST_CNT + K.MB_FEEDBACK] = c_fb
        S[K.F_CAN_STIFF] = stiff_q
        S[K.F_CAN_ST_FB] = 0.0  # the coupling sends status 0
        S[K.F_CAN_T_FB] = t
    t_imu = S[K.F_CAN_T_RATE] if S[K.F_CAN_T_RATE] < S[K.F_CAN_T_AX] else S[K.F_CAN_T_AX]  # noqa: FURB136
    ax = S[K.F_CAN_AX]
    ay = S[K.F_CAN_AY]
    yaw_rate = S[K.F_CAN_YAW]
    imu_age = t - t_imu
    imu_status = int(S[K.F_CAN_ST_RATE]) | int(S[K.F_CAN_ST_AX])
    coupling_feedback = S[K.F_CAN_STIFF]
    coupling_status = int(S[K.F_CAN_ST_FB])
    coupling_age = t - S[K.F_CAN_T_FB]

    # ---- estimators (Estimator.update)
    t_frame = t - imu_age
    new_frame = S[K.F_EST_HAVE_AX] == 0.0 or t_frame > S[K.F_EST_T_IMU_PREV] + _NEW_FRAME
    if gps_new:
        S[K.F_EST_V_FIX] = S[K.F_GPS_SPEED]
        S[K.F_EST_V_INT] = 0.0
    elif new_frame and S[K.F_EST_HAVE_AX] != 0.0:
        S[K.F_EST_V_INT] += 0.5 * (S[K.F_EST_AX_PREV] + ax) * (t_frame - S[K.F_EST_T_IMU_PREV])
    if new_frame:
        S[K.F_EST_AX_PREV] = ax
        S[K.F_EST_T_IMU_PREV] = t_frame
        S[K.F_EST_HAVE_AX] = 1.0
    v = _pymax(S[K.F_EST_V_FIX] + S[K.F_EST_V_INT], 0.0)
    te = model.engine_torque(P, engine_speed, throttle)
    tb_f = 2.0 * P[L.P_KB_F] * _pymax(brake_front, 0.0)
    tb_r = 2.0 * P[L.P_KB_R] * _pymax(brake_rear, 0.0)
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    dw = 0.5 * (w_rl + w_rr) * i_r - 0.5 * (w_fl + w_fr) * i_f
    tc = CPL.coupling_torque(P, coupling_feedback, dw)[0]
    ratio = P[L.P_GEAR_RATIO + gear] if 1 <= gear <= int(P[L.P_NGEARS]) else 0.0
    t_gb = te * ratio
    axle_f = i_f * tc - tb_f
    axle_r = i_r * (t_gb - tc) - tb_r

    delta = steer_angle / P[L.P_STEER_RATIO]
    # DelayLine.push(t, delta v / L): the value yaw_delay ago, linear between ticks
    depth = int(C[K.K_EST_DL_DEPTH])
    start = int(S[K.F_DL_START])
    cnt = int(S[K.F_DL_N])
    if cnt < depth:
        j = (start + cnt) % depth
        cnt += 1
    else:
        j = start
        start = (start + 1) % depth
    S[K.F_DL_T + j] = t
    S[K.F_DL_X + j] = delta * v / P[L.P_WHEELBASE]
    S[K.F_DL_START] = start
    S[K.F_DL_N] = cnt
    tq = t - C[K.K_EST_YAW_DELAY]
    r_ref = S[K.F_DL_X + start]
    if tq > S[K.F_DL_T + start]:
        for k in range(cnt - 1, 0, -1):
            j0 = start + k - 1  # (start + k - 1) % depth without a division: start < depth, k < cnt <= depth
            if j0 >= depth:
                j0 -= depth
            if S[K.F_DL_T + j0] <= tq:
                j1 = j0 + 1 if j0 + 1 < depth else 0
                t0 = S[K.F_DL_T + j0]
                t1 = S[K.F_DL_T + j1]
                x0 = S[K.F_DL_X + j0]
                x1 = S[K.F_DL_X + j1]
                r_ref = x0 + (x1 - x0) * (tq - t0) / (t1 - t0) if t1 > t0 else x1
                break
    db = C[K.K_EST_AY_DEADBAND]
    if ay > db:
        S[K.F_EST_AY_SIGN] = 1.0
    elif ay < -db:
        S[K.F_EST_AY_SIGN] = -1.0
    yaw_error = (r_ref - yaw_rate) * S[K.F_EST_AY_SIGN] * C[K.K_EST_YAW_ERROR_SIGN]

    t_frame = t - imu_age
    if S[K.F_EST_HAVE_R] == 0.0:
        S[K.F_EST_R_PREV] = yaw_rate
        S[K.F_EST_T_R_PREV] = t_frame
        S[K.F_EST_HAVE_R] = 1.0
    elif t_frame > S[K.F_EST_T_R_PREV] + _NEW_FRAME:
        S[K.F_EST_YAW_ACC_RAW] = (yaw_rate - S[K.F_EST_R_PREV]) / (t_frame - S[K.F_EST_T_R_PREV])
        S[K.F_EST_R_PREV] = yaw_rate
        S[K.F_EST_T_R_PREV] = t_frame
    dt = t - S[K.F_EST_T_PREV] if S[K.F_EST_HAVE_T] != 0.0 else 0.0
    tau = C[K.K_EST_YAW_ACC_TAU]
    a = 1.0 if tau <= 0.0 else dt / (tau + dt)
    S[K.F_EST_YAW_ACC] += a * (S[K.F_EST_YAW_ACC_RAW] - S[K.F_EST_YAW_ACC])
    S[K.F_EST_T_PREV] = t
    S[K.F_EST_HAVE_T] = 1.0
    yaw_acc = S[K.F_EST_YAW_ACC]

    if C[K.K_EST_SLIP] == K.SLIP_NET:
        x7 = S[K.F_NET_X:K.F_NET_X + 7]
        x7[0] = delta
        x7[1] = axle_f
        x7[2] = axle_r
        x7[3] = ax
        x7[4] = ay
        x7[5] = yaw_rate
        x7[6] = v
        slip = _forward(x7, CI, C[K.K_SIZE:], S[K.F_NET_BUF:K.F_NET_BUF + int(C[K.K_NET_BUF_N])])
    else:  # the oracle: the simulator's truth
        slip = block[last, L.O_BETA_RATE]

    # ---- fault monitor (FaultMonitor.update); NaN ages and values count as bad
    imu_bad_age = not imu_age <= C[K.K_FLT_IMU_TIMEOUT]
    acc_max = C[K.K_FLT_ACC_MAX]
    imu_bad_val = (imu_status & int(C[K.K_FLT_IMU_MASK])) != 0 or not (
        abs(ax) <= acc_max and abs(ay) <= acc_max and abs(yaw_rate) <= C[K.K_FLT_YAW_MAX])
    if imu_bad_age:
        imu_bad_val = False
    cpl_bad_age = not coupling_age <= C[K.K_FLT_CPL_TIMEOUT]
    cpl_bad_st = (coupling_status & int(C[K.K_FLT_CPL_MASK])) != 0 and not cpl_bad_age
    n_deb = C[K.K_FLT_DEBOUNCE]
    bad_analog = 0
    for j in range(K.N_CHANNELS):
        if C[K.K_FLT_HAS_BAND + j] != 0.0:
            bad = flag[j] != 0.0 or not C[K.K_FLT_BAND_LO + j] <= volts[j] <= C[K.K_FLT_BAND_HI + j]
        else:  # no band calibrated: only the sensor layer's flag counts
            bad = flag[j] != 0.0
        if bad:
            S[K.F_FLT_COUNT + j] += 1.0
            if S[K.F_FLT_COUNT + j] >= n_deb:
                bad_analog |= 1 << j
        else:
            S[K.F_FLT_COUNT + j] = 0.0
    stuck = False
    if C[K.K_FLT_STUCK_TICKS] != 0.0 and not imu_bad_age:
        moving = v > C[K.K_FLT_STUCK_SPEED]
        tol_acc = C[K.K_FLT_STUCK_TOL_ACC]
        if (S[K.F_FLT_HAVE_REF] != 0.0 and moving
                and abs(yaw_rate - S[K.F_FLT_REF]) <= C[K.K_FLT_STUCK_TOL_YAW]
                and abs(ay - S[K.F_FLT_REF + 1]) <= tol_acc
                and abs(ax - S[K.F_FLT_REF + 2]) <= tol_acc):
            S[K.F_FLT_STUCK_COUNT] += 1.0
        else:
            S[K.F_FLT_REF] = yaw_rate
            S[K.F_FLT_REF + 1] = ay
            S[K.F_FLT_REF + 2] = ax
            S[K.F_FLT_HAVE_REF] = 1.0
            S[K.F_FLT_STUCK_COUNT] = 0.0
        stuck = S[K.F_FLT_STUCK_COUNT] >= C[K.K_FLT_STUCK_TICKS]
    rec = C[K.K_FLT_RECOVER]
    f = 0
    if _latch(S, 0, imu_bad_age, rec):
        f |= 1
    if _latch(S, 1, imu_bad_val, rec):
        f |= 2
    if _latch(S, 2, stuck, rec):
        f |= 4
    if _latch(S, 3, cpl_bad_age, rec):
        f |= 8
    if _latch(S, 4, cpl_bad_st, rec):
        f |= 16
    if _latch(S, 5, bad_analog != 0, rec):
        f |= 32
        if bad_analog != 0:
            S[K.F_FLT_ANALOG_BAD] = bad_analog
    else:
        S[K.F_FLT_ANALOG_BAD] = 0.0
    new = f & ~int(S[K.F_FLT_FAULTS])
    for i in range(K.N_FAULTS):
        if new & (1 << i) and math.isnan(S[K.F_FLT_FIRST_SEEN + i]):
            S[K.F_FLT_FIRST_SEEN + i] = t
    S[K.F_FLT_FAULTS] = f

    # ---- controller (controllers.CONTROLLERS)
    kind = int(C[K.K_CTL_KIND])
    term2 = 0.0
    if kind == K.CTL_YTC:
        raw = C[K.K_CTL_YTC_GAIN] * yaw_error
        term1 = raw
    elif kind == K.CTL_YDC or kind == K.CTL_YTDC:
        if C[K.K_CTL_YDC_ABS] != 0.0:
            u_ydc = C[K.K_CTL_YDC_GAIN] * abs(yaw_acc)
        else:
            turn = math.copysign(1.0, ay) if ay != 0.0 else 0.0
            u_ydc = C[K.K_CTL_YDC_GAIN] * turn * yaw_acc
        if kind == K.CTL_YDC:
            raw = u_ydc
            term1 = raw
        else:
            term1 = C[K.K_CTL_YTC_GAIN] * yaw_error
            term2 = u_ydc
            raw = term1 + term2
    elif kind == K.CTL_SVC:
        raw = C[K.K_CTL_SVC_GAIN] * abs(slip)
        term1 = raw
    elif kind == K.CTL_LEGACY_MAP:
        nx = int(C[K.K_MAP_NX])
        ny = int(C[K.K_MAP_NY])
        xm = _pymin(_pymax(abs(ax), C[K.K_MAP_AX]), C[K.K_MAP_AX + nx - 1])
        ym = _pymin(_pymax(abs(ay), C[K.K_MAP_AY]), C[K.K_MAP_AY + ny - 1])
        jx = 0
        for i in range(nx):
            if C[K.K_MAP_AX + i] <= xm:
                jx += 1
        jx = min(max(jx - 1, 0), nx - 2)
        iy = 0
        for i in range(ny):
            if C[K.K_MAP_AY + i] <= ym:
                iy += 1
        iy = min(max(iy - 1, 0), ny - 2)
        fx = (xm - C[K.K_MAP_AX + jx]) / (C[K.K_MAP_AX + jx + 1] - C[K.K_MAP_AX + jx])
        fy = (ym - C[K.K_MAP_AY + iy]) / (C[K.K_MAP_AY + iy + 1] - C[K.K_MAP_AY + iy])
        z = K.K_MAP_Z
        z00 = C[z + iy * nx + jx]
        z01 = C[z + iy * nx + jx + 1]
        z10 = C[z + (iy + 1) * nx + jx]
        z11 = C[z + (iy + 1) * nx + jx + 1]
        lo = z00 + fx * (z01 - z00)
        hi = z10 + fx * (z11 - z10)
        term1 = lo + fy * (hi - lo)
        full = throttle >= C[K.K_MAP_FULL_THROTTLE]
        term2 = 1.0 if full else 0.0
        raw = C[K.K_MAP_LOCKED] if full else term1
    elif kind == K.CTL_OPEN:
        raw = 0.0
        term1 = 0.0
    else:  # locked
        raw = C[K.K_CTL_LOCKED]
        term1 = raw
    S[K.F_CTL_TERM] = term1
    S[K.F_CTL_TERM + 1] = term2

    # the fault monitor's safe command (faults.safe_command: the lowest safe one wins)
    cmd = raw
    if f != 0:
        safe = math.inf
        if f & 24:  # COUPLING_SILENT | COUPLING_FAULT
            safe = C[K.K_FLT_CPL_SAFE]
        if f & 39:  # IMU_TIMEOUT | IMU_RANGE | IMU_STUCK | ANALOG_RANGE
            safe = _pymin(safe, C[K.K_FLT_PASSIVE])
        if safe != math.inf:
            cmd = safe

    # ---- output shaping (OutputShaping.step) and the transport delay (TransportDelay.push)
    if not math.isfinite(cmd):
        S[K.F_ERR_VALUE] = cmd
        return K.ERR_NOT_FINITE
    keep = int(C[K.K_SH_KEEP])
    td_start = int(S[K.F_TD_START])
    td_n = int(S[K.F_TD_N])
    delay = C[K.K_SH_DELAY]
    if td_n > 0 and t + delay < S[K.F_TD_VALID + (td_start + td_n - 1) % keep] - _EPS_T:
        return K.ERR_TIME_ORDER
    rl_prev = S[K.F_SH_RL]
    rl = _pymin(_pymax(cmd, rl_prev - C[K.K_SH_FALL]), rl_prev + C[K.K_SH_RISE])
    sat = _pymin(_pymax(rl, C[K.K_SH_MIN]), C[K.K_SH_MAX])
    w = C[K.K_SH_WEIGHT]
    lag = w * sat + (1.0 - w) * S[K.F_SH_LAG]
    S[K.F_SH_RAW] = cmd
    S[K.F_SH_RL] = rl
    S[K.F_SH_SAT] = sat
    S[K.F_SH_LAG] = lag
    S[K.F_SH_T] = t
    if td_n == keep:
        S[K.F_SH_DROPPED] = 1.0
        j = td_start
        S[K.F_TD_START] = (td_start + 1) % keep
    else:
        j = (td_start + td_n) % keep
        S[K.F_TD_N] = td_n + 1
    S[K.F_TD_VALID + j] = t + delay
    S[K.F_TD_VALUE + j] = lag
    S[K.F_SH_K] += 1.0
    # the command frame to the coupling, which reads it at once (its delay is the shaping's)
    c_cmd = int(S[K.F_CAN_C_CMD])
    S[K.F_CAN_C_CMD] = (c_cmd + 1) & 15
    S[K.F_CAN_LAST_CNT + K.MB_COMMAND] = c_cmd

    # ---- the signals (Ecu.SIGNALS)
    sig[K.G_ECU_TIME] = t
    sig[K.G_SPEED_EST] = v
    sig[K.G_YAW_RATE_MEAS] = yaw_rate
    sig[K.G_AX_MEAS] = ax
    sig[K.G_AY_MEAS] = ay
    sig[K.G_ROAD_WHEEL_ANGLE] = delta
    sig[K.G_YAW_REF] = r_ref
    sig[K.G_YAW_ERROR] = yaw_error
    sig[K.G_YAW_ACC] = yaw_acc
    sig[K.G_SLIP_RATE_EST] = slip
    sig[K.G_ENGINE_TORQUE_EST] = te
    sig[K.G_AXLE_TORQUE_FRONT_EST] = axle_f
    sig[K.G_AXLE_TORQUE_REAR_EST] = axle_r
    sig[K.G_COUPLING_DW_EST] = dw
    sig[K.G_COUPLING_TORQUE_EST] = tc
    sig[K.G_CMD_RAW] = raw
    sig[K.G_CMD_SHAPED] = lag
    sig[K.G_CMD_DELAYED] = _delay_at(S, C, t)
    sig[K.G_COUPLING_FEEDBACK] = coupling_feedback
    sig[K.G_FAULTS] = f
    return K.OK
