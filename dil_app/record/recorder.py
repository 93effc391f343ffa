"""Streaming a run to disk: one MDF4 file per lap, a crash journal while it is driven.

Usage (the loop, the maneuver runner and ``dil sim`` do this)::

    meta = run_metadata(car=car, course=course, coupling=ecu, driver="autopilot", kind="session")
    rec = Recorder(run_folder("runs", "autopilot", car, course), meta)
    rec.begin_lap(1, initial_state=S.copy())      # S before the lap's first model step
    ... every block:  rec.add(out_rows, input_rows)   # every model step, in order, none skipped
    ... every ECU tick (after its block was added): rec.add_ecu(ecu.signal_row())
    rec.end_lap({"number": 1, "time": 66.1, "penalty": 0.0, "valid": True, "finished": True,
                 "sectors": [...], "cones": 0, "reason": "finished"})     # -> runs/.../lap_01.mf4
    rec.close()

Files in the run folder: ``lap_NN.mf4`` (see :mod:`dil_app.record.recording`), ``session.json``
(the run's metadata and one entry per lap: number, file, time, valid; rewritten atomically after
each lap), ``lap_NN.partial`` while lap NN is being driven, and ``can.blf`` when the CAN traffic
is logged (:func:`can_log_path`: build the ECU's ``CanConfig.load(log_file=...)`` with it).

Crash safety: the rows of the lap being driven are appended to ``lap_NN.partial``
(:mod:`dil_app.record.journal`), handed to the OS once per simulated second of rows (so a
killed process loses at most that second) and fsync'd at most once per wall second (so a
300x unpaced session does not wait on the disk 300 times a second; the Recorder is the only
code here that reads a clock, and only for that). ``end_lap`` writes the lap summary into the
journal, converts it to ``lap_NN.mf4.tmp``, renames that to ``lap_NN.mf4`` and only then
deletes the journal, so a completed lap is never lost: if the program dies during the
conversion, ``dil recover`` rebuilds the lap from the journal, summary included. A lap is
durable once the journal's end record is fsync'd: :meth:`Recorder.durable` says when (at once
inline; in background mode when the journal thread has caught up, without waiting for the
MDF4 conversion), and the callers report a lap as done only then (``Loop.end_lap`` before its
``on_lap``, ``learning_session`` between blocks, so the unpaced loop does not wait).

A failed write (disk full, I/O error, the folder gone: an ``OSError`` of the journal, the MDF4
conversion or ``session.json``) stops the recording where it happens: :attr:`Recorder.error`
becomes a :class:`RecordingStopped` (``recording stopped: <folder>: No space left on device;
...``), nothing more is written (``add``, ``begin_lap`` and ``end_lap`` do nothing), what is
durable stays (completed laps, and the lap in progress up to its last flushed second in its
journal, for ``dil recover``). The owner checks :attr:`Recorder.error` between blocks or laps
(the background journal thread's error is taken up at the next flush, a simulated second at
most) and decides: end the run, or drive on unrecorded; :meth:`close` never raises it.

Memory: only the current second of rows is held; ``end_lap`` reads one lap back from its
journal to write the MDF4 file (one lap at a time, never a session).

Background mode (``background=True``, what the paced loop and ``dil autopilot`` use): the
journal's writes and fsyncs run in a thread of their own (an fsync can take 10-20 ms), and
the MDF4 conversion of a finished lap runs in a *process* of its own (:func:`_convert_lap`,
one spawned worker, started with the Recorder so that it exists before the loop is paced
and takes none of its scheduling). Measured in a thread, the ~1.25 CPU-s conversion (of the first format) of a
66 s lap stalled the paced loop by up to ~100 ms at every lap end: numpy's and asammdf's
long calls hold the interpreter lock for longer than the loop's 2 ms block. Only a path
and the run's metadata cross to the worker (it reads the lap from the journal on disk); the
session file is still updated by the Recorder's own process, under its lock.
"""

from __future__ import annotations

