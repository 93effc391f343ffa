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

A record whose bytes are cut short or whose checksum fails ends the readable part: it and
everything after it are dropped (a write in progress when the process died).
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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
    problem: str  # "" if the journal ended cleanly, else what cut it short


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
    veh: list[np.ndarray] = []
    ecu: list[np.ndarray] = []
    summary = None
    problem = ""
    while pos < len(data):
        if len(data) - pos < _REC.size:
            problem = f"last record cut short at byte {pos}"
            break
        tag, rows, cols, crc = _REC.unpack_from(data, pos)
        start = pos + _REC.size
        size = rows if tag == TAG_END else rows * cols * 8
        payload = data[start:start + size]
        if tag not in (TAG_VEH, TAG_ECU, TAG_END):
            problem = f"unknown record at byte {pos}"
            break
        if len(payload) < size:
            problem = f"last record cut short at byte {pos}"
            break
        if zlib.crc32(payload) != crc:
            problem = f"record checksum mismatch at byte {pos}"
            break
        if tag == TAG_END:
            summary = json.loads(payload.decode("utf-8"))
        else:
            (veh if tag == TAG_VEH else ecu).append(np.frombuffer(payload, "<f8").reshape(rows, cols))
        pos = start + size
    nveh = int(header.get("veh_cols", 0))
    V = np.concatenate(veh).astype(float, copy=False) if veh else np.zeros((0, nveh))
    E = np.concatenate(ecu).astype(float, copy=False) if ecu else None
    return JournalContents(header=header, veh=V, ecu=E, summary=summary, problem=problem)
