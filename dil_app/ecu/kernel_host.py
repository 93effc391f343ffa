"""The Python side of the compiled ECU tick (:mod:`dil_app.ecu.kernel`): packing, path choice, hand-over.

:class:`EcuKernel` packs the kernel's arrays (:mod:`dil_app.ecu.kernel_layout`) from an
:class:`~dil_app.ecu.ecu.Ecu`'s Python objects: the calibration from their parameters as
built, the state from their state (:meth:`EcuKernel.load`), and writes the state back
(:meth:`EcuKernel.store`). :func:`select` chooses the path at every tick and moves the
state when it changes; :func:`why_python` says why a tick runs on the Python path.
"""

from __future__ import annotations

import math

import numpy as np

from dil_app.ecu import kernel_layout as K
from dil_app.ecu.can_link import IMU_AX, IMU_RATE, LSC_FEEDBACK, CanLink
from dil_app.ecu.controllers import (
    LegacyMapControl,
    LockedCoupling,
    OpenCoupling,
    SlipVelocityControl,
    YawDampingControl,
    YawTargetControl,
    YawTargetDampingControl,
)
from dil_app.ecu.estimators import Estimator, NetSlip, OracleSlip
from dil_app.ecu.faults import FAULT_NAMES, FaultMonitor
from dil_app.ecu.kernel import command_profile, ecu_tick
from dil_app.ecu.sensors import ANALOG_CHANNELS, CHANNELS, PSI_PER_MPA, RPM, Sensors
from dil_app.ecu.shaping import OutputShaping, TransportDelay

_CONTROLLERS = {YawTargetControl: K.CTL_YTC, YawDampingControl: K.CTL_YDC, YawTargetDampingControl: K.CTL_YTDC,
                SlipVelocityControl: K.CTL_SVC, LegacyMapControl: K.CTL_LEGACY_MAP, OpenCoupling: K.CTL_OPEN,
                LockedCoupling: K.CTL_LOCKED}
# the controller's signals() keys per kind, in CTL_TERM order
_TERMS = {K.CTL_YTC: ("ytc",), K.CTL_YDC: ("ydc",), K.CTL_YTDC: ("ytc", "ydc"), K.CTL_SVC: ("svc",),
          K.CTL_LEGACY_MAP: ("map", "full_throttle"), K.CTL_OPEN: ("open",), K.CTL_LOCKED: ("locked",)}
_FAULT_BITS = tuple(FAULT_NAMES)  # 1, 2, 4, ... in latch order
_F64 = np.dtype(np.float64)


