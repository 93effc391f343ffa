"""The ECU's fault monitor: detect lost, silent, severed or stuck signals; choose a safe command.

Pure and deterministic: no clock, no I/O; one :meth:`FaultMonitor.update` per
10 ms ECU tick (``ECU_PERIOD``) from what the ECU itself sees (frame ages from
its CAN mailboxes, raw ADC voltages, decoded values). Calibration:
``vehicles/ecu/faults.yaml`` (:class:`FaultParams`, read by
:func:`dil_app.config.ecu_calibration.load_fault_params`).

Faults, their detection bound and the safe coupling command (:func:`safe_command`):

==================  ==============================================  ==========================  ============
fault (bit)          detected when                                   bound after the cause       safe command
==================  ==============================================  ==========================  ============
IMU_TIMEOUT (1)      no fresh IMU frame for > imu_timeout            imu_timeout + 1 tick        passive
IMU_RANGE (2)        IMU status bit set, or |ax|,|ay|,|r| beyond     at once (the tick itself)   passive
                     the plausible limits (sensor saturated)
IMU_STUCK (4)        optional (stuck_time > 0): yaw rate, ay, ax     stuck_time + 1 tick         passive
                     all unchanged within stuck_tolerance for
                     stuck_time while speed > stuck_min_speed
COUPLING_SILENT (8)  no fresh coupling feedback for                  coupling_timeout + 1 tick   0 (open)
                     > coupling_timeout
COUPLING_FAULT (16)  the coupling reports its fault or               at once                     0 (open)
                     over-temperature bit (LSC_Status bits 0, 1)
ANALOG_RANGE (32)    a configured ADC channel outside its valid      analog_debounce ticks       passive
                     band for analog_debounce consecutive ticks
                     (a severed line reads its bias rail: 0 or 5 V)
==================  ==============================================  ==========================  ============

"passive" is ``passive_command`` [MBengt], a fixed stiffness standing in for the
passive centre coupling of thesis 3.8.1: with no trustworthy yaw rate or driver
inputs the closed loop has nothing to act on, so the car keeps a fixed, mild
front drive. A silent or faulty coupling gets 0 (open: rear drive, the Haldex's
own default with no pressure) so that it restarts open when it answers again.
Where several faults are active the lowest safe command wins.

Recovery (hysteresis): a fault clears after its signal has been good for
``recover_ticks`` consecutive ticks, i.e. ``recover_ticks * ECU_PERIOD`` after
the signal returns. A frozen IMU (frames keep coming but the message counter
stops, see :mod:`dil_app.ecu.can_link`) shows as IMU_TIMEOUT.

The stuck test is optional and off by default: a noiseless simulated IMU on a
straight at constant speed is legitimately constant, so the test only makes sense
with sensor noise on (the real Bosch unit's noise is far above its 0.005 deg/s
resolution), and the counter check already catches a unit that stops updating.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from dil_app.errors import ConfigError
from dil_app.schema import quantity

IMU_TIMEOUT = 1
IMU_RANGE = 2
IMU_STUCK = 4
COUPLING_SILENT = 8
COUPLING_FAULT = 16
ANALOG_RANGE = 32

FAULT_NAMES = {
    IMU_TIMEOUT: "imu_timeout",
    IMU_RANGE: "imu_range",
    IMU_STUCK: "imu_stuck",
    COUPLING_SILENT: "coupling_silent",
    COUPLING_FAULT: "coupling_fault",
    ANALOG_RANGE: "analog_range",
}
IMU_FAULTS = IMU_TIMEOUT | IMU_RANGE | IMU_STUCK
COUPLING_FAULTS = COUPLING_SILENT | COUPLING_FAULT
LSC_STATUS_FAULT_BITS = 0b0011  # LSC_Status bit0 coupling fault, bit1 over-temperature (DBC)


def fault_names(faults: int) -> tuple[str, ...]:
    """Names of the bits set in ``faults``, lowest bit first."""
    return tuple(name for bit, name in FAULT_NAMES.items() if faults & bit)


@dataclass(frozen=True)
class AnalogBand:
    """Valid voltage band of one ADC channel; outside it the line is taken as severed or shorted."""

    name: str  # channel name as in Readings.adc_volts (steering, brake_front, brake_rear, throttle, gear)
    low: float | None = quantity("V", ge=-50.0, le=50.0, default=None)  # None: 0 V is a legitimate reading
    high: float | None = quantity("V", ge=-50.0, le=50.0, default=None)  # None: 5 V is a legitimate reading

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``low`` is below ``high`` (when both are set).

        Args:
            file: Fault file named in the error.
            path: Dotted path of this band in the file.
        """
        if self.low is not None and self.high is not None and not self.low < self.high:
            raise ConfigError(file, path, f"low ({self.low} V) must be below high ({self.high} V)")


