"""What the ECU's inputs see of the car: pure sensor models, one :class:`Sensors` per run (3.2, 3.3).

Called once per 10 ms ECU tick with the model's output rows of that tick (an
``(n, O_SIZE)`` block, oldest first; one row also works) and returns the
:class:`~dil_app.ecu.contract.Readings` the hardware would hold:

* IMU (Bosch 0247800622, 3.2.5): ax, ay, yaw rate of the latest row, one frame
  every ``imu.period``, with bias, Gaussian noise, saturation and the CAN
  resolution (``round(x / res) * res``). :meth:`Sensors.imu` gives one sample on
  its own for the CAN encoder; :meth:`Sensors.read` fills the Readings' IMU
  fields straight from it (imu_age = time since that frame).
* Wheel speeds (3.3.1) and engine speed (3.3.2): the toothed wheel's angle is
  integrated (trapezoid) from O_OMEGA / O_ENGINE_RPM over the rows; every tooth
  edge is time-stamped (interpolated inside the 1 ms step, floored to the TPU
  timer tick) and the reading is ``2 pi / teeth / (t_last_edge - t_prev_edge)``.
  It changes only when an edge passes, and reads 0 before two edges, when no
  edge came for ``timeout`` or when the last period was longer than that (the
  period timer overflowed): below ``pitch / timeout`` it always reads 0. Hall and VR pickups do not see direction: the
  readings are speed magnitudes. Each wheel starts at a random tooth phase.
* GPS ground speed (3.6.1): O_SPEED with noise and resolution, a fix at
  ``phase + k * period``; ``gps_new`` on the tick a fix arrives.
* Analog channels (3.2): physical value -> volts (linear calibration) + noise ->
  10-bit ADC (``code = round(V / LSB)``, 0..1023, LSB = 5 V / 1024) -> volts ->
  value, saturated to the calibrated range. A conversion outside the channel's
  valid band is listed in ``Readings.adc_fault``. :meth:`Sensors.cut` severs a
  line: it then reads its bias rail (``cut_bias``: ground 0 V or reference 5 V).
* Gear position (3.2.4): nominal band voltage of the drum position + drift +
  noise -> ADC -> first-order low-pass -> band decode -> debounce (a new band
  must be seen ``debounce_ticks`` ticks in a row). Out-of-band readings (cut
  line: 5 V) hold the last gear. Because the vehicle model shows neutral for the
  whole flat shift, the drum position keeps the old gear while O_GEAR reads 0
  for less than ``neutral_hold``.

Nothing here reads the wall clock or a file (the calibration, :class:`SensorParams`, is
read from ``vehicles/ecu/sensors.yaml`` by :mod:`dil_app.config.ecu_calibration`); all
randomness comes from one seeded ``numpy.random.Generator``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from dil_app.ecu.contract import Readings
from dil_app.errors import ConfigError
from dil_app.schema import quantity
from dil_app.vehicle import layout as L

PSI_PER_MPA = 1.0e6 / 6894.757293168  # [psi/MPa]
RPM = 60.0 / (2.0 * math.pi)
ANALOG_CHANNELS = ("steering", "brake_front", "brake_rear", "throttle")
CHANNELS = (*ANALOG_CHANNELS, "gear")
_EPS_T = 1e-9  # [s] tolerance on schedule times
PERIOD_MIN = 1.0e-4  # [s] fastest sensor or ECU period accepted: 10 kHz, ten model steps a period at most
PERIOD_MAX = 10.0  # [s] slowest: a 0.1 Hz sensor is no sensor for a car
VOLTS_MAX = 50.0  # [V] sensor and ADC voltages: 5 V shipped, 12-24 V vehicle rails


# ------------------------------------------------------------------------ calibration data

@dataclass(frozen=True)
class ImuParams:
    """IMU: frame period [s], resolutions and ranges [m/s^2, rad/s], noise and bias of ax, ay, yaw rate."""

    # plausible ranges: the shipped IMU (10 ms, +-40.9 m/s^2, +-2.86 rad/s) and any automotive
    # one (1-1000 Hz, up to +-100 g and +-100 rad/s); beyond them a file is nonsense
    period: float = quantity("s", gt=0.0, ge=PERIOD_MIN, le=PERIOD_MAX)
    accel_resolution: float = quantity("m/s^2", gt=0.0, le=10.0)
    yaw_rate_resolution: float = quantity("rad/s", gt=0.0, le=1.0)
    accel_range: float = quantity("m/s^2", gt=0.0, le=1000.0)
    yaw_rate_range: float = quantity("rad/s", gt=0.0, le=100.0)
    noise_ax: float = quantity("m/s^2", ge=0.0, le=100.0, default=0.0)
    noise_ay: float = quantity("m/s^2", ge=0.0, le=100.0, default=0.0)
    noise_yaw_rate: float = quantity("rad/s", ge=0.0, le=10.0, default=0.0)
    bias_ax: float = quantity("m/s^2", ge=-100.0, le=100.0, default=0.0)
    bias_ay: float = quantity("m/s^2", ge=-100.0, le=100.0, default=0.0)
    bias_yaw_rate: float = quantity("rad/s", ge=-10.0, le=10.0, default=0.0)


@dataclass(frozen=True)
class ToothWheelParams:
    """Toothed-wheel speed sensor: teeth per turn, edge timeout [s] and timer resolution [s]."""

    teeth: int = quantity("-", ge=1, le=1000, doc="32 on the wheels, 8 on the engine; ABS rings ~48")
    timeout: float = quantity("s", gt=0.0, le=10.0)
    timer_resolution: float = quantity("s", ge=0.0, le=0.1, default=0.0, doc="1 us shipped")

    @property
    def pitch(self) -> float:
        """[rad] angle between two edges."""
        return 2.0 * math.pi / self.teeth

    @property
    def min_speed(self) -> float:
        """[rad/s] below this no edge comes within the timeout: the reading is 0."""
        return self.pitch / self.timeout


@dataclass(frozen=True)
class GpsParams:
    """GPS speed: fix period and phase [s], resolution and noise [m/s]."""

    period: float = quantity("s", gt=0.0, ge=PERIOD_MIN, le=PERIOD_MAX, doc="5 Hz shipped; receivers 1-100 Hz")
    phase: float = quantity("s", ge=0.0, le=PERIOD_MAX, default=0.0)
    resolution: float = quantity("m/s", ge=0.0, le=10.0, default=0.0)
    noise: float = quantity("m/s", ge=0.0, le=10.0, default=0.0)


@dataclass(frozen=True)
class AdcParams:
    """ADC: resolution ``bits`` and reference voltage [V]."""

    bits: int = quantity("-", ge=1, le=24)
    reference: float = quantity("V", gt=0.0, le=VOLTS_MAX, doc="5 V shipped")

    @property
    def lsb(self) -> float:
        """[V] one ADC step: reference / 2^bits (5 V / 1024)."""
        return self.reference / (1 << self.bits)

    def convert(self, volts: float) -> float:
        """Quantised voltage the ADC reports for an input of ``volts``."""
        code = min(max(round(volts / self.lsb), 0), (1 << self.bits) - 1)
        return code * self.lsb


_RAILS = ("ground", "reference")


@dataclass(frozen=True)
class AnalogChannel:
    """Linear channel: ``value_lo..value_hi`` [unit] <-> ``volts_lo..volts_hi`` [V]."""

    # the physical value at each end (deg, psi, %): +-1e6 of any unit is no sensor's span
    value_lo: float = quantity("channel unit", ge=-1.0e6, le=1.0e6)
    value_hi: float = quantity("channel unit", ge=-1.0e6, le=1.0e6)
    volts_lo: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    volts_hi: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    valid_lo: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    valid_hi: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    cut_bias: str = field(default="ground")
    unit: str = field(default="")
    noise: float = quantity("V", ge=0.0, le=VOLTS_MAX, default=0.0)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on an unknown ``cut_bias`` rail, a zero span, or valid_hi < valid_lo.

        Args:
            file: Sensor file named in the error.
            path: Dotted path of this channel in the file.
        """
        if self.cut_bias not in _RAILS:
            raise ConfigError(file, f"{path}.cut_bias", f"must be one of {', '.join(_RAILS)}, got {self.cut_bias!r}")
        if self.volts_hi == self.volts_lo:
            raise ConfigError(file, f"{path}.volts_hi", "must differ from volts_lo")
        if self.value_hi == self.value_lo:
            raise ConfigError(file, f"{path}.value_hi", "must differ from value_lo")
        if not self.valid_lo <= self.valid_hi:
            raise ConfigError(file, f"{path}.valid_hi", "must be >= valid_lo")

    def to_volts(self, value: float) -> float:
        """[V] sensor output for a physical value (no noise)."""
        return self.volts_lo + (value - self.value_lo) * (self.volts_hi - self.volts_lo) / (self.value_hi - self.value_lo)

    def from_volts(self, volts: float) -> float:
        """Physical value for a converted voltage, saturated to the calibrated range."""
        v = self.value_lo + (volts - self.volts_lo) * (self.value_hi - self.value_lo) / (self.volts_hi - self.volts_lo)
        lo, hi = sorted((self.value_lo, self.value_hi))
        return min(max(v, lo), hi)


