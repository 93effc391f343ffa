"""MoTeC i2's native log: a recorded lap as an ``.ld`` file (``dil export LAP --ld OUT.ld``).

MoTeC does not publish the ``.ld`` format. This writer follows the layout reverse-engineered
from MoTeC's own sample logs and Assetto Corsa Competizione's by gotzl/ldparser
(https://github.com/gotzl/ldparser, ``ldparser.py`` at commit 776d393, 2023) and the placement
of the header's blocks that stevendaniluk/MotecLogGenerator (``motec_log.py``) found the same
in every MoTeC file it inspected and whose files i2 Standard and i2 Pro open. Only the fields
below are known; everything else is written as zeros, as those writers do. All integers are
little-endian; text fields are ASCII, NUL-padded, at most their size less one byte.

File layout (byte offsets):

* ``0``: the header, 1762 bytes (:data:`_HEAD`);
* ``1762``: the vehicle block (id, weight, type, comment);
* ``5078``: the venue block (its name; a 16-bit pointer to the vehicle block);
* ``8180``: the event block (name, session, long comment; a 16-bit pointer to the venue block);
* ``11336``: one 124-byte channel block per channel (:data:`_CHANNEL`), a doubly linked list
  (previous / next block offsets, 0 at either end), each with its samples' offset and count,
  data type, frequency [Hz, whole, 16 bit], the conversion ``value = (raw / scale *
  10**-dec_places + shift) * mul`` (here 0, 1, 1, 0: the raw value), name (31 characters),
  short name (7) and unit (11);
* after the channel blocks: each channel's samples, one channel after the other.

What is written: every vehicle output (but ``time``: i2's own time axis is the sample index
over the frequency, starting at the lap's first row) and every driver input at the model rate
or ``rate_hz``, and the ECU's signals at the ECU's own rate (10 ms: 100 Hz), with the names and
units of the CSV export (:func:`dil_app.record.recording.export_csv`). Each as float32 (data
type 0x07, 4 bytes): it holds every recorded quantity to 7 significant digits and integers
(gear, fault flags) exactly up to 2**24; MoTeC's integer types with a scale would save 2
bytes a sample for a few channels at the cost of a second code path no i2 here can check.
Resampling holds the latest sample at or before each time, as the CSV export does (exact
decimation for rates that divide the model rate); an ECU channel holds its latest tick at or
before each of its sample times from the lap's first row (the first tick's value before it).

Text from the lap's metadata: driver, vehicle (the vehicle file's name; its file stem as the
type, the first 16 hex digits of its sha256 as the vehicle comment), venue (the course, or
the maneuver), the date and time the run was started (UTC, as the CSV export), event
``dil-app <kind>``, session ``lap N``, a short comment (lap time and validity) and a long
one (controller, model time of the first row, the source file). i2 shows no channel data
for a log whose driver, vehicle, venue or session is empty (MotecLogGenerator's finding), so
an empty one becomes ``Unknown``. Not written: the ``.ldx`` side file (i2's lap markers and
beacons), the vehicle's weight (0: not recorded in a lap's metadata).
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from dil_app.errors import DilError
from dil_app.record import channels as CH
from dil_app.record.recording import RecordedLap, RecordingError
from dil_app.vehicle import layout as L

# ------------------------------------------------------------------------------ the layout

# where the blocks go [byte offset] (MotecLogGenerator's constants, found in MoTeC's own files)
VEHICLE_AT = 1762  # right after the 1762-byte header
VENUE_AT = 5078
EVENT_AT = 8180
CHANNELS_AT = 11336
CHANNEL_SIZE = 124  # [bytes] one channel block

# (field, offset [byte], struct code or text size) of each block: ldparser's formats as offsets
_HEAD = {
    "marker": (0, "<I"),  # 0x40
    "channels_ptr": (8, "<I"),  # first channel block
    "data_ptr": (12, "<I"),  # first channel's samples
    "event_ptr": (36, "<I"),
    "unknown_1": (64, "<H"),  # 1, 0x4240, 0xF in MoTeC's sample files (meaning unknown)
    "unknown_2": (66, "<H"),
    "unknown_3": (68, "<H"),
    "device_serial": (70, "<I"),  # 0x1F44 (8004), device "ADL", version 420: an ADL logger
    "device_type": (74, 8),
    "device_version": (82, "<H"),
    "unknown_4": (84, "<H"),  # 0xADB0
    "channel_count": (86, "<I"),
    "date": (94, 16),  # dd/mm/yyyy
    "time": (126, 16),  # HH:MM:SS
    "driver": (158, 64),
    "vehicle": (222, 64),
    "venue": (350, 64),
    "pro_logging": (1502, "<I"),  # 0xC81A4: the "Pro logging" mark that lets i2 Standard open it
    "short_comment": (1572, 64),
}
HEAD_SIZE = 1762
_VEHICLE = {"id": (0, 64), "weight": (192, "<I"), "type": (196, 32), "comment": (228, 32)}  # 260 bytes
_VENUE = {"name": (0, 64), "vehicle_ptr": (1098, "<H")}  # 1100 bytes
_EVENT = {"name": (0, 64), "session": (64, 64), "comment": (128, 1024), "venue_ptr": (1152, "<H")}  # 1154
_CHANNEL = {
    "prev": (0, "<I"), "next": (4, "<I"), "data_ptr": (8, "<I"), "count": (12, "<I"),
    "id": (16, "<H"),  # 0x2EE1 + the channel's index, as MoTeC's files number them
    "type_class": (18, "<H"),  # 0x07 floating point (0x03 int16, 0x05 int32)
    "type_size": (20, "<H"),  # bytes per sample: 4 float32 (2 float16)
    "frequency": (22, "<H"),  # [Hz]
    "shift": (24, "<h"), "mul": (26, "<h"), "scale": (28, "<h"), "dec_places": (30, "<h"),
    "name": (32, 32), "short_name": (64, 8), "unit": (72, 12),
}
_FLOAT32 = (0x07, 4)
MAX_FREQUENCY = 65535  # [Hz] the frequency field is 16 bits
UNKNOWN = "Unknown"  # what an empty driver, vehicle, venue or session becomes (i2 needs them)
_ASCII = {"°": "deg", "µ": "u", "²": "^2", "³": "^3", "Ω": "ohm", "ä": "ae", "ö": "oe", "ü": "ue",
          "Ä": "Ae", "Ö": "Oe", "Ü": "Ue", "ß": "ss", "é": "e", "è": "e", "á": "a", "à": "a"}


def _put(buf: bytearray, base: int, block: dict, **values: object) -> None:
    """Write ``values`` into the block of ``buf`` at ``base`` by its field table."""
    for field, value in values.items():
        offset, code = block[field]
        if isinstance(code, int):  # a text field of ``code`` bytes, NUL-terminated
            raw = str(value).encode("ascii")
            if len(raw) >= code:
                raise ValueError(f"{field}: {len(raw)} bytes do not fit in {code - 1}")
            buf[base + offset:base + offset + len(raw)] = raw
        else:
            struct.pack_into(code, buf, base + offset, value)


def ascii_text(text: object, size: int) -> str:
    """``text`` as it fits a ``size``-byte text field: ASCII (a few symbols spelled out, others ``?``), cut to ``size - 1``."""
    s = str(text)
    for k, v in _ASCII.items():
        s = s.replace(k, v)
    s = s.encode("ascii", "replace").decode("ascii")
    s = " ".join(s.replace("\0", " ").split())  # no NUL, line breaks or tabs inside a field
    return s[:size - 1]


# ------------------------------------------------------------------------------ the channels

@dataclass(frozen=True)
class LdChannel:
    """One channel as it goes into the file: name, short name, unit, frequency [Hz], float32 samples."""

    name: str
    short_name: str
    unit: str
    frequency: int
    samples: np.ndarray


def _rate(t: np.ndarray, what: str, path: Path) -> int:
    """The whole-Hz rate of the uniform time base ``t`` [s], else a RecordingError."""
    if len(t) < 2:
        raise RecordingError(path, f"{what}: {len(t)} sample(s), too few to give MoTeC a frequency")
    f = 1.0 / float(np.median(np.diff(t)))
    if not (math.isfinite(f) and abs(f - round(f)) < 1e-6 * f and 1 <= round(f) <= MAX_FREQUENCY):
        raise RecordingError(path, f"{what}: a {f:.6g} Hz time base is not a whole number of Hz "
                                   f"from 1 to {MAX_FREQUENCY} (MoTeC .ld frequencies are)")
    return int(round(f))


def check_rate(rate_hz: float | None) -> int | None:
    """``rate_hz`` as MoTeC's whole-Hz frequency (None stays None), else a one-line DilError naming ``--rate``."""
    if rate_hz is None:
        return None
    ok = math.isfinite(rate_hz) and rate_hz == round(rate_hz) and 1 <= rate_hz <= MAX_FREQUENCY
    if not ok:
        raise DilError(f"--rate: a MoTeC .ld channel's frequency is a whole number of Hz from 1 to "
                       f"{MAX_FREQUENCY}, got {rate_hz:g}")
    return int(rate_hz)


