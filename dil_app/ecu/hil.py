"""ECU hardware in the loop (thesis 3.6.6, 6.7): the car on one end of a CAN bus, an ECU on the other.

Both ends of the link run in the simulator's process otherwise (:mod:`dil_app.ecu.can_link`);
here they are split over a real python-can bus (``socketcan``, ``pcan``, ``vector``,
``kvaser``, ``slcan`` or ``serial``; two processes of one machine meet over python-can's
``serial`` interface on a pseudo-terminal pair, :mod:`dil_app.adapters.pty_bridge`):

* the car's side, :class:`ExternalEcu`, a :class:`~dil_app.vehicle.coupling_source.CouplingSource`:
  every 10 ms it runs the sensor models (:class:`~dil_app.ecu.sensors.Sensors`, the same
  seeded models as the in-process ECU) and sends the sensor frames of the DBC at their rates
  (the two IMU frames, the wheel and engine speeds and the ADC codes every 10 ms, GPS at each
  5 Hz fix, the coupling's feedback), then ``HIL_Sync`` with the tick number; it takes the
  Haldex command from the ``LSC_Command`` frame that answers it and applies it after the
  coupling's 25 ms transport delay (figure C.2), which stays on the car's side with the
  hydraulics;
* the ECU's side, :class:`EcuNode` and :func:`serve`: reads a sensor set, runs what the
  MPC555 runs on it (ADC conversion, gear-band decoding, the estimators, the fault monitor,
  the controller, the output shaping) and sends the shaped command, its alive counter the
  set's tick modulo 16 (``dil ecu``).

Synchronisation. **Lock-step** (headless runs): after each set the car waits for the command
frame answering it, up to the watchdog timeout of wall time; the run is then deterministic
up to the bus's quantisation. **Real time** (``dil drive``): the car never waits; it takes the
newest answer that has arrived. In both, a command later than the timeout (default 50 ms,
``vehicles/ecu/can.yaml``) or missing trips the **watchdog**: the coupling gets its safe
command (open, as ``LSC_CmdValid = 0`` asks in the DBC and as the fault monitor's
``coupling_safe_command``), the trip is counted, and the session goes on; once tripped, the
car waits at most one ECU period a tick for the ECU to answer again (a dead ECU costs real
time, not five times it); a late answer to an earlier set says the ECU lives, and the car
waits the full timeout again.

This module reads the wall clock (``time.perf_counter``) for the watchdog and the command
latency, the one thing besides the pacer that must: an external ECU's delay is wall time.
Nothing here reads a file (the configuration, the DBC and the calibration come from
:mod:`dil_app.config`).
"""

from __future__ import annotations

import math
import select
import struct
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from dil_app.ecu.can_link import (
    G,
    IMU_AX,
    IMU_RATE,
    LSC_COMMAND,
    LSC_FEEDBACK,
    RAD2DEG,
    CanConfig,
    MessageCodec,
    close_bus,
    open_bus,
    open_logger,
)
from dil_app.ecu.contract import ECU_PERIOD, Readings
from dil_app.ecu.ecu import SIGNALS, EcuCalibration, EcuCore
from dil_app.ecu.sensors import GearSensor, Sensors, adc_readings
from dil_app.ecu.shaping import TransportDelay
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource

HIL_WHEELS = "HIL_WheelSpeeds"
HIL_ENGINE = "HIL_EngineSpeed"
HIL_GPS = "HIL_GpsSpeed"
HIL_ADC = "HIL_Adc"
HIL_SYNC = "HIL_Sync"
#: The messages the split link needs in its DBC, beside the in-process link's four.
HIL_MESSAGES = (IMU_RATE, IMU_AX, LSC_COMMAND, LSC_FEEDBACK, HIL_WHEELS, HIL_ENGINE, HIL_GPS, HIL_ADC, HIL_SYNC)
ADC_ORDER = ("steering", "brake_front", "brake_rear", "throttle", "gear")  # HIL_Adc's signal order

#: Car-side flag in the recorded ``faults`` signal: the watchdog had no command this tick
#: (above the ECU's own bits of :mod:`dil_app.ecu.faults`, which the ECU keeps to itself).
COMMAND_LOST = 64