@dataclass(frozen=True)
class GearParams:
    """Gear-position sensor: nominal voltage per gear (N, 1st, ...) [V], valid band [V], filtering, noise."""

    volts: tuple[float, ...] = quantity("V", ge=0.0, le=VOLTS_MAX)  # nominal N, 1st, 2nd, ...
    valid_lo: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    valid_hi: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX)
    filter_tau: float = quantity("s", ge=0.0, le=10.0, doc="10 ms shipped")
    debounce_ticks: int = quantity("-", ge=1, le=1000)
    neutral_hold: float = quantity("s", ge=0.0, le=10.0, default=0.0)
    noise: float = quantity("V", ge=0.0, le=VOLTS_MAX, default=0.0)
    drift: float = quantity("V", ge=-VOLTS_MAX, le=VOLTS_MAX, default=0.0)
    cut_bias: str = field(default="reference")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on bad band voltages, a valid band not enclosing them, or a bad rail.

        Args:
            file: Sensor file named in the error.
            path: Dotted path of this section in the file.
        """
        if len(self.volts) < 2:
            raise ConfigError(file, f"{path}.volts", "needs neutral and at least one gear")
        if any(b <= a for a, b in zip(self.volts, self.volts[1:])):
            raise ConfigError(file, f"{path}.volts", "band voltages must increase strictly (N, 1st, 2nd, ...)")
        if not self.valid_lo < self.volts[0] or not self.volts[-1] < self.valid_hi:
            raise ConfigError(file, f"{path}.valid_hi", "valid_lo .. valid_hi must enclose all band voltages")
        if self.cut_bias not in _RAILS:
            raise ConfigError(file, f"{path}.cut_bias", f"must be one of {', '.join(_RAILS)}, got {self.cut_bias!r}")

    @property
    def edges(self) -> np.ndarray:
        """[V] band limits: valid_lo, midpoints between neighbours, valid_hi."""
        v = np.asarray(self.volts)
        return np.concatenate(([self.valid_lo], (v[1:] + v[:-1]) / 2.0, [self.valid_hi]))

    def band(self, volts: float) -> int | None:
        """Gear (0 = N) whose band holds ``volts``; None outside valid_lo..valid_hi."""
        if not self.valid_lo <= volts <= self.valid_hi:
            return None
        return int(min(np.searchsorted(self.edges, volts, side="right") - 1, len(self.volts) - 1))


@dataclass(frozen=True)
class SensorParams:
    """Every sensor model's parameters: ``vehicles/ecu/sensors.yaml`` less its ``estimators:``."""

    imu: ImuParams
    wheel_speed: ToothWheelParams
    engine_speed: ToothWheelParams
    gps: GpsParams
    adc: AdcParams
    steering: AnalogChannel
    brake_front: AnalogChannel
    brake_rear: AnalogChannel
    throttle: AnalogChannel
    gear: GearParams