def _held(t: np.ndarray, t0: float, rate: int, n: int, tol: float) -> np.ndarray:
    """Index of the latest sample of ``t`` at or before each of ``t0 + k / rate`` (k < n); 0 before the first."""
    grid = t0 + np.arange(n) / rate
    return np.clip(np.searchsorted(t, grid + tol, side="right") - 1, 0, len(t) - 1)


def short_names(names: list[str]) -> list[str]:
    """MoTeC's 7-character short names, distinct: the name if it fits, else 3 letters a word and the corner.

    ``axle_torque_f`` -> ``axltorf``, ``fz_fl`` -> ``fz_fl``, ``ecu_cmd_shaped`` -> ``ecucmds``;
    a clash gets a digit in its last place.
    """
    out: list[str] = []
    corners = set(L.CORNERS) | {"f", "r"}
    for name in names:
        if len(name) <= 7:
            s = name
        else:
            words = [w for w in name.split("_") if w]
            tail = words.pop() if len(words) > 1 and words[-1] in corners else ""
            s = ("".join(w[:3] for w in words)[:7 - len(tail)] + tail)[:7]
        k, base = 1, s
        while s in out:
            s = base[:6] + str(k % 10) if k < 10 else base[:5] + str(k)
            k += 1
        out.append(s)
    return out