#: [ms] upper edges of the command-latency histogram's bins (the last bin is everything above).
LATENCY_EDGES_MS = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
#: [bit/s] the bitrate the bus load is quoted at (classic CAN's highest).
LOAD_BITRATE = 1_000_000


def frame_bits(data_bytes: int) -> int:
    """Bits on the wire of one classic CAN 2.0A data frame of ``data_bytes`` bytes, worst-case stuffing.

    ``47 + 8 n`` bits without stuffing (SOF 1, identifier 11, RTR 1, IDE 1, r0 1, DLC 4, data
    8 n, CRC 15, CRC delimiter 1, ACK 2, EOF 7, intermission 3), plus one stuff bit per 4 bits
    of the ``34 + 8 n`` bits from SOF to the CRC that stuffing applies to, at worst:
    ``floor((34 + 8 n - 1) / 4)`` (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN)
    schedulability analysis: refuted, revisited and revised", Real-Time Systems 35, 2007).
    8 bytes: 135 bits.
    """
    n = int(data_bytes)
    return 47 + 8 * n + (34 + 8 * n - 1) // 4


def missing_messages(codecs: Mapping[str, MessageCodec]) -> list[str]:
    """The messages of :data:`HIL_MESSAGES` the DBC's ``codecs`` lack."""
    return [name for name in HIL_MESSAGES if name not in codecs]


# --------------------------------------------------------------------------- figures


class LatencyHistogram:
    """Command latencies [ms] (sensor set out -> its command frame in), binned at :data:`LATENCY_EDGES_MS`."""

    def __init__(self) -> None:
        self.counts = [0] * (len(LATENCY_EDGES_MS) + 1)
        self.n = 0
        self.total = 0.0
        self.worst = 0.0
        self.last = math.nan
        self._samples: list[float] = []

    def add(self, ms: float) -> None:
        """Count one latency [ms]."""
        i = 0
        while i < len(LATENCY_EDGES_MS) and ms > LATENCY_EDGES_MS[i]:
            i += 1
        self.counts[i] += 1
        self.n += 1
        self.total += ms
        self.worst = max(self.worst, ms)
        self.last = ms
        if len(self._samples) < 200_000:  # 33 min of 10 ms ticks, for the percentiles
            self._samples.append(ms)

    def percentile(self, q: float) -> float:
        """The ``q``-th percentile [ms] of the latencies counted (NaN before the first)."""
        return float(np.percentile(self._samples, q)) if self._samples else math.nan

    def as_dict(self) -> dict[str, Any]:
        """Plain values for ``stats.json``: the bins (``"<=0.25"``, ..., ``">50"``) and mean, p50, p99, max."""
        labels = [f"<={e:g}" for e in LATENCY_EDGES_MS] + [f">{LATENCY_EDGES_MS[-1]:g}"]
        return {"unit": "ms", "bins": dict(zip(labels, self.counts)), "count": self.n,
                "mean": self.total / self.n if self.n else math.nan,
                "p50": self.percentile(50), "p99": self.percentile(99), "max": self.worst if self.n else math.nan}

    def line(self) -> str:
        """One line: count, mean, p50, p99 and worst."""
        if not self.n:
            return "no command answered"
        return (f"{self.n} answers, latency mean {self.total / self.n:.2f} ms, p50 {self.percentile(50):.2f}, "
                f"p99 {self.percentile(99):.2f}, max {self.worst:.2f} ms")


class BusCounter:
    """Frames and bits each way, for the bus load at :data:`LOAD_BITRATE` (formula: :func:`frame_bits`)."""

    def __init__(self) -> None:
        self.frames_out = self.frames_in = 0
        self.bits = 0

    def count(self, data_bytes: int, out: bool) -> None:
        """Count one frame of ``data_bytes`` bytes sent (``out``) or received."""
        if out:
            self.frames_out += 1
        else:
            self.frames_in += 1
        self.bits += frame_bits(data_bytes)

    def load_percent(self, seconds: float, bitrate: int = LOAD_BITRATE) -> float:
        """[%] of ``bitrate`` the counted frames take over ``seconds`` (simulated time on the car's side)."""
        return 100.0 * self.bits / (seconds * bitrate) if seconds > 0 else math.nan