import dataclasses
import math
import os
import socket
import sys
import threading
import time
import multiprocessing as mp
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dil_app.record import recording as R
from dil_app.record.journal import JournalWriter, read_journal
from dil_app.record.names import inside, safe_name
from dil_app.config.provenance import file_info
from dil_app.ecu.controllers import TrustedController
from dil_app.errors import DilError
from dil_app.vehicle import layout as L
from dil_app.proc import child_args, child_start, ignore_signals, terminal_signals

if TYPE_CHECKING:
    from dil_app.vehicle.coupling_source import CouplingSource

CAN_LOG_NAME = "can.blf"
FLUSH_SIM_S = 1.0  # [s] simulated time of rows per journal block (the most a crash loses)
SYNC_WALL_S = 1.0  # [s] wall time between fsyncs of the journal


def _jsonable(x: object) -> object:
    """Plain JSON values from numpy scalars/arrays, tuples, paths and dataclasses."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x)
    if isinstance(x, Path):
        return str(x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _jsonable({f.name: getattr(x, f.name) for f in dataclasses.fields(x)})
    if x is None or isinstance(x, (int, str)):
        return x
    return str(x)


def _coupling_meta(coupling: CouplingSource | None) -> tuple[dict, dict | None, int | None]:
    """(coupling description, estimator weights file info, source's seed) of a coupling source.

    From the source's own :meth:`~dil_app.vehicle.coupling_source.CouplingSource.describe`;
    its ``estimator_weights`` go to the metadata's top level, its ``seed`` is the run's default.
    A plug-in controller adds ``plugin``: ``{"spec", "path", "sha256"}`` of its source file.
    """
    if coupling is None:
        return {"type": "inputs", "note": "the Haldex command column of the driver inputs"}, None, None
    desc = dict(coupling.describe())
    weights = desc.pop("estimator_weights", None)
    ctl = desc.get("controller")
    if isinstance(ctl, TrustedController):  # a plug-in made the run: which one, by its source's sha256
        desc["controller"], desc["plugin"] = str(ctl), ctl.describe()
    return desc, weights, desc.get("seed")


def run_metadata(*, car, course=None, coupling: CouplingSource | None = None, driver: str, seed: int | None = None, kind: str,
                 extra: dict | None = None) -> dict:
    """The run's metadata as plain JSON values (see the module docstring of recorder.py).

    ``driver``: "autopilot" | "person: <device>" | "maneuver: <name>" | "replay" | "script: <file>";
    ``kind``: "session" | "maneuver" | "sim" | "drive" | "replay"; ``seed`` defaults to the ECU's.
    ``extra`` is merged in last (e.g. ``{"maneuver": name}``, ``{"replay_of": path}``).
    """
    import dil_app

    v = car.vehicle
    cdesc, weights, ecu_seed = _coupling_meta(coupling)
    meta: dict[str, object] = {
        "format": R.FORMAT,
        "dil_version": dil_app.__version__,
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "host": socket.gethostname(),
        "kind": kind,
        "driver": driver,
        "seed": seed if seed is not None else ecu_seed,
        "vehicle": {"name": getattr(v.params, "name", ""), "path": str(v.path), "sha256": v.sha256,
                    "dt": float(car.dt)},
        "course": None,
        "coupling": cdesc,
        "estimator_weights": weights,
        "can_log": (cdesc.get("can") or {}).get("log_file") if cdesc.get("type") == "ecu" else None,
    }
    if course is not None:
        info = file_info(course.path) if course.path else None
        meta["course"] = {"name": course.name, "id": Path(course.path).stem if course.path else course.name,
                          "path": str(course.path), "sha256": info["sha256"] if info else None,
                          "length": float(course.length), "mu_road": float(course.mu_road),
                          "start_pose": [float(a) for a in course.start_pose]}
    if extra:
        meta.update(extra)
    return _jsonable(meta)  # type: ignore[return-value]


def run_folder(base: str | Path, kind: str, car, course=None, name: str | None = None) -> Path:
    """A new folder ``<base>/<kind>_<vehicle>_<course or name>_<UTC time>`` (suffix -2, -3 if taken).

    Each part is a :func:`~dil_app.record.names.safe_name` (a maneuver's ``name: x/../..``
    from its file cannot put the folder elsewhere), and the folder is checked to be under
    ``base`` (RecordingError otherwise).
    """
    stem = Path(car.vehicle.path).name.removesuffix(".yaml")
    where = name or (Path(course.path).stem if course is not None and course.path else
                     (course.name if course is not None else ""))
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    label = "_".join(safe_name(x) for x in (kind, stem, where, stamp) if x)
    folder = Path(base) / label
    k = 2
    while folder.exists():
        folder = Path(base) / f"{label}-{k}"
        k += 1
    return inside(base, folder)


class RecordingStopped(R.RecordingError):
    """A write of the recording failed: nothing more is recorded; one line naming the folder and the error."""

    def __init__(self, folder: Path, reason: str, kept: str):
        DilError.__init__(self, f"recording stopped: {folder}: {reason}; {kept}")
        self.path = str(folder)
        self.problem = reason


def _reason(e: BaseException) -> str:
    """"No space left on device" for an OSError, else its text."""
    if isinstance(e, OSError) and e.strerror:
        return e.strerror
    return str(e) or type(e).__name__


def can_log_path(folder: str | Path) -> Path:
    """Where a run's CAN traffic goes: ``<run folder>/can.blf`` beside the laps."""
    return Path(folder) / CAN_LOG_NAME


class Recorder:
    """Streams one run (session) to disk: one MDF4 file per lap, plus the run's metadata."""

    def __init__(self, folder: str | Path, meta: dict[str, object], *, background: bool = False,
                 compression: int = R.COMPRESSION, flush_sim_s: float = FLUSH_SIM_S,
                 sync_wall_s: float = SYNC_WALL_S):
        """``background=True`` converts finished laps to MDF4 in a worker process (``end_lap`` returns
        at once with the path the file will have, :meth:`durable` when its journal is on disk;
        :meth:`wait` / :meth:`close` block until written): for the paced loop, which must not
        stall for the ~1 s a 66 s lap takes to compress."""
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise R.RecordingError(self.folder, f"cannot create the recording folder: {e.strerror}") from None
        self.meta = _jsonable(dict(meta))
        self.compression = compression
        dt = float((self.meta.get("vehicle") or {}).get("dt", 0.001) or 0.001)
        self._flush_rows = max(1, int(round(flush_sim_s / dt)))
        self._sync_wall_s = sync_wall_s
        self._cols = L.O_SIZE + L.U_SIZE
        self._buf = np.empty((self._flush_rows + 64, self._cols))
        self._n = 0
        self._ecu: list[np.ndarray] = []
        self._journal: JournalWriter | None = None
        self._number = 0
        self._lap_header: dict = {}
        self._rows = 0
        self._last_sync = time.monotonic()
        self._paths: list[Path] = []
        self._lock = threading.Lock()
        self._pool = (ThreadPoolExecutor(max_workers=1, thread_name_prefix="dil-recorder")
                      if background else None)
        self._io = (ThreadPoolExecutor(max_workers=1, thread_name_prefix="dil-journal")
                    if background else None)
        self._procs: ProcessPoolExecutor | None = None
        if background:
            self._procs = ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"),
                                              initializer=_worker_init, initargs=(*child_args(), str(self.folder)))
            self._warm = self._procs.submit(_worker_ready)  # spawned now, not at the first lap's end
        self._pending: list[Future] = []
        self._closed = False
        self.flushed_rows = 0  # rows of the current lap handed to the OS (what a crash keeps)
        self.error: RecordingStopped | None = None  # the first failed write: nothing recorded since
        self._laps_done: list[int] = []  # laps whose end record is durable
        self._durable: dict[int, Future] = {}  # lap -> its end record on disk (True) or failed (False)
        can = self.meta.get("can_log")
        try:
            R.update_session(self.folder, self.meta, None, can_log=str(can) if can else None)
        except OSError as e:
            self._shutdown()
            raise R.RecordingError(self.folder / R.SESSION_FILE, f"cannot write: {_reason(e)}") from None

    # -- a failed write stops the recording ------------------------------------------------
    def _fail(self, e: BaseException | str, lap: int | None = None, journal_kept: bool = True) -> None:
        """Stop recording after a failed write (the first failure is the one reported; any thread).

        Only :attr:`error` is set here; the lap in progress keeps its journal as it is (its
        complete blocks are what ``dil recover`` reads), closed by the owner's next call.
        """
        with self._lock:
            if self.error is not None:
                return
            if lap is None and self._journal is not None:
                lap = self._number
            done = sorted(set(self._laps_done) - ({lap} if lap is not None else set()))
            kept = (f"laps {', '.join(map(str, done))} kept" if done else "no completed lap before it")
            if lap is not None and journal_kept:
                kept += (f"; lap {lap} is in {self._journal_path(lap).name} up to its last flushed second: "
                         f"dil recover {self.folder}")
            self.error = RecordingStopped(self.folder, e if isinstance(e, str) else _reason(e), kept)

    def _drop_journal(self) -> None:
        """Close the journal of the lap in progress without an end record (after a failed write)."""
        j, self._journal = self._journal, None
        if isinstance(j, JournalWriter):
            for close in (j.close, j._f.close):  # close() flushes first; on a full disk only the file closes
                try:
                    close()
                    break
                except OSError:
                    continue
        elif isinstance(j, _JournalInThread):
            j.close()  # skipped by the thread if its own write failed

    # -- laps ------------------------------------------------------------------------------
    @property
    def paths(self) -> list[Path]:
        """The .mf4 files of the laps ended so far (in background mode: written or being written)."""
        return list(self._paths)

    @property
    def lap_open(self) -> bool:
        """Whether a lap has begun and not yet ended (its journal is open)."""
        return self._journal is not None

    def begin_lap(self, number: int, initial_state: np.ndarray | None = None,
                  lap_meta: dict | None = None) -> None:
        """Start lap ``number``; ``initial_state``: the state vector S before its first step (for replay);
        ``lap_meta``: metadata that holds for this lap only (e.g. the controller after a switch)."""
        if self._closed:
            raise RuntimeError("Recorder is closed")
        if self.error is not None:
            self._drop_journal()
            return
        if self._journal is not None:
            self.end_lap({"number": self._number, "time": math.nan, "valid": False, "finished": False,
                          "reason": "aborted: next lap began"})
        self._number = int(number)
        lap: dict[str, object] = {"number": self._number}
        if initial_state is not None:
            S = np.asarray(initial_state, float)
            lap["initial_state"] = [float(v) for v in S]
            lap["start"] = {"x": float(S[L.S_X]), "y": float(S[L.S_Y]), "yaw": float(S[L.S_PSI]),
                            "speed": float(S[L.S_U]), "gear": int(S[L.S_GEAR])}
        meta = dict(self.meta)
        if lap_meta:
            meta.update(_jsonable(lap_meta))  # type: ignore[arg-type]
        self._lap_header = {"format": "dil-journal/1", "number": self._number, "meta": meta, "lap": lap,
                            "veh_cols": self._cols, "ecu_cols": _n_signals(),
                            "output_columns": [n for n, _u in L.output_columns()]}
        jpath = self._journal_path(self._number)
        try:
            if self._io is not None:
                self._journal = _JournalInThread(self._io, jpath, self._lap_header, self._written)
            else:
                self._journal = JournalWriter(jpath, self._lap_header)
        except OSError as e:
            self._fail(e, self._number, journal_kept=False)
            return
        self._n = 0
        self._ecu = []
        self._rows = 0
        self.flushed_rows = 0

    def _journal_path(self, number: int) -> Path:
        return self.folder / f"lap_{number:02d}{R.PARTIAL_SUFFIX}"

    def add(self, outputs: np.ndarray, inputs: np.ndarray) -> None:
        """Model-rate output rows and the input rows that produced them (one per step, in order)."""
        if self.error is not None:
            self._drop_journal()
            return
        if self._journal is None:
            raise RuntimeError("Recorder.add before begin_lap")
        n = outputs.shape[0]
        if inputs.shape[0] != n:
            raise ValueError(f"{n} output rows but {inputs.shape[0]} input rows")
        if self._n + n > self._buf.shape[0]:
            self._flush()
            if self._journal is None:  # that write failed: recording stopped
                return
            if n > self._buf.shape[0]:  # a long block (dil sim runs 1 s at a time): straight through
                try:
                    self._journal.write(b"VEH ", np.hstack([outputs, inputs]))
                except OSError as e:
                    self._fail(e, self._number)
                    self._drop_journal()
                    return
                self._rows += n
                self._after_write()
                return
        b = self._buf
        b[self._n:self._n + n, :L.O_SIZE] = outputs
        b[self._n:self._n + n, L.O_SIZE:] = inputs
        self._n += n
        if self._n >= self._flush_rows:
            self._flush()

    def add_ecu(self, row: np.ndarray) -> None:
        """One row of ``ecu.SIGNALS`` at an ECU tick (its first field is ecu_time)."""
        if self.error is not None:
            return
        if self._journal is None:
            raise RuntimeError("Recorder.add_ecu before begin_lap")
        self._ecu.append(np.array(row, dtype=float))

    def _flush(self) -> None:
        j = self._journal
        if j is None:
            return
        if self._n:
            try:
                j.write(b"VEH ", self._buf[:self._n])
            except OSError as e:
                self._fail(e, self._number)
                self._drop_journal()
                return
            self._rows += self._n
            self._n = 0
        self._after_write()

    def _after_write(self) -> None:
        j = self._journal
        if j is None:
            return
        try:
            if self._ecu:
                j.write(b"ECU ", np.vstack(self._ecu))
                self._ecu = []
            if isinstance(j, _JournalInThread):
                j.flush(self._rows)  # flushed_rows follows when the thread has written them
            else:
                j.flush()
                self.flushed_rows = self._rows
            now = time.monotonic()
            if now - self._last_sync >= self._sync_wall_s:
                j.sync()
                self._last_sync = now
        except OSError as e:
            self._fail(e, self._number)
            self._drop_journal()
            return
        if isinstance(j, _JournalInThread) and j.error is not None:  # the thread's write failed
            self._fail(j.error, self._number)
            self._drop_journal()

    def end_lap(self, summary: dict[str, object]) -> Path:
        """Close the lap: summary into the journal, MDF4 to a temporary name, rename; returns the .mf4 path.

        Inline, it returns once the journal's end record is fsync'd and the lap file written;
        in background mode at once, the journal thread and the MDF4 worker following:
        :meth:`durable` says when the end record is on disk (the lap is durable then:
        ``dil recover`` rebuilds it whole from the journal), report the lap after that. After a
        failed write (:attr:`error`) it writes nothing.

        summary: number, time [s], penalty [s], valid, finished, sectors, cones, reason (and
        anything else JSON-able). The lap's first and last sample times are added as
        ``t_start`` / ``t_end`` (its boundaries in the run).
        """
        final = self.folder / f"lap_{self._number:02d}.mf4"
        if self.error is not None:
            self._drop_journal()
            return final
        if self._journal is None:
            raise RuntimeError("Recorder.end_lap without begin_lap")
        number = self._number
        self._durable[number] = _NOT_DURABLE
        self._flush()
        j = self._journal
        if j is None:  # the flush failed: recording stopped
            return final
        s = _jsonable(dict(summary))
        s.setdefault("number", self._number)
        s.update({k: v for k, v in self._lap_header["lap"].items() if k not in s})
        jpath = j.path
        try:
            j.write_summary(s)
            closed = j.close()  # fsync'd: the finished lap is on disk before anything else
        except OSError as e:
            self._fail(e, self._number)
            self._drop_journal()
            return final
        self._journal = None
        meta = self._lap_header["meta"]
        self._paths.append(final)
        if isinstance(j, _JournalInThread):  # durable when the thread has written and fsync'd its backlog
            self._durable[number] = closed
            closed.add_done_callback(lambda f, n=number: self._lap_durable(n) if f.result() else None)
            self._pending.append(self._pool.submit(self._finalise, jpath, final, meta, j))
        else:
            self._durable[number] = _DURABLE
            self._laps_done.append(number)
            self._finalise(jpath, final, meta)
        return final

    def _lap_durable(self, number: int) -> None:
        with self._lock:
            self._laps_done.append(number)

    def durable(self, number: int) -> Future:
        """When lap ``number``'s end record is on disk: a future of True, or of False if its write failed.

        Done at once inline (``end_lap`` wrote it); in background mode when the journal thread
        has written and fsync'd it (its backlog: up to seconds behind an unpaced loop).
        """
        return self._durable.get(int(number), _NOT_DURABLE)

    def _written(self, rows: int) -> None:
        self.flushed_rows = rows

    def _finalise(self, jpath: Path, final: Path, meta: dict, journal: _JournalInThread | None = None) -> Path | None:
        """The lap's journal (durable, its end record on disk) to ``final``; a failure stops the recording."""
        if journal is not None:
            if not journal.closed.result():  # the thread's write or fsync failed: not durable
                self._drop_path(final)
                self._fail(journal.error or "the lap journal could not be written", journal.number)
                return None
        if self._procs is not None:
            try:
                summary, failed = self._procs.submit(_convert_lap, str(jpath), str(final), meta,
                                                     self.compression).result()
            except BrokenProcessPool:  # the worker was killed (out of memory, a signal)
                summary, failed = {}, "the conversion process died"
        else:
            summary, failed = _convert_lap(jpath, final, meta, self.compression)
        if failed is not None:  # disk full, folder gone: the journal holds the lap, say how to get it
            self._drop_path(final)
            self._fail(f"cannot write {final.name} ({failed}); its journal {jpath.name} is kept, "
                       f"complete: dil recover {self.folder}")
            return None
        R.fsync_dir(self.folder)
        try:
            jpath.unlink()
            with self._lock:
                R.update_session(self.folder, None, R.lap_entry(summary.get("number", 0), final.name, summary))
        except OSError as e:  # the lap file is written; only the session index could not be
            self._fail(f"cannot update {R.SESSION_FILE} ({_reason(e)})")
        return final

    def _drop_path(self, final: Path) -> None:
        with self._lock:
            if final in self._paths:
                self._paths.remove(final)

    def wait(self) -> list[Path]:
        """Block until every lap handed to the background writer is on disk (a failure: :attr:`error`)."""
        pending, self._pending = self._pending, []
        for f in pending:
            f.result()
        return self.paths

    def close(self) -> list[Path]:
        """Finish a lap in progress as "aborted" (kept, marked invalid); idempotent. Returns the lap files.

        A failed write does not raise here: it is :attr:`error` (the owner reports it).
        """
        if self._closed:
            return self.paths
        try:
            if self._journal is not None and self.error is None:
                self.end_lap({"number": self._number, "time": math.nan, "penalty": 0.0, "valid": False,
                              "finished": False, "sectors": [], "cones": 0, "reason": "aborted"})
            self._drop_journal()  # after a failed write: the lap in progress as its journal holds it
            self.wait()
        finally:
            self._closed = True
            self._shutdown()
        return self.paths

    def _shutdown(self) -> None:
        if self._io is not None:
            self._io.shutdown(wait=True)
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        if self._procs is not None:
            self._procs.shutdown(wait=True)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _JournalInThread:
    """A :class:`JournalWriter` whose file work (writes, fsyncs, which can take 10-20 ms) runs in
    a thread of its own, in order: the paced loop only copies a block and queues it. Used by
    background recorders. The first ``OSError`` there is kept in :attr:`error` (the Recorder
    takes it up at its next flush) and the work queued after it is skipped: a journal ends at
    its last complete block."""

    def __init__(self, io: ThreadPoolExecutor, path: Path, header: dict, on_written) -> None:
        self.path = path
        self.number = int(header.get("number", 0))
        self._io = io
        self._on_written = on_written
        self.error: OSError | None = None
        self._w: JournalWriter | None = None

        def open_it() -> None:
            self._w = JournalWriter(path, header)

        self._submit(open_it)

    def _submit(self, fn) -> Future:
        def run() -> None:
            if self.error is not None:
                return
            try:
                fn()
            except OSError as e:
                self.error = e
                if self._w is not None:
                    try:
                        self._w._f.close()
                    except OSError:
                        pass

        return self._io.submit(run)

    def write(self, tag: bytes, rows: np.ndarray) -> None:
        block = np.array(rows, dtype="<f8", copy=True)  # the caller reuses its buffer
        self._submit(lambda: self._w.write(tag, block))

    def write_summary(self, summary: dict) -> None:
        self._submit(lambda: self._w.write_summary(summary))

    def flush(self, rows: int | None = None) -> None:
        def run() -> None:
            self._w.flush()
            if rows is not None:
                self._on_written(rows)

        self._submit(run)

    def sync(self) -> None:
        self._submit(lambda: self._w.sync())

    def close(self) -> Future:
        """Write what is queued, fsync and close; a future of whether it all reached the disk."""
        self.closed: Future = Future()

        def run() -> None:
            if self.error is None:
                try:
                    self._w.close()
                except OSError as e:
                    self.error = e
            self.closed.set_result(self.error is None)

        self._io.submit(run)
        return self.closed