def ld_channels(lap: RecordedLap, rate_hz: float | None = None) -> list[LdChannel]:
    """The channels of ``lap`` as :func:`write_ld` writes them (vehicle at ``rate_hz`` or the model rate, ECU at its own).

    Args:
        lap: The lap, from :func:`dil_app.record.recording.read_lap`.
        rate_hz: Frequency of the vehicle channels [Hz, whole]; None: the lap's model rate.

    Returns:
        Every output (but ``time``), every input ``u_*`` and every ECU signal ``ecu_*``, in the CSV's order.

    Raises:
        DilError: ``rate_hz`` is not a whole number of Hz from 1 to 65535.
        RecordingError: The lap has too few samples, a time base that is not a whole number of
            Hz, or a channel whose name or unit does not fit MoTeC's fields.
    """
    rate = check_rate(rate_hz)
    t = np.asarray(lap.t, float)
    model = _rate(t, "vehicle channels", lap.path)
    rate = rate or model
    t0 = float(t[0])
    tol = 1e-3 / max(rate, model)  # [s] a thousandth of a sample: above the summed float error of t
    if rate == model and np.allclose(np.diff(t), 1.0 / model, rtol=0, atol=tol):
        idx = np.arange(len(t))  # the recorded rows themselves
    else:
        idx = _held(t, t0, rate, int(math.floor((t[-1] - t0) * rate + 1e-3)) + 1, tol)
    cols = [(n, lap.units.get(n, u), lap.channels[n]) for n, u in L.output_columns()[1:]]
    cols += [(n, lap.units.get(n, u), lap.channels[n]) for n, u, _d in CH.input_channels()]
    rates = [rate] * len(cols)
    samples = [np.asarray(c[idx], np.float32) for _n, _u, c in cols]
    if lap.ecu and lap.ecu_t is not None and len(lap.ecu_t):
        et = np.asarray(lap.ecu_t, float)
        er = _rate(et, "ECU channels", lap.path)
        e_idx = _held(et, t0, er, int(math.floor((t[-1] - t0) * er + 1e-3)) + 1, tol)
        for name, unit, _d in CH.ecu_channels()[1:]:
            mdf = CH.ecu_mdf_name(name)
            cols.append((mdf, lap.units.get(mdf, unit), lap.ecu[name]))
            rates.append(er)
            samples.append(np.asarray(np.asarray(lap.ecu[name])[e_idx], np.float32))
    names = [n for n, _u, _c in cols]
    for n, u, _c in cols:
        for what, text, size in (("name", n, 32), ("unit", u, 12)):
            if ascii_text(text, size) != text:
                raise RecordingError(lap.path, f"channel {n}: its {what} {text!r} does not fit MoTeC's "
                                               f"{size - 1}-character ASCII field")
    return [LdChannel(n, s, u, r, x) for (n, u, _c), s, r, x in
            zip(cols, short_names(names), rates, samples, strict=True)]