# --------------------------------------------------------------------------- one end of the bus


class Port:
    """One node's end of a python-can bus: frames by DBC message name, a wait that does not spin.

    A bus with a file descriptor (serial, slcan, socketcan) is waited on with ``select``; the
    others (virtual, vendor drivers) with the bus's own ``recv`` timeout.
    """

    def __init__(self, bus: Any, codecs: Mapping[str, MessageCodec], writer: Any = None):
        import can

        self.bus = bus
        self.codecs = codecs
        self.by_id = {c.frame_id: c for c in codecs.values()}
        self.writer = writer
        self.counter = BusCounter()
        self.bus_errors = 0
        self._message = can.Message
        self._can_error = can.CanError
        try:
            self._fd = bus.fileno()
        except (NotImplementedError, AttributeError, OSError, ValueError):
            self._fd = None
        if self._fd is not None and self._fd < 0:
            self._fd = None

    def send(self, name: str, t: float, *values: float) -> None:
        """Send message ``name`` with its signal ``values`` (DBC order), stamped with simulated time ``t``."""
        c = self.codecs[name]
        msg = self._message(timestamp=max(t, 0.0), arbitration_id=c.frame_id, is_extended_id=False,
                            data=c.encode(*values), is_rx=False)
        if self.writer is not None:
            self.writer.on_message_received(msg)
        self.bus.send(msg)
        self.counter.count(c.length, True)

    def recv(self, timeout: float, t: float = 0.0) -> tuple[str, tuple] | None:
        """The next known frame within ``timeout`` [s] of wall time, decoded: (name, values), else None.

        Frames of other IDs, of the wrong length, error and remote frames are skipped; a
        broken frame on the wire (a serial stream cut mid-frame) is counted in
        :attr:`bus_errors` and skipped. ``t`` stamps the frame in the log.
        """
        deadline = time.perf_counter() + max(timeout, 0.0)
        while True:
            left = deadline - time.perf_counter()
            try:
                if self._fd is not None:
                    if not select.select([self._fd], [], [], max(left, 0.0))[0]:
                        return None
                    msg = self.bus.recv(0.0)
                else:
                    msg = self.bus.recv(max(left, 0.0))
            except (self._can_error, ValueError, OSError, TypeError, struct.error):
                # a frame cut on the wire (serial: a short read inside a frame): counted, skipped
                self.bus_errors += 1
                msg = None
            if msg is not None and not (msg.is_error_frame or msg.is_remote_frame):
                c = self.by_id.get(msg.arbitration_id)
                if c is not None and len(msg.data) == c.length:
                    self.counter.count(c.length, False)
                    if self.writer is not None:
                        msg.timestamp = t
                        self.writer.on_message_received(msg)
                    return c.name, c.decode(bytes(msg.data))
            if time.perf_counter() >= deadline:
                return None

    def close(self) -> None:
        """Close the log and shut the bus down (idempotent)."""
        if self.writer is not None:
            self.writer.stop()
            self.writer = None
        if self.bus is not None:
            close_bus(self.bus)
            self.bus = None


def open_port(config: CanConfig, codecs: Mapping[str, MessageCodec], source: str, dbc: str = "DBC") -> Port:
    """A :class:`Port` on the bus of ``config`` (and its log file, if any).

    Args:
        config: Interface, channel, log file.
        codecs: The DBC's compiled codecs.
        source: The configuration's file (or option), named in errors.
        dbc: The DBC's file, named in errors.

    Raises:
        ConfigError: The DBC lacks a message of :data:`HIL_MESSAGES`, or the bus or log cannot be opened.
    """
    from dil_app.errors import ConfigError

    missing = missing_messages(codecs)
    if missing:
        raise ConfigError(dbc, None, f"missing message(s) {', '.join(missing)} (hardware in the loop needs them)")
    bus = open_bus(config, source)
    try:
        writer = open_logger(config, source)
    except BaseException:
        close_bus(bus)
        raise
    return Port(bus, codecs, writer)


# --------------------------------------------------------------------------- the car's side