_DURABLE: Future = Future()
_DURABLE.set_result(True)
_NOT_DURABLE: Future = Future()
_NOT_DURABLE.set_result(False)


def _convert_lap(jpath: str | Path, final: str | Path, meta: dict, compression: int) -> tuple[dict, str | None]:
    """Journal -> ``final.tmp`` -> ``final`` (in the worker process, or inline). Returns the lap's
    summary (with t_start / t_end) and None, or the reason the file could not be written."""
    jpath, final = Path(jpath), Path(final)
    with _folder_log(final.parent):
        return _convert(jpath, final, meta, compression)


def _convert(jpath: Path, final: Path, meta: dict, compression: int) -> tuple[dict, str | None]:
    c = read_journal(jpath)
    summary = dict(c.summary or {})
    if len(c.veh):
        summary.setdefault("t_start", float(c.veh[0, L.O_TIME]))
        summary.setdefault("t_end", float(c.veh[-1, L.O_TIME]))
    tmp = final.with_name(final.name + ".tmp")
    try:
        R.write_lap_mdf(tmp, meta, summary, c.veh, c.ecu, compression=compression)
        os.replace(tmp, final)
    except OSError as e:
        try:
            tmp.unlink(missing_ok=True)  # half a file, taking the space the journal's lap needs
        except OSError:
            pass
        return summary, str(e.strerror or e)
    return summary, None


