"""The engine sound in a process of its own, so that the sound card can never stall the physics.

Measured with :class:`~dil_app.adapters.sound.EngineSound` in the loop's process (10 min
paced, SDL's ``disk`` driver, one headless Chromium): its median call costs a few us, but its
worst took 219 ms and was the largest single source of late steps. pygame's
``Sound(buffer=...)`` and ``Channel.queue`` take SDL's audio-device lock while holding the
interpreter lock, and SDL's audio thread, which holds that lock while it mixes, is a native
thread of normal priority that the pacer cannot see: when the browser's renderer preempts it
inside the lock, the loop waits for both locks.

:class:`SoundProcess` has the interface the loop calls (``update_from``, ``update``,
``underruns``, ``available``, ``message``, ``preset``, ``latency_ms``, ``close``). The
engine's state crosses as six numbers in shared memory: ``update`` stores them (about 1 us,
no system call, no pickling, no thread), the child reads the newest whenever its channel
wants a block. A torn read (rpm of one block, load of the next) is harmless for a sound. The
child renders through the unchanged :class:`EngineSound` (same synth, same 10 ms blocks,
same latency estimate), at real-time priority one level below the loop where the system
allows it, and exits when the parent goes away (:func:`dil_app.proc.child_start`). The
priority is the platform host's for a helper of the loop (:func:`dil_app.proc.realtime_helper`,
as the pacer asks the host for the loop's): on Linux ``SCHED_FIFO | SCHED_RESET_ON_FORK``
(:func:`dil_app.proc.fifo_policy`), like the loop's: nothing the child starts inherits it, not
even a thread, so SDL's audio thread is raised once the mixer has started it
(:meth:`~dil_app.proc.Priority.include`; the threads that were there before, numpy's and the
parent watcher, and Python's own, the queue's feeder, stay at normal priority, as before); on
Windows ``HIGH_PRIORITY_CLASS`` for the whole process (below the loop's time-critical thread);
elsewhere normal priority.

When the loop stops feeding (paused, or the session is over) the child lets the channel run
dry after :data:`STALE_S` and does not count the silence as an underrun; an underrun is
the device running out while the loop is feeding.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import time
from pathlib import Path

import numpy as np

from dil_app.adapters.sound import engine_cues
from dil_app.config.sound_file import load_sound_preset
from dil_app.proc import Priority, child_args, child_start, native_threads, realtime_helper

START_TIMEOUT = 60.0  # [s] a cold child imports numpy, pygame and the synth (estimated, with margin)
STALE_S = 0.1  # [s] no new engine state for this long: the loop is paused, let the sound stop
POLL_S = 0.001  # [s] the child's look at its channel: 10 % of a 10 ms block
RT_PRIORITY = 9  # SCHED_FIFO priority of the child: one below the loop's (pacer.Pacer.rt_priority = 10)

# the shared cue vector
_RPM, _LOAD, _LIMITER, _SHIFTING, _SLIP, _SEQ = range(6)
# what the child reports back in shared memory
_UNDERRUNS, _BLOCKS = range(2)


class SoundProcess:
    """:class:`~dil_app.adapters.sound.EngineSound` in a child process, fed through shared memory."""

    def __init__(self, preset: str | Path = "gsxr600", *, block_ms: float = 10.0, seed: int = 0,
                 rt_priority: int | None = RT_PRIORITY, start_timeout: float = START_TIMEOUT) -> None:
        self.preset = load_sound_preset(preset)  # bad preset: ConfigError here, one line, before a process
        if not 1.0 <= block_ms <= 100.0:
            raise ValueError(f"block_ms must be within 1..100 ms, got {block_ms}")
        self.available = False
        self.message = ""
        self.latency_ms = float("nan")
        self.rate = 0
        ctx = mp.get_context("spawn")  # no copy of the loop's state, threads or scheduling
        self._cues_raw = ctx.RawArray("d", 6)
        self._stats_raw = ctx.RawArray("d", 2)
        self._cues = np.frombuffer(self._cues_raw, dtype=np.float64)
        self._stats = np.frombuffer(self._stats_raw, dtype=np.float64)
        self._back = ctx.Queue()
        self._stop = ctx.Event()
        self._seq = 0.0
        self._closed = False
        self._proc = ctx.Process(
            target=_play, name="dil-sound", daemon=True,
            args=(str(preset), float(block_ms), int(seed), rt_priority, self._cues_raw, self._stats_raw,
                  self._back, self._stop, *child_args()))
        self._proc.start()
        reply: tuple = ("off", f"sound off: the sound process did not start within {start_timeout:.0f} s")
        end = time.monotonic() + start_timeout
        while time.monotonic() < end:
            try:
                reply = self._back.get(timeout=0.2)
                break
            except queue.Empty:
                if not self._proc.is_alive():
                    reply = ("off", f"sound off: the sound process exited at start (code {self._proc.exitcode})")
                    break
        if reply[0] == "ready":
            _kind, self.message, self.latency_ms, self.rate = reply
            self.available = True
        else:
            self.message = str(reply[1])
            self.close()

    # ------------------------------------------------------------------ the loop's calls
    def update(self, rpm: float, load: float, limiter: bool, shifting: bool, tire_slip: float = 0.0) -> None:
        """Store the engine's state for the child (never blocks)."""
        if self._closed:
            return
        c = self._cues
        c[_RPM] = rpm
        c[_LOAD] = load
        c[_LIMITER] = 1.0 if limiter else 0.0
        c[_SHIFTING] = 1.0 if shifting else 0.0
        c[_SLIP] = tire_slip
        self._seq += 1.0
        c[_SEQ] = self._seq  # last: the child sees a new state when this changes

    def update_from(self, out: np.ndarray, state: np.ndarray, rev_limit_rpm: float) -> None:
        """:meth:`update` with the cues of the model's last output row and state
        (:func:`~dil_app.adapters.sound.engine_cues`)."""
        self.update(*engine_cues(out, state, rev_limit_rpm, self.preset.tire))

    @property
    def underruns(self) -> int:
        """Blocks the sound device ran out of so far, as the child counted."""
        return int(self._stats[_UNDERRUNS])

    @property
    def blocks(self) -> int:
        """Blocks the child has queued on its channel so far."""
        return int(self._stats[_BLOCKS])

    def poll_message(self) -> str | None:
        """A message from the child since the last call (the device lost mid-session), or None."""
        try:
            kind, msg = self._back.get_nowait()
        except (queue.Empty, OSError, ValueError):
            return None
        if kind == "lost":
            self.available = False
            self.message = str(msg)
        return str(msg)

    def close(self) -> None:
        """Stop the sound, end the child (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._proc.join(5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(5.0)
        self._back.cancel_join_thread()
        self._back.close()
        if self.available:
            self.available = False
            self.message = "sound: closed"


def _play(preset: str, block_ms: float, seed: int, rt_priority: int | None, cues_raw, stats_raw,
          back, stop, parent: int, by_main_thread: bool = False) -> None:
    """The child: one EngineSound, fed from shared memory until told to stop or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C belongs to the parent, which closes us
    child_start(parent, by_main_thread)  # ordinary scheduling first, and gone with the parent
    # the platform host's priority for a helper of the loop (Linux: SCHED_FIFO with reset-on-fork
    # for this thread alone; Windows: the high class); not granted: normal priority, the sound
    # may underrun on a busy machine, the loop never waits
    priority = realtime_helper(int(rt_priority)) if rt_priority else Priority(False, "normal")
    try:
        _run(priority, preset, block_ms, seed, cues_raw, stats_raw, back, stop, parent)
    finally:
        priority.close()