@dataclass(frozen=True)
class HilTiming:
    """How the car waits for the external ECU (``vehicles/ecu/can.yaml``)."""

    lockstep: bool = True  # wait for each set's answer (headless); False: real time (dil drive)
    watchdog_timeout: float = 0.050  # [s] a command later than this (wall time) or missing: safe state
    connect_timeout: float = 30.0  # [s] how long the first set waits for the ECU to answer
    safe_command: float = 0.0  # [MBengt] the coupling's own default without a valid command: open (DBC)


class ExternalEcu(CouplingSource):
    """The car's side of hardware in the loop: sensor frames out, the Haldex command in (module docstring)."""

    def __init__(self, sensors: Any, port: Port, timing: HilTiming, *, delay: float, initial: float,
                 seed: int = 0, describe: Mapping[str, Any] | None = None,
                 notice: Callable[[str], None] | None = None):
        """Attach to the bus.

        Args:
            sensors: The sensor calibration (:class:`~dil_app.ecu.sensors.SensorParams`).
            port: The car's end of the bus (:func:`open_port`); closed by :meth:`close`.
            timing: Lock-step or real time, the watchdog timeout, the safe command.
            delay: [s] the coupling's transport delay (figure C.2: 25 ms).
            initial: [MBengt] the coupling's command before the first one arrives.
            seed: Sensor noise (the in-process ECU's ``seed``: the same noise on both).
            describe: What the recorder stores about the link (interface, channel, ...).
            notice: Where to say that the car waits on the ECU (one line per wait).
        """
        self.params = sensors
        self.port = port
        self.timing = timing
        self.seed = seed
        self._describe = dict(describe or {})
        self.notice = notice or (lambda _text: None)
        self.delay = TransportDelay(delay, ECU_PERIOD, initial=initial)
        self.initial = float(initial)
        self.latency = LatencyHistogram()
        self.watchdog_trips = 0  # ticks without a command in time
        self.watchdog_events = 0  # times the watchdog went from ok to tripped
        self.sets_sent = 0
        self.commands_received = 0
        self.late_answers = 0  # answers that came after the watchdog had tripped for their set
        self.waited_s = 0.0  # [s] wall time spent waiting for commands
        self._run = 0
        self._connected = False
        self._sig = np.zeros(len(SIGNALS))  # the ECU's signals, SIGNALS order
        self._i = {name: k for k, name in enumerate(SIGNALS)}
        self.reset()

    # -- the CouplingSource protocol ---------------------------------------------------------
    def reset(self) -> None:
        """A new run: fresh sensors and delay line, the next run number (the ECU powers up afresh)."""
        self.sensors = Sensors(self.params, seed=self.seed)
        self.delay.reset()
        self._run = (self._run + 1) & 255
        self._tick = 0
        self._lost = False
        self._heard = False  # an answer (to any set) came during the last wait
        self._sent_wall: list[float] = [math.nan] * 16
        self._last_ok_wall = math.nan
        self._cmd = self.initial
        self._fb_counter = self._imu_counter = self._eng_counter = self._gps_counter = self._adc_counter = 0
        self._sig[:] = math.nan

    @property
    def transport_delay(self) -> float:
        """[s] The coupling's transport delay (25 ms)."""
        return float(self.delay.delay)

    def command(self, t: float, outputs: np.ndarray) -> float:
        """Send this tick's sensor set, take the command answering it (or the safe one)."""
        block = outputs if outputs.ndim == 2 else outputs[None, :]
        rd = self.sensors.read(t, block)
        row = block[-1]
        tick = int(round(t / ECU_PERIOD))
        wall = self._send_set(t, tick, rd, float(row[L.O_CPL_STIFFNESS]))
        cc = self._answer(t, tick, wall)
        lost = cc is None
        if lost:
            cc = self.timing.safe_command
            self.watchdog_trips += 1
            if not self._lost:
                self.watchdog_events += 1
                if self.watchdog_events <= 3:
                    more = "; further trips are counted in the summary" if self.watchdog_events == 3 else ""
                    self.notice(f"no command from the external ECU within {1000 * self.timing.watchdog_timeout:.0f} ms "
                                f"at t = {t:.2f} s: the coupling is in its safe state until it answers{more}")
        self._lost = lost
        self._cmd = float(cc)
        self.delay.push(t, self._cmd)
        s, i = self._sig, self._i
        s[:] = math.nan
        s[i["ecu_time"]], s[i["yaw_rate_meas"]], s[i["ax_meas"]], s[i["ay_meas"]] = t, rd.yaw_rate, rd.ax, rd.ay
        s[i["cmd_raw"]] = s[i["cmd_shaped"]] = self._cmd
        s[i["cmd_delayed"]] = self.delay.command_at(t)
        s[i["coupling_feedback"]] = float(row[L.O_CPL_STIFFNESS])
        s[i["faults"]] = float(COMMAND_LOST if lost else 0)
        return self._cmd

    def command_profile(self, times: np.ndarray) -> np.ndarray:
        """The command [MBengt] at each model time of ``times``: the answers, 25 ms later."""
        return np.fromiter((self.delay.command_at(float(x)) for x in times), float, len(times))

    def signal_row(self) -> np.ndarray:
        """The ECU signals the car's side knows (:data:`~dil_app.ecu.ecu.SIGNALS` order; the rest NaN).

        The readings it sent, the command it got (``cmd_raw`` and ``cmd_shaped``: the frame's
        value), the delayed command, the feedback, and :data:`COMMAND_LOST` in ``faults``; the
        estimates stay in the external ECU.
        """
        return self._sig.copy()

    def live_signals(self) -> dict[str, float]:
        """The dashboard's figures: the command, its latency, the watchdog's count."""
        return {"cmd_shaped": float(self._cmd), "cmd_delayed": float(self._sig[self._i["cmd_delayed"]]),
                "hil_latency_ms": float(self.latency.last), "hil_watchdog_trips": float(self.watchdog_trips),
                "hil_lost": float(self._lost)}

    def describe(self) -> dict[str, Any]:
        """The recorder's ``coupling`` metadata: an external ECU and its bus."""
        return {"type": "external-ecu", "seed": int(self.seed), "lockstep": self.timing.lockstep,
                "watchdog_timeout_s": self.timing.watchdog_timeout, "can": self._describe,
                "estimator_weights": None}

    def close(self) -> None:
        """Close the bus."""
        self.port.close()

    # -- figures -----------------------------------------------------------------------------
    def stats(self) -> dict[str, Any]:
        """``stats.json``'s ``hil`` section: sync, frames, commands, watchdog, latency, bus load."""
        c = self.port.counter
        return {"sync": "lock-step" if self.timing.lockstep else "real time",
                "watchdog_timeout_ms": 1000.0 * self.timing.watchdog_timeout,
                "sets_sent": self.sets_sent, "commands_received": self.commands_received,
                "late_answers": self.late_answers,
                "frames_out": c.frames_out, "frames_in": c.frames_in, "bus_errors": self.port.bus_errors,
                "watchdog_trips": self.watchdog_trips, "watchdog_events": self.watchdog_events,
                "waited_s": self.waited_s, "latency": self.latency.as_dict(),
                "bus_load_percent_1mbit": c.load_percent(self.sets_sent * ECU_PERIOD),
                "bus_load_formula": "47 + 8n + floor((34 + 8n - 1)/4) bits per 2.0A frame of n bytes "
                                    "(worst-case stuffing), over the simulated time of the sets sent"}

    def summary_line(self) -> str:
        """One line for a maneuver's or autopilot's output: latency, watchdog, bus load."""
        st = self.stats()
        return (f"external ECU ({st['sync']}): {self.latency.line()}; watchdog trips {self.watchdog_trips} "
                f"(timeout {st['watchdog_timeout_ms']:.0f} ms); frames out {st['frames_out']}, in {st['frames_in']}; "
                f"bus load {st['bus_load_percent_1mbit']:.1f} % at 1 Mbit/s")

    # -- the bus -----------------------------------------------------------------------------
    def _send_set(self, t: float, tick: int, rd: Readings, feedback: float) -> float:
        s = self.sensors
        _, ax, ay, r = s.imu_frame
        frames: list[tuple[str, tuple]] = []
        c = self._imu_counter
        self._imu_counter = (c + 1) & 15
        frames.append((IMU_RATE, (r * RAD2DEG, ay / G, c, 0)))
        frames.append((IMU_AX, (ax / G, c, 0)))
        w = rd.wheel_speed
        frames.append((HIL_WHEELS, (float(w[0]), float(w[1]), float(w[2]), float(w[3]))))
        c = self._eng_counter
        self._eng_counter = (c + 1) & 15
        frames.append((HIL_ENGINE, (float(rd.engine_speed), c)))
        if rd.gps_new:
            c = self._gps_counter
            self._gps_counter = (c + 1) & 15
            frames.append((HIL_GPS, (float(rd.gps_speed), c)))
        lsb = self.params.adc.lsb
        c = self._adc_counter
        self._adc_counter = (c + 1) & 15
        frames.append((HIL_ADC, (*(round(rd.adc_volts[name] / lsb) for name in ADC_ORDER), c)))
        c = self._fb_counter
        self._fb_counter = (c + 1) & 15
        frames.append((LSC_FEEDBACK, (feedback, 0, c)))
        frames.append((HIL_SYNC, (tick, self._run)))
        self._set = frames
        self.sets_sent += 1
        return self._send_frames(t, tick)

    def _send_frames(self, t: float, tick: int) -> float:
        """Send the set of :meth:`_send_set` (again, while connecting); the wall time it went out."""
        wall = time.perf_counter()
        self._sent_wall[tick & 15] = wall
        for name, values in self._set:
            self.port.send(name, t, *values)
        return wall

    def _answer(self, t: float, tick: int, wall: float) -> float | None:
        """The command answering set ``tick`` (lock-step) or the newest answer (real time); None: none in time."""
        timing = self.timing
        if not self._connected and timing.lockstep:
            return self._connect(t, tick, wall)
        if timing.lockstep:
            # tripped and silent since (no answer at all, not even a late one): a dead ECU; wait
            # one period, not the timeout. A late answer says it lives: the full timeout again
            wait = ECU_PERIOD if self._lost and not self._heard else timing.watchdog_timeout
            self._heard = False
            deadline = wall + wait
            while True:
                got = self.port.recv(deadline - time.perf_counter(), t)
                if got is None:
                    self.waited_s += time.perf_counter() - wall
                    return None
                if got[0] == LSC_COMMAND:
                    self._heard = True
                    deadline = wall + timing.watchdog_timeout  # it lives: give it the full timeout
                cc = self._take(got, tick)
                if cc is not None:
                    self.waited_s += time.perf_counter() - wall
                    return cc
        # real time: everything that has arrived, the newest answer wins
        newest = None
        while (got := self.port.recv(0.0, t)) is not None:
            cc = self._take(got, None)
            if cc is not None:
                newest = cc
        now = time.perf_counter()
        if newest is not None:
            self._last_ok_wall = now
            return newest
        if math.isfinite(self._last_ok_wall) and now - self._last_ok_wall <= timing.watchdog_timeout:
            return self._cmd  # the last command holds until the watchdog's timeout
        return None

    def _take(self, got: tuple[str, tuple], tick: int | None, timed: bool = True) -> float | None:
        """A decoded frame: the command if it is an answer (to ``tick``, or to any set sent), else None.

        ``timed`` False: not counted in the latency (the first set, which waits for the ECU to start).
        """
        name, values = got
        if name != LSC_COMMAND:
            return None
        cc, valid, counter = values
        sent = self._sent_wall[counter]
        if not math.isfinite(sent):
            return None  # no set of this counter waits for an answer (an answer repeated, or very late)
        if timed:  # late answers too: the histogram has every answer's latency
            self.latency.add(1000.0 * (time.perf_counter() - sent))
        self._sent_wall[counter] = math.nan
        if tick is not None and counter != (tick & 15):
            self.late_answers += 1
            return None  # a late answer to an earlier set: the watchdog has already tripped for it
        self.commands_received += 1
        return float(cc) if valid else self.timing.safe_command

    def _connect(self, t: float, tick: int, wall: float) -> float | None:
        """The first set: resent every 0.5 s until the ECU answers, up to ``connect_timeout``."""
        limit = wall + self.timing.connect_timeout
        said = False
        while True:
            got = self.port.recv(min(0.5, limit - time.perf_counter()), t)
            if got is not None:
                cc = self._take(got, tick, timed=False)
                if cc is not None:
                    self._connected = True
                    return cc
                continue
            if time.perf_counter() >= limit:
                self._connected = True  # go on without it: the watchdog holds the coupling safe
                self.notice(f"no answer from the external ECU in {self.timing.connect_timeout:g} s; "
                            "driving on with the coupling in its safe state")
                return None
            if not said:
                self.notice("waiting for the external ECU to answer (start `dil ecu` on the other end)")
                said = True
            # the same set again (same tick: the ECU answers a repeated set without ticking twice)
            self._send_frames(t, tick)