LOG_NAME = "recorder.log"  # in the run folder: what a library printed in the conversion worker (if anything)


class _LogLines:
    """A text stream whose lines become log records (the conversion worker's ``sys.stdout``)."""

    def __init__(self, log) -> None:
        self.log = log
        self._part = ""

    def write(self, text: str) -> int:
        lines = (self._part + text).split("\n")
        self._part = lines.pop()
        for line in lines:
            if line.strip():
                self.log.info("printed: %s", line)
        return len(text)

    def flush(self) -> None:
        pass


@contextmanager
def _folder_log(folder: Path):
    """While a lap is converted inline, what a library printed goes to ``<folder>/recorder.log`` too
    (the conversion worker has that handler for good: :func:`_worker_log`)."""
    import logging

    log = logging.getLogger(R.THIRD_PARTY_LOG)
    if log.handlers:
        yield
        return
    handler = logging.FileHandler(folder / LOG_NAME, encoding="utf-8", delay=True)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s: %(message)s"))
    handler.handleError = lambda record: None  # a full disk: the log line is lost, no traceback
    log.addHandler(handler)
    try:
        yield
    finally:
        log.removeHandler(handler)
        handler.close()


def _worker_init(parent: int, by_main_thread: bool, folder: str | None = None) -> None:
    """The conversion worker: ordinary scheduling (never a real-time policy inherited), lower
    priority than anything interactive (nice 10), and it exits when the recorder's process goes
    (kill -9 of ``dil autopilot`` left it running for good: :func:`dil_app.proc.child_start`).

    Ctrl-C or a terminal's hang-up (Windows: Ctrl-C, Ctrl-Break, the console closed) reach the
    whole process group: the worker leaves them to the Recorder's process, which finishes its
    laps and then shuts the worker down (the worker printed a KeyboardInterrupt traceback and
    could die before the last lap was converted).
    """
    ignore_signals(terminal_signals())
    child_start(parent, by_main_thread, nice=10)
    _worker_log(folder)


