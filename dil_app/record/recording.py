"""Lap recordings on disk: the MDF4 lap file, reading it back, CSV export, journal recovery.

One ASAM MDF4 file per lap (``lap_NN.mf4``, written by :class:`~dil_app.record.recorder.Recorder`),
format ``dil-lap/2``:

* channel group ``vehicle``: master ``time`` [s] (the model's ``O_TIME``) at the model rate (1 ms),
  every driver input ``u_*`` as float64 (what ``dil replay`` runs again, bit for bit), and the
  outputs that echo them (pedals, steering, gear, brake pressures and torques, the Haldex
  command) as float32;
* channel groups ``vehicle_200Hz`` and ``vehicle_100Hz``: the car's other outputs as float32,
  every 5th or 10th model step (:data:`dil_app.record.channels.OUTPUT_RATE_DIVISOR` says
  which and why); ``x`` and ``y`` as offsets from the lap's first position
  (``storage.origin``); each channel with its unit and description
  (:mod:`dil_app.record.channels`);
* channel group ``ecu`` (when an ECU ran): master ``ecu_time`` and the ECU's signals as
  ``ecu_<signal>`` at the ECU rate (10 ms), float64;
* a channel that never changes during the lap is not a channel: its value is kept once,
  exactly, in ``storage.constants``;
* the run's metadata and this lap's summary as the embedded attachment ``dil_meta.json``
  (the machine-readable copy: vehicle file and sha256, course, controller, calibration files
  and hashes, estimator weights, seed, driver, initial state, lap time, validity, ...; and
  ``storage``: origin, constants, and the sha256 of the full float64 rows the lap was made of,
  outputs and inputs, and of the ECU rows), and a human-readable digest in the header comment
  (``HDcomment``: TX text plus common properties vehicle / course / controller / driver / lap).
  asammdf adds its file-history block.

Data blocks are deflate-compressed after transposition (asammdf compression 2).

Reading (:func:`read_lap`) gives every channel back at the model rate, as float64: channels
stored at a lower rate are interpolated linearly between their samples (exact at them:
:meth:`RecordedLap.samples` gives the samples as stored), constants repeated. A replay is
checked bit for bit against the sha256 of the rows (:meth:`RecordedLap.reproduced_by`), and
:meth:`RecordedLap.as_recorded` turns a replay's outputs into what the file holds, to compare
like with like. Files of the first format (``dil-lap/1``: every channel float64 at the model
rate in one group) are read as they are (the stored rows are the full ones).
"""

from __future__ import annotations

import gc
import hashlib
import io
import json
import logging
import math
import os
import stat
import sys
import threading
import warnings
from collections.abc import Iterable
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from dil_app.errors import DilError
from dil_app.record import channels as CH
from dil_app.vehicle import layout as L

FORMAT = "dil-lap/2"
FORMAT_V1 = "dil-lap/1"  # every channel float64 at the model rate in one group (read as it is)
META_ATTACHMENT = "dil_meta.json"
PARTIAL_SUFFIX = ".partial"
F32_MAX = float(np.finfo(np.float32).max)  # a value beyond it is kept float64
COMPRESSION = 2  # asammdf: transposition + deflate (smallest files; lossless)


class RecordingError(DilError):
    """A recording cannot be used: one line ``<file>: <problem>``."""

    def __init__(self, path: str | Path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}")


@dataclass(frozen=True)
class Stored:
    """How one output channel sits in a ``dil-lap/2`` file: which model-rate rows, in what precision."""

    index: np.ndarray  # the model-rate rows stored (ascending; the first and the last always)
    float32: bool  # stored as float32 (else float64)
    offset: float = 0.0  # [the channel's unit] subtracted before storing (x, y: the lap's first position)