# ---- the state's plain slots: (part, attribute, slot, type as the Python object holds it). load()
# copies each attribute into its slot, store() back; the structured state (frames, ring buffers,
# latches, the delay queue) is moved by hand below. Parts: s sensors, gs its gear sensor, link the
# CAN link, est the estimator, flt the fault monitor, sh the output shaping.
_SCALARS = (
    ("s", "next_imu", K.F_IMU_NEXT, float), ("s", "next_gps", K.F_GPS_NEXT, float),
    ("s", "gps_speed", K.F_GPS_SPEED, float), ("s", "drum", K.F_DRUM, int),
    ("s", "neutral_since", K.F_NEUTRAL_SINCE, float),
    ("gs", "filtered", K.F_GS_FILTERED, float), ("gs", "gear", K.F_GS_GEAR, int),
    ("gs", "count", K.F_GS_COUNT, int), ("gs", "last_t", K.F_GS_LAST_T, float),
    ("link", "_c_imu", K.F_CAN_C_IMU, int), ("link", "_c_cmd", K.F_CAN_C_CMD, int),
    ("link", "_c_fb", K.F_CAN_C_FB, int), ("link", "_yaw_rate", K.F_CAN_YAW, float),
    ("link", "_ay", K.F_CAN_AY, float), ("link", "_ax", K.F_CAN_AX, float),
    ("link", "_st_rate", K.F_CAN_ST_RATE, int), ("link", "_st_ax", K.F_CAN_ST_AX, int),
    ("link", "_t_rate", K.F_CAN_T_RATE, float), ("link", "_t_ax", K.F_CAN_T_AX, float),
    ("link", "_t_fb", K.F_CAN_T_FB, float), ("link", "_stiffness", K.F_CAN_STIFF, float),
    ("link", "_st_fb", K.F_CAN_ST_FB, int),
    ("est", "v_fix", K.F_EST_V_FIX, float), ("est", "v_int", K.F_EST_V_INT, float),
    ("est", "ay_sign", K.F_EST_AY_SIGN, float), ("est", "yaw_acc_raw", K.F_EST_YAW_ACC_RAW, float),
    ("est", "yaw_acc", K.F_EST_YAW_ACC, float),
    ("flt", "_stuck_count", K.F_FLT_STUCK_COUNT, int), ("flt", "faults", K.F_FLT_FAULTS, int),
    ("sh", "_k", K.F_SH_K, int), ("sh", "_t", K.F_SH_T, float), ("sh", "_raw", K.F_SH_RAW, float),
    ("sh", "_rl", K.F_SH_RL, float), ("sh", "_sat", K.F_SH_SAT, float), ("sh", "_lag", K.F_SH_LAG, float),
)
# the estimator's memories that start as None: (flag slot, the attribute that is None until the
# first sample, ((slot, attribute) held while the flag is 1, None otherwise))
_OPTIONAL = (
    (K.F_EST_HAVE_AX, "ax_prev", ((K.F_EST_AX_PREV, "ax_prev"), (K.F_EST_T_IMU_PREV, "t_imu_prev"))),
    (K.F_EST_HAVE_R, "t_r_prev", ((K.F_EST_R_PREV, "r_prev"), (K.F_EST_T_R_PREV, "t_r_prev"))),
    (K.F_EST_HAVE_T, "t_prev", ((K.F_EST_T_PREV, "t_prev"),)),
)
# each toothed wheel's state (the four wheels, then the engine), at slot + wheel index
_WHEEL = ((K.F_TW_ANGLE, "angle"), (K.F_TW_T, "t"), (K.F_TW_W, "w"), (K.F_TW_LAST, "last_edge"),
          (K.F_TW_PREV, "prev_edge"))


class NotCompiled(Exception):
    """Why an ECU runs on the Python path (the message says what the kernel does not run)."""


# the physical signals the kernel quantises, where CanLink puts them: (message, position)
_CAN_WHERE = {K.CAN_YAW_RATE: (IMU_RATE, 0), K.CAN_AY: (IMU_RATE, 1), K.CAN_AX: (IMU_AX, 0),
              K.CAN_STIFFNESS: (LSC_FEEDBACK, 0)}
# the counters and status fields CanLink writes, which the kernel carries as plain integers:
# (message, position, highest value CanLink writes)
_CAN_INTEGERS = ((IMU_RATE, 2, 15), (IMU_RATE, 3, 15), (IMU_AX, 1, 15), (IMU_AX, 2, 15),
                 (LSC_FEEDBACK, 1, 15), (LSC_FEEDBACK, 2, 15))


def _can_signals(codecs) -> np.ndarray:
    """(scale, offset, lo, hi) per kernel CAN signal, from the link's compiled codecs
    (:attr:`~dil_app.ecu.can_link.MessageCodec.limits`, as
    :func:`~dil_app.ecu.can_link.compile_codec` makes them: the raw limits are the signal's
    bits cut to its DBC minimum / maximum)."""
    out = np.zeros((4, 4))
    for k, (msg, pos) in _CAN_WHERE.items():
        out[k] = codecs[msg].limits[pos]
    return out


def _check_codecs(codecs) -> None:
    """NotCompiled unless the codecs carry the frames as the kernel models them: the four
    physical signals quantised by scale and offset, and the counters and status fields
    CanLink writes as integers (scale 1, offset 0, 0..15 within their raw range), as in
    vehicles/can/dil_awd.dbc."""
    for msg, pos, top in _CAN_INTEGERS:
        scale, offset, lo, hi = codecs[msg].limits[pos]
        if (scale, offset) != (1.0, 0.0) or lo > 0 or hi < top:
            name = codecs[msg].names[pos]
            raise NotCompiled(f"the CAN link's DBC carries {msg}.{name} otherwise than the kernel "
                              f"models it (an integer 0..{top})")