def _worker_log(folder: str | None) -> None:
    """The worker's output goes to the log, never the user's terminal (which it shares with the loop).

    Its ``sys.stdout`` (asammdf's debug print, a ``print(format_exc())``) and the records of
    :data:`~dil_app.record.recording.THIRD_PARTY_LOG`, warnings included, are appended to
    ``<folder>/recorder.log``, a file made only when there is something to say.
    """
    import logging

    if folder is None:
        return
    handler = logging.FileHandler(Path(folder) / LOG_NAME, encoding="utf-8", delay=True)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s: %(message)s"))
    handler.handleError = lambda record: None  # a full disk: the log line is lost, no traceback
    for name in (R.THIRD_PARTY_LOG, "py.warnings"):
        log = logging.getLogger(name)
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False
    logging.captureWarnings(True)
    sys.stdout = _LogLines(logging.getLogger(R.THIRD_PARTY_LOG))


def _worker_ready() -> bool:
    with R.quiet_third_party("asammdf"):
        import asammdf  # noqa: F401 - imported once, before the first lap needs it

    return True


def _n_signals() -> int:
    from dil_app.ecu.ecu import SIGNALS

    return len(SIGNALS)


def describe_meta(meta: dict) -> str:
    """A few lines for a terminal: what a recording is."""
    veh = meta.get("vehicle") or {}
    course = meta.get("course") or {}
    cpl = meta.get("coupling") or {}
    lines = [f"dil-app {meta.get('dil_version')} {meta.get('kind')} run, "
             f"{meta.get('created_utc')} on {meta.get('host')}",
             f"driver     {meta.get('driver')}",
             f"vehicle    {veh.get('name')} ({veh.get('path')}, sha256 {str(veh.get('sha256'))[:16]})"]
    if course:
        lines.append(f"course     {course.get('name')} ({course.get('path')}, "
                     f"sha256 {str(course.get('sha256'))[:16]})")
    if meta.get("maneuver"):
        lines.append(f"maneuver   {meta.get('maneuver')}")
    if cpl.get("type") == "ecu":
        w = meta.get("estimator_weights") or {}
        lines.append(f"coupling   ECU controller {cpl.get('controller')}, estimator {cpl.get('estimator')}"
                     + (f" ({w.get('path')}, sha256 {str(w.get('sha256'))[:16]})" if w else "")
                     + f", seed {cpl.get('seed')}")
        cal = (cpl.get("calibration_files") or {}).get("controllers") or {}
        lines.append(f"calibration {cal.get('path')} (sha256 {str(cal.get('sha256'))[:16]})")
    elif cpl.get("type") == "fixed":
        lines.append(f"coupling   fixed Haldex command {cpl.get('command'):g} MBengt")
    else:
        lines.append(f"coupling   {cpl.get('type')}")
    if meta.get("can_log"):
        lines.append(f"CAN log    {meta.get('can_log')}")
    return "\n".join(lines)


__all__ = ["Recorder", "RecordingStopped", "run_metadata", "run_folder", "can_log_path", "describe_meta", "file_info"]
