"""The ECU's CAN bus (thesis 3.1, 3.2.5, 3.4): IMU frames in, coupling command out, feedback in.

Frames are defined in the DBC dil-app ships (``vehicles/can/dil_awd.dbc``: IDs,
signals with scale, offset and unit; read and compiled by
:func:`dil_app.config.can_file.load_can_codecs`, the link takes the compiled codecs) and
travel one of two ways:

* **fast path** (default when no real bus is configured and nothing is logged):
  in-process mailboxes, one per frame ID, written by the sender and read by the
  receiver as the ECU reads its CAN mailboxes. Frames are packed and unpacked by
  codecs compiled once from the DBC (:func:`compile_codec`: each message's bit
  layout becomes one generated function of shifts and masks) that produce the
  same bytes as ``cantools`` (tested), at a few microseconds per tick;
* **bus path**: a python-can ``Bus`` for each side of the link, the sensors /
  coupling side and the ECU side, on the configured interface and channel
  (python-can's ``virtual`` interface in process; ``socketcan``, ``pcan``, ...
  for hardware in the loop), optionally logging every frame to ``.blf`` or
  ``.asc`` through python-can's writers.

Timestamps are simulated time, never the wall clock: every frame carries the
``t`` of the call that sent it, and log files hold those times. On a hardware
interface (whose driver stamps frames with its own clock) a frame's arrival time
is the ``t`` of the receive call that read it.

Freshness: a frame counts as *arrived* only when its message counter moved on
from the last one accepted; a unit that keeps repeating its last frame (hung
firmware, :meth:`CanLink.freeze`) ages like one that went silent, so the fault
monitor (:mod:`dil_app.ecu.faults`) sees both as a timeout.

Tick order used by the runtime and by the micro-benchmark (:func:`bench_tick`, run by
``python -m dil_app.bench --can``)::

    link.send_imu(t, ax, ay, r)            # IMU: 2 frames
    cc = link.receive_coupling(t)          # coupling reads its command (None: no new frame)
    link.send_feedback(t, stiffness, 0)    # coupling answers
    m = link.receive_ecu(t)                # ECU reads its mailboxes
    link.send_command(t, command)          # ECU -> coupling

python-can and cantools are imported only when a bus is opened or a codec is built, so
importing this module costs nothing in the pure ECU core. Nothing here reads a file: the
CAN configuration (``vehicles/ecu/can.yaml``) and the DBC are read by
:mod:`dil_app.config.can_file`.
"""

from __future__ import annotations

import difflib
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from dil_app.errors import ConfigError
from dil_app.schema import quantity

G = 9.80665  # [m/s^2] standard gravity: the IMU's acceleration unit
RAD2DEG = 180.0 / math.pi

# Message names in the DBC; group names accepted by drop() / freeze().
IMU_RATE = "IMU_YawRate_Ay"
IMU_AX = "IMU_Ax"
LSC_COMMAND = "LSC_Command"
LSC_FEEDBACK = "LSC_Feedback"
GROUPS = {"imu": (IMU_RATE, IMU_AX), "coupling": (LSC_FEEDBACK,), "command": (LSC_COMMAND,)}

_IDX = {IMU_RATE: 0, IMU_AX: 1, LSC_COMMAND: 2, LSC_FEEDBACK: 3}
#: The messages the link needs in its DBC.
REQUIRED_MESSAGES = tuple(_IDX)
_INF = math.inf


# --------------------------------------------------------------------------- codecs


@dataclass(frozen=True)
class MessageCodec:
    """One DBC message compiled to two functions over its signals in DBC order."""

    name: str
    frame_id: int
    length: int  # [bytes]
    names: tuple[str, ...]  # signal names, the argument / result order
    encode: Callable[..., bytes]  # encode(*physical values) -> payload; values saturate at min/max
    decode: Callable[[bytes], tuple]  # decode(payload) -> physical values (ints for scale 1, offset 0)
    source: str  # the generated Python, for inspection
    # per signal, names order: (scale, offset, lowest raw, highest raw): the raw range is the
    # signal's bits cut to its DBC minimum / maximum, where encode saturates
    limits: tuple[tuple[float, float, float, float], ...] = ()