@dataclass(frozen=True)
class FaultParams:
    """Fault-monitor calibration (``vehicles/ecu/faults.yaml``)."""

    # plausible ranges: the shipped monitor (10 ms tick, 30-50 ms timeouts, 3 g, 2.8 rad/s) and
    # any ECU's (a 0.1-1000 ms tick); beyond them a file is nonsense
    period: float = quantity("s", gt=0.0, ge=1.0e-4, le=1.0, default=0.010, doc="ECU tick, thesis 3.2.5")
    imu_timeout: float = quantity("s", gt=0.0, le=10.0, default=0.030)
    coupling_timeout: float = quantity("s", gt=0.0, le=10.0, default=0.050)
    recover_ticks: int = quantity("ticks", ge=1, le=100000, default=10)
    analog_debounce: int = quantity("ticks", ge=1, le=10000, default=2)
    imu_accel_max: float = quantity("m/s^2", gt=0.0, le=1000.0, default=29.4)
    imu_yaw_rate_max: float = quantity("rad/s", gt=0.0, le=100.0, default=2.80)
    imu_status_mask: int = quantity("-", ge=0, le=15, default=0b1011)
    coupling_status_mask: int = quantity("-", ge=0, le=15, default=LSC_STATUS_FAULT_BITS)
    stuck_time: float = quantity("s", ge=0.0, le=3600.0, default=0.0, doc="0 = off")
    stuck_min_speed: float = quantity("m/s", ge=0.0, le=100.0, default=5.0)
    stuck_tolerance_yaw_rate: float = quantity("rad/s", gt=0.0, le=10.0, default=2.0e-4)
    stuck_tolerance_accel: float = quantity("m/s^2", gt=0.0, le=100.0, default=2.5e-3)
    passive_command: float = quantity("MBengt", ge=0.0, le=5000.0, default=22.0)
    coupling_safe_command: float = quantity("MBengt", ge=0.0, le=5000.0, default=0.0)
    analog: tuple[AnalogBand, ...] = field(default=())

    def detection_bounds(self) -> dict[str, float]:
        """Worst-case time [s] from the cause (last good frame, first bad sample) to the flag."""
        return {
            "imu_timeout": self.imu_timeout + self.period,
            "imu_range": 0.0,
            "imu_stuck": self.stuck_time + self.period if self.stuck_time > 0 else math.inf,
            "coupling_silent": self.coupling_timeout + self.period,
            "coupling_fault": 0.0,
            "analog_range": (self.analog_debounce - 1) * self.period,
            "recovery": self.recover_ticks * self.period,
        }


def safe_command(faults: int, normal_cmd: float, params: FaultParams | None = None) -> float:
    """The coupling command [MBengt] to send given the active ``faults`` (the lowest safe one wins)."""
    if not faults:
        return normal_cmd
    p = params if params is not None else _DEFAULT
    cmd = math.inf
    if faults & COUPLING_FAULTS:
        cmd = p.coupling_safe_command
    if faults & (IMU_FAULTS | ANALOG_RANGE):
        cmd = min(cmd, p.passive_command)
    return cmd if cmd != math.inf else normal_cmd


_DEFAULT = FaultParams()
_TIME_EPS = 1e-6  # [s]


class _Latch:
    """Set at once when bad; clear after ``recover`` consecutive good ticks."""

    __slots__ = ("active", "good")

    def __init__(self) -> None:
        self.active = False
        self.good = 0

    def step(self, bad: bool, recover: int) -> bool:
        if bad:
            self.active = True
            self.good = 0
        elif self.active:
            self.good += 1
            if self.good >= recover:
                self.active = False
                self.good = 0
        return self.active