@dataclass(frozen=True)
class EstimatorCalibration:
    """Estimator settings (3.6), the ``estimators:`` section of the sensor file."""

    yaw_delay: float = quantity("s", ge=0.0, le=1.0, default=0.048, doc="3.6: 48 ms")
    ay_deadband: float = quantity("m/s^2", ge=0.0, le=50.0, default=0.3)
    yaw_acc_tau: float = quantity("s", ge=0.0, le=10.0, default=0.02)
    slip_estimator: str = field(default="oracle")
    # the reading of fig. 3.9's yaw error: "target - measured" (r_ref - r, the figure's order;
    # positive when the car yaws less than the neutral-steer reference) or "measured - target"
    yaw_error: str = quantity("", default="target - measured", doc="target - measured | measured - target")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``yaw_error`` is one of :data:`YAW_ERROR_READINGS`.

        Args:
            file: Sensor file named in the error.
            path: Dotted path of this section in the file.
        """
        if self.yaw_error not in YAW_ERROR_READINGS:
            raise ConfigError(file, f"{path}.yaw_error" if path else "yaw_error",
                              f"must be one of {', '.join(map(repr, YAW_ERROR_READINGS))}, got {self.yaw_error!r}")

    @property
    def yaw_error_sign(self) -> float:
        """+1: e = (r_ref - r) sgn(ay); -1: e = (r - r_ref) sgn(ay)."""
        return 1.0 if self.yaw_error == YAW_ERROR_READINGS[0] else -1.0


YAW_ERROR_READINGS = ("target - measured", "measured - target")


# ------------------------------------------------------------------------ sensor models

@njit(cache=True)
def _feed_edges(angle, t0, w0, prev_edge, last_edge, t, w, pitch, res):
    """Integrate a toothed wheel over rows (trapezoid in speed) and time-stamp its tooth edges.

    Within a row interval the angle is taken linear in time, so an edge at tooth k falls
    at ``t_a + (k - angle_a) / d_angle * (t_b - t_a)``; only the last two edges are kept
    (the period timer needs no more), floored to the timer's resolution ``res``.
    """
    for i in range(t.size):
        t1 = t[i]
        w1 = abs(w[i])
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
    return angle, t0, w0, prev_edge, last_edge


class ToothedWheel:
    """Period measurement of one toothed wheel by the TPU (3.3.1, 3.3.2)."""

    def __init__(self, params: ToothWheelParams, phase: float = 0.0):
        self.p = params
        self.angle = phase  # [teeth] accumulated wheel angle in tooth pitches
        self.t = math.nan  # [s] time of the last row integrated
        self.w = 0.0  # [rad/s] speed at that row
        self.last_edge = math.nan
        self.prev_edge = math.nan

    def feed(self, t: np.ndarray, w: np.ndarray) -> None:
        """Integrate rows at times ``t`` [s] with speeds ``w`` [rad/s]; time-stamp the edges."""
        w = np.asarray(w, float)
        t = np.asarray(t, float)
        if math.isnan(self.t):
            self.t, self.w = float(t[0]), abs(float(w[0]))
            t, w = t[1:], w[1:]
            if t.size == 0:
                return
        self.angle, self.t, self.w, self.prev_edge, self.last_edge = _feed_edges(
            self.angle, self.t, self.w, self.prev_edge, self.last_edge, t, w, self.p.pitch,
            self.p.timer_resolution)

    def speed(self, now: float) -> float:
        """[rad/s] reading at time ``now``: pitch / last period, 0 on timeout or before two edges."""
        if math.isnan(self.prev_edge) or now - self.last_edge > self.p.timeout + _EPS_T:
            return 0.0
        period = self.last_edge - self.prev_edge
        if not 0.0 < period <= self.p.timeout + _EPS_T:  # the period timer overflowed: too slow
            return 0.0
        return self.p.pitch / period


class GearSensor:
    """Gear-position voltage -> filtered, debounced gear (3.2.4)."""

    def __init__(self, params: GearParams, adc: AdcParams):
        self.p = params
        self.adc = adc
        self.filtered = math.nan  # [V]
        self.gear = 0
        self.candidate: int | None = None
        self.count = 0
        self.last_t = math.nan

    def update(self, t: float, volts: float) -> int:
        """Feed one converted voltage sampled at ``t``; returns the debounced gear."""
        if math.isnan(self.filtered):
            self.filtered = volts
            b = self.p.band(volts)
            self.gear = b if b is not None else 0
        else:
            dt = t - self.last_t
            tau = self.p.filter_tau
            a = dt / (tau + dt) if tau > 0.0 else 1.0
            self.filtered += a * (volts - self.filtered)
            b = self.p.band(self.filtered)
            if b is None or b == self.gear:
                self.candidate, self.count = None, 0
            elif b == self.candidate:
                self.count += 1
            else:
                self.candidate, self.count = b, 1
            if self.candidate is not None and self.count >= self.p.debounce_ticks:
                self.gear, self.candidate, self.count = self.candidate, None, 0
        self.last_t = t
        return self.gear


def adc_readings(params: SensorParams, volts: dict[str, float], gear: GearSensor, t: float) -> dict:
    """The :class:`~dil_app.ecu.contract.Readings` fields of the ADC channels' converted volts.

    The one decoding of the ADC channels, the in-process sensors' (:meth:`Sensors.read`) and
    the external ECU's (:meth:`dil_app.ecu.hil.EcuNode.readings`, from the ``HIL_Adc`` codes):
    each analog channel's physical value (saturated to its calibrated range), the gear from
    ``gear`` (fed ``volts["gear"]`` sampled at ``t`` [s]: filtered and debounced), and the
    channels outside their valid band, in :data:`CHANNELS` order.

    Args:
        params: The sensor calibration.
        volts: Converted voltage [V] of each of :data:`CHANNELS` (kept as ``adc_volts``).
        gear: The run's gear sensor (its state moves on).
        t: ECU time [s] of the sample.

    Returns:
        ``steer_angle``, ``brake_pressure_front``, ``brake_pressure_rear``, ``throttle``,
        ``gear``, ``adc_volts`` and ``adc_fault``, as keyword arguments of ``Readings``.
    """
    vals: dict[str, float] = {}
    faults: list[str] = []
    for name in ANALOG_CHANNELS:
        ch: AnalogChannel = getattr(params, name)
        vals[name] = ch.from_volts(volts[name])
        if not ch.valid_lo <= volts[name] <= ch.valid_hi:
            faults.append(name)
    if params.gear.band(volts["gear"]) is None:
        faults.append("gear")
    return dict(
        steer_angle=math.radians(vals["steering"]),
        brake_pressure_front=vals["brake_front"] / PSI_PER_MPA,
        brake_pressure_rear=vals["brake_rear"] / PSI_PER_MPA,
        throttle=min(max(vals["throttle"] / 100.0, 0.0), 1.0),
        gear=gear.update(t, volts["gear"]),
        adc_volts=volts,
        adc_fault=tuple(faults),
    )


class Sensors:
    """All of the car's sensors as the ECU sees them, for one run.

    ``read(t, block)`` once per ECU tick with the model rows since the last call.
    """

    def __init__(self, params: SensorParams, seed: int = 0):
        """Power the sensors up for a run.

        Args:
            params: The sensor calibration (``vehicles/ecu/sensors.yaml``, read by
                :func:`dil_app.config.ecu_calibration.load_sensor_params`).
            seed: Seed of the noise and of the toothed wheels' starting phases.
        """
        self.p = params
        self.rng = np.random.default_rng(seed)
        phases = self.rng.random(5)
        self.wheels = [ToothedWheel(self.p.wheel_speed, phases[i]) for i in range(4)]
        self.engine = ToothedWheel(self.p.engine_speed, phases[4])
        self.gear_sensor = GearSensor(self.p.gear, self.p.adc)
        self.severed: set[str] = set()
        self.next_imu = 0.0
        self.imu_frame: tuple[float, float, float, float] | None = None  # (t, ax, ay, r)
        self.next_gps = self.p.gps.phase
        self.gps_speed = 0.0
        self.drum = 0  # gear the drum (sensor) is at
        self.neutral_since = math.nan  # [s] when the model's gear went to 0

    # ---- faults
    def cut(self, channel: str) -> None:
        """Sever an analog line: it reads its bias rail until :meth:`restore`."""
        if channel not in CHANNELS:
            raise ValueError(f"unknown analog channel {channel!r}; known: {', '.join(CHANNELS)}")
        self.severed.add(channel)

    def restore(self, channel: str) -> None:
        """Reconnect an analog line severed by :meth:`cut`.

        Raises:
            ValueError: ``channel`` is not one of :data:`CHANNELS`.
        """
        if channel not in CHANNELS:
            raise ValueError(f"unknown analog channel {channel!r}; known: {', '.join(CHANNELS)}")
        self.severed.discard(channel)

    def _rail(self, bias: str) -> float:
        return 0.0 if bias == "ground" else self.p.adc.reference

    # ---- individual sensors
    def imu(self, row: np.ndarray) -> tuple[float, float, float]:
        """One IMU sample (ax [m/s^2], ay [m/s^2], yaw rate [rad/s]) of a model row.

        true value + bias + noise, saturated to +-range, rounded to the resolution.
        """
        q = self.p.imu
        n = self.rng.standard_normal(3)
        spec = ((row[L.O_AX], q.bias_ax, q.noise_ax, q.accel_range, q.accel_resolution),
                (row[L.O_AY], q.bias_ay, q.noise_ay, q.accel_range, q.accel_resolution),
                (row[L.O_YAW_RATE], q.bias_yaw_rate, q.noise_yaw_rate, q.yaw_rate_range, q.yaw_rate_resolution))
        out = []
        for k, (x, bias, sd, lim, res) in enumerate(spec):
            x = min(max(float(x) + bias + sd * n[k], -lim), lim)
            out.append(round(x / res) * res)
        return out[0], out[1], out[2]

    def analog(self, channel: str, value: float) -> float:
        """Converted volts of an analog channel for a true ``value`` in its unit (:func:`adc_readings`
        turns them into the physical value)."""
        ch: AnalogChannel = getattr(self.p, channel)
        if channel in self.severed:
            v = self._rail(ch.cut_bias)
        else:
            v = ch.to_volts(value) + ch.noise * self.rng.standard_normal()
        return self.p.adc.convert(v)

    def gear_volts(self, gear: int) -> float:
        """Converted gear-position voltage for the drum at ``gear``."""
        g = self.p.gear
        if "gear" in self.severed:
            v = self._rail(g.cut_bias)
        else:
            gear = min(max(int(gear), 0), len(g.volts) - 1)
            v = g.volts[gear] + g.drift + g.noise * self.rng.standard_normal()
        return self.p.adc.convert(v)

    def _track_drum(self, rows: np.ndarray) -> None:
        for t, g in zip(rows[:, L.O_TIME], rows[:, L.O_GEAR]):
            g = int(round(g))
            if g != 0:
                self.drum, self.neutral_since = g, math.nan
            else:
                if math.isnan(self.neutral_since):
                    self.neutral_since = float(t)
                if t - self.neutral_since >= self.p.gear.neutral_hold - _EPS_T:
                    self.drum = 0

    # ---- one ECU tick
    def read(self, t: float, block: np.ndarray) -> Readings:
        """Readings at ECU time ``t`` [s] from the model rows of this tick (oldest first)."""
        t = float(t)
        rows = np.atleast_2d(np.asarray(block, float))
        last = rows[-1]
        times = rows[:, L.O_TIME]
        for i, wh in enumerate(self.wheels):
            wh.feed(times, rows[:, L.O_OMEGA + i])
        self.engine.feed(times, rows[:, L.O_ENGINE_RPM] / RPM)

        if self.imu_frame is None or t >= self.next_imu - _EPS_T:  # frames every period from the first
            first = self.imu_frame is None
            self.imu_frame = (t, *self.imu(last))
            self.next_imu = t + self.p.imu.period if first else self.next_imu + self.p.imu.period
            while self.next_imu <= t + _EPS_T:  # a late tick: skip the frames missed
                self.next_imu += self.p.imu.period
        t_imu, ax, ay, r = self.imu_frame

        gps_new = False
        if t >= self.next_gps - _EPS_T:
            g = self.p.gps
            v = float(last[L.O_SPEED]) + g.noise * self.rng.standard_normal()
            if g.resolution > 0.0:
                v = round(v / g.resolution) * g.resolution
            self.gps_speed = max(v, 0.0)
            gps_new = True
            while self.next_gps <= t + _EPS_T:
                self.next_gps += g.period

        volts: dict[str, float] = {}
        truth = {
            "steering": math.degrees(last[L.O_STEER_WHEEL]),
            "brake_front": last[L.O_P_BRAKE_F] * PSI_PER_MPA,
            "brake_rear": last[L.O_P_BRAKE_R] * PSI_PER_MPA,
            "throttle": last[L.O_THROTTLE] * 100.0,
        }
        for name in ANALOG_CHANNELS:
            volts[name] = self.analog(name, float(truth[name]))
        self._track_drum(rows)
        volts["gear"] = self.gear_volts(self.drum)

        return Readings(
            t=t,
            ax=ax, ay=ay, yaw_rate=r, imu_age=float(t - t_imu),
            wheel_speed=np.array([wh.speed(t) for wh in self.wheels]),
            engine_speed=float(self.engine.speed(t)),
            gps_speed=self.gps_speed, gps_new=gps_new,
            coupling_feedback=float(last[L.O_CPL_STIFFNESS]),
            coupling_age=0.0,
            **adc_readings(self.p, volts, self.gear_sensor, t),
        )