@dataclass(frozen=True)
class RecordedLap:
    """One lap read back (from its .mf4 or a crash journal): metadata, model-rate channels, ECU signals."""

    path: Path
    meta: dict  # run metadata, this lap's summary keys at top level too (number, time, valid, ...)
    t: np.ndarray  # [s] model-rate time (O_TIME)
    channels: dict[str, np.ndarray]  # output columns by name, inputs as u_*, all at the model rate
    units: dict[str, str]
    ecu_t: np.ndarray | None  # [s] ECU-rate time
    ecu: dict[str, np.ndarray]  # ECU signals by ecu.SIGNALS name; empty if no ECU ran
    stored: dict[str, Stored] = field(default_factory=dict)  # outputs stored below the model rate
    # or as float32 (dil-lap/2); a channel not in it is as recorded at every row, in float64

    @property
    def summary(self) -> dict:
        """This lap's summary (number, time [s], penalty [s], valid, finished, sectors, ...)."""
        return dict(self.meta.get("lap", {}))

    def outputs(self) -> np.ndarray:
        """The output rows, (n, layout.O_SIZE) float64, in layout order."""
        cols = [name for name, _u in L.output_columns()]
        return np.column_stack([self.channels[c] for c in cols])

    def inputs(self) -> np.ndarray:
        """The driver-input rows that produced them, (n, layout.U_SIZE) float64."""
        return np.column_stack([self.channels[c] for c, _u, _d in CH.input_channels()])

    def ecu_rows(self) -> np.ndarray | None:
        """The ECU signal rows (m, len(ecu.SIGNALS)), or None."""
        if not self.ecu:
            return None
        return np.column_stack([self.ecu[name] for name, _u, _d in CH.ecu_channels()])

    def samples(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """A channel's samples as stored, at their own times: ([s], values); every row if at the model rate."""
        if name in self.stored:
            idx = self.stored[name].index
            return self.t[idx], self.channels[name][idx]
        if name in self.channels:
            return self.t, self.channels[name]
        if name in self.ecu and self.ecu_t is not None:
            return self.ecu_t, self.ecu[name]
        raise KeyError(name)

    def rate_hz(self, name: str) -> float:
        """[Hz] the rate a channel is stored at (the model rate unless it is in :attr:`stored`)."""
        t = self.t if name not in self.ecu else self.ecu_t
        if t is None or len(t) < 2:
            return math.nan
        per = float(np.median(np.diff(t)))
        if name in self.stored:
            idx = self.stored[name].index
            per *= float(np.median(np.diff(idx))) if len(idx) > 1 else len(self.t)
        return 1.0 / per

    def as_recorded(self, outputs: np.ndarray) -> np.ndarray:
        """Output rows (n, O_SIZE) as this lap's file would give them back: what :meth:`outputs` is to
        the rows that made the lap (a replay's outputs compared like with like). Identity for a
        ``dil-lap/1`` file or a journal, whose rows are stored in full."""
        out = np.array(outputs, dtype=float, copy=True)
        if not any(name in self.channels for name in self.stored):
            return out
        col = {name: i for i, (name, _u) in enumerate(L.output_columns())}
        groups: dict[int, list[str]] = {}
        for name, st in self.stored.items():
            if name in col:
                groups.setdefault(id(st.index), []).append(name)
        for names in groups.values():
            idx = self.stored[names[0]].index
            if len(out) != len(self.t):  # another length (a replay cut short): sampled the same way
                idx = sample_index(len(out), int(np.median(np.diff(idx))) if len(idx) > 1 else 1)
            vals = np.vstack([_stored_values(out[idx, col[n]], self.stored[n]) for n in names])
            up = upsample(idx, vals, len(out))
            for k, n in enumerate(names):
                out[:, col[n]] = up[k]
        return out

    def ecu_as_recorded(self, rows: np.ndarray | None) -> np.ndarray | None:
        """ECU rows (m, len(ecu.SIGNALS)) as this lap's file would give them back (float32 signals)."""
        if rows is None:
            return None
        out = np.array(rows, dtype=float, copy=True)
        for k, (name, _u, _d) in enumerate(CH.ecu_channels()):
            if CH.ecu_mdf_name(name) in self.stored and k < out.shape[1]:
                out[:, k] = out[:, k].astype(np.float32).astype(float)
        return out

    def reproduced_by(self, outputs: np.ndarray, inputs: np.ndarray, ecu: np.ndarray | None = None) -> bool:
        """Whether ``outputs`` and ``inputs`` (and ``ecu``, when given) are this lap's rows bit for bit.

        Against the sha256 of the full float64 rows kept in the metadata (``dil-lap/2``), else
        against the rows as read (a ``dil-lap/1`` file or a journal holds them in full).
        """
        digests = (self.meta.get("storage") or {}).get("sha256") or {}
        if len(outputs) != len(self.t):
            return False
        if digests.get("rows"):
            same = rows_sha256(np.hstack([outputs, inputs])) == digests["rows"]
        else:
            same = np.array_equal(outputs, self.outputs()) and np.array_equal(inputs, self.inputs())
        if ecu is None or not same:
            return same
        mine = self.ecu_rows()
        if mine is None or len(ecu) != len(mine):
            return False
        if digests.get("ecu"):
            return rows_sha256(ecu) == digests["ecu"]
        return bool(np.array_equal(ecu, mine))


def sample_index(n: int, divisor: int) -> np.ndarray:
    """The rows of ``n`` a channel stored every ``divisor``-th model step keeps: 0, d, 2d, ... and the last."""
    idx = np.arange(0, n, max(1, int(divisor)))
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def upsample(idx: np.ndarray, vals: np.ndarray, n: int) -> np.ndarray:
    """Channels sampled at rows ``idx`` (``vals``: (k, len(idx))) back at every row 0..n-1.

    Linear interpolation between the samples, exact at them.
    """
    vals = np.asarray(vals, float)
    if len(idx) == n:
        return vals.copy()
    if len(idx) == 1:
        return np.repeat(vals, n, axis=1)
    rows = np.arange(n)
    seg = np.minimum(np.searchsorted(idx, rows, side="right") - 1, len(idx) - 2)
    w = (rows - idx[seg]) / (idx[seg + 1] - idx[seg])
    a = vals[:, seg]
    out = a + w * (vals[:, seg + 1] - a)
    out[:, idx] = vals
    return out


def _to_file(v: np.ndarray, st: Stored) -> np.ndarray:
    """Values as they are written: less the offset, in the stored precision."""
    v = v - st.offset if st.offset else np.asarray(v, float)
    return v.astype(np.float32) if st.float32 else v


def _from_file(v: np.ndarray, st: Stored) -> np.ndarray:
    """Stored values back as float64 in the channel's unit (the offset added back)."""
    x = np.asarray(v, float)
    return x + st.offset if st.offset else x


def _stored_values(v: np.ndarray, st: Stored) -> np.ndarray:
    """Values as a ``dil-lap/2`` file gives them back at its samples."""
    return _from_file(_to_file(v, st), st)


def rows_sha256(rows: np.ndarray) -> str:
    """The sha256 of rows as little-endian float64, row after row (the lap's fingerprint)."""
    return hashlib.sha256(np.ascontiguousarray(rows, dtype="<f8").data).hexdigest()


# ------------------------------------------------------------------------------ writing

def _digest(meta: dict, summary: dict) -> tuple[str, dict[str, object]]:
    """Header comment text and common properties (strings) from the metadata."""
    veh = meta.get("vehicle") or {}
    course = meta.get("course") or {}
    cpl = meta.get("coupling") or {}
    fixed = f"fixed {cpl.get('command')} MBengt" if cpl.get("type") == "fixed" else ""
    ctrl = cpl.get("controller") or fixed
    t = summary.get("time")
    time_s = f"{t:.3f} s" if isinstance(t, (int, float)) and math.isfinite(t) else "not finished"
    text = (f"dil-app {meta.get('dil_version', '?')} {meta.get('kind', '')} "
            f"lap {summary.get('number', '?')}: "
            f"{veh.get('name', '')} on {course.get('name', meta.get('maneuver', '-'))}, {ctrl or 'no ECU'}, "
            f"driver {meta.get('driver', '?')}; {time_s}, "
            f"{'valid' if summary.get('valid') else 'invalid'} ({summary.get('reason', '')}). "
            f"Full metadata: attachment {META_ATTACHMENT}.")
    props: dict[str, object] = {
        "author": str(meta.get("driver", "")),
        "project": "dil-app",
        "subject": str(veh.get("name", "")),
        "vehicle": str(veh.get("path", "")),
        "vehicle_sha256": str(veh.get("sha256", "")),
        "course": str(course.get("name", "")),
        "controller": str(ctrl),
        "lap": str(summary.get("number", "")),
        "lap_time": time_s,
        "valid": str(bool(summary.get("valid"))),
    }
    return text, props


THIRD_PARTY_LOG = "dil_app.third_party"  # what a library printed during our calls, as log records


class _ThreadStdout(io.TextIOBase):
    """``sys.stdout`` while a quiet block runs: the writes of a thread inside one go to its buffer, the
    others' to the real stdout (the viewer, the loop and our own lines are not swallowed)."""

    def __init__(self, real) -> None:
        self.real = real
        self.buffers: dict[int, list[str]] = {}

    def write(self, text: str) -> int:
        buf = self.buffers.get(threading.get_ident())
        if buf is None:
            return self.real.write(text)
        buf.append(text)
        return len(text)

    def flush(self) -> None:
        self.real.flush()

    def __getattr__(self, name: str):
        return getattr(self.real, name)


_STDOUT_LOCK = threading.Lock()


@contextmanager
def quiet_third_party(library: str = "asammdf"):
    """Keep a library's prints, warnings and log lines off the user's terminal: into the log instead.

    During the block, what this thread writes to ``sys.stdout`` (asammdf's debug print in
    ``blocks/mdf_v4.py`` when reading a data block takes over 10 s, its ``print(format_exc())``
    on a bad header comment or attachment), the warnings raised and asammdf's own log records
    below CRITICAL are kept, and logged after it on :data:`THIRD_PARTY_LOG` (INFO; the
    recorder's conversion worker writes them to its run folder's ``recorder.log``).
    """
    ident = threading.get_ident()
    with _STDOUT_LOCK:
        proxy = sys.stdout if isinstance(sys.stdout, _ThreadStdout) else _ThreadStdout(sys.stdout)
        sys.stdout = proxy
        outer = ident in proxy.buffers
        buf = proxy.buffers.setdefault(ident, [])
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield
    finally:
        with _STDOUT_LOCK:
            if not outer:
                proxy.buffers.pop(ident, None)
                if not proxy.buffers and sys.stdout is proxy:
                    sys.stdout = proxy.real
        log = logging.getLogger(THIRD_PARTY_LOG)
        if log.level == logging.NOTSET:
            log.setLevel(logging.INFO)  # kept for a handler (a run folder's recorder.log), never the terminal
        text = "".join(buf).strip() if not outer else ""
        if text:
            log.info("%s printed: %s", library, text)
        for w in caught:
            log.info("%s warned: %s", library, warnings.formatwarning(w.message, w.category, w.filename, w.lineno,
                                                                        None).strip())


@contextmanager
def _quiet_asammdf():
    """Silence asammdf: its prints and warnings into the log (:func:`quiet_third_party`), its log
    records, and the errors its half-built objects raise when collected.

    Opening a damaged file makes asammdf log, and its ``MDF4.__del__`` fail on the object it
    abandoned; the user gets our one line instead of either.
    """
    log = logging.getLogger("asammdf")
    level = log.level
    log.setLevel(logging.CRITICAL)
    hook = sys.unraisablehook
    def quiet(u) -> None:
        if not str(getattr(u.object, "__module__", "") or "").startswith("asammdf"):
            hook(u)

    sys.unraisablehook = quiet
    try:
        with quiet_third_party("asammdf"):
            yield
    finally:
        sys.unraisablehook = hook
        log.setLevel(level)


def _constant_columns(a: np.ndarray) -> np.ndarray:
    """Which columns of ``a`` (n >= 2 rows) hold one value bit for bit (NaN and -0.0 included)."""
    if len(a) < 2:
        return np.zeros(a.shape[1], bool)
    bits = np.ascontiguousarray(a, dtype="<f8").view(np.uint64)
    maybe = np.flatnonzero(np.all(bits[::97] == bits[0], axis=0))  # candidates on every 97th row
    out = np.zeros(a.shape[1], bool)
    out[maybe] = np.all(bits[:, maybe] == bits[0, maybe], axis=0)
    return out


def _duplicate_columns(a: np.ndarray, skip: list[bool]) -> dict[int, int]:
    """Output columns of the rows ``a`` equal bit for bit to an input column or an earlier output one.

    Returns {column: the column it equals}; ``skip``: columns not to consider (constants). Inputs
    come first (they are stored at the model rate in float64 anyway); candidates are found on
    every 13th row and confirmed on all, in one pass over the rows.
    """
    n_o = L.O_SIZE
    bits = np.ascontiguousarray(a, dtype="<f8").view(np.uint64)
    probe = np.ascontiguousarray(bits[::13].T)
    seen: dict[bytes, int] = {}
    pairs: list[tuple[int, int]] = []
    order = list(range(n_o, a.shape[1])) + list(range(1, n_o))  # inputs, then outputs but time
    for c in order:
        if skip[c]:
            continue
        key = probe[c].tobytes()
        if key in seen and c < n_o:
            pairs.append((c, seen[key]))
        else:
            seen.setdefault(key, c)
    if not pairs:
        return {}
    cols = np.array([c for c, _k in pairs])
    like = np.array([k for _c, k in pairs])
    same = np.ones(len(pairs), bool)
    for r in range(0, len(bits), 8192):  # row blocks: each row's bytes read once for every pair
        blk = bits[r:r + 8192]
        same &= np.all(blk[:, cols] == blk[:, like], axis=0)
    return {int(c): int(k) for c, k, ok in zip(cols, like, same, strict=True) if ok}


def _json_exact(v: float) -> bool:
    """Whether ``v`` survives the metadata's JSON bit for bit (repr round-trips; NaN payloads do not)."""
    back = np.float64(json.loads(json.dumps(float(v), allow_nan=True)))
    return bool(back.view(np.uint64) == np.float64(v).view(np.uint64))


def write_lap_mdf(path: str | Path, meta: dict, summary: dict, veh: np.ndarray, ecu: np.ndarray | None,
                  compression: int = COMPRESSION) -> Path:
    """Write one lap to ``path`` (an MDF4 file, format ``dil-lap/2``; the caller renames it into place).

    What asammdf prints or warns meanwhile goes to the log (:func:`quiet_third_party`).

    Args:
        path: The file to write.
        meta: The run's metadata (:func:`dil_app.record.recorder.run_metadata`).
        summary: This lap's summary (number, time, valid, ...).
        veh: The lap's rows, (n, O_SIZE + U_SIZE) float64: each output row, then the input row.
        ecu: The ECU's rows at its ticks, (m, len(ecu.SIGNALS)), or None.
        compression: asammdf's data-block compression (2: transposition + deflate).

    Returns:
        ``path``.
    """
    with _quiet_asammdf():
        return _write_lap_mdf(path, meta, summary, veh, ecu, compression)


def _write_lap_mdf(path: str | Path, meta: dict, summary: dict, veh: np.ndarray, ecu: np.ndarray | None,
                   compression: int = COMPRESSION) -> Path:
    """:func:`write_lap_mdf` inside its quiet block."""
    from asammdf import MDF, Signal

    path = Path(path)
    n_o, n_u = L.O_SIZE, L.U_SIZE
    veh = np.asarray(veh, float)
    if veh.ndim != 2 or veh.shape[1] != n_o + n_u:
        raise ValueError(f"vehicle rows must be (n, {n_o + n_u}), got {veh.shape}")
    n = len(veh)
    t = veh[:, L.O_TIME].copy()
    const = _constant_columns(veh)
    constants: dict[str, float] = {}
    origin = [float(veh[0, L.O_X]), float(veh[0, L.O_Y])] if n else [0.0, 0.0]
    offsets = dict(zip(CH.RELATIVE_OUTPUTS, origin, strict=True))
    divisors = CH.output_rate_divisors()
    index = {d: sample_index(n, d) for d in sorted(set(divisors.values()))}
    sampled = {d: (veh[idx] if d != 1 else veh) for d, idx in index.items()}
    groups: dict[int, list] = {d: [] for d in index}
    master = ("time", 1)
    all_names = [c[0] for c in CH.output_channels()] + [c[0] for c in CH.input_channels()]
    exact_const = [bool(c) and _json_exact(veh[0, i]) for i, c in enumerate(const)]
    same_as = {all_names[c]: all_names[k] for c, k in _duplicate_columns(veh, exact_const).items()}
    for i, (name, unit, text) in enumerate(CH.output_channels()):
        if i == L.O_TIME:
            continue
        if exact_const[i]:
            constants[name] = float(veh[0, i])
            continue
        if name in same_as:
            continue
        d = divisors[name]
        v = sampled[d][:, i]
        st = Stored(index[d], True, offsets.get(name, 0.0))
        if np.any(np.abs(v - st.offset) > F32_MAX):  # beyond float32's range (or infinite): float64
            st = Stored(index[d], False, st.offset)
        v32 = _to_file(v, st)
        groups[d].append(Signal(v32, t[index[d]], unit=unit, name=name, comment=text, master_metadata=master))
    for j, (name, unit, text) in enumerate(CH.input_channels()):
        if exact_const[n_o + j] and (groups[1] or j < n_u - 1):
            constants[name] = float(veh[0, n_o + j])  # (the model-rate group keeps one channel at least)
            continue
        groups[1].append(Signal(veh[:, n_o + j].copy(), t, unit=unit, name=name, comment=text,
                                master_metadata=master))
    e_sigs = []
    if ecu is not None and len(ecu):
        e = np.asarray(ecu, float)
        econst = _constant_columns(e)
        et = e[:, 0].copy()
        emaster = (CH.ecu_mdf_name("ecu_time"), 1)
        for k, (name, unit, text) in enumerate(CH.ecu_channels()):
            mname = CH.ecu_mdf_name(name)
            if k == 0:
                continue
            if econst[k] and _json_exact(e[0, k]) and (e_sigs or k < e.shape[1] - 1):
                constants[mname] = float(e[0, k])
                continue
            v = e[:, k]
            v32 = v.copy() if np.any(np.abs(v) > F32_MAX) else v.astype(np.float32)  # float32 if it holds
            e_sigs.append(Signal(v32, et, unit=unit, name=mname, comment=text, master_metadata=emaster))
    storage = {"origin": origin, "origin_channels": list(CH.RELATIVE_OUTPUTS), "constants": constants,
               "same_as": same_as,
               "rate_divisors": {name: d for name, d in divisors.items() if name not in constants},
               "sha256": {"rows": rows_sha256(veh),
                          "ecu": rows_sha256(ecu) if ecu is not None and len(ecu) else None}}
    full = {**meta, **summary, "lap": summary, "rows": int(n),
            "ecu_rows": int(len(ecu)) if ecu is not None else 0, "format": FORMAT, "storage": storage}
    with _quiet_asammdf():
        mdf = MDF(version="4.10")
        text, props = _digest(meta, summary)
        mdf.header.description = text
        for k, v in props.items():
            mdf.header._common_properties[k] = v
        started = meta.get("created_utc")
        if isinstance(started, str):
            try:
                mdf.header.start_time = datetime.fromisoformat(started)
            except ValueError:
                pass
        for d in sorted(groups):
            if not groups[d]:
                continue
            rate = 1.0 / (float((meta.get("vehicle") or {}).get("dt", 0.001) or 0.001) * d)
            what = ("driver inputs (float64) and the outputs that echo them (float32) at the model rate"
                    if d == 1 else f"vehicle outputs every {d} model steps (float32)")
            mdf.append(groups[d], acq_name="vehicle" if d == 1 else f"vehicle_{rate:.0f}Hz", comment=what,
                       common_timebase=True)
        if e_sigs:
            mdf.append(e_sigs, acq_name="ecu", comment="ECU signals at the ECU rate", common_timebase=True)
        blob = json.dumps(full, indent=1, allow_nan=True).encode("utf-8")
        mdf.attach(blob, file_name=META_ATTACHMENT, comment="dil-app run metadata and lap summary",
                   mime="application/json", embedded=True, compression=True)
        with open(path, "wb") as f:  # a file object: asammdf keeps our (temporary) name
            mdf.save(f, overwrite=True, compression=compression)
            f.flush()
            os.fsync(f.fileno())
        mdf.close()
    return path


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half a file)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def fsync_dir(folder: Path) -> None:
    """Fsync the directory ``folder`` so a rename in it survives a crash (best effort: errors ignored)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ------------------------------------------------------------------------------ reading

def _required() -> list[str]:
    return [n for n, _u in L.output_columns()] + [n for n, _u, _d in CH.input_channels()]


def _check_course(path: Path, meta: dict, course: str | None) -> None:
    if course is None:
        return
    if not isinstance(course, (str, Path)):  # a loaded Course
        course = Path(course.path).stem if getattr(course, "path", "") else course.name
    want = str(course)
    c = meta.get("course") or None
    if not c:
        raise RecordingError(path, f"recorded without a course ({meta.get('kind', '?')} run), "
                                   f"not on '{want}'")
    where = str(c.get("path", ""))
    names = {str(c.get("id", "")), str(c.get("name", "")), where, Path(where).stem}
    if want not in names and Path(want).stem not in names:
        raise RecordingError(path, f"recorded on course '{c.get('id') or c.get('name')}', not '{want}'")


def read_lap(path: str | Path, course=None) -> RecordedLap:
    """Read a lap file (``.mf4``, or a crash journal ``.partial``); see the module docstring.

    Raises :class:`RecordingError` for a missing, truncated or foreign file, missing channels,
    or (with ``course``: a name, a file, or a loaded Course) a lap recorded on another course.
    """
    p = Path(path)
    if not p.exists():
        raise RecordingError(p, "file not found")
    if not p.is_file():  # a named pipe would block the read, a folder fail inside asammdf
        raise RecordingError(p, "is a named pipe, not a lap file" if stat.S_ISFIFO(p.stat().st_mode)
                             else "is not a regular file (a lap file is .mf4 or .partial)")
    if p.suffix == PARTIAL_SUFFIX:
        lap = read_partial(p)
        _check_course(p, lap.meta, course)
        return lap
    with open(p, "rb") as f:
        magic = f.read(8)
    if not magic.startswith(b"MDF "):
        raise RecordingError(p, "not an MDF4 file (no MDF identification block)")
    problem = ""
    lap = None
    with _quiet_asammdf():  # errors are turned into text inside, raised outside (see _quiet_asammdf)
        from asammdf import MDF

        try:
            mdf = MDF(p)
        except Exception as e:  # noqa: BLE001 - asammdf raises many kinds for damaged files
            problem = f"unreadable MDF4 file (truncated or damaged): {_first_line(e)}"
        else:
            try:
                lap = _read_mdf(p, mdf, course)
            except RecordingError as e:
                problem = e.problem
            except Exception as e:  # noqa: BLE001
                problem = f"unreadable MDF4 data (truncated or damaged): {_first_line(e)}"
            finally:
                mdf.close()
        if lap is None:
            gc.collect()  # the half-built objects of a damaged file go while their errors are silenced
    if lap is None:
        raise RecordingError(p, problem)
    return lap


def _first_line(e: BaseException) -> str:
    s = str(e).strip().splitlines()
    return (s[0] if s else type(e).__name__)[:160]


def _read_mdf(p: Path, mdf, course: str | None) -> RecordedLap:
    meta = None
    for i, at in enumerate(getattr(mdf, "attachments", []) or []):
        if Path(str(getattr(at, "file_name", ""))).name == META_ATTACHMENT:
            data, _name, _md5 = mdf.extract_attachment(i)
            try:
                meta = json.loads(bytes(data).decode("utf-8"))
            except (ValueError, UnicodeDecodeError):
                raise RecordingError(p, f"damaged {META_ATTACHMENT} attachment") from None
            break
    if meta is None:
        raise RecordingError(p, f"not a dil-app recording (MDF4 file without the {META_ATTACHMENT} "
                                "attachment)")
    fmt = meta.get("format")
    if fmt not in (FORMAT, FORMAT_V1):
        raise RecordingError(p, f"unknown recording format {fmt!r} (this dil-app reads {FORMAT_V1} and {FORMAT})")
    _check_course(p, meta, course)
    if fmt == FORMAT_V1:
        return _read_v1(p, mdf, meta)
    return _read_v2(p, mdf, meta)


def _missing(p: Path, db, names: list[str], what: str = "channels") -> None:
    missing = [n for n in names if n not in db]
    if missing:
        more = f" and {len(missing) - 6} more" if len(missing) > 6 else ""
        raise RecordingError(p, f"missing {what} {', '.join(missing[:6])}{more}")


def _read_v1(p: Path, mdf, meta: dict) -> RecordedLap:
    """A ``dil-lap/1`` file: every output and input float64 at the model rate, one group."""
    db = mdf.channels_db
    _missing(p, db, _required())
    names = [n for n in _required() if n != "time"]
    sigs = mdf.select([(n, db[n][0][0], db[n][0][1]) for n in names])
    t = np.asarray(sigs[0].timestamps, float)
    rows = int(meta.get("rows", len(t)))
    if len(t) != rows:
        raise RecordingError(p, f"truncated: {len(t)} of {rows} samples")
    ch: dict[str, np.ndarray] = {"time": t}
    units: dict[str, str] = {"time": "s"}
    for n, s in zip(names, sigs, strict=True):
        a = np.asarray(s.samples, float)
        if len(a) != rows:
            raise RecordingError(p, f"channel {n}: {len(a)} of {rows} samples (truncated)")
        ch[n] = a
        units[n] = s.unit
    ecu_t, ecu = _read_ecu(p, mdf, meta, units, {})
    return RecordedLap(path=p, meta=meta, t=t, channels=ch, units=units, ecu_t=ecu_t, ecu=ecu)


def _read_v2(p: Path, mdf, meta: dict) -> RecordedLap:
    """A ``dil-lap/2`` file (the module docstring): every channel back at the model rate, float64."""
    storage = meta.get("storage") or {}
    constants = storage.get("constants") or {}
    origin = dict(zip(storage.get("origin_channels") or (), storage.get("origin") or (), strict=False))
    rows = int(meta.get("rows", 0))
    db = mdf.channels_db
    out_names = [n for n, _u in L.output_columns()]
    in_names = [n for n, _u, _d in CH.input_channels()]
    same_as = storage.get("same_as") or {}
    names = [n for n in out_names[1:] + in_names if n not in constants and n not in same_as]
    _missing(p, db, names)
    sigs = mdf.select([(n, db[n][0][0], db[n][0][1]) for n in names], copy_master=False)
    by_group: dict[int, list[tuple[str, object]]] = {}
    for n, s in zip(names, sigs, strict=True):
        by_group.setdefault(db[n][0][0], []).append((n, s))
    t = None
    for members in by_group.values():
        if any(n in in_names for n, _s in members):
            t = np.asarray(members[0][1].timestamps, float)
            break
    if t is None:
        raise RecordingError(p, "no model-rate channel group (the driver inputs)")
    if len(t) != rows:
        raise RecordingError(p, f"truncated: {len(t)} of {rows} samples")
    ch: dict[str, np.ndarray] = {}
    units: dict[str, str] = {"time": "s"}
    stored: dict[str, Stored] = {}
    for members in by_group.values():
        ts = np.asarray(members[0][1].timestamps, float)
        if len(ts) == rows:
            idx = np.arange(rows)
        else:
            idx = np.searchsorted(t, ts)
            if len(ts) > rows or np.any(idx >= rows) or not np.array_equal(t[np.minimum(idx, rows - 1)], ts):
                raise RecordingError(p, f"channel {members[0][0]}: its samples are not at model steps (damaged)")
        outs: list[tuple[str, Stored]] = []
        vals = []
        for n, s in members:
            a = np.asarray(s.samples)
            if len(a) != len(ts):
                raise RecordingError(p, f"channel {n}: {len(a)} of {len(ts)} samples (truncated)")
            units[n] = s.unit
            if n in in_names:
                ch[n] = np.asarray(a, float)
                continue
            st = Stored(idx, a.dtype == np.float32, float(origin.get(n, 0.0)))
            outs.append((n, st))
            vals.append(_from_file(a, st))
        if outs:
            up = upsample(idx, np.vstack(vals), rows)
            for k, (n, st) in enumerate(outs):
                ch[n] = up[k]
                if st.float32 or len(idx) != rows:
                    stored[n] = st
    unit_of = {n: u for n, u, _d in CH.output_channels() + CH.input_channels()}
    for n, v in constants.items():
        if n in unit_of:
            ch[n] = np.full(rows, float(v))
            units[n] = unit_of[n]
    for n, other in same_as.items():
        if n in unit_of and other in ch:
            ch[n] = ch[other]
            units[n] = unit_of[n]
            if other in stored:
                stored[n] = stored[other]
    ch["time"] = t
    gone = [n for n in out_names + in_names if n not in ch]
    if gone:
        raise RecordingError(p, f"missing channels {', '.join(gone[:6])} (damaged storage metadata)")
    ch = {n: ch[n] for n in out_names + in_names}  # layout order
    ecu_t, ecu = _read_ecu(p, mdf, meta, units, constants, stored)
    return RecordedLap(path=p, meta=meta, t=t, channels=ch, units=units, ecu_t=ecu_t, ecu=ecu, stored=stored)


def _read_ecu(p: Path, mdf, meta: dict, units: dict[str, str], constants: dict,
              stored: dict[str, Stored] | None = None) -> tuple[np.ndarray | None, dict[str, np.ndarray]]:
    """The ECU group (float64 at the ECU's ticks; constants by their MDF names): (ecu_t, signals)."""
    ecu_t = None
    ecu: dict[str, np.ndarray] = {}
    n_ecu = int(meta.get("ecu_rows", 0))
    if not n_ecu:
        return ecu_t, ecu
    db = mdf.channels_db
    cols = CH.ecu_channels()
    enames = [name for name, _u, _d in cols]
    mdf_names = [CH.ecu_mdf_name(x) for x in enames[1:] if CH.ecu_mdf_name(x) not in constants]
    _missing(p, db, mdf_names, "ECU channels")
    es = mdf.select([(m, db[m][0][0], db[m][0][1]) for m in mdf_names], copy_master=False)
    ecu_t = np.asarray(es[0].timestamps, float)
    if len(ecu_t) != n_ecu:
        raise RecordingError(p, f"truncated: {len(ecu_t)} of {n_ecu} ECU samples")
    got = {m: s for m, s in zip(mdf_names, es, strict=True)}
    ecu[enames[0]] = ecu_t
    units[enames[0]] = "s"
    for name, unit, _d in cols[1:]:
        m = CH.ecu_mdf_name(name)
        if m in got:
            a = np.asarray(got[m].samples)
            if stored is not None and a.dtype == np.float32:
                stored[m] = Stored(np.arange(n_ecu), True)
            ecu[name] = np.asarray(a, float)
            if len(ecu[name]) != n_ecu:
                raise RecordingError(p, f"channel {m}: {len(ecu[name])} of {n_ecu} samples (truncated)")
            unit = got[m].unit
        else:
            ecu[name] = np.full(n_ecu, float(constants[m]))
        units[m] = unit  # the ECU's units, by their file names
        units.setdefault(name, unit)
    return ecu_t, ecu


def lap_from_arrays(path: Path, meta: dict, veh: np.ndarray, ecu: np.ndarray | None) -> RecordedLap:
    """A RecordedLap from raw journal arrays (outputs then inputs per row; ECU rows)."""
    ch: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for i, (name, unit, _d) in enumerate(CH.output_channels()):
        ch[name] = veh[:, i].copy()
        units[name] = unit
    for j, (name, unit, _d) in enumerate(CH.input_channels()):
        ch[name] = veh[:, L.O_SIZE + j].copy()
        units[name] = unit
    e: dict[str, np.ndarray] = {}
    ecu_t = None
    if ecu is not None and len(ecu):
        for k, (name, unit, _d) in enumerate(CH.ecu_channels()):
            e[name] = ecu[:, k].copy()
            units[CH.ecu_mdf_name(name)] = unit
            units.setdefault(name, unit)
        ecu_t = e["ecu_time"]
    return RecordedLap(path=path, meta=meta, t=ch["time"], channels=ch, units=units, ecu_t=ecu_t, ecu=e)


def partial_summary(header: dict, veh: np.ndarray, problem: str) -> dict:
    """The summary of a lap cut short: what was recorded, marked aborted and invalid."""
    t_end = float(veh[-1, L.O_TIME]) if len(veh) else 0.0
    lap = dict(header.get("lap") or {})
    return {"number": int(lap.get("number", header.get("number", 0))), "time": math.nan, "penalty": 0.0,
            "valid": False, "finished": False, "sectors": [], "cones": 0,
            "reason": "aborted: recovered from the crash journal up to t = "
                      f"{t_end:.3f} s" + (f" ({problem})" if problem else ""),
            "initial_state": lap.get("initial_state"), "recovered": True}


def read_partial(path: str | Path) -> RecordedLap:
    """A crash journal as a lap: everything up to its last complete block; marked aborted."""
    from dil_app.record.journal import JournalError, read_journal

    p = Path(path)
    try:
        j = read_journal(p)
    except JournalError as e:
        raise RecordingError(p, str(e)) from None
    want = L.O_SIZE + L.U_SIZE
    if int(j.header.get("veh_cols", -1)) != want:
        raise RecordingError(p, f"journal has {j.header.get('veh_cols')} vehicle columns, "
                                f"this dil-app {want}")
    if not len(j.veh):
        raise RecordingError(p, "journal holds no complete data block")
    summary = j.summary if j.summary is not None else partial_summary(j.header, j.veh, j.problem)
    meta = {**j.header.get("meta", {}), **summary, "lap": summary, "rows": len(j.veh),
            "ecu_rows": 0 if j.ecu is None else len(j.ecu), "format": FORMAT}
    return lap_from_arrays(p, meta, j.veh, j.ecu)


def read_laps(paths: Iterable[str | Path], course: str | None = None
              ) -> tuple[list[RecordedLap], list[tuple[Path, str]]]:
    """Read every lap it can: (laps read, [(path, one-line reason)] skipped). A folder means its laps."""
    laps: list[RecordedLap] = []
    skipped: list[tuple[Path, str]] = []
    for item in paths:
        p = Path(item)
        files = sorted(p.glob("lap_*.mf4")) if p.is_dir() else [p]
        if p.is_dir() and not files:
            skipped.append((p, "folder holds no lap_*.mf4 files"))
        for f in files:
            try:
                laps.append(read_lap(f, course))
            except RecordingError as e:
                skipped.append((f, e.problem))
    return laps, skipped


# ------------------------------------------------------------------------------ CSV export

def _resample_index(t: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Index of the latest sample at or before each grid time (sample and hold)."""
    return np.clip(np.searchsorted(t, grid + 1e-9, side="right") - 1, 0, len(t) - 1)


def export_csv(lap: RecordedLap, out: str | Path, rate_hz: float | None = None, style: str = "motec") -> Path:
    """Write ``lap`` as CSV: every output, input and ECU channel at ``rate_hz`` (default the model rate).

    ``style="motec"``: MoTeC i2's CSV layout (a block of ``"key","value"`` header lines,
    then quoted channel names, quoted units, the data), which spreadsheets open as well;
    ``style="plain"``: one header row ``name [unit]`` like the other CSV files of dil-app.
    Resampling holds the latest sample at or before each time (exact decimation for rates
    that divide the model rate; the ECU's 10 ms signals are held between ticks).
    """
    out = Path(out)
    t = lap.t
    if len(t) == 0:
        raise RecordingError(lap.path, "no samples to export")
    if rate_hz is not None and not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise DilError(f"--rate: must be a positive number of Hz, got {rate_hz}")
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.001
    if rate_hz is None:
        idx = np.arange(len(t))
        grid = t
    else:
        n = int(math.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1
        grid = t[0] + np.arange(n) / rate_hz
        idx = _resample_index(t, grid)
    names = [n for n, _u in L.output_columns()] + [n for n, _u, _d in CH.input_channels()]
    data = [grid if rate_hz is not None else t] + [lap.channels[n][idx] for n in names[1:]]
    units = [lap.units.get(n, "") for n in names]
    if lap.ecu and lap.ecu_t is not None and len(lap.ecu_t):
        eidx = _resample_index(lap.ecu_t, grid)
        before = grid < lap.ecu_t[0] - 1e-9
        for name, unit, _d in CH.ecu_channels()[1:]:
            col = lap.ecu[name][eidx].copy()
            col[before] = np.nan
            data.append(col)
            names.append(CH.ecu_mdf_name(name))
            units.append(unit)
    M = np.column_stack(data)
    meta = lap.meta
    rate = rate_hz if rate_hz is not None else 1.0 / dt
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with open(out, "w", encoding="utf-8", newline="") as f:
            if style == "motec":
                veh = meta.get("vehicle") or {}
                course = meta.get("course") or {}
                created = str(meta.get("created_utc", ""))
                try:
                    when = datetime.fromisoformat(created).astimezone(timezone.utc)
                    date, clock = when.strftime("%d/%m/%Y"), when.strftime("%H:%M:%S")
                except ValueError:
                    date, clock = "", ""
                tl = meta.get("time")
                valid = "valid" if meta.get("valid") else "invalid"
                lap_time = f"{tl:.3f}" if isinstance(tl, (int, float)) and math.isfinite(tl) else ""
                head = [("Format", "MoTeC CSV File"), ("Venue", course.get("name", meta.get("maneuver", ""))),
                        ("Vehicle", veh.get("name", "")), ("Driver", meta.get("driver", "")),
                        ("Device", f"dil-app {meta.get('dil_version', '')}"),
                        ("Comment", f"lap {meta.get('number', '')} {valid} {meta.get('reason', '')}"),
                        ("Log Date", date), ("Log Time", clock), ("Sample Rate", f"{rate:.3f}"),
                        ("Duration", f"{t[-1] - t[0]:.3f}"),
                        ("Lap Time", lap_time)]
                for k, v in head:
                    f.write(f'"{k}","{v}"\n')
                f.write("\n\n")
                f.write(",".join(f'"{n}"' for n in names) + "\n")
                f.write(",".join(f'"{u}"' for u in units) + "\n\n\n")
            elif style == "plain":
                f.write(",".join(f"{n} [{u}]" if u else n for n, u in zip(names, units, strict=True)) + "\n")
            else:
                raise DilError(f"CSV style: 'motec' or 'plain', got {style!r}")
            buf = io.StringIO()
            np.savetxt(buf, M, delimiter=",", fmt="%.10g")
            f.write(buf.getvalue())
    except OSError as e:
        raise RecordingError(out, f"cannot write: {e.strerror}") from None
    return out


# ------------------------------------------------------------------------------ the run folder

SESSION_FILE = "session.json"


def read_session(folder: str | Path) -> dict:
    """Return the contents of ``folder``'s ``session.json`` (empty when there is none).

    Raises:
        RecordingError: The file exists but cannot be read or parsed.
    """
    p = Path(folder) / SESSION_FILE
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as e:
        raise RecordingError(p, f"unreadable session file: {_first_line(e)}") from None


def lap_entry(number: int, file: str, summary: dict) -> dict:
    """Return the ``session.json`` entry of lap ``number`` stored in ``file``, from its summary."""
    t = summary.get("time")
    return {"number": int(number), "file": file,
            "time": t if isinstance(t, (int, float)) and math.isfinite(t) else None,
            "penalty": summary.get("penalty", 0.0), "valid": bool(summary.get("valid", False)),
            "finished": bool(summary.get("finished", False)), "reason": str(summary.get("reason", ""))}


def update_session(folder: Path, meta: dict | None, entry: dict | None, can_log: str | None = None) -> None:
    """Add/replace one lap entry of ``session.json`` (atomically: temporary file, rename)."""
    s = read_session(folder) if (folder / SESSION_FILE).exists() else {}
    if meta is not None:
        s["meta"] = meta
    s.setdefault("format", "dil-session/1")
    s.setdefault("laps", [])
    if can_log is not None:
        s["can_log"] = can_log
    if entry is not None:
        s["laps"] = [x for x in s["laps"] if x.get("number") != entry["number"]] + [entry]
        s["laps"].sort(key=lambda x: x["number"])
    atomic_write_text(folder / SESSION_FILE, json.dumps(s, indent=1, allow_nan=False, default=str))


def recover_folder(folder: str | Path) -> list[tuple[Path, str]]:
    """Turn every crash journal in ``folder`` into a lap file; [(lap path or journal, what happened)].

    A journal whose lap had ended (its END record is there) becomes that lap as it finished;
    one cut short becomes an aborted, invalid lap up to its last complete block. A damaged
    block in the middle is read past (:func:`dil_app.record.journal.read_journal`). The lap
    is written to ``lap_NN.mf4.tmp``, read back and compared with what was recovered (rows,
    samples, ECU rows and summary) before it is renamed into place; only then is the journal
    removed, and only when every byte of it was converted: one with skipped or cut-short
    bytes is kept as ``lap_NN.partial.bad``. A journal that cannot be converted, whose lap
    does not verify, or whose ``lap_NN.mf4`` already exists with other data is left where it
    is (the first element is then the journal itself) and nothing is overwritten.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise RecordingError(folder, "not a folder")
    return [_recover_journal(folder, j) for j in sorted(folder.glob(f"*{PARTIAL_SUFFIX}"))]


def _recover_journal(folder: Path, j: Path) -> tuple[Path, str]:
    """One journal of :func:`recover_folder`: (the lap file, what it holds) or (the journal, why it was left)."""
    from dil_app.record.journal import JournalError, read_journal

    try:
        c = read_journal(j)
    except JournalError as e:
        return j, f"left as is: {e}"
    want = L.O_SIZE + L.U_SIZE
    if int(c.header.get("veh_cols", -1)) != want:
        return j, f"left as is: journal has {c.header.get('veh_cols')} vehicle columns, this dil-app {want}"
    if not len(c.veh):
        return j, "left as is: no complete data block" + (f" ({c.problem})" if c.problem else "")
    meta = c.header.get("meta", {})
    if c.summary is not None:
        summary = dict(c.summary)
        if not c.whole:
            summary.update(recovered=True, journal_problem=c.problem)
    else:
        summary = partial_summary(c.header, c.veh, c.problem)
    summary.setdefault("t_start", float(c.veh[0, L.O_TIME]))
    summary.setdefault("t_end", float(c.veh[-1, L.O_TIME]))
    final = j.with_suffix(".mf4")
    if final.exists():  # converted before the crash, or another lap of that number: never overwritten
        if c.whole and not _differs(final, c.veh, c.ecu, None):
            j.unlink()
            fsync_dir(folder)
            return final, f"{len(c.veh)} rows, already converted: journal removed"
        return j, f"left as is: {final.name} exists and holds other data (move one of them elsewhere)"
    tmp = final.with_name(final.name + ".tmp")
    try:
        write_lap_mdf(tmp, meta, summary, c.veh, c.ecu)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        return j, f"left as is: cannot write {tmp.name}: {e.strerror or e}"
    problem = _differs(tmp, c.veh, c.ecu, summary)
    if problem:
        tmp.unlink(missing_ok=True)
        return j, f"left as is: the recovered lap did not verify ({problem})"
    os.replace(tmp, final)
    fsync_dir(folder)
    update_session(folder, meta if not (folder / SESSION_FILE).exists() else None,
                   lap_entry(summary.get("number", 0), final.name, summary))
    what = "completed lap" if c.summary is not None else (
        f"aborted lap up to t = {float(c.veh[-1, L.O_TIME]):.3f} s")
    line = f"{len(c.veh)} rows, {what}" + (f"; {c.problem}" if c.problem else "")
    if c.whole:
        j.unlink()
    else:
        bad = _free_name(j.with_name(j.name + ".bad"))
        os.replace(j, bad)
        line += f"; journal kept as {bad.name} ({c.lost_bytes} bytes not converted)"
    fsync_dir(folder)
    return final, line


def _differs(path: Path, veh: np.ndarray, ecu: np.ndarray | None, summary: dict | None) -> str:
    """Why the lap file ``path`` does not hold exactly ``veh``, ``ecu`` (and ``summary``), or "" if it does."""
    try:
        lap = read_lap(path)
    except RecordingError as e:
        return e.problem
    if len(lap.t) != len(veh):
        return f"{len(lap.t)} of {len(veh)} rows read back"
    outs, ins = veh[:, :L.O_SIZE], veh[:, L.O_SIZE:]
    if not (np.array_equal(lap.inputs(), ins, equal_nan=True)
            and np.array_equal(lap.outputs(), lap.as_recorded(outs), equal_nan=True)):
        return "the samples read back differ"
    want = ((lap.meta.get("storage") or {}).get("sha256") or {}).get("rows")
    if want is not None and want != rows_sha256(veh):
        return "the lap's fingerprint (sha256 of its rows) differs"
    e = lap.ecu_rows()
    n_ecu = 0 if ecu is None else len(ecu)
    if (0 if e is None else len(e)) != n_ecu:
        return f"{0 if e is None else len(e)} of {n_ecu} ECU rows read back"
    if n_ecu and not np.array_equal(e, lap.ecu_as_recorded(ecu), equal_nan=True):
        return "the ECU rows read back differ"
    want_ecu = ((lap.meta.get("storage") or {}).get("sha256") or {}).get("ecu")
    if n_ecu and want_ecu is not None and want_ecu != rows_sha256(ecu):
        return "the ECU rows' fingerprint (sha256) differs"
    if summary is not None:
        def canon(d: dict) -> str:
            return json.dumps(json.loads(json.dumps(d, allow_nan=True, default=str)), sort_keys=True)

        if canon(lap.summary) != canon(summary):
            return "the lap summary read back differs"
    return ""


def _free_name(path: Path) -> Path:
    """``path``, or ``path-2``, ``path-3``, ... whichever does not exist yet."""
    k, p = 2, path
    while p.exists():
        p = path.with_name(f"{path.name}-{k}")
        k += 1
    return p
