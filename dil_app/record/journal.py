"""The crash-safe journal a lap is streamed to while it is driven (``lap_NN.partial``).

An MDF4 file is written once, at the end of a lap; until then the lap's rows go to a
journal beside it, appended block by block. A program that dies (SIGKILL, power cut of the
process, an exception) leaves the journal; :func:`read_journal` gives back everything up to
its last complete block, and ``dil recover`` turns it into a normal (aborted) lap file.

Layout (all integers little-endian)::

    b"DILJRNL1"  u32 n  <n bytes of JSON header>  u32 crc32(header)
    then records:  4-byte tag  u32 rows  u32 cols  u32 crc32(payload)  payload
      tag b"VEH ": rows x (O_SIZE + U_SIZE) float64, output row then the input row that made it
      tag b"ECU ": rows x len(ecu.SIGNALS) float64, one row per ECU tick
      tag b"END ": rows = length of a JSON lap summary (cols 0), written by end_lap

Every record carries the checksum of its payload, and its tag is a sync marker: a record
whose checksum fails (a damaged block in the middle of the file) is skipped, and reading
resumes at the next record whose tag, shape and checksum all hold, found by scanning for the
tags (a false match needs a payload whose crc32 happens to agree: about 1 in 4e9). So the
format needs no change to read past a bad block, and journals written before this reader
read the same way. A record cut short at the end of the file (a write in progress when the
process died) ends the readable part. :class:`JournalContents` says what was skipped: how
many damaged regions, their bytes, and the model-rate rows they held (from the time gap).
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dil_app.vehicle.indices import O_TIME

MAGIC = b"DILJRNL1"
TAG_VEH = b"VEH "
TAG_ECU = b"ECU "
TAG_END = b"END "
_REC = struct.Struct("<4sIII")


class JournalWriter:
    """Append-only writer; :meth:`flush` hands the bytes to the OS, :meth:`sync` to the disk."""

    def __init__(self, path: Path, header: dict[str, object]):
        self.path = Path(path)
        self._f = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        blob = json.dumps(header, allow_nan=True).encode("utf-8")
        self._f.write(MAGIC + struct.pack("<I", len(blob)) + blob + struct.pack("<I", zlib.crc32(blob)))
        self.sync()

    def write(self, tag: bytes, rows: np.ndarray) -> None:
        """Append one record of ``rows`` (a 2-D float array) under ``tag`` (``TAG_VEH`` or ``TAG_ECU``)."""
        a = np.ascontiguousarray(rows, dtype="<f8")
        payload = a.tobytes()
        self._f.write(_REC.pack(tag, a.shape[0], a.shape[1], zlib.crc32(payload)) + payload)

    def write_summary(self, summary: dict[str, object]) -> None:
        """Append the ``END`` record: the lap's summary as JSON."""
        blob = json.dumps(summary, allow_nan=True).encode("utf-8")
        self._f.write(_REC.pack(TAG_END, len(blob), 0, zlib.crc32(blob)) + blob)

    def flush(self) -> None:
        """Hand the written bytes to the OS: they survive the process being killed."""
        self._f.flush()

    def sync(self) -> None:
        """Flush and fsync: the bytes survive the machine going down too."""
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        """Sync and close the file (idempotent)."""
        if not self._f.closed:
            self.sync()
            self._f.close()


@dataclass(frozen=True)
class JournalContents:
    """What :func:`read_journal` recovered: header, vehicle and ECU rows, summary, and what cut it short."""

    header: dict
    veh: np.ndarray  # (n, O_SIZE + U_SIZE)
    ecu: np.ndarray | None  # (m, len(SIGNALS)) or None when no ECU rows were written
    summary: dict | None  # the END record (a lap that was finished), else None
    problem: str  # "" if the journal was read whole, else what was skipped or cut it short
    skipped_blocks: int = 0  # damaged regions in the middle read past (each at least one record)
    skipped_rows: int = 0  # model-rate (VEH) rows lost in them, from the time gap around each
    lost_bytes: int = 0  # bytes not converted: the damaged regions and a cut-short tail

    @property
    def whole(self) -> bool:
        """True when every byte of the journal was read into a record (nothing skipped or cut short)."""
        return self.lost_bytes == 0


class JournalError(Exception):
    """The file is not a journal (or its header is damaged): the message says which."""