# --------------------------------------------------------------------------- the ECU's side


class EcuNode(EcuCore):
    """The ECU at the far end of the bus: a sensor set in, the shaped command out (``dil ecu``).

    The in-process ECU's tick from the frames instead of the car: :meth:`readings` decodes the
    set into :class:`~dil_app.ecu.contract.Readings` as the frames carry them (ADC codes converted
    with the sensor calibration, the gear decoded and debounced, the frames' ages), and
    :meth:`~dil_app.ecu.ecu.EcuCore.decide`, the very code :meth:`dil_app.ecu.ecu.Ecu.tick` runs,
    makes the command of them: the estimators, the fault monitor on the frame ages and status
    bits, the controller, the output shaping. The transport delay is the car's (the shaping's
    delay line is not read here).
    """

    def __init__(self, P: np.ndarray, calibration: EcuCalibration, controller: str, estimator: str):
        """Build it.

        Args:
            P: The car's packed parameters (its estimators use the engine maps, wheelbase, ...).
            calibration: The :class:`~dil_app.ecu.ecu.EcuCalibration`.
            controller: A controller registry name or ``module:Class``.
            estimator: ``net`` (the ``oracle`` reads the simulator's state, which an ECU on the far
                side of a bus does not have).

        Raises:
            ValueError: ``estimator`` is not ``net``.
        """
        if estimator != "net":
            raise ValueError("an external ECU has no oracle (it reads the simulator's state): use --estimator net")
        self.P = P
        self.cal = calibration
        self.controller_name = controller
        self.estimator_name = estimator
        self.run: int | None = None
        self.last_tick: int | None = None
        self.ticks = 0
        self.commands = 0
        self.resets = 0
        self.reset()

    def reset(self) -> None:
        """Power up afresh (a new run on the car's side)."""
        cal = self.cal
        self.power_up(self.P, cal, self.controller_name, self.estimator_name)
        self.gear = GearSensor(cal.sensors.gear, cal.sensors.adc)
        self.frames: dict[str, tuple] = {}
        self._last = {IMU_RATE: -1, IMU_AX: -1, LSC_FEEDBACK: -1, HIL_GPS: -1}
        self._t = {IMU_RATE: -math.inf, IMU_AX: -math.inf, LSC_FEEDBACK: -math.inf}
        self.yaw_rate = self.ay = self.ax = 0.0
        self.st_rate = self.st_ax = self.st_fb = 0
        self.feedback = 0.0
        self.wheels = np.zeros(4)
        self.engine = 0.0
        self.gps = 0.0
        self.volts = {name: 0.0 for name in ADC_ORDER}
        self.answer: float = math.nan

    def warm_up(self) -> None:
        """Tick once on an empty set, then power up afresh: ready before the first real set.

        The first tick loads and compiles what the estimators call (the slip network's kernel:
        seconds on a fresh machine, where numba's cache is empty); an ECU that did that on the
        car's first set would miss it. Counts nothing.
        """
        self._compute(0.0)
        self.reset()

    def take(self, name: str, values: tuple) -> None:
        """Keep one decoded frame of the set being received (the newest of each message)."""
        self.frames[name] = values

    def tick(self, tick: int, run: int) -> float | None:
        """The set ``tick`` of run ``run`` is complete: the command to send, None when it was already answered.

        A new run number, or a tick number that went back, powers the ECU up afresh (and the set
        just taken is that run's first); the same tick again (the car resending its first set
        while it waits) gets the same answer.
        """
        if self.run is not None and run == self.run and tick == self.last_tick:
            self.frames = {}
            return self.answer
        if self.run is not None and (run != self.run or self.last_tick is None or tick < self.last_tick):
            frames = self.frames  # the new run's first set, taken before its HIL_Sync said it was one
            self.reset()
            self.frames = frames
            self.resets += 1
        self.run, self.last_tick = run, tick
        t = tick * ECU_PERIOD
        self.answer = self._compute(t)
        self.ticks += 1
        return self.answer

    def _fresh(self, name: str, counter: int) -> bool:
        if counter == self._last[name]:
            return False
        self._last[name] = counter
        return True

    def _compute(self, t: float) -> float:
        """The shaped command [MBengt] for the set received, at ``t`` [s]."""
        rd = self.readings(t)
        return float(self.decide(t, rd, None, self.st_rate | self.st_ax, self.st_fb).shaped)

    def readings(self, t: float) -> Readings:
        """The set received (the frames :meth:`take` kept, then cleared) as the ECU's readings at ``t`` [s].

        A message missing from the set holds its last value; a frame whose alive counter has not
        moved is not fresh (its age goes on growing). Updates the frame ages and status bits
        :meth:`_compute` gives the fault monitor.
        """
        f, self.frames = self.frames, {}
        s = self.cal.sensors
        if IMU_RATE in f:
            yr, ayg, cnt, st = f[IMU_RATE]
            if self._fresh(IMU_RATE, cnt):
                self.yaw_rate, self.ay, self.st_rate, self._t[IMU_RATE] = yr / RAD2DEG, ayg * G, st, t
        if IMU_AX in f:
            axg, cnt, st = f[IMU_AX]
            if self._fresh(IMU_AX, cnt):
                self.ax, self.st_ax, self._t[IMU_AX] = axg * G, st, t
        if LSC_FEEDBACK in f:
            k, st, cnt = f[LSC_FEEDBACK]
            if self._fresh(LSC_FEEDBACK, cnt):
                self.feedback, self.st_fb, self._t[LSC_FEEDBACK] = k, st, t
        if HIL_WHEELS in f:
            self.wheels = np.array(f[HIL_WHEELS], float)
        if HIL_ENGINE in f:
            self.engine = float(f[HIL_ENGINE][0])
        gps_new = False
        if HIL_GPS in f:
            v, cnt = f[HIL_GPS]
            if self._fresh(HIL_GPS, cnt):
                self.gps, gps_new = float(v), True
        if HIL_ADC in f:
            codes = f[HIL_ADC][:5]
            self.volts = {name: int(code) * s.adc.lsb for name, code in zip(ADC_ORDER, codes)}
        t_imu = min(self._t[IMU_RATE], self._t[IMU_AX])
        return Readings(
            t=t, ax=self.ax, ay=self.ay, yaw_rate=self.yaw_rate, imu_age=t - t_imu,
            wheel_speed=self.wheels.copy(), engine_speed=self.engine, gps_speed=self.gps, gps_new=gps_new,
            coupling_feedback=self.feedback, coupling_age=t - self._t[LSC_FEEDBACK],
            **adc_readings(s, dict(self.volts), self.gear, t),
        )