def _patched(*objs) -> str | None:
    """The first ``obj.method`` replaced on an instance (a wrapper, a test's stub), or None."""
    for o in objs:
        cls = type(o)
        for name in vars(o):
            if callable(getattr(cls, name, None)):
                return f"{cls.__name__}.{name} is replaced on the instance"
    return None


def _exact(obj, cls, what: str) -> None:
    if type(obj) is not cls:
        raise NotCompiled(f"the {what} is a {type(obj).__module__}.{type(obj).__qualname__}, "
                          f"not the built-in {cls.__name__}")


class EcuKernel:
    """The compiled tick's arrays for one ECU run, packed from the ECU's Python objects.

    Made by :func:`select` at the first tick after a reset (so that parts swapped in after
    ``reset()`` are the ones packed); raises :class:`NotCompiled` with the reason when a
    part is one the kernel does not run."""

    def __init__(self, ecu):
        s, est, flt, ctl, sh, link = ecu.sensors, ecu.estimator, ecu.faults, ecu.controller, ecu.shaping, ecu.link
        _exact(s, Sensors, "sensor set")
        _exact(est, Estimator, "estimator")
        _exact(flt, FaultMonitor, "fault monitor")
        _exact(sh, OutputShaping, "output shaping")
        _exact(sh.delay, TransportDelay, "transport delay")
        _exact(link, CanLink, "CAN link")
        kind = _CONTROLLERS.get(type(ctl))
        if kind is None:
            name = (getattr(ctl, "label", None) or getattr(ctl, "name", None)
                    or f"{type(ctl).__module__}:{type(ctl).__qualname__}")
            why = (" (its centroid is a BLAS dot product, whose summation order a kernel cannot reproduce"
                   " bit for bit)" if name == "fuzzy" else "")
            raise NotCompiled(f"the controller {name} is not one the kernel runs "
                              f"({', '.join(c.name for c in _CONTROLLERS)}){why}")
        slip = est.slip
        if type(slip) not in (OracleSlip, NetSlip):
            raise NotCompiled(f"the slip estimator {type(slip).__qualname__} is not net or oracle")
        if link.uses_bus:
            raise NotCompiled("the CAN frames go through a python-can bus")
        _check_codecs(link.codecs)
        why = _patched(s, *s.wheels, s.engine, s.gear_sensor, est, est.delay, slip, flt, ctl, sh, sh.delay, link)
        if why:
            raise NotCompiled(why)
        self.parts = (s, est, flt, ctl, sh, link, slip)
        self._dicts = tuple((vars(o), len(vars(o))) for o in self.parts)
        self.kind = kind
        self.terms = _TERMS[kind]
        self.P = est.P
        self.C, self.CI = self._pack(ecu, kind)
        self.cals = self._cals()
        self.S = np.zeros(K.F_SIZE)
        self.loaded = False

    # ---- the calibration
    def _pack(self, ecu, kind: int) -> tuple[np.ndarray, np.ndarray]:
        s, est, flt, ctl, sh = ecu.sensors, ecu.estimator, ecu.faults, ecu.controller, ecu.shaping
        p = s.p
        slip = est.slip
        net = slip.net if isinstance(slip, NetSlip) else None
        tail = net._flt if net is not None else np.zeros(0)
        C = np.zeros(K.K_SIZE + tail.size)
        C[K.K_SIZE:] = tail
        CI = net._ints.astype(np.int64) if net is not None else np.zeros(2, np.int64)
        q = p.imu
        C[K.K_IMU_PERIOD] = q.period
        C[K.K_IMU_RES:K.K_IMU_RES + 3] = (q.accel_resolution, q.accel_resolution, q.yaw_rate_resolution)
        C[K.K_IMU_RANGE:K.K_IMU_RANGE + 3] = (q.accel_range, q.accel_range, q.yaw_rate_range)
        C[K.K_IMU_NOISE:K.K_IMU_NOISE + 3] = (q.noise_ax, q.noise_ay, q.noise_yaw_rate)
        C[K.K_IMU_BIAS:K.K_IMU_BIAS + 3] = (q.bias_ax, q.bias_ay, q.bias_yaw_rate)
        for j, wh in enumerate([*s.wheels, s.engine]):
            C[K.K_TW_PITCH + j] = wh.p.pitch
            C[K.K_TW_TIMEOUT + j] = wh.p.timeout
            C[K.K_TW_RES + j] = wh.p.timer_resolution
            C[K.K_TW_DIV + j] = RPM if j == K.TW_ENGINE else 1.0  # x / 1.0 is x exactly
        C[K.K_GPS_PERIOD] = p.gps.period
        C[K.K_GPS_RES] = p.gps.resolution
        C[K.K_GPS_NOISE] = p.gps.noise
        C[K.K_ADC_LSB] = p.adc.lsb
        C[K.K_ADC_CODE_MAX] = (1 << p.adc.bits) - 1
        for j, name in enumerate(ANALOG_CHANNELS):
            ch = getattr(p, name)
            C[K.K_CH_VALUE_LO + j] = ch.value_lo
            C[K.K_CH_VALUE_HI + j] = ch.value_hi
            C[K.K_CH_VOLTS_LO + j] = ch.volts_lo
            C[K.K_CH_VOLTS_HI + j] = ch.volts_hi
            C[K.K_CH_VALID_LO + j] = ch.valid_lo
            C[K.K_CH_VALID_HI + j] = ch.valid_hi
            C[K.K_CH_NOISE + j] = ch.noise
            C[K.K_CH_SAT_LO + j], C[K.K_CH_SAT_HI + j] = sorted((ch.value_lo, ch.value_hi))
        C[K.K_PSI_PER_MPA] = PSI_PER_MPA
        C[K.K_RAD_TO_DEG] = 180.0 / math.pi  # math.degrees(x) is x * (180 / pi) (CPython's radToDeg)
        C[K.K_DEG_TO_RAD] = math.pi / 180.0  # math.radians(x) is x * (pi / 180)
        g = p.gear
        if len(g.volts) > K.GEAR_CAP:
            raise NotCompiled(f"the gear sensor has {len(g.volts)} bands (the kernel holds {K.GEAR_CAP})")
        C[K.K_GEAR_N] = len(g.volts)
        C[K.K_GEAR_VOLTS:K.K_GEAR_VOLTS + len(g.volts)] = g.volts
        C[K.K_GEAR_EDGES:K.K_GEAR_EDGES + len(g.volts) + 1] = g.edges
        C[K.K_GEAR_VALID_LO] = g.valid_lo
        C[K.K_GEAR_VALID_HI] = g.valid_hi
        C[K.K_GEAR_DRIFT] = g.drift
        C[K.K_GEAR_NOISE] = g.noise
        C[K.K_GEAR_TAU] = g.filter_tau
        C[K.K_GEAR_DEBOUNCE] = g.debounce_ticks
        C[K.K_GEAR_NEUTRAL_HOLD] = g.neutral_hold
        # estimators: the delay line as built (its delay and depth), the calibration's numbers
        dl = est.delay
        if dl.t.maxlen > K.DL_CAP:
            raise NotCompiled(f"the yaw reference's delay line holds {dl.t.maxlen} samples "
                              f"(the kernel holds {K.DL_CAP})")
        C[K.K_EST_YAW_DELAY] = dl.delay
        C[K.K_EST_DL_DEPTH] = dl.t.maxlen
        C[K.K_EST_AY_DEADBAND] = est.cal.ay_deadband
        C[K.K_EST_YAW_ACC_TAU] = est.cal.yaw_acc_tau
        C[K.K_EST_YAW_ERROR_SIGN] = est.cal.yaw_error_sign
        C[K.K_EST_SLIP] = K.SLIP_NET if net is not None else K.SLIP_ORACLE
        if net is not None:
            if net._buf.size > K.NET_BUF_CAP:
                raise NotCompiled(f"the slip network is wider than the kernel's scratch ({K.NET_BUF_CAP // 2})")
            C[K.K_NET_BUF_N] = net._buf.size
        # CAN: g and deg/s on the bus (can_link.G, RAD2DEG), the DBC's signals
        from dil_app.ecu.can_link import RAD2DEG, G

        C[K.K_CAN_G] = G
        C[K.K_CAN_RAD2DEG] = RAD2DEG
        sigs = _can_signals(ecu.link.codecs)
        C[K.K_CAN_SCALE:K.K_CAN_SCALE + 4] = sigs[:, 0]
        C[K.K_CAN_OFFSET:K.K_CAN_OFFSET + 4] = sigs[:, 1]
        C[K.K_CAN_LO:K.K_CAN_LO + 4] = sigs[:, 2]
        C[K.K_CAN_HI:K.K_CAN_HI + 4] = sigs[:, 3]
        # fault monitor: as FaultMonitor holds it (timeouts with their 1 us slack, stuck ticks rounded)
        fp = flt.params
        C[K.K_FLT_IMU_TIMEOUT] = flt._imu_timeout
        C[K.K_FLT_CPL_TIMEOUT] = flt._coupling_timeout
        C[K.K_FLT_RECOVER] = fp.recover_ticks
        C[K.K_FLT_DEBOUNCE] = fp.analog_debounce
        C[K.K_FLT_ACC_MAX] = fp.imu_accel_max
        C[K.K_FLT_YAW_MAX] = fp.imu_yaw_rate_max
        C[K.K_FLT_IMU_MASK] = fp.imu_status_mask
        C[K.K_FLT_CPL_MASK] = fp.coupling_status_mask
        C[K.K_FLT_STUCK_TICKS] = flt._stuck_ticks
        C[K.K_FLT_STUCK_SPEED] = fp.stuck_min_speed
        C[K.K_FLT_STUCK_TOL_YAW] = fp.stuck_tolerance_yaw_rate
        C[K.K_FLT_STUCK_TOL_ACC] = fp.stuck_tolerance_accel
        C[K.K_FLT_PASSIVE] = fp.passive_command
        C[K.K_FLT_CPL_SAFE] = fp.coupling_safe_command
        names = [b[0] for b in flt._bands]
        if len(set(names)) != len(names):
            raise NotCompiled("the fault monitor has two analog bands for one channel")
        for name, lo, hi in flt._bands:
            if name in CHANNELS:  # a band for no channel never sees a voltage (FaultMonitor.update)
                j = CHANNELS.index(name)
                C[K.K_FLT_HAS_BAND + j] = 1.0
                C[K.K_FLT_BAND_LO + j] = lo
                C[K.K_FLT_BAND_HI + j] = hi
        # controller: its own calibration
        cal = ctl.cal
        C[K.K_CTL_KIND] = kind
        C[K.K_CTL_YTC_GAIN] = cal.ytc.gain
        C[K.K_CTL_YDC_GAIN] = cal.ydc.gain
        C[K.K_CTL_YDC_ABS] = 1.0 if cal.ydc.mode == "abs" else 0.0
        C[K.K_CTL_SVC_GAIN] = cal.svc.gain
        C[K.K_CTL_LOCKED] = cal.locked.stiffness
        if kind == K.CTL_LEGACY_MAP:
            ax_bp, ay_bp, z = ctl._ax, ctl._ay, ctl._z
            if max(ax_bp.size, ay_bp.size) > K.MAP_CAP:
                raise NotCompiled(f"the legacy map is larger than {K.MAP_CAP} x {K.MAP_CAP}")
            C[K.K_MAP_NX] = ax_bp.size
            C[K.K_MAP_NY] = ay_bp.size
            C[K.K_MAP_AX:K.K_MAP_AX + ax_bp.size] = ax_bp
            C[K.K_MAP_AY:K.K_MAP_AY + ay_bp.size] = ay_bp
            C[K.K_MAP_Z:K.K_MAP_Z + z.size] = z.ravel()  # row i (|ay|), column j (|ax|)
            C[K.K_MAP_FULL_THROTTLE] = cal.legacy_map.full_throttle
            C[K.K_MAP_LOCKED] = cal.legacy_map.locked_stiffness
        # output shaping and the delay as built
        c = sh.cal
        d = sh.delay
        if d._keep > K.TD_CAP:
            raise NotCompiled(f"the transport delay keeps {d._keep} ticks (the kernel holds {K.TD_CAP})")
        C[K.K_SH_RISE] = c.rise_limit
        C[K.K_SH_FALL] = c.fall_limit
        C[K.K_SH_MIN] = c.min_stiffness
        C[K.K_SH_MAX] = c.max_stiffness
        C[K.K_SH_WEIGHT] = c.input_weight
        C[K.K_SH_DELAY] = d.delay
        C[K.K_SH_KEEP] = d._keep
        C[K.K_SH_INITIAL] = d.initial
        return C, CI

    def _cals(self) -> tuple:
        """The calibration objects packed: one assigned anew (the live menu's gains) is repacked."""
        s, est, flt, ctl, sh, _, _ = self.parts
        return (s.p, est.cal, flt.params, ctl.cal, sh.cal)

    def repack(self, ecu) -> None:
        """Pack the calibration again (a part's ``cal`` was replaced, as ``ControllerMenu.set_gain`` does)."""
        self.C, self.CI = self._pack(ecu, self.kind)
        self.cals = self._cals()

    # ---- is the compiled path still right for this ECU?
    def fits(self, ecu) -> bool:
        """True while the ECU has the parts packed, untouched: no frame dropped or frozen, no line
        severed, no method replaced on an instance (an attribute added shows as a longer __dict__)."""
        s, est, flt, ctl, sh, link, slip = self.parts
        if not (ecu.compiled and ecu.sensors is s and ecu.estimator is est and ecu.faults is flt
                and ecu.controller is ctl and ecu.shaping is sh and ecu.link is link and est.slip is slip
                and link._plain and not s.severed):
            return False
        for d, n in self._dicts:
            if len(d) != n:
                return False
        return True

    # ---- state: Python objects <-> arrays
    def _objects(self) -> dict:
        """The parts the plain slots (_SCALARS) belong to, by their short names."""
        s, est, flt, _, sh, link, _ = self.parts
        return {"s": s, "gs": s.gear_sensor, "link": link, "est": est, "flt": flt, "sh": sh}

    def load(self, ecu) -> None:
        """The arrays from the Python objects' state (the compiled path takes over)."""
        s, est, flt, ctl, sh, link, _ = self.parts
        S = self.S
        S[:] = 0.0
        objs = self._objects()
        for part, attr, slot, _ in _SCALARS:
            S[slot] = getattr(objs[part], attr)
        for have, key, slots in _OPTIONAL:
            if getattr(est, key) is not None:
                S[have] = 1.0
                for slot, attr in slots:
                    S[slot] = getattr(est, attr)
        for j, wh in enumerate([*s.wheels, s.engine]):
            for slot, attr in _WHEEL:
                S[slot + j] = getattr(wh, attr)
        if s.imu_frame is not None:
            S[K.F_IMU_HAVE] = 1.0
            S[K.F_IMU_T] = s.imu_frame[0]
            S[K.F_IMU_VAL:K.F_IMU_VAL + 3] = s.imu_frame[1:]
        gs = s.gear_sensor
        S[K.F_GS_CANDIDATE] = -1 if gs.candidate is None else gs.candidate
        # CAN link (plain: every mailbox is read in the tick it was written)
        if any(m is not None for m in link._mb):
            raise RuntimeError("the CAN link has an unread frame; the compiled path takes over between ticks")
        S[K.F_CAN_LAST_CNT:K.F_CAN_LAST_CNT + 4] = link._last_cnt
        # the estimator's yaw-reference delay line
        n = len(est.delay.t)
        S[K.F_DL_N] = n
        S[K.F_DL_T:K.F_DL_T + n] = est.delay.t
        S[K.F_DL_X:K.F_DL_X + n] = est.delay.x
        # fault monitor
        for i, bit in enumerate(_FAULT_BITS):
            S[K.F_FLT_ACTIVE + i] = 1.0 if flt._latch[bit].active else 0.0
            S[K.F_FLT_GOOD + i] = flt._latch[bit].good
            S[K.F_FLT_FIRST_SEEN + i] = flt.first_seen.get(FAULT_NAMES[bit], math.nan)
        for j, name in enumerate(CHANNELS):
            S[K.F_FLT_COUNT + j] = flt._analog_bad_ticks.get(name, 0)
        if flt._stuck_ref is not None:
            S[K.F_FLT_HAVE_REF] = 1.0
            S[K.F_FLT_REF:K.F_FLT_REF + 3] = flt._stuck_ref
        S[K.F_FLT_ANALOG_BAD] = sum(1 << CHANNELS.index(c) for c in flt.analog_bad if c in CHANNELS)
        # controller terms
        sig = ctl._sig
        for i, key in enumerate(self.terms):
            S[K.F_CTL_TERM + i] = sig.get(key, 0.0)
        # output shaping's transport delay
        S[K.F_SH_DROPPED] = 1.0 if sh.delay._dropped else 0.0
        q = sh.delay._q
        S[K.F_TD_N] = len(q)
        for i, (valid_from, value) in enumerate(q):
            S[K.F_TD_VALID + i] = valid_from
            S[K.F_TD_VALUE + i] = value
        self.refill()
        self.loaded = True

    def refill(self) -> None:
        """Pre-draw the next NOISE_CAP normals; the Generator stays at the first unused one."""
        S = self.S
        rng = self.parts[0].rng
        pos = int(S[K.F_NOISE_POS])
        if pos:
            rng.standard_normal(pos)  # the values the kernel used: the Generator moves past them
        state = rng.bit_generator.state
        S[K.F_NOISE:K.F_NOISE + K.NOISE_CAP] = rng.standard_normal(K.NOISE_CAP)
        rng.bit_generator.state = state
        S[K.F_NOISE_POS] = 0.0
        S[K.F_NOISE_N] = K.NOISE_CAP

    def store(self, ecu) -> None:
        """Write the arrays into the Python objects (the Python path takes over, or a look at them);
        the kernel stays loaded, its noise drawn afresh from where the Generator now is."""
        s, est, flt, ctl, sh, link, _ = self.parts
        S = self.S
        objs = self._objects()
        for part, attr, slot, typ in _SCALARS:
            setattr(objs[part], attr, typ(S[slot]))
        for have, _, slots in _OPTIONAL:
            held = S[have] != 0.0
            for slot, attr in slots:
                setattr(est, attr, float(S[slot]) if held else None)
        for j, wh in enumerate([*s.wheels, s.engine]):
            for slot, attr in _WHEEL:
                setattr(wh, attr, float(S[slot + j]))
        s.imu_frame = (float(S[K.F_IMU_T]), *(float(x) for x in S[K.F_IMU_VAL:K.F_IMU_VAL + 3])) \
            if S[K.F_IMU_HAVE] else None
        gs = s.gear_sensor
        gs.candidate = None if S[K.F_GS_CANDIDATE] < 0 else int(S[K.F_GS_CANDIDATE])
        link._last_cnt = [int(x) for x in S[K.F_CAN_LAST_CNT:K.F_CAN_LAST_CNT + 4]]
        depth = int(self.C[K.K_EST_DL_DEPTH])
        start, n = int(S[K.F_DL_START]), int(S[K.F_DL_N])
        idx = [(start + i) % depth for i in range(n)]
        est.delay.t.clear()
        est.delay.t.extend(float(S[K.F_DL_T + i]) for i in idx)
        est.delay.x.clear()
        est.delay.x.extend(float(S[K.F_DL_X + i]) for i in idx)
        for i, bit in enumerate(_FAULT_BITS):
            latch = flt._latch[bit]
            latch.active = bool(S[K.F_FLT_ACTIVE + i])
            latch.good = int(S[K.F_FLT_GOOD + i])
        flt.first_seen = {FAULT_NAMES[bit]: float(S[K.F_FLT_FIRST_SEEN + i])
                          for i, bit in sorted(enumerate(_FAULT_BITS), key=lambda ib: S[K.F_FLT_FIRST_SEEN + ib[0]])
                          if not math.isnan(S[K.F_FLT_FIRST_SEEN + i])}
        band_names = [b[0] for b in flt._bands]
        counts = {name: 0 for name in band_names}
        for j, name in enumerate(CHANNELS):
            c = int(S[K.F_FLT_COUNT + j])
            if name in counts or c:
                counts[name] = c
        flt._analog_bad_ticks = counts
        flt._stuck_ref = tuple(float(x) for x in S[K.F_FLT_REF:K.F_FLT_REF + 3]) if S[K.F_FLT_HAVE_REF] else None
        bad = int(S[K.F_FLT_ANALOG_BAD])
        order = [n for n in band_names if n in CHANNELS] + [n for n in CHANNELS if n not in band_names]
        flt.analog_bad = tuple(n for n in order if bad & (1 << CHANNELS.index(n)))
        ctl._sig = {key: float(S[K.F_CTL_TERM + i]) for i, key in enumerate(self.terms)}
        sh.delay._dropped = bool(S[K.F_SH_DROPPED])
        keep = int(self.C[K.K_SH_KEEP])
        start, n = int(S[K.F_TD_START]), int(S[K.F_TD_N])
        q = sh.delay._q
        q.clear()
        q.extend((float(S[K.F_TD_VALID + (start + i) % keep]), float(S[K.F_TD_VALUE + (start + i) % keep]))
                 for i in range(n))
        self.refill()  # moves the Generator past the noise used, draws the next chunk from there

    # ---- one tick
    def tick(self, t: float, block: np.ndarray, sig: np.ndarray) -> None:
        """Run one compiled ECU tick at ``t`` [s] on the model output rows ``block``, writing ``sig``.

        Args:
            t: Time of the tick [s].
            block: The model's output rows of the tick just run (one row may be given as a 1-D array).
            sig: The ECU's signal array, filled in :data:`~dil_app.ecu.ecu.SIGNALS` order.

        Raises:
            ValueError: The raw command is not finite, or ``t`` is earlier than the last tick.
        """
        S = self.S
        if S[K.F_NOISE_POS] > S[K.F_NOISE_N] - K.MAX_DRAWS:
            self.refill()
        if block.ndim == 1:
            block = block[None, :]
        if block.dtype is not _F64 and block.dtype != _F64:  # (numba compiles a strided block's own)
            block = np.asarray(block, np.float64)
        err = ecu_tick(float(t), block, self.P, self.C, self.CI, S, sig)
        if err:
            if err == K.ERR_NOT_FINITE:
                raise ValueError(f"output shaping: raw command is not finite ({float(S[K.F_ERR_VALUE])}) "
                                 f"at t = {float(t):.3f} s")
            raise ValueError(f"transport delay: tick at t = {float(t)} s is earlier than the last one")

    def profile(self, times) -> np.ndarray:
        """Return the delayed command [MBengt] at each model time of ``times`` (``Ecu.command_profile``)."""
        if type(times) is not np.ndarray or times.dtype is not _F64:
            times = np.asarray(times, np.float64)
        return command_profile(self.S, self.C, times, np.empty(times.shape[0]))