def _lit(x: float | int) -> str:
    return repr(x) if isinstance(x, int) else repr(float(x))


def compile_codec(message: Any) -> MessageCodec:
    """Compile a cantools ``Message`` into shift-and-mask encode/decode functions.

    The encoder computes each raw value exactly as cantools does
    (``round((value - offset) / scale)``, banker's rounding), saturates it at the
    signal's minimum/maximum (where cantools would raise) and ORs the fields
    into one integer; the decoder is the inverse (``raw * scale + offset``).
    Intel and Motorola byte orders and signed signals are supported; float and
    multiplexed signals are not (none in dil-app's DBC).
    """
    from cantools.database.utils import start_bit

    n = message.length
    nbits = 8 * n
    args, lines, little, big, outs, limits = [], [], [], [], [], []
    for i, s in enumerate(message.signals):
        if s.is_multiplexer or s.multiplexer_ids:
            raise NotImplementedError(f"{message.name}.{s.name}: multiplexed signals are not supported")
        if s.conversion.is_float:
            raise NotImplementedError(f"{message.name}.{s.name}: float signals are not supported")
        length = s.length
        mask = (1 << length) - 1
        if s.is_signed:
            lo_bits, hi_bits = -(1 << (length - 1)), (1 << (length - 1)) - 1
        else:
            lo_bits, hi_bits = 0, mask
        scale, offset = s.scale, s.offset
        identity = scale == 1 and offset == 0
        conv = s.conversion
        lo = lo_bits if s.minimum is None else max(lo_bits, round(conv.numeric_scaled_to_raw(s.minimum)))
        hi = hi_bits if s.maximum is None else min(hi_bits, round(conv.numeric_scaled_to_raw(s.maximum)))
        limits.append((float(scale), float(offset), float(lo), float(hi)))
        if s.byte_order == "little_endian":
            shift = s.start
            little.append(f"r{i}{' & ' + hex(mask) if s.is_signed else ''}) << {shift}")
            src = "xl"
        else:
            shift = nbits - start_bit(s) - length
            big.append(f"r{i}{' & ' + hex(mask) if s.is_signed else ''}) << {shift}")
            src = "xb"
        v = f"v{i}"
        args.append(v)
        if identity:
            x = v
        else:
            x = "x"
            lines.append(f"    x = ({v} - {_lit(offset)}) / {_lit(scale)}")
        lines.append(f"    r{i} = {lo} if not {x} >= {lo} else ({hi} if {x} > {hi} else round({x}))")
        field = f"({src} >> {shift} & {hex(mask)})" if shift else f"({src} & {hex(mask)})"
        if s.is_signed:
            sign = 1 << (length - 1)
            field = f"(({field} ^ {hex(sign)}) - {hex(sign)})"
        outs.append(field if identity else f"{field} * {_lit(scale)} + {_lit(offset)}")
    little = [f"({p}" for p in little]
    big = [f"({p}" for p in big]
    if little and big:
        lsb = f"int.from_bytes(({' | '.join(little)}).to_bytes({n}, 'little'), 'big')"
        ret = f"    return (({' | '.join(big)}) | {lsb}).to_bytes({n}, 'big')"
    elif big:
        ret = f"    return ({' | '.join(big)}).to_bytes({n}, 'big')"
    else:
        ret = f"    return ({' | '.join(little) or '0'}).to_bytes({n}, 'little')"
    enc = [f"def encode({', '.join(args)}):", *lines, ret]
    dec = ["def decode(data):"]
    if little:
        dec.append("    xl = int.from_bytes(data, 'little')")
    if big:
        dec.append("    xb = int.from_bytes(data, 'big')")
    dec.append(f"    return ({', '.join(outs)}{',' if len(outs) == 1 else ''})")
    source = "\n".join(enc) + "\n\n" + "\n".join(dec) + "\n"
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<codec {message.name}>", "exec"), namespace)  # noqa: S102 - our own text
    return MessageCodec(
        name=message.name,
        frame_id=message.frame_id,
        length=n,
        names=tuple(s.name for s in message.signals),
        encode=namespace["encode"],
        decode=namespace["decode"],
        source=source,
        limits=tuple(limits),
    )