# ------------------------------------------------------------------------------ the text

def _when(lap: RecordedLap) -> datetime:
    """When the lap's run started (``created_utc``), else the lap file's modification time, in UTC."""
    try:
        return datetime.fromisoformat(str(lap.meta.get("created_utc", ""))).astimezone(timezone.utc)
    except ValueError:
        try:
            return datetime.fromtimestamp(lap.path.stat().st_mtime, timezone.utc)
        except OSError:
            return datetime.fromtimestamp(0, timezone.utc)


def _controller(meta: dict) -> str:
    """The Haldex command's source in a few words (``ECU svc, estimator net``, ``fixed 0 MBengt``)."""
    c = meta.get("coupling") or {}
    kind = c.get("type", "")
    if kind == "ecu":
        return f"ECU {c.get('controller', '?')}" + (f", estimator {c['estimator']}" if c.get("estimator") else "")
    if kind == "fixed":
        return f"fixed {c.get('command', 0):g} MBengt"
    return str(kind or "unknown")


def header_text(lap: RecordedLap) -> dict[str, str]:
    """The text fields :func:`write_ld` fills, from the lap's metadata, as they are written (ASCII, cut to fit).

    Keys: ``driver``, ``vehicle``, ``venue``, ``date``, ``time``, ``short_comment``, ``event``,
    ``session``, ``comment``, ``vehicle_type``, ``vehicle_comment``.
    """
    m = lap.meta
    veh = m.get("vehicle") or {}
    course = m.get("course") or {}
    when = _when(lap)
    tl = m.get("time")
    lap_time = f"{tl:.3f} s" if isinstance(tl, (int, float)) and math.isfinite(tl) else "DNF"
    valid = "valid" if m.get("valid") else "invalid"
    number = m.get("number", "")
    t0 = float(lap.t[0]) if len(lap.t) else math.nan
    comment = (f"lap {number}: {lap_time}, {valid}, {m.get('reason', '')}; Haldex command: {_controller(m)}; "
               f"log time 0 is model time {t0:.3f} s; run started {when:%Y-%m-%d %H:%M:%S} UTC; "
               f"vehicle file {veh.get('path', '')} sha256 {veh.get('sha256', '')}; "
               f"written by dil-app {m.get('dil_version', '')} from {lap.path.name}")
    text = {
        "driver": (m.get("driver"), 64), "vehicle": (veh.get("name"), 64),
        "venue": (course.get("name") or m.get("maneuver"), 64),
        "date": (f"{when:%d/%m/%Y}", 16), "time": (f"{when:%H:%M:%S}", 16),
        "short_comment": (f"lap {number} {lap_time} {valid}", 64),
        "event": (f"dil-app {m.get('kind', '')}".strip(), 64), "session": (f"lap {number}", 64),
        "comment": (comment, 1024), "vehicle_type": (Path(str(veh.get("path", ""))).stem, 32),
        "vehicle_comment": (f"sha256 {str(veh.get('sha256', ''))[:16]}" if veh.get("sha256") else "", 32),
    }
    out = {k: ascii_text(v if v is not None else "", size) for k, (v, size) in text.items()}
    for k in ("driver", "vehicle", "venue", "session"):
        out[k] = out[k] or UNKNOWN
    return out


# ------------------------------------------------------------------------------ the file