class FaultMonitor:
    """Per-tick fault detection with latching and hysteresis (see the module table)."""

    def __init__(self, params: FaultParams | None = None):
        self.params = params if params is not None else FaultParams()
        p = self.params
        self._bands = tuple(
            (b.name, -math.inf if b.low is None else b.low, math.inf if b.high is None else b.high)
            for b in p.analog
        )
        self._band_names = frozenset(b.name for b in p.analog)
        self._stuck_ticks = round(p.stuck_time / p.period) if p.stuck_time > 0 else 0
        # ages are differences of float times (n * 0.01 - m * 0.01): 1 us of slack keeps "more than
        # 30 ms" from tripping on 0.030000000000000027, so detection falls on a whole tick count
        self._imu_timeout = p.imu_timeout + _TIME_EPS
        self._coupling_timeout = p.coupling_timeout + _TIME_EPS
        self.reset()

    def reset(self) -> None:
        """Forget every fault and counter (start of a run)."""
        self._latch = {bit: _Latch() for bit in FAULT_NAMES}
        self._analog_bad_ticks = {name: 0 for name, _, _ in self._bands}
        self._stuck_ref: tuple[float, float, float] | None = None
        self._stuck_count = 0
        self.faults = 0
        self.analog_bad: tuple[str, ...] = ()
        self.first_seen: dict[str, float] = {}

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the faults active now."""
        return fault_names(self.faults)

    def update(
        self,
        t: float,
        imu_age: float,
        coupling_age: float,
        adc_volts: Mapping[str, float] | None = None,
        ax: float = 0.0,
        ay: float = 0.0,
        yaw_rate: float = 0.0,
        imu_status: int = 0,
        coupling_status: int = 0,
        speed: float = 0.0,
        adc_fault: tuple[str, ...] = (),
    ) -> int:
        """Advance one tick at ``t`` [s]; returns the active fault bitmask (also ``self.faults``).

        ``imu_age``/``coupling_age`` [s] since the last fresh frame (inf: never), ``adc_volts``
        raw channel voltages [V] by name, ax/ay [m/s^2], yaw_rate [rad/s] as decoded,
        status bits as on CAN, ``speed`` [m/s] the ECU's speed estimate (for the stuck test),
        ``adc_fault`` channels the sensor layer already flags as outside their band this tick.
        """
        p = self.params
        rec = p.recover_ticks
        L = self._latch
        # NaN ages or values count as bad: every comparison is written so that NaN fails it.
        imu_bad_age = not imu_age <= self._imu_timeout
        imu_bad_val = bool(imu_status & p.imu_status_mask) or not (
            abs(ax) <= p.imu_accel_max and abs(ay) <= p.imu_accel_max and abs(yaw_rate) <= p.imu_yaw_rate_max
        )
        if imu_bad_age:
            imu_bad_val = False  # stale values: the timeout is the fault, not what they say
        cpl_bad_age = not coupling_age <= self._coupling_timeout
        cpl_bad_st = bool(coupling_status & p.coupling_status_mask) and not cpl_bad_age

        # analog: out of its band here, or flagged by the sensor layer, for analog_debounce ticks
        bad_analog = []
        n_deb = p.analog_debounce
        counts = self._analog_bad_ticks
        for name, lo, hi in self._bands:
            v = adc_volts.get(name) if adc_volts else None
            if name in adc_fault or (v is not None and not lo <= v <= hi):
                counts[name] += 1
                if counts[name] >= n_deb:
                    bad_analog.append(name)
            else:
                counts[name] = 0
        if adc_fault or len(counts) > len(self._band_names):
            for name in adc_fault:  # flagged by the sensor layer, no band calibrated here
                if name not in self._band_names:
                    counts[name] = counts.get(name, 0) + 1
                    if counts[name] >= n_deb:
                        bad_analog.append(name)
            for name in counts.keys() - self._band_names - set(adc_fault):
                counts[name] = 0

        stuck = False
        if self._stuck_ticks and not imu_bad_age:
            ref = self._stuck_ref
            moving = speed > p.stuck_min_speed
            if (
                ref is not None
                and moving
                and abs(yaw_rate - ref[0]) <= p.stuck_tolerance_yaw_rate
                and abs(ay - ref[1]) <= p.stuck_tolerance_accel
                and abs(ax - ref[2]) <= p.stuck_tolerance_accel
            ):
                self._stuck_count += 1
            else:
                self._stuck_ref = (yaw_rate, ay, ax)
                self._stuck_count = 0
            stuck = self._stuck_count >= self._stuck_ticks

        f = 0
        if L[IMU_TIMEOUT].step(imu_bad_age, rec):
            f |= IMU_TIMEOUT
        if L[IMU_RANGE].step(imu_bad_val, rec):
            f |= IMU_RANGE
        if L[IMU_STUCK].step(stuck, rec):
            f |= IMU_STUCK
        if L[COUPLING_SILENT].step(cpl_bad_age, rec):
            f |= COUPLING_SILENT
        if L[COUPLING_FAULT].step(cpl_bad_st, rec):
            f |= COUPLING_FAULT
        if L[ANALOG_RANGE].step(bool(bad_analog), rec):
            f |= ANALOG_RANGE
            if bad_analog:
                self.analog_bad = tuple(bad_analog)
        else:
            self.analog_bad = ()
        new = f & ~self.faults
        if new:
            for name in fault_names(new):
                self.first_seen.setdefault(name, t)
        self.faults = f
        return f

    def update_link(
        self, t: float, mailboxes: Mapping[str, Any], adc_volts: Mapping[str, float] | None = None,
        speed: float = 0.0,
    ) -> int:
        """:meth:`update` from a :meth:`CanLink.receive_ecu` dict (ages, values, status bits)."""
        m = mailboxes
        return self.update(t, m["imu_age"], m["coupling_age"], adc_volts, m["ax"], m["ay"], m["yaw_rate"],
                           m["imu_status"], m["coupling_status"], speed)

    def update_readings(self, readings: Any, imu_status: int = 0, coupling_status: int = 0,
                        speed: float | None = None) -> int:
        """:meth:`update` from a :class:`~dil_app.ecu.contract.Readings` (speed: GPS unless given)."""
        r = readings
        return self.update(r.t, r.imu_age, r.coupling_age, r.adc_volts, r.ax, r.ay, r.yaw_rate,
                           imu_status, coupling_status, r.gps_speed if speed is None else speed,
                           tuple(getattr(r, "adc_fault", ())))

    def command(self, normal_cmd: float) -> float:
        """The coupling command [MBengt] to send now: ``normal_cmd`` unless a fault overrides it."""
        return safe_command(self.faults, normal_cmd, self.params)