# --------------------------------------------------------------------------- configuration


@dataclass(frozen=True)
class CanConfig:
    """Where the ECU's CAN frames travel (``vehicles/ecu/can.yaml``)."""

    interface: str = "virtual"  # python-can interface name: virtual, socketcan, pcan, vector, kvaser, ...
    channel: str | None = None  # interface channel (vcan0, PCAN_USBBUS1, 0); None: a private virtual channel
    bitrate: int = quantity("bit/s", gt=0, le=10_000_000, default=500_000,
                            doc="thesis 3.1: 500 kbit/s; classic CAN <= 1 Mbit/s, CAN FD data <= 8")
    log_file: str | None = None  # None, or a .blf / .asc file receiving every frame (forces the bus path)
    fast: bool = True  # in-process mailboxes when the interface is virtual and nothing is logged
    # hardware in the loop (dil_app.ecu.hil): a command frame later than this, or missing, puts the
    # coupling in its safe state; 5 ECU periods, the coupling_timeout of vehicles/ecu/faults.yaml
    watchdog_timeout: float = quantity("s", gt=0.0, le=10.0, default=0.050,
                                       doc="5 missed 10 ms commands; a wall-time bound on the external ECU")
    connect_timeout: float = quantity("s", gt=0.0, le=3600.0, default=30.0,
                                      doc="how long the first sensor set waits for the external ECU")
    dbc: str | None = None  # the DBC the frames are defined by; None: the shipped vehicles/can/dil_awd.dbc

    def validate(self, file: str, path: str = "") -> None:
        """Check the interface name and the log suffix against python-can's registries."""
        import can
        from can.io.logger import MESSAGE_WRITERS

        def where(name: str) -> str:
            return f"{path}.{name}" if path else name

        known = sorted(can.interfaces.VALID_INTERFACES)
        if self.interface not in can.interfaces.VALID_INTERFACES:
            close = difflib.get_close_matches(self.interface, known, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            msg = f"unknown CAN interface '{self.interface}'{hint}; known: {', '.join(known)}"
            raise ConfigError(file, where("interface"), msg)
        if self.log_file is not None:
            suffix = Path(self.log_file).suffix.lower()
            if suffix not in MESSAGE_WRITERS:
                others = ", ".join(s for s in sorted(MESSAGE_WRITERS) if s not in (".blf", ".asc"))
                msg = f"cannot log CAN frames to '{suffix or self.log_file}' files; use .blf or .asc"
                raise ConfigError(file, where("log_file"), f"{msg} (python-can also writes {others})")

    @property
    def uses_bus(self) -> bool:
        """True when frames go through python-can (a real interface, logging, or ``fast: false``)."""
        return not (self.fast and self.interface == "virtual" and self.log_file is None)


# --------------------------------------------------------------------------- opening a bus

#: Interfaces whose channel is a device file (a serial port, a pseudo-terminal): opened with an
#: exclusive lock, so that a second process on the same channel is refused, not interleaved.
DEVICE_INTERFACES = ("serial", "slcan")
_locks: dict[int, int] = {}  # id(bus) -> the locked descriptor of its device


def _lock_device(cfg: CanConfig, channel: Any, source: str) -> int | None:
    """Lock a serial device for this process alone (as pyserial's ``exclusive``); its descriptor."""
    import fcntl
    import os

    if cfg.interface not in DEVICE_INTERFACES or not isinstance(channel, str) or "://" in channel:
        return None
    path = channel.split("@", 1)[0]
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as e:
        msg = f"cannot open CAN interface '{cfg.interface}' channel '{channel}': {e.strerror}"
        raise ConfigError(source, "channel", msg) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        msg = f"CAN interface '{cfg.interface}' channel '{channel}' is in use by another process"
        raise ConfigError(source, "channel", msg) from None
    try:  # a fresh start: nothing another run left in the line's queues
        import termios

        termios.tcflush(fd, termios.TCIOFLUSH)
    except (ImportError, OSError):
        pass  # not a terminal: nothing queued to drop
    return fd


def open_bus(cfg: CanConfig, source: str = "<code>") -> Any:
    """A python-can bus on ``cfg``'s interface and channel (release it with :func:`close_bus`).

    ``virtual`` keeps the senders' timestamps; the others get ``cfg.bitrate`` (``serial`` has no
    CAN bitrate: it is a byte stream to an adapter or to the other end of a pseudo-terminal).
    A device channel of ``serial`` / ``slcan`` is locked for this process (a second user is refused).

    Raises:
        ConfigError: One line naming ``source`` and the field: an unknown interface, a missing
            driver or device, a channel in use.
    """
    import can

    cfg.validate(source)
    channel: Any = cfg.channel
    kwargs: dict[str, Any] = {"receive_own_messages": False}
    if cfg.interface == "virtual":
        kwargs["preserve_timestamps"] = True
    elif cfg.interface == "serial":
        kwargs = {"timeout": 0.005}  # the wait for the rest of a frame once its first byte came
    else:
        kwargs["bitrate"] = cfg.bitrate
        if isinstance(channel, str) and channel.isdigit():
            channel = int(channel)
    if cfg.interface != "virtual" and channel is None:
        raise ConfigError(source, "channel", f"CAN interface '{cfg.interface}' needs a channel")
    lock = _lock_device(cfg, channel, source)
    # python-can backends raise any of these for a missing driver, device or channel
    errors = (can.CanError, NotImplementedError, OSError, ValueError, TypeError, ImportError,
              AttributeError)
    try:
        bus = can.Bus(interface=cfg.interface, channel=channel, ignore_config=True, **kwargs)
    except errors as e:
        if lock is not None:
            import os

            os.close(lock)
        detail = " ".join(str(e).split()) or type(e).__name__
        msg = f"cannot open CAN interface '{cfg.interface}' channel '{channel}': {detail}"
        raise ConfigError(source, "interface", msg) from None
    if lock is not None:
        _locks[id(bus)] = lock
    return bus


def close_bus(bus: Any) -> None:
    """Shut a bus of :func:`open_bus` down and release its device lock."""
    import os

    try:
        bus.shutdown()
    finally:
        fd = _locks.pop(id(bus), None)
        if fd is not None:
            os.close(fd)


def open_logger(cfg: CanConfig, source: str = "<code>") -> Any:
    """python-can's writer for ``cfg.log_file`` (None without one).

    Raises:
        ConfigError: The file cannot be written.
    """
    if cfg.log_file is None:
        return None
    import can

    try:
        return can.Logger(cfg.log_file)
    except (OSError, ValueError) as e:
        detail = getattr(e, "strerror", None) or str(e)
        raise ConfigError(source, "log_file", f"cannot write {cfg.log_file}: {detail}") from None


# --------------------------------------------------------------------------- the link

_channel_ids = itertools.count(1)


class CanLink:
    """Both ends of the ECU's CAN bus: IMU and coupling on one side, the ECU on the other.

    All times [s] are simulated. Physical units at the API: ax, ay [m/s^2] and
    yaw rate [rad/s] (ISO 8855), stiffness [MBengt]; the DBC carries g and deg/s
    as the Bosch IMU does. Values beyond a signal's range saturate at it.
    """

    def __init__(
        self, config: CanConfig | None, codecs: Mapping[str, MessageCodec], *, source: str | None = None
    ):
        """Open the link.

        Args:
            config: Where the frames travel; None: the fast in-process link.
            codecs: The DBC's compiled codecs by message name
                (:func:`dil_app.config.can_file.load_can_codecs`); must hold
                :data:`REQUIRED_MESSAGES`.
            source: The configuration's file, for error messages (default: the one it was
                loaded from, or ``<code>``).

        Raises:
            ConfigError: A bus that cannot be opened, or a log file that cannot be written.
        """
        self.config = cfg = config if config is not None else CanConfig()
        self._source = source or getattr(cfg, "_file", "<code>")
        missing = [name for name in REQUIRED_MESSAGES if name not in codecs]
        if missing:
            raise ValueError(f"the CAN codecs lack message(s) {', '.join(missing)}")
        self.codecs = codecs
        self._enc = [codecs[n].encode for n in _IDX]
        self._dec = [codecs[n].decode for n in _IDX]
        self._ids = [codecs[n].frame_id for n in _IDX]
        self._lens = [codecs[n].length for n in _IDX]
        self._by_id = {fid: i for i, fid in enumerate(self._ids)}
        self._c_imu = self._c_cmd = self._c_fb = 0  # next message counters (modulo 16)
        self._plain = True  # fast path with no fault injected: senders write the mailboxes directly
        self._last_tx: list[bytes | None] = [None] * 4  # last payload sent, repeated while frozen
        self._drop: list[list[tuple[float, float]]] = [[], [], [], []]
        self._freeze: list[list[tuple[float, float]]] = [[], [], [], []]
        # mailboxes: latest unread frame (payload, arrival time) per frame, on the receiving side
        self._mb: list[tuple[bytes, float] | None] = [None] * 4
        # the ECU's view: latest fresh values, their arrival times and last counters
        self._yaw_rate = self._ay = self._ax = 0.0
        self._st_rate = self._st_ax = 0
        self._t_rate = self._t_ax = self._t_fb = -_INF
        self._stiffness = 0.0
        self._st_fb = 0
        self._last_cnt = [-1, -1, -1, -1]
        self._closed = False
        self._bus_tx = self._bus_rx = None  # sensors/coupling side, ECU side
        self._writer = None
        self._tx_ids: set[int] = set()
        self._message = None
        self._stamped = True  # frames keep the sender's simulated timestamp (virtual bus)
        if cfg.uses_bus:
            self._open_bus()
            self._plain = False

    # ---- bus path ----------------------------------------------------------------------------

    def _open_bus(self) -> None:
        import can

        cfg = self.config
        if cfg.interface == "virtual" and cfg.channel is None:
            cfg = CanConfig(interface="virtual", channel=f"dil_awd_{next(_channel_ids)}", bitrate=cfg.bitrate,
                            log_file=cfg.log_file, fast=cfg.fast)
        self._stamped = cfg.interface == "virtual"
        self._bus_tx = open_bus(cfg, self._source)
        try:
            self._bus_rx = open_bus(cfg, self._source)
            self._writer = open_logger(cfg, self._source)
        except BaseException:
            self._shutdown_buses()
            raise
        self._message = can.Message

    def _shutdown_buses(self) -> None:
        for bus in (self._bus_tx, self._bus_rx):
            if bus is not None:
                close_bus(bus)
        self._bus_tx = self._bus_rx = None

    def _bus_send(self, bus: Any, i: int, data: bytes, t: float) -> None:
        msg = self._message(
            timestamp=t, arbitration_id=self._ids[i], is_extended_id=False, data=data, is_rx=False
        )
        self._tx_ids.add(self._ids[i])
        if self._writer is not None:
            self._writer.on_message_received(msg)
        bus.send(msg)

    def _drain(self, bus: Any, t: float, limit: int = 1000) -> None:
        """Move every frame waiting on ``bus`` into the mailboxes (latest per frame ID wins)."""
        by_id, lens, mb = self._by_id, self._lens, self._mb
        for _ in range(limit):
            msg = bus.recv(0.0)
            if msg is None:
                return
            i = by_id.get(msg.arbitration_id)
            if msg.arbitration_id not in self._tx_ids and self._writer is not None:
                msg.timestamp = t  # a hardware node's frame: log it at simulated time
                self._writer.on_message_received(msg)
            if i is None or len(msg.data) != lens[i] or msg.is_error_frame or msg.is_remote_frame:
                continue
            mb[i] = (bytes(msg.data), msg.timestamp if self._stamped else t)

    # ---- sending -------------------------------------------------------------------------------

    def _gate(self, i: int, t: float, data: bytes) -> bytes | None:
        """Apply fault injection: None if frame ``i`` is dropped at ``t``, else the payload to send."""
        for a, b in self._drop[i]:
            if a <= t < b:
                return None
        for a, b in self._freeze[i]:
            if a <= t < b and self._last_tx[i] is not None:
                return self._last_tx[i]
        self._last_tx[i] = data
        return data

    def _put(self, i: int, t: float, data: bytes, side_tx: bool) -> None:
        if self._drop[i] or self._freeze[i]:
            data = self._gate(i, t, data)
            if data is None:
                return
        if self._bus_tx is None:
            self._mb[i] = (data, t)
        else:
            self._bus_send(self._bus_tx if side_tx else self._bus_rx, i, data, t)

    def send_imu(self, t: float, ax: float, ay: float, r: float, status: int = 0) -> None:
        """IMU: both frames at ``t``: ax, ay [m/s^2], yaw rate r [rad/s].

        ``status``: bit0 yaw rate invalid, bit1 ay invalid, bit2 initialising, bit3 internal
        fault (IMU_Status1); bit4 ax invalid, sent with bits 2-3 as IMU_Status2.
        """
        c = self._c_imu
        self._c_imu = (c + 1) & 15
        enc = self._enc
        d0 = enc[0](r * RAD2DEG, ay / G, c, status & 15)
        d1 = enc[1](ax / G, c, (status >> 4 & 1) | (status & 0b1100))
        if self._plain:
            mb = self._mb
            mb[0] = (d0, t)
            mb[1] = (d1, t)
        else:
            self._put(0, t, d0, True)
            self._put(1, t, d1, True)

    def send_feedback(self, t: float, stiffness: float, status: int = 0) -> None:
        """Coupling: actual stiffness [MBengt] and status bits (DBC ``LSC_Status``) at ``t``."""
        c = self._c_fb
        self._c_fb = (c + 1) & 15
        d = self._enc[3](stiffness, status, c)
        if self._plain:
            self._mb[3] = (d, t)
        else:
            self._put(3, t, d, True)

    def send_command(self, t: float, cc: float, valid: bool = True) -> None:
        """ECU: stiffness command Cc [MBengt] (0-5000) at ``t``; ``valid`` False asks for the default."""
        c = self._c_cmd
        self._c_cmd = (c + 1) & 15
        d = self._enc[2](cc, 1 if valid else 0, c)
        if self._plain:
            self._mb[2] = (d, t)
        else:
            self._put(2, t, d, False)

    # ---- receiving -----------------------------------------------------------------------------

    def receive_ecu(self, t: float) -> dict[str, float]:
        """What the ECU's mailboxes hold at ``t``: latest fresh IMU values and coupling feedback.

        Keys: ``ax``, ``ay`` [m/s^2], ``yaw_rate`` [rad/s], ``imu_status`` (bits of both
        frames), ``imu_time`` [s] arrival of the older of the two IMU frames,
        ``imu_age`` [s] = t - imu_time (inf before the first frame), ``coupling_feedback``
        [MBengt], ``coupling_status``, ``coupling_time``, ``coupling_age`` [s].
        """
        mb = self._mb
        if self._bus_rx is not None:
            self._drain(self._bus_rx, t)
        e = mb[0]
        if e is not None:
            mb[0] = None
            yr, ayg, cnt, st = self._dec[0](e[0])
            if cnt != self._last_cnt[0]:
                self._last_cnt[0] = cnt
                self._yaw_rate = yr / RAD2DEG
                self._ay = ayg * G
                self._st_rate = st
                self._t_rate = e[1]
        e = mb[1]
        if e is not None:
            mb[1] = None
            axg, cnt, st = self._dec[1](e[0])
            if cnt != self._last_cnt[1]:
                self._last_cnt[1] = cnt
                self._ax = axg * G
                self._st_ax = st
                self._t_ax = e[1]
        e = mb[3]
        if e is not None:
            mb[3] = None
            k, st, cnt = self._dec[3](e[0])
            if cnt != self._last_cnt[3]:
                self._last_cnt[3] = cnt
                self._stiffness = k
                self._st_fb = st
                self._t_fb = e[1]
        t_imu = self._t_rate if self._t_rate < self._t_ax else self._t_ax
        return {
            "ax": self._ax,
            "ay": self._ay,
            "yaw_rate": self._yaw_rate,
            "imu_status": self._st_rate | self._st_ax,
            "imu_time": t_imu,
            "imu_age": t - t_imu,
            "coupling_feedback": self._stiffness,
            "coupling_status": self._st_fb,
            "coupling_time": self._t_fb,
            "coupling_age": t - self._t_fb,
        }

    def receive_coupling(self, t: float) -> float | None:
        """The command [MBengt] of a fresh LSC_Command frame, or None (none, stale, or CmdValid = 0)."""
        if self._bus_tx is not None:
            self._drain(self._bus_tx, t)
        e = self._mb[2]
        if e is None:
            return None
        self._mb[2] = None
        cc, valid, cnt = self._dec[2](e[0])
        if cnt == self._last_cnt[2]:
            return None
        self._last_cnt[2] = cnt
        return cc if valid else None

    # ---- fault injection -----------------------------------------------------------------------

    def _windows(self, group: str, start_t: float, end_t: float) -> list[int]:
        if group not in GROUPS:
            raise ValueError(f"unknown frame group {group!r}; known: {', '.join(GROUPS)}")
        if not end_t > start_t:
            raise ValueError(f"empty fault window [{start_t}, {end_t})")
        return [_IDX[name] for name in GROUPS[group]]

    def drop(self, group: str, start_t: float, end_t: float) -> None:
        """Stop the frames of ``group`` ("imu", "coupling" feedback, "command") for start_t <= t < end_t."""
        for i in self._windows(group, start_t, end_t):
            self._drop[i].append((float(start_t), float(end_t)))
        self._plain = False

    def freeze(self, group: str, start_t: float, end_t: float) -> None:
        """Make ``group`` repeat its last frame (same counter, same values) for start_t <= t < end_t."""
        for i in self._windows(group, start_t, end_t):
            self._freeze[i].append((float(start_t), float(end_t)))
        self._plain = False

    # ---- lifetime ------------------------------------------------------------------------------

    @property
    def uses_bus(self) -> bool:
        """Whether frames go over a python-can bus (False: the in-process link)."""
        return self._bus_tx is not None

    def close(self) -> None:
        """Flush and close the log file and shut the buses down (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._writer is not None:
            self._writer.stop()
            self._writer = None
        self._shutdown_buses()

    def __enter__(self) -> CanLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------- micro-benchmark


def bench_tick(link: CanLink, n: int) -> float:
    """Wall time per tick [us] of one ECU period's traffic: 2 IMU frames, command, feedback.

    Args:
        link: The link to time.
        n: Ticks to run.

    Returns:
        Microseconds of wall time per tick (the mean over ``n``).
    """
    import time

    dt = 0.010
    stiffness = 0.0
    t0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        link.send_imu(t, 1.0 + 1e-4 * k, -3.0, 0.25)
        cc = link.receive_coupling(t)
        if cc is not None:
            stiffness = cc
        link.send_feedback(t, stiffness, 0)
        m = link.receive_ecu(t)
        link.send_command(t, 1000.0 + m["ax"], True)
    return (time.perf_counter() - t0) / n * 1e6