def serve(port: Port, node: EcuNode, stopped: Callable[[], bool], poll: float = 0.1,
          on_run: Callable[[int], None] | None = None) -> None:
    """Answer sensor sets on ``port`` until ``stopped()`` (checked at least every ``poll`` s of wall time).

    Every ``HIL_Sync`` closes a set: the node ticks and one ``LSC_Command`` goes out, stamped
    with the set's simulated time, its alive counter the tick modulo 16. ``on_run(run)`` is
    called at the first set of each run.
    """
    while not stopped():
        got = port.recv(poll)
        if got is None:
            continue
        name, values = got
        if name != HIL_SYNC:
            node.take(name, values)
            continue
        tick, run = int(values[0]), int(values[1])
        new_run = node.run != run or node.last_tick is None or tick < node.last_tick
        cc = node.tick(tick, run)
        if new_run and on_run is not None:
            on_run(run)
        if cc is not None:
            port.send(LSC_COMMAND, tick * ECU_PERIOD, cc, 1, tick & 15)
            node.commands += 1


__all__ = ["ADC_ORDER", "COMMAND_LOST", "HIL_MESSAGES", "BusCounter", "EcuNode", "ExternalEcu", "HilTiming",
           "LatencyHistogram", "Port", "frame_bits", "missing_messages", "open_port", "serve"]