def _run(priority: Priority, preset: str, block_ms: float, seed: int, cues_raw, stats_raw, back, stop,
         parent: int) -> None:
    """The child's sound at ``priority`` (its threads SDL starts raised with it, where granted)."""
    realtime = f", {priority.text}" if priority.granted else ""
    existing = set(native_threads())  # numpy's (OpenBLAS) threads, the watcher: not raised
    try:
        from dil_app.adapters.sound import EngineSound

        snd = EngineSound(preset, block_ms=block_ms, seed=seed)
    except Exception as e:  # noqa: BLE001 - reported to the parent as one line
        back.put(("off", f"sound off: the sound process could not start: {type(e).__name__}: {e}"))
        return
    if not snd.available:
        back.put(("off", snd.message or "sound off"))
        return
    if priority.granted:
        priority.include(_new_native_threads(existing))
    back.put(("ready", f"{snd.message} (own process{realtime})", snd.latency_ms, snd.rate))
    cues = np.frombuffer(cues_raw, dtype=np.float64)
    stats = np.frombuffer(stats_raw, dtype=np.float64)
    seq = 0.0
    fed_at = -1.0
    try:
        while not stop.is_set() and os.getppid() == parent:
            now = time.monotonic()
            s = cues[_SEQ]
            if s != seq:
                seq, fed_at = s, now
            if fed_at >= 0.0 and now - fed_at <= STALE_S:
                c = cues.copy()
                snd.update(float(c[_RPM]), float(c[_LOAD]), c[_LIMITER] > 0.5, c[_SHIFTING] > 0.5, float(c[_SLIP]))
                if not snd.available:  # the device went away: say so once, the session goes on
                    back.put(("lost", snd.message))
                    break
            elif fed_at >= 0.0:
                snd.rest()  # not fed: let it fall silent, and do not call the restart an underrun
            stats[_UNDERRUNS] = snd.underruns
            stats[_BLOCKS] = snd.blocks
            time.sleep(POLL_S)
    finally:
        snd.close()


def _new_native_threads(existing: set[int]) -> list[int]:
    """SDL's threads (the audio thread that mixes into the device), to raise with the child: the
    native threads that starting the mixer created (not in ``existing``, not one of Python's)."""
    import threading

    python = {t.native_id for t in threading.enumerate()}
    return [tid for tid in native_threads() if tid not in existing and tid not in python]


__all__ = ["SoundProcess", "STALE_S"]