def ld_bytes(lap: RecordedLap, rate_hz: float | None = None) -> bytes:
    """The ``.ld`` file of ``lap`` (see the module docstring), built in memory.

    Args:
        lap: The lap, from :func:`dil_app.record.recording.read_lap`.
        rate_hz: Frequency of the vehicle channels [Hz, whole]; None: the lap's model rate.

    Returns:
        The file's bytes.

    Raises:
        DilError: ``rate_hz`` is not a whole number of Hz from 1 to 65535.
        RecordingError: The lap cannot be written (:func:`ld_channels`), or is too big for the
            format's 32-bit offsets.
    """
    chans = ld_channels(lap, rate_hz)
    text = header_text(lap)
    data_at = CHANNELS_AT + CHANNEL_SIZE * len(chans)
    size = data_at + sum(4 * len(c.samples) for c in chans)
    if size >= 2**32:
        raise RecordingError(lap.path, f"{size} bytes: too big for a MoTeC .ld file (32-bit offsets); "
                                       "give a lower --rate")
    buf = bytearray(data_at)
    _put(buf, 0, _HEAD, marker=0x40, channels_ptr=CHANNELS_AT if chans else 0, data_ptr=data_at,
         event_ptr=EVENT_AT, unknown_1=1, unknown_2=0x4240, unknown_3=0xF, device_serial=0x1F44,
         device_type="ADL", device_version=420, unknown_4=0xADB0, channel_count=len(chans),
         date=text["date"], time=text["time"], driver=text["driver"], vehicle=text["vehicle"],
         venue=text["venue"], pro_logging=0xC81A4, short_comment=text["short_comment"])
    _put(buf, VEHICLE_AT, _VEHICLE, id=text["vehicle"], weight=0, type=text["vehicle_type"],
         comment=text["vehicle_comment"])
    _put(buf, VENUE_AT, _VENUE, name=text["venue"], vehicle_ptr=VEHICLE_AT)
    _put(buf, EVENT_AT, _EVENT, name=text["event"], session=text["session"], comment=text["comment"],
         venue_ptr=VENUE_AT)
    parts = [b""]  # the header and channel blocks, filled in below, then each channel's samples
    at = data_at
    for i, c in enumerate(chans):
        here = CHANNELS_AT + CHANNEL_SIZE * i
        _put(buf, here, _CHANNEL, prev=here - CHANNEL_SIZE if i else 0,
             next=here + CHANNEL_SIZE if i + 1 < len(chans) else 0, data_ptr=at, count=len(c.samples),
             id=0x2EE1 + i, type_class=_FLOAT32[0], type_size=_FLOAT32[1], frequency=c.frequency,
             shift=0, mul=1, scale=1, dec_places=0, name=c.name, short_name=c.short_name, unit=c.unit)
        data = c.samples.astype("<f4").tobytes()
        parts.append(data)
        at += len(data)
    parts[0] = bytes(buf)
    return b"".join(parts)


def write_ld(lap: RecordedLap, path: str | Path, rate_hz: float | None = None, data: bytes | None = None) -> Path:
    """Write ``lap`` as a MoTeC i2 ``.ld`` file at ``path`` (a temporary file renamed into place).

    Args:
        lap: The lap, from :func:`dil_app.record.recording.read_lap`.
        path: The ``.ld`` file (the caller has checked it may be written:
            the command's output check).
        rate_hz: Frequency of the vehicle channels [Hz, whole]; None: the lap's model rate
            (the ECU's channels keep the ECU's rate).
        data: The file's bytes when the caller has built them already (:func:`ld_bytes` of
            ``lap`` and ``rate_hz``), else they are built here.

    Returns:
        ``path`` as a Path.

    Raises:
        DilError: ``rate_hz`` is not a whole number of Hz from 1 to 65535.
        RecordingError: The lap cannot be written as ``.ld`` (:func:`ld_bytes`), or the write
            failed (the file named, nothing left behind; an existing file is kept as it was).
    """
    out = Path(path)
    data = ld_bytes(lap, rate_hz) if data is None else data
    tmp = out.with_name(out.name + ".tmp")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, out)
    except OSError as e:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise RecordingError(out, f"cannot write: {e.strerror or e}") from None
    return out


__all__ = ["CHANNELS_AT", "CHANNEL_SIZE", "EVENT_AT", "HEAD_SIZE", "VENUE_AT", "VEHICLE_AT", "LdChannel",
           "ascii_text", "check_rate", "header_text", "ld_bytes", "ld_channels", "short_names", "write_ld"]