def _kernel_of(ecu) -> EcuKernel | None:
    """The kernel ``ecu`` has, built at the first call after a reset (no state moved); None
    when it cannot have one (the reason in ``ecu._kernel_why``)."""
    if ecu._kernel is None:
        try:
            ecu._kernel = EcuKernel(ecu)
            ecu._kernel_why = None
        except NotCompiled as e:
            ecu._kernel = False
            ecu._kernel_why = str(e)
    return ecu._kernel or None


def select(ecu) -> EcuKernel | None:
    """The kernel for this tick of ``ecu``, or None for the Python path; hands the state over
    (load or store) when the path changes, repacks a calibration assigned anew."""
    k = ecu._kernel or _kernel_of(ecu)
    if k is None:
        return None
    if k.fits(ecu):
        if not k.loaded:
            k.load(ecu)
        s, est, flt, ctl, sh, _, _ = k.parts
        p, ec, fp, cc, sc = k.cals
        if s.p is not p or est.cal is not ec or flt.params is not fp or ctl.cal is not cc or sh.cal is not sc:
            k.repack(ecu)
        return k
    if k.loaded:
        k.store(ecu)
        k.loaded = False
    return None


def why_python(ecu) -> str | None:
    """Why ``ecu`` ticks on the Python path now (None: it runs compiled)."""
    k = _kernel_of(ecu)
    if k is not None and k.fits(ecu):
        return None
    if not ecu.compiled:
        return "the compiled path is switched off (Ecu(..., compiled=False))"
    if k is None:
        return ecu._kernel_why
    s, _, _, _, _, link, _ = k.parts
    if not link._plain:
        return "CAN frames are dropped or frozen (CanLink.drop / freeze)"
    if s.severed:
        return f"a sensor line is severed ({', '.join(sorted(s.severed))})"
    return "a part was replaced or a method patched on an instance after the ECU was built"