def read_journal(path: str | Path) -> JournalContents:
    """Everything readable in a journal; raises :class:`JournalError` if there is no valid header."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise JournalError(f"cannot read: {e.strerror}") from None
    if not data.startswith(MAGIC):
        raise JournalError("not a dil-app lap journal (bad magic bytes)")
    if len(data) < len(MAGIC) + 4:
        raise JournalError("journal header truncated")
    (n,) = struct.unpack_from("<I", data, len(MAGIC))
    pos = len(MAGIC) + 4
    blob = data[pos:pos + n]
    if len(blob) < n or len(data) < pos + n + 4:
        raise JournalError("journal header truncated")
    (crc,) = struct.unpack_from("<I", data, pos + n)
    if zlib.crc32(blob) != crc:
        raise JournalError("journal header checksum mismatch")
    header = json.loads(blob.decode("utf-8"))
    pos += n + 4
    shapes = {TAG_VEH: header.get("veh_cols"), TAG_ECU: header.get("ecu_cols"), TAG_END: 0}
    veh: list[np.ndarray] = []
    ecu: list[np.ndarray] = []
    summary = None
    problems: list[str] = []
    gaps: list[int] = []  # index into veh (blocks read before it) of each damaged region
    lost = 0
    while pos < len(data):
        rec = _record_at(data, pos, shapes)
        if isinstance(rec, str):  # not a good record here: resume at the next one, if any
            nxt = _next_record(data, pos + 1, shapes)
            if nxt is None:
                problems.append(rec)
                lost += len(data) - pos
                break
            gaps.append(len(veh))
            lost += nxt - pos
            pos = nxt
            continue
        tag, rows, cols, payload, end = rec
        if tag == TAG_END:
            summary = json.loads(payload.decode("utf-8"))
        else:
            (veh if tag == TAG_VEH else ecu).append(np.frombuffer(payload, "<f8").reshape(rows, cols))
        pos = end
    skipped_rows = sum(_gap_rows(veh, k) for k in set(gaps))
    if gaps:
        problems.insert(0, f"{len(gaps)} damaged block{'s' if len(gaps) > 1 else ''} skipped "
                           f"(~{skipped_rows} rows)")
    nveh = int(header.get("veh_cols", 0))
    V = np.concatenate(veh).astype(float, copy=False) if veh else np.zeros((0, nveh))
    E = np.concatenate(ecu).astype(float, copy=False) if ecu else None
    return JournalContents(header=header, veh=V, ecu=E, summary=summary, problem="; ".join(problems),
                           skipped_blocks=len(gaps), skipped_rows=skipped_rows, lost_bytes=lost)


def _record_at(data: bytes, pos: int, shapes: dict[bytes, object]
               ) -> tuple[bytes, int, int, bytes, int] | str:
    """The record starting at ``pos`` (tag, rows, cols, payload, end), or why there is none.

    A good record has a known tag, the column count the header gives for it (0 for END) and a
    payload of the stated size whose crc32 matches.
    """
    if len(data) - pos < _REC.size:
        return f"last record cut short at byte {pos}"
    tag, rows, cols, crc = _REC.unpack_from(data, pos)
    if tag not in shapes:
        return f"unreadable bytes from byte {pos} (no record tag)"
    want = shapes[tag]
    if want is not None and cols != int(want):  # type: ignore[call-overload]
        return f"damaged record header at byte {pos}"
    start = pos + _REC.size
    size = rows if tag == TAG_END else rows * cols * 8
    if len(data) - start < size:
        return f"last record cut short at byte {pos}"
    payload = data[start:start + size]
    if zlib.crc32(payload) != crc:
        return f"record checksum mismatch at byte {pos}"
    return tag, rows, cols, payload, start + size


def _next_record(data: bytes, pos: int, shapes: dict[bytes, object]) -> int | None:
    """The first byte at or after ``pos`` where a good record starts (see :func:`_record_at`), else None."""
    found = {tag: data.find(tag, pos) for tag in shapes}
    while True:
        live = [i for i in found.values() if i >= 0]
        if not live:
            return None
        i = min(live)
        if not isinstance(_record_at(data, i, shapes), str):
            return i
        for tag, j in found.items():
            if j == i:
                found[tag] = data.find(tag, i + 1)


def _gap_rows(veh: list[np.ndarray], k: int) -> int:
    """Model-rate rows missing between vehicle block ``k - 1`` and block ``k`` (0 at either end).

    A vehicle row's time is column ``O_TIME``; the model's step is read from the rows themselves.
    """
    if k == 0 or k >= len(veh):
        return 0
    before, after = veh[k - 1], veh[k]
    times = np.concatenate([before[-2:, O_TIME], after[:2, O_TIME]])
    steps = np.diff(times)
    dt = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    if not dt > 0:
        return 0
    return max(0, int(round((after[0, O_TIME] - before[-1, O_TIME]) / dt)) - 1)
